//! Solver kernels on RLC ladders of growing size: whole transient runs (cost per section per
//! step should stay flat as the ladder grows) and the sparse LU alone.
//!
//! Run with `cargo bench --bench solver`. The ladder: a 1 V step (UIC) into N sections of
//! series R = 1 Ω, L = 1 µH and shunt C = 1 nF, terminated by 50 Ω; TMAX fixes the step, so
//! every size takes the same number of steps.

use hemospice::analysis::system::System;
use hemospice::analysis::transient;
use hemospice::circuit::{Capacitor, Circuit, Inductor, Resistor, Source, TranSpec};
use hemospice::output::{OutputSink, Variable};

fn main() {
    divan::main();
}

/// Discards the output (the benchmark measures the solver, not the disk).
struct NullSink;

impl OutputSink for NullSink {
    fn begin(&mut self, _: &str, _: &str, _: &[Variable]) -> std::io::Result<()> {
        Ok(())
    }
    fn push(&mut self, _: &[f64]) -> std::io::Result<()> {
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// N-section ladder; `steps` fixed steps of 1 ns.
pub fn ladder(sections: usize, steps: usize) -> Circuit {
    let mut c = Circuit {
        title: format!("rlc ladder {sections}"),
        ..Circuit::default()
    };
    c.nodes.push("in".into());
    c.vsources.push(Source {
        name: "v1".into(),
        nodes: [Some(0), None],
        dc: 1.0,
        waveform: None,
        ac: None,
    });
    let mut prev = 0;
    for k in 1..=sections {
        let mid = c.nodes.len();
        c.nodes.push(format!("m{k}"));
        let out = c.nodes.len();
        c.nodes.push(format!("n{k}"));
        c.resistors.push(Resistor {
            name: format!("r{k}"),
            nodes: [Some(prev), Some(mid)],
            resistance: 1.0,
        });
        c.inductors.push(Inductor {
            name: format!("l{k}"),
            nodes: [Some(mid), Some(out)],
            inductance: 1e-6,
            ic: Some(0.0),
        });
        c.capacitors.push(Capacitor {
            name: format!("c{k}"),
            nodes: [Some(out), None],
            capacitance: 1e-9,
            ic: Some(0.0),
        });
        prev = out;
    }
    c.resistors.push(Resistor {
        name: "rload".into(),
        nodes: [Some(prev), None],
        resistance: 50.0,
    });
    let h = 1e-9;
    c.tran = Some(TranSpec {
        tstep: h,
        tstop: h * steps as f64,
        tstart: 0.0,
        tmax: Some(h),
        uic: true,
    });
    c.saves = vec![format!("v(n{sections})")];
    c
}

#[divan::bench(args = [1_000, 10_000, 100_000], sample_count = 5)]
fn transient_100_steps(bencher: divan::Bencher, sections: usize) {
    let c = ladder(sections, 100);
    bencher.bench(|| transient(&c, &mut NullSink).map(|s| s.accepted_steps));
}

#[divan::bench(args = [1_000, 10_000, 100_000], sample_count = 5)]
fn setup_and_symbolic_lu(bencher: divan::Bencher, sections: usize) {
    let c = ladder(sections, 1);
    bencher.bench(|| System::new(&c).map(|s| s.size));
}
