//! One compiled expression evaluated with its derivatives, as a Newton iteration does for
//! every behavioural source: the Young–Tsai stenosis drop `Rv·Q + kt·|Q|·Q` (Q = i(vs)) and
//! the pressure of an elastance heart, E(t)·(v(vol) − V0), with the normalised double-Hill
//! activation of Stergiopulos et al. (1996) for a 0.8 s cycle.
//!
//! Before the timings it counts the heap allocations made by 100 000 evaluations of each,
//! with a counting global allocator, and prints them: they must be 0 (the evaluator works in
//! a `Scratch` made once, before the count), and the bench stops with an error otherwise. Run with `cargo bench --bench expr`.

use hemospice::expr::{compile, Context, Program, Scratch};
use hemospice::parse::{parse_expression, Grammar};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting every allocation and reallocation.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const YOUNG_TSAI: &str = "Rv*i(vs) + kt*abs(i(vs))*i(vs)";

const ELASTANCE: &str = "(Emin + (Emax-Emin)*k*((time+sh-T*floor((time+sh)/T))/Tmax/0.7)^1.9\
    /(1+((time+sh-T*floor((time+sh)/T))/Tmax/0.7)^1.9)\
    /(1+((time+sh-T*floor((time+sh)/T))/Tmax/1.17)^21.9))*(v(vol)-V0)";

fn params(name: &str) -> Option<f64> {
    Some(match name {
        "rv" => 2.09,
        "kt" => 0.482,
        "emax" => 2.5,
        "emin" => 0.067,
        "k" => 1.55613,
        "v0" => 12.0,
        "t" => 0.8,
        "tmax" => 0.32,
        "sh" => 0.045,
        _ => return None,
    })
}

fn program(text: &str) -> Program {
    let expr = parse_expression(text, Grammar::Behavioural).expect("expression");
    compile(&expr, &Context::behavioural(&params)).expect("compiles")
}

/// Evaluate `n` times at varying controls and time in `scratch`; the sum keeps the work
/// observable.
fn run(p: &Program, scratch: &mut Scratch, n: usize) -> f64 {
    let mut grad = [0.0; 1];
    let mut sum = 0.0;
    for k in 0..n {
        let x = 100.0 * ((k % 97) as f64 / 97.0 - 0.5);
        let t = k as f64 * 1e-4;
        sum += p.eval(&[x], t, scratch, &mut grad).unwrap_or(0.0) + grad[0];
    }
    sum
}

fn main() {
    for (name, text) in [("young_tsai", YOUNG_TSAI), ("elastance", ELASTANCE)] {
        let p = program(text);
        let mut scratch = p.scratch();
        let evaluations = 100_000;
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let sum = run(&p, &mut scratch, evaluations);
        let made = ALLOCATIONS.load(Ordering::Relaxed) - before;
        println!(
            "{name}: {} instructions, {} registers; {made} allocations in {evaluations} \
             evaluations with derivatives (checksum {sum:e})",
            p.len(),
            p.registers()
        );
        assert_eq!(made, 0, "{name}: evaluation allocated");
    }
    divan::main();
}

#[divan::bench(args = ["young_tsai", "elastance"])]
fn eval_with_derivatives(bencher: divan::Bencher, which: &str) {
    let p = program(if which == "young_tsai" {
        YOUNG_TSAI
    } else {
        ELASTANCE
    });
    let mut scratch = p.scratch();
    let mut grad = [0.0; 1];
    let mut k = 0u32;
    bencher.bench_local(|| {
        k = k.wrapping_add(1);
        let x = divan::black_box(f64::from(k % 97) - 48.0);
        let t = divan::black_box(f64::from(k) * 1e-4);
        p.eval(&[x], t, &mut scratch, &mut grad)
    });
}

#[divan::bench(args = ["young_tsai", "elastance"])]
fn value_only(bencher: divan::Bencher, which: &str) {
    let p = program(if which == "young_tsai" {
        YOUNG_TSAI
    } else {
        ELASTANCE
    });
    let mut scratch = p.scratch();
    let mut k = 0u32;
    bencher.bench_local(|| {
        k = k.wrapping_add(1);
        let x = divan::black_box(f64::from(k % 97) - 48.0);
        let t = divan::black_box(f64::from(k) * 1e-4);
        p.value(&[x], t, &mut scratch)
    });
}
