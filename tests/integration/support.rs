//! Helpers shared by the test modules.

use hemospice::circuit::{Circuit, Node, Resistor};
use hemospice::output::Waveforms;
use std::process::{Command, Stdio};

/// Whether ngspice can be run; panics when it cannot and `REQUIRE_NGSPICE=1` (CI), so a
/// missing oracle fails the run instead of skipping its tests.
pub fn have_ngspice() -> bool {
    let ok = Command::new("ngspice")
        .arg("--version")
        .stdin(Stdio::null())
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok && std::env::var("REQUIRE_NGSPICE").as_deref() == Ok("1") {
        panic!("ngspice is not on PATH and REQUIRE_NGSPICE=1");
    }
    if !ok {
        eprintln!("skipping: ngspice not on PATH");
    }
    ok
}

/// A resistor element for circuits built directly in tests (no parser).
pub fn resistor(name: &str, a: Node, b: Node, r: f64) -> Resistor {
    Resistor {
        name: name.into(),
        nodes: [a, b],
        resistance: r,
    }
}

/// The vector `name` of `w`; panics naming it when it is missing.
pub fn column<'a>(w: &'a Waveforms, name: &str) -> &'a [f64] {
    &w.data[w.find(name).unwrap_or_else(|| panic!("no vector {name}"))]
}

/// Largest |simulated − exact| of vector `name` over the output points.
pub fn max_error(w: &Waveforms, name: &str, exact: impl Fn(f64) -> f64) -> f64 {
    column(w, name)
        .iter()
        .zip(&w.data[0])
        .map(|(v, &t)| (v - exact(t)).abs())
        .fold(0.0, f64::max)
}

/// The resistance of the flat resistor `name`; panics naming it when it is missing.
pub fn resistance(c: &Circuit, name: &str) -> f64 {
    c.resistors
        .iter()
        .find(|r| r.name == name)
        .map(|r| r.resistance)
        .unwrap_or_else(|| panic!("no resistor {name}"))
}
