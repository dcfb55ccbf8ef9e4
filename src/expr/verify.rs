//! Checks of a compiled program, so that evaluation may index its register file without
//! further thought: every register an instruction names is inside the file, jumps go forward
//! and stay within the program, no instruction is unreachable, and every register read (and
//! the result) has been written on every path that reaches it — the controls and `time`
//! (the first `preset` registers) being written before the first instruction — and every
//! `ddt` call names a record of its own (`0..ddt_calls`).

use super::program::{Op, Output};
use std::collections::HashMap;

/// `Err` says what is wrong (an internal error of the compiler).
pub(crate) fn verify(
    code: &[Op],
    registers: usize,
    preset: usize,
    ddt_calls: usize,
    output: Output,
) -> Result<(), String> {
    let mut defined = vec![false; registers];
    for d in defined.iter_mut().take(preset) {
        *d = true;
    }
    // What is defined on the ways into each jump target seen so far.
    let mut into: HashMap<usize, Vec<bool>> = HashMap::new();
    let merge = |into: &mut HashMap<usize, Vec<bool>>, at: usize, set: &[bool]| {
        into.entry(at)
            .and_modify(|old| {
                for (o, s) in old.iter_mut().zip(set) {
                    *o &= *s;
                }
            })
            .or_insert_with(|| set.to_vec());
    };
    let mut reachable = true;
    for pc in 0..=code.len() {
        match (into.remove(&pc), reachable) {
            (Some(set), true) => {
                for (d, s) in defined.iter_mut().zip(set) {
                    *d &= s;
                }
            }
            (Some(set), false) => defined = set,
            (None, true) => {}
            (None, false) => return Err(format!("instruction {pc} is unreachable")),
        }
        reachable = true;
        let Some(op) = code.get(pc) else {
            break;
        };
        for r in op.reads().into_iter().flatten() {
            if !defined.get(r as usize).copied().unwrap_or(false) {
                return Err(format!(
                    "instruction {pc} reads register {r} before it is written"
                ));
            }
        }
        match *op {
            Op::Ddt { cell, .. } if cell as usize >= ddt_calls => {
                return Err(format!("instruction {pc} names ddt record {cell}"));
            }
            Op::JumpIfZero { target, .. } | Op::Jump { target } => {
                let target = target as usize;
                if target <= pc || target > code.len() {
                    return Err(format!("instruction {pc} jumps to {target}"));
                }
                merge(&mut into, target, &defined);
                reachable = !matches!(op, Op::Jump { .. });
            }
            _ => {}
        }
        if let Some(dst) = op.dst() {
            match defined.get_mut(dst as usize) {
                Some(d) => *d = true,
                None => return Err(format!("instruction {pc} writes register {dst}")),
            }
        }
    }
    match output {
        Output::Reg(r) if !defined.get(r as usize).copied().unwrap_or(false) => {
            Err(format!("the result, register {r}, is not written"))
        }
        _ => Ok(()),
    }
}
