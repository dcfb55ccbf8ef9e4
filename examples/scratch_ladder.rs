use hemospice::circuit::{Capacitor, Circuit, Inductor, Resistor, Source, TranSpec};
include!("/tmp/ladder.rs");
fn main() {
    let n: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let c = ladder(n, 100);
    let mut w = hemospice::output::Waveforms::default();
    let t = std::time::Instant::now();
    let s = hemospice::analysis::transient(&c, &mut w).unwrap();
    println!("{:?} {:?} points {}", t.elapsed(), s, w.len());
}
