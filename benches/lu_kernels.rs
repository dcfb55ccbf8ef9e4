//! Sparse LU kernels on the arterial deck's transient matrix (`netlists/arterial.cir`: the
//! 219 coupled unknowns of 464 — inductor branches and series nodes out, see
//! `analysis::elimination` — and 4 valves left out, as the junction-space Newton factors
//! it): the first
//! factorisation (COLAMD ordering + partial pivoting), and, with the LU as a long run
//! leaves it (the other ordering tried after `EXPLORE_AFTER_SOLVES` solves), a
//! refactorisation of a matrix with the same pattern and one solve (as any caller makes it,
//! and as a time step makes it: `solve_dense`).
//!
//! Run with `cargo bench --bench lu_kernels`. Also prints the matrix's size and the
//! factors' fill.

use std::path::Path;

use hemospice::analysis::integrate::Coefficients;
use hemospice::analysis::system::{LoadContext, System};
use hemospice::mna::{Pattern, SparseLu, EXPLORE_AFTER_SOLVES};

fn main() {
    let (pattern, values) = arterial_matrix();
    let mut lu = SparseLu::new(pattern.clone()).expect("ordering");
    lu.factor(&values).expect("factor");
    let (l, u) = lu.factor_nonzeros().expect("factored");
    let lu = explored(pattern.clone(), &values);
    let (el, eu) = lu.factor_nonzeros().expect("factored");
    println!(
        "arterial matrix: {} unknowns, {} nonzeros; COLAMD: L {l} + U {u} entries; \
         after the ordering try: L {el} + U {eu}",
        pattern.size(),
        pattern.nnz()
    );
    divan::main();
}

/// The pattern and linear-part values of the arterial deck at a 0.5 ms trapezoidal step.
fn arterial_matrix() -> (Pattern, Vec<f64>) {
    let deck = Path::new(env!("CARGO_MANIFEST_DIR")).join("netlists/arterial.cir");
    let loaded = hemospice::load(&deck).expect("arterial deck");
    let mut sys = System::new(&loaded.circuit).expect("system");
    let h = 0.5e-3;
    let ctx = LoadContext {
        time: 0.0,
        coefficients: Coefficients {
            a0: 2.0 / h,
            c_s0: -2.0 / h,
            c_s1: 0.0,
            c_d0: -1.0,
        },
        source_scale: 1.0,
        gshunt: 0.0,
        init_junctions: false,
    };
    sys.factor_linear_part(&ctx).expect("linear part");
    let (pattern, values) = sys.factored_matrix();
    (pattern.clone(), values.to_vec())
}

/// An LU of `values` after enough solves that the other ordering was tried.
fn explored(pattern: Pattern, values: &[f64]) -> SparseLu {
    let n = pattern.size();
    let mut lu = SparseLu::new(pattern).expect("ordering");
    lu.factor(values).expect("factor");
    let mut rhs = vec![0.0; n + 1];
    while lu.stats().solves < EXPLORE_AFTER_SOLVES {
        lu.solve(&mut rhs).expect("solve");
    }
    lu.factor(values).expect("factor");
    lu
}

/// Ordering and the first, pivoting factorisation.
#[divan::bench(sample_count = 200)]
fn first_factorisation(bencher: divan::Bencher) {
    let (pattern, values) = arterial_matrix();
    bencher.bench(|| {
        let mut lu = SparseLu::new(pattern.clone()).expect("ordering");
        lu.factor(&values).map(|_| lu.factor_nonzeros())
    });
}

/// A factorisation after the first (the values scaled, as a new step size would change them
/// but without changing which pivots are large).
#[divan::bench(sample_count = 500)]
fn next_factorisation(bencher: divan::Bencher) {
    let (pattern, values) = arterial_matrix();
    let mut lu = explored(pattern, &values);
    let scaled: Vec<f64> = values.iter().map(|v| v * 1.5).collect();
    let mut flip = false;
    bencher.bench_local(|| {
        flip = !flip;
        lu.factor(if flip { &scaled } else { &values })
    });
}

/// One forward and back substitution.
#[divan::bench(sample_count = 500)]
fn solve(bencher: divan::Bencher) {
    bench_solve(bencher, SparseLu::solve);
}

/// The same substitution as a time step makes it: known dense, no entry count and no
/// finiteness check (`SparseLu::solve_dense`).
#[divan::bench(sample_count = 500)]
fn solve_dense(bencher: divan::Bencher) {
    bench_solve(bencher, SparseLu::solve_dense);
}

/// Time `solve` on the LU as a long run leaves it, with a fixed dense right-hand side.
fn bench_solve(
    bencher: divan::Bencher,
    solve: fn(&mut SparseLu, &mut [f64]) -> Result<(), hemospice::mna::Singular>,
) {
    let (pattern, values) = arterial_matrix();
    let n = pattern.size();
    let mut lu = explored(pattern, &values);
    let b: Vec<f64> = (0..=n)
        .map(|i| if i < n { (i % 7) as f64 - 3.0 } else { 0.0 })
        .collect();
    let mut rhs = b.clone();
    bencher.bench_local(|| {
        rhs.copy_from_slice(&b);
        solve(&mut lu, &mut rhs)
    });
}
