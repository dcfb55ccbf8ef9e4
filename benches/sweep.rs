//! Benchmark: the default stenosis sweep (the paper's five vessels, 32 stenosed points plus
//! the healthy baseline, 10 cycles each) on 1 and 2 threads. Before divan's table it prints
//! one timed run of each and the speedup of `--jobs 2` over `--jobs 1`.

use hemospice::arterial::StenosisMode;
use hemospice::sweep::{run_sweep, SweepSettings};
use std::time::Instant;

fn default_sweep(jobs: usize) {
    let settings = SweepSettings::paper(StenosisMode::Diameter);
    if let Err(e) = run_sweep(&settings, None, jobs, &|| ()) {
        panic!("sweep failed: {e}");
    }
}

#[divan::bench(args = [1, 2], sample_count = 1, sample_size = 1)]
fn sweep_default(jobs: usize) {
    default_sweep(jobs);
}

fn main() {
    let time = |jobs| {
        let start = Instant::now();
        default_sweep(jobs);
        start.elapsed().as_secs_f64()
    };
    let one = time(1);
    let two = time(2);
    println!(
        "default sweep: --jobs 1 {one:.2} s, --jobs 2 {two:.2} s, speedup {:.2}x",
        one / two
    );
    divan::main();
}
