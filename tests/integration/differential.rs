//! Differential testing against live ngspice: seeded random decks run through both simulators.
//!
//! [`generate`] builds a deck from a seed (a SplitMix64 generator of our own, so a seed means
//! the same deck everywhere): an RLC ladder or tree whose series branches are R, L, R+L, R∥C
//! or D∥R, with C, R, R+C, R+L, Shockley diodes (random IS/N/RS/CJO/TT, either polarity) and
//! `sidiode` valves as shunts, driven by 1–3 PULSE/SIN/PWL V and I sources, and in half the
//! decks 1–3 controlled or behavioural elements (B, E, F, G, H: [`Builder::controlled`]);
//! every value is drawn log-uniformly over decades around one random time scale. It is well-posed by
//! construction: series branches all conduct at DC and the root has a DC path to ground, so
//! every node does; V sources are grounded and either drive the root directly (only one) or
//! their own node through a resistor, and no shunt is a bare L, so there is no V/L loop.
//!
//! Periodic PWL (`r=`/`td=`): hemospice always gets the compact form. ngspice 39.3 rejects it
//! on I sources and places breakpoints only at the unshifted, unrepeated time points on V
//! sources (golden/NGSPICE-FACTS.md §5), so ngspice's deck always has the waveform written out
//! period by period (a reference that steps over corners would judge us by its own defect).
//!
//! SIN delay: ngspice 39.3 sets no breakpoint at a SIN source's `td`, the kink where the
//! sine starts, and its trapezoidal rule steps across it and rings (seed 111: the tight run
//! alternated between −0.327 V and −0.018 V on an inductor voltage whose true value is
//! −0.172 V). Both of ngspice's decks therefore get `Ibreak<k> 0 0 PWL(0 0 td 0)` per
//! delayed SIN, a zero current from ground to ground whose corner is a breakpoint. Measured
//! on seed 111 against an even tighter run with the breakpoint (reltol 1e-7, TMAX/100): the
//! tight run without it is off by nrms 7.0e-2 of `v(m3)`'s scale (max 0.15 V), even the
//! tighter run without it by 2.4e-3, the tight run with it by 1.2e-4 (max 6.4e-5 V).
//!
//! Each deck is run three times: ngspice at the deck's settings, ngspice "tight" (reltol 1e-6,
//! TMAX/10: the converged answer) and hemospice. Decks ngspice itself cannot run (its log shows
//! `Error`, `Timestep too small` or `singular matrix`) are skipped and counted. ngspice's own
//! error is the deck-settings run against the tight run; ours is hemospice against the tight
//! run (the tight run interpolated onto each one's time points, `output::compare`, skipping
//! points inside a jump of the tight run and inside its first interval after the operating
//! point, see [`errors`]). Per
//! vector, with `scale` = peak-to-peak (max |v| when flat), hemospice passes when
//!
//! - `max |err| <= ABSTOL + LEVEL_TOL · max|v| + max(2 · own max_rel, MAX_FLOOR) · scale` and
//! - `rms err  <= ABSTOL + LEVEL_TOL · max|v| + max(2 · own nrms, NRMS_FLOOR) · scale`,
//!
//! where "own" is ngspice's worst vector of that deck: we must be as close to the converged
//! answer as ngspice is at the same settings, within a factor OWN_FACTOR = 2: the two
//! simulators place their steps differently, and on seeds 1–240 either one is the more
//! accurate by up to 1.6× deck by deck (with a factor 1, 61 of 240 decks fail at ratios
//! 1.0–1.6). The floors are the uncertainty of the reference itself: the tight run against
//! an even tighter one (reltol 1e-7, TMAX/100) on 29 of the decks differs by median 2.5e-5
//! nrms / 1.3e-4 max, but by more than 2e-4 / 2e-3 on 7 of them (24 %); below the floors
//! the "converged answer" is not converged enough to rank two simulators. ABSTOL is VNTOL
//! (1 µV) for voltages and 1 nA for currents; LEVEL_TOL covers a small swing on a large value.
//!
//! A failing deck is shrunk ([`shrink`]: drop elements while the same kind of failure
//! remains and ngspice still runs it) and printed in full, ready to become
//! `netlists/regress_<what>.cir`.
//!
//! Env: `DIFF_DECKS` (default 240) decks from `DIFF_SEED` (default 1); `DIFF_KEEP=DIR` keeps
//! each deck's files (`ours.cir`, `ng.cir`, `tight.cir`, rawfiles, logs) in `DIR/seed<N>/`;
//! `DIFF_ALL=1` counts the [`KNOWN_DISAGREEMENTS`] as failures too (and shrinks the first);
//! ngspice missing → skipped, or a failure when `REQUIRE_NGSPICE=1`.

use crate::support::have_ngspice;
use hemospice::output::compare::{compare, CompareOptions};
use hemospice::output::{read_rawfile, VarKind, Waveforms};
use std::fmt::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const NRMS_FLOOR: f64 = 2e-4;
const MAX_FLOOR: f64 = 2e-3;
const OWN_FACTOR: f64 = 2.0;
/// Seeds (from 1) whose disagreement is open and reported to the engine owner (see
/// docs/verification.md, "Open disagreements"): printed on every run, not counted as failures, and
/// not counted towards the 200 decks that must agree. Remove a seed once it agrees.
/// 82 and 205: a TT diode's snap-off edge, a few ns wide, that the tight run resolves and both
/// simulators step across at their own settings; a hemospice point falls on the edge
/// (205: 0.5 ns after the tight run's edge at 24.74494 µs, 0.11 V where it reads 0.37 V).
const KNOWN_DISAGREEMENTS: [u64; 2] = [82, 205];
/// Allowed error as a fraction of a vector's largest |value|, on top of the swing-relative
/// tolerance: a 90 µV ripple on a 0.94 V diode (seed 116) cannot be judged against its swing
/// alone, since both simulators converge each point only to RELTOL·|v| (1e-3) + VNTOL.
/// 1e-5 of the level is 100× tighter than that convergence criterion.
const LEVEL_TOL: f64 = 1e-5;
const ABSTOL_V: f64 = 1e-6;
const ABSTOL_I: f64 = 1e-9;
const TIGHT_RELTOL: f64 = 1e-6;
const NGSPICE_TIMEOUT: Duration = Duration::from_secs(20);

// ---- a tiny deterministic PRNG ----

/// SplitMix64 (Steele, Lea, Flood 2014): 64-bit state, one multiply-xorshift per draw.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed ^ 0x5DEE_CE66_D1CE_4E5B)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Log-uniform in [lo, hi]: every decade equally likely.
    fn decades(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }

    /// Uniform integer in [0, n).
    fn below(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n.max(1)
    }

    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

// ---- decks ----

/// One removable part of a deck: its lines for hemospice and for ngspice (they differ only
/// for periodic PWL sources that ngspice gets written out).
#[derive(Debug, Clone)]
struct Item {
    ours: Vec<String>,
    theirs: Vec<String>,
}

impl Item {
    fn same(lines: Vec<String>) -> Self {
        Item {
            ours: lines.clone(),
            theirs: lines,
        }
    }
}

/// A generated deck: removable items plus the fixed analysis cards.
#[derive(Debug, Clone)]
struct Deck {
    title: String,
    items: Vec<Item>,
    models: Vec<String>,
    tstep: f64,
    tstop: f64,
    gear: bool,
}

#[derive(Clone, Copy, PartialEq)]
enum Flavour {
    Ours,
    Ngspice,
    NgspiceTight,
}

impl Deck {
    fn text(&self, flavour: Flavour) -> String {
        let mut s = format!("{}\n", self.title);
        for item in &self.items {
            let lines = if flavour == Flavour::Ours {
                &item.ours
            } else {
                &item.theirs
            };
            for line in lines {
                let _ = writeln!(s, "{line}");
            }
        }
        if flavour != Flavour::Ours {
            // ngspice sets no breakpoint at a SIN delay: a zero current source from ground to
            // ground with a PWL corner there makes it land on the kink (see the module docs).
            let delays = self
                .items
                .iter()
                .flat_map(|i| &i.theirs)
                .filter_map(|l| sin_delay(l));
            for (k, td) in delays.filter(|&td| td > 0.0).enumerate() {
                let _ = writeln!(s, "Ibreak{k} 0 0 PWL(0 0 {} 0)", num(td));
            }
        }
        for m in &self.models {
            let _ = writeln!(s, "{m}");
        }
        if self.gear {
            s.push_str(".options method=gear\n");
        }
        if flavour == Flavour::NgspiceTight {
            let tmax = self.tstep.min(self.tstop / 50.0) / 10.0;
            let _ = writeln!(s, ".options reltol={TIGHT_RELTOL:e}");
            let _ = writeln!(
                s,
                ".tran {} {} 0 {}",
                num(self.tstep),
                num(self.tstop),
                num(tmax)
            );
        } else {
            let _ = writeln!(s, ".tran {} {}", num(self.tstep), num(self.tstop));
        }
        s.push_str(".end\n");
        s
    }
}

fn num(x: f64) -> String {
    format!("{x:.5e}")
}

/// The delay `td` of a SIN source on an element line (its fourth value), if it has one.
fn sin_delay(line: &str) -> Option<f64> {
    let args = line.split_once("SIN(")?.1.split(')').next()?;
    args.split_whitespace().nth(3)?.parse().ok()
}

/// Builds the elements of one deck; keeps the node and element counters.
struct Builder {
    rng: Rng,
    tstop: f64,
    items: Vec<Item>,
    models: Vec<String>,
    next_id: usize,
}

impl Builder {
    fn id(&mut self) -> usize {
        self.next_id += 1;
        self.next_id
    }

    /// A resistance, 1 Ω to 100 kΩ.
    fn r(&mut self) -> f64 {
        self.rng.decades(1.0, 1e5)
    }

    /// A time constant between TSTOP/300 and 1.5 TSTOP.
    fn tau(&mut self) -> f64 {
        self.rng.decades(self.tstop / 300.0, self.tstop * 1.5)
    }

    fn push(&mut self, lines: Vec<String>) {
        self.items.push(Item::same(lines));
    }

    fn series(&mut self, a: &str, b: &str) {
        let k = self.id();
        let r = self.r();
        let tau = self.tau();
        let lines = match self.rng.below(6) {
            0 | 1 => vec![format!("R{k} {a} {b} {}", num(r))],
            2 => vec![format!("L{k} {a} {b} {}", num(tau * r))],
            3 => vec![
                format!("R{k} {a} m{k} {}", num(r)),
                format!("L{k} m{k} {b} {}", num(tau * r)),
            ],
            4 => vec![
                format!("R{k} {a} {b} {}", num(r)),
                format!("C{k} {a} {b} {}", num(tau / r)),
            ],
            _ => {
                let model = self.diode_model();
                let (p, n) = if self.rng.chance(0.5) { (a, b) } else { (b, a) };
                vec![
                    format!("R{k} {a} {b} {}", num(r * 10.0)),
                    format!("D{k} {p} {n} {model}"),
                ]
            }
        };
        self.push(lines);
    }

    fn shunt(&mut self, node: &str) {
        let k = self.id();
        let r = self.r();
        let tau = self.tau();
        let lines = match self.rng.below(7) {
            0 | 1 => vec![format!("C{k} {node} 0 {}", num(tau / r))],
            2 => vec![format!("R{k} {node} 0 {}", num(r))],
            3 => vec![
                format!("R{k} {node} m{k} {}", num(r)),
                format!("C{k} m{k} 0 {}", num(tau / r)),
            ],
            4 => vec![
                format!("R{k} {node} m{k} {}", num(r)),
                format!("L{k} m{k} 0 {}", num(tau * r)),
            ],
            5 => {
                let model = self.diode_model();
                let polarity = self.rng.chance(0.5);
                let (p, n) = if polarity { (node, "0") } else { ("0", node) };
                vec![format!("D{k} {p} {n} {model}")]
            }
            _ => {
                let model = self.sidiode_model();
                let polarity = self.rng.chance(0.5);
                let (p, n) = if polarity { (node, "0") } else { ("0", node) };
                vec![format!("a{k} {p} {n} {model}")]
            }
        };
        self.push(lines);
    }

    /// A new Shockley diode model; returns its name.
    fn diode_model(&mut self) -> String {
        let k = self.id();
        let rng = &mut self.rng;
        let mut params = format!(
            "IS={} N={}",
            num(rng.decades(1e-16, 1e-9)),
            num(rng.uniform(1.0, 2.0))
        );
        if rng.chance(0.6) {
            let _ = write!(params, " RS={}", num(rng.decades(0.1, 100.0)));
        }
        if rng.chance(0.5) {
            let _ = write!(params, " CJO={}", num(rng.decades(1e-13, 1e-10)));
        }
        if rng.chance(0.4) {
            let tt = rng.decades(self.tstop / 1e4, self.tstop / 10.0);
            let _ = write!(params, " TT={}", num(tt));
        }
        self.models.push(format!(".model dm{k} D({params})"));
        format!("dm{k}")
    }

    /// A new sidiode model (EPSILON >= 0.3: ngspice 39.3 fails on 0.1, NGSPICE-FACTS.md §7).
    fn sidiode_model(&mut self) -> String {
        let k = self.id();
        let rng = &mut self.rng;
        let ron = rng.decades(0.1, 10.0);
        self.models.push(format!(
            ".model sm{k} sidiode(Ron={} Roff={} Vfwd={} Vrev={} Rrev={} Epsilon={} Revepsilon={})",
            num(ron),
            num(rng.decades(1e4, 1e7)),
            num(rng.uniform(0.3, 1.0)),
            num(rng.uniform(3.0, 50.0)),
            num(ron * rng.decades(1.0, 10.0)),
            num(rng.uniform(0.3, 0.6)),
            num(rng.uniform(0.3, 0.6)),
        ));
        format!("sm{k}")
    }

    /// A source waveform scaled to `amp`; returns (ours, ngspice's) text.
    fn waveform(&mut self, amp: f64, voltage: bool) -> (String, String) {
        let t = self.tstop;
        let rng = &mut self.rng;
        let text = match rng.below(3) {
            0 => {
                let v1 = amp * rng.uniform(-1.0, 1.0);
                let v2 = amp * rng.uniform(-1.0, 1.0);
                let tr = rng.decades(t / 2000.0, t / 20.0);
                let tf = rng.decades(t / 2000.0, t / 20.0);
                let pw = rng.uniform(0.05, 0.4) * t;
                let per = tr + tf + pw + rng.uniform(0.05, 0.5) * t;
                format!(
                    "PULSE({} {} {} {} {} {} {})",
                    num(v1),
                    num(v2),
                    num(rng.uniform(0.0, 0.3) * t),
                    num(tr),
                    num(tf),
                    num(pw),
                    num(per)
                )
            }
            1 => {
                let td = if rng.chance(0.5) {
                    0.0
                } else {
                    rng.uniform(0.0, 0.3) * t
                };
                let theta = if rng.chance(0.5) {
                    0.0
                } else {
                    rng.uniform(0.0, 3.0) / t
                };
                format!(
                    "SIN({} {} {} {} {} {})",
                    num(amp * rng.uniform(-0.5, 0.5)),
                    num(amp),
                    num(rng.decades(1.0 / t, 20.0 / t)),
                    num(td),
                    num(theta),
                    num(if rng.chance(0.5) {
                        0.0
                    } else {
                        rng.uniform(0.0, 360.0)
                    })
                )
            }
            _ => return self.pwl(amp, voltage),
        };
        (text.clone(), text)
    }

    /// PWL, plain or periodic (`r=`/`td=`); see the module docs for ngspice's version.
    fn pwl(&mut self, amp: f64, voltage: bool) -> (String, String) {
        let t = self.tstop;
        let rng = &mut self.rng;
        let n = 3 + rng.below(4);
        let mut times = Vec::with_capacity(n);
        let mut time = if rng.chance(0.5) {
            0.0
        } else {
            rng.uniform(0.0, 0.1) * t
        };
        for _ in 0..n {
            times.push(time);
            time += rng.decades(t / 200.0, t / 4.0);
        }
        let mut values: Vec<f64> = (0..n).map(|_| amp * rng.uniform(-1.0, 1.0)).collect();
        let points = |times: &[f64], values: &[f64]| -> String {
            let pairs: Vec<String> = times
                .iter()
                .zip(values)
                .map(|(t, v)| format!("{} {}", num(*t), num(*v)))
                .collect();
            format!("PWL({})", pairs.join(" "))
        };
        if rng.chance(0.4) {
            let plain = points(&times, &values);
            return (plain.clone(), plain);
        }
        // Periodic: repeat from point `r` (never the last: ngspice hangs there), with the
        // last value equal to v(r) so the waveform is continuous at every period end.
        let r = rng.below(n - 1);
        values[n - 1] = values[r];
        let delay = if rng.chance(0.7) {
            rng.uniform(0.0, 0.2) * t
        } else {
            0.0
        };
        let ours = format!(
            "{} r={} td={}",
            points(&times, &values),
            num(times[r]),
            num(delay)
        );
        // ngspice always gets it written out: even where it accepts the compact form it steps
        // over the corners of later periods, which would put its own defect into the
        // reference. Written out: shift by td, append the periods until past TSTOP.
        let _ = voltage;
        let period = times[n - 1] - times[r];
        let (mut ts, mut vs): (Vec<f64>, Vec<f64>) =
            (times.iter().map(|x| x + delay).collect(), values.clone());
        let mut m = 1.0;
        while ts.last().is_some_and(|&last| last <= t) {
            for j in r + 1..n {
                ts.push(times[j] + delay + m * period);
                vs.push(values[j]);
            }
            m += 1.0;
        }
        (ours, points(&ts, &vs))
    }

    /// A linear controlled or behavioural element on `node` (controls from `other`): a G
    /// self-conductance, E/G/F/H/B sensors driving their own grounded resistor (so they feed
    /// nothing back), a B current law `I = v/R + v³/(R V0²)` (written
    /// `v*v*v`: ngspice's `^` is |a|^b) and a B stenosis drop
    /// `R·i + K·|i|·i` behind a 0 V sensor. Every one is passive or feeds back nothing, so the
    /// deck stays stable and well-posed.
    fn controlled(&mut self, node: &str, other: &str) {
        let k = self.id();
        let r = self.r();
        let rng = &mut self.rng;
        let gain = rng.decades(0.1, 10.0) * if rng.chance(0.5) { 1.0 } else { -1.0 };
        let v0 = rng.decades(0.1, 10.0);
        let sensor = |k: usize| {
            vec![
                format!("Vs{k} {node} s{k} 0"),
                format!("Rs{k} s{k} 0 {}", num(r)),
            ]
        };
        let lines = match rng.below(8) {
            0 => vec![format!("G{k} {node} 0 {node} 0 {}", num(1.0 / r))],
            1 => vec![
                format!("E{k} e{k} 0 {node} {other} {}", num(gain)),
                format!("Re{k} e{k} 0 1e3"),
            ],
            2 => vec![
                format!("G{k} 0 g{k} {node} 0 {}", num(gain / r)),
                format!("Rg{k} g{k} 0 {}", num(r)),
            ],
            3 => {
                let mut l = sensor(k);
                l.push(format!("F{k} 0 f{k} Vs{k} {}", num(gain)));
                l.push(format!("Rf{k} f{k} 0 {}", num(r)));
                l
            }
            4 => {
                let mut l = sensor(k);
                l.push(format!("H{k} h{k} 0 Vs{k} {}", num(gain * r)));
                l.push(format!("Rh{k} h{k} 0 1e3"));
                l
            }
            5 => vec![format!(
                "B{k} {node} 0 I=v({node})/{} + v({node})*v({node})*v({node})/{}",
                num(r),
                num(r * v0 * v0)
            )],
            6 => vec![
                format!("Vs{k} {node} s{k} 0"),
                format!(
                    "B{k} s{k} m{k} V={rr}*i(vs{k}) + {kt}*abs(i(vs{k}))*i(vs{k})",
                    rr = num(r),
                    kt = num(r * r / v0)
                ),
                format!("R{k} m{k} 0 {}", num(r)),
            ],
            _ => vec![
                format!(
                    "B{k} b{k} 0 V={v}*tanh(v({node},{other})/{v}) + v({node})*v({other})/{v}",
                    v = num(v0)
                ),
                format!("Rb{k} b{k} 0 1e3"),
            ],
        };
        self.push(lines);
    }

    fn source(&mut self, node: &str, direct: bool) {
        let k = self.id();
        let voltage = direct || self.rng.chance(0.5);
        if voltage {
            let amp = self.rng.decades(0.1, 10.0);
            let (ours, theirs) = self.waveform(amp, true);
            if direct {
                self.items.push(Item {
                    ours: vec![format!("V{k} {node} 0 {ours}")],
                    theirs: vec![format!("V{k} {node} 0 {theirs}")],
                });
            } else {
                let r = self.r();
                self.items.push(Item {
                    ours: vec![
                        format!("V{k} s{k} 0 {ours}"),
                        format!("R{k} s{k} {node} {}", num(r)),
                    ],
                    theirs: vec![
                        format!("V{k} s{k} 0 {theirs}"),
                        format!("R{k} s{k} {node} {}", num(r)),
                    ],
                });
            }
        } else {
            let amp = self.rng.decades(0.1, 10.0) / self.rng.decades(10.0, 1e4);
            let (ours, theirs) = self.waveform(amp, false);
            self.items.push(Item {
                ours: vec![format!("I{k} 0 {node} {ours}")],
                theirs: vec![format!("I{k} 0 {node} {theirs}")],
            });
        }
    }
}

/// The deck of one seed; see the module docs.
fn generate(seed: u64) -> Deck {
    let mut rng = Rng::new(seed);
    let tstop = rng.decades(1e-5, 1e-2);
    let tstep = tstop / rng.uniform(100.0, 500.0);
    let gear = rng.chance(0.2);
    let mut b = Builder {
        rng,
        tstop,
        items: Vec::new(),
        models: Vec::new(),
        next_id: 0,
    };
    let nodes = 2 + b.rng.below(11);
    let tree = b.rng.chance(0.5);
    let direct = b.rng.chance(0.5);
    if direct {
        b.source("n0", true);
    } else {
        let k = b.id();
        let r = b.r();
        b.push(vec![format!("R{k} n0 0 {}", num(r))]);
    }
    for i in 1..nodes {
        let parent = if tree { b.rng.below(i) } else { i - 1 };
        b.series(&format!("n{parent}"), &format!("n{i}"));
        for _ in 0..1 + b.rng.below(2) {
            b.shunt(&format!("n{i}"));
        }
    }
    let extra = if direct {
        b.rng.below(3)
    } else {
        1 + b.rng.below(3)
    };
    for _ in 0..extra {
        let node = format!("n{}", b.rng.below(nodes));
        b.source(&node, false);
    }
    // Drawn last, so the rest of the deck is what the seed gave before these elements.
    if b.rng.chance(0.5) {
        for _ in 0..1 + b.rng.below(3) {
            let node = format!("n{}", b.rng.below(nodes));
            let other = format!("n{}", b.rng.below(nodes));
            b.controlled(&node, &other);
        }
    }
    Deck {
        title: format!("differential deck, seed {seed}"),
        items: b.items,
        models: b.models,
        tstep,
        tstop,
        gear,
    }
}

// ---- running the simulators ----

/// What one deck gave.
#[derive(Debug)]
enum Outcome {
    Agree(Stats),
    /// hemospice disagrees: the worst vector, ours and the allowed error.
    Disagree(String),
    /// hemospice failed where ngspice ran.
    OursFailed(String),
    /// ngspice could not run the deck itself.
    Skipped(String),
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Agree(s) => write!(
                f,
                "agrees (nrms {:.3e}, max {:.3e}; ngspice's own {:.3e}, {:.3e})",
                s.ours_nrms, s.ours_max, s.own_nrms, s.own_max
            ),
            Outcome::Disagree(why) => write!(f, "disagrees: {why}"),
            Outcome::OursFailed(why) => write!(f, "hemospice failed: {why}"),
            Outcome::Skipped(why) => write!(f, "skipped: {why}"),
        }
    }
}

impl Outcome {
    fn same_kind(&self, other: &Outcome) -> bool {
        matches!(
            (self, other),
            (Outcome::Disagree(_), Outcome::Disagree(_))
                | (Outcome::OursFailed(_), Outcome::OursFailed(_))
        )
    }
}

/// Worst-vector errors of one deck, relative to scale.
#[derive(Debug, Clone, Copy, Default)]
struct Stats {
    own_nrms: f64,
    own_max: f64,
    ours_nrms: f64,
    ours_max: f64,
    /// Largest ratio of our error to what is allowed (≤ 1 passes).
    excess: f64,
}

fn run_ngspice(dir: &Path, name: &str, text: &str) -> Result<Waveforms, String> {
    let deck = dir.join(format!("{name}.cir"));
    let raw = dir.join(format!("{name}.raw"));
    std::fs::write(&deck, text).map_err(|e| format!("write {}: {e}", deck.display()))?;
    let log = dir.join(format!("{name}.log"));
    let log_file = std::fs::File::create(&log).map_err(|e| format!("{e}"))?;
    let mut child = Command::new("ngspice")
        .arg("-n")
        .arg("-b")
        .arg("-r")
        .arg(&raw)
        .arg(&deck)
        .current_dir(dir)
        .env_remove("SPICE_ASCIIRAWFILE")
        .stdout(log_file.try_clone().map_err(|e| format!("{e}"))?)
        .stderr(log_file)
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot start ngspice: {e}"))?;
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if start.elapsed() > NGSPICE_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("ngspice timed out after {NGSPICE_TIMEOUT:?}"));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(format!("waiting for ngspice: {e}")),
        }
    }
    let log_text = std::fs::read_to_string(&log).unwrap_or_default();
    let bad: Vec<&str> = log_text
        .lines()
        .filter(|l| {
            let l = l.to_ascii_lowercase();
            l.contains("error") || l.contains("timestep too small") || l.contains("singular")
        })
        .collect();
    if !bad.is_empty() {
        return Err(bad.join(" | "));
    }
    let plots = read_rawfile(&raw).map_err(|e| format!("ngspice rawfile: {e}"))?;
    plots
        .into_iter()
        .find(|p| p.plotname.eq_ignore_ascii_case("Transient Analysis"))
        .ok_or_else(|| "ngspice wrote no transient plot".to_string())
}

/// One vector's error: name, kind, RMS and max |error| (absolute) and the vector's scale.
struct VectorError {
    name: String,
    kind: VarKind,
    rms: f64,
    max: f64,
    scale: f64,
    /// max |value|.
    level: f64,
}

/// A jump: consecutive points of a run differing by more than this fraction of the scale.
const JUMP: f64 = 0.05;

/// The scale of a vector: peak-to-peak, or max |v| when flat, or 1 when zero.
fn scale_of(values: &[f64]) -> f64 {
    let (lo, hi, peak) = values.iter().fold(
        (f64::INFINITY, f64::NEG_INFINITY, 0.0f64),
        |(lo, hi, peak), &x| (lo.min(x), hi.max(x), peak.max(x.abs())),
    );
    if hi > lo {
        hi - lo
    } else if peak > 0.0 {
        peak
    } else {
        1.0
    }
}

/// One vector of `from` as its own plot, without the points that fall strictly inside a
/// jump of `other` or inside its first interval after an operating point at t = 0 (see
/// [`errors`]).
fn single(from: &Waveforms, col: usize, other: &Waveforms, other_col: usize) -> Waveforms {
    let (ot, ov) = (&other.data[0], &other.data[other_col]);
    let limit = JUMP * scale_of(ov);
    let inside_jump = |t: f64| {
        let j = ot.partition_point(|&x| x <= t);
        let after_op = j == 1 && ot[0] == 0.0 && t > 0.0;
        j > 0 && j < ot.len() && ot[j - 1] < t && (after_op || (ov[j] - ov[j - 1]).abs() > limit)
    };
    let keep: Vec<usize> = (0..from.len())
        .filter(|&k| !inside_jump(from.data[0][k]))
        .collect();
    Waveforms {
        title: from.title.clone(),
        plotname: from.plotname.clone(),
        vars: vec![from.vars[0].clone(), from.vars[col].clone()],
        data: vec![
            keep.iter().map(|&k| from.data[0][k]).collect(),
            keep.iter().map(|&k| from.data[col][k]).collect(),
        ],
        imag: Vec::new(),
    }
}

/// Per vector of `a`, its error against `b`: `output::compare` with `b` interpolated onto
/// `a`'s times, skipping the points of `a` that lie strictly inside a jump of `b` (two
/// consecutive points more than [`JUMP`] of the scale apart, e.g. a capacitor current where a
/// source's slope changes). Both simulators resolve such a jump within one step, but linear
/// interpolation across it is off by a fraction of the jump whenever the other run's first
/// step after it is shorter, although both runs are right. The first interval after the
/// operating point is skipped whatever its size: the operating point is the left limit at
/// t = 0, and state derivatives (capacitor currents, inductor voltages) jump at 0⁺ whenever a
/// source starts with a nonzero slope, so the tight run interpolated there is not the
/// converged answer. Seed 55: `i(v1)` steps by 2.4e-4 of its scale, under [`JUMP`]; at our
/// first point (0.77 ns, inside the tight run's first interval of 0.98 ns) an even tighter
/// run (reltol 1e-7, TMAX/100) is within 1.2e-6 A of ours but 5.2e-5 A (3.0e-3 of the scale)
/// from the interpolated tight run, which alone made the seed disagree.
fn errors(a: &Waveforms, b: &Waveforms) -> Result<Vec<VectorError>, String> {
    let report = compare(a, b, &CompareOptions::default());
    if !report.problems.is_empty() {
        return Err(report.problems.join("; "));
    }
    if !report.only_in_reference.is_empty() || !report.only_in_other.is_empty() {
        return Err(format!(
            "vector names differ: only in the first {:?}, only in the second {:?}",
            report.only_in_reference, report.only_in_other
        ));
    }
    let mut out = Vec::new();
    for v in &report.vectors {
        let (Some(col), Some(other_col)) = (a.find(&v.name), b.find(&v.name)) else {
            return Err(format!("{} vanished", v.name));
        };
        let mine = single(a, col, b, other_col);
        let theirs = single(b, other_col, b, other_col);
        let judged = compare(&mine, &theirs, &CompareOptions::default());
        let w = judged
            .vectors
            .first()
            .ok_or_else(|| format!("{}: nothing left to compare", v.name))?;
        let scale = scale_of(&a.data[col]);
        out.push(VectorError {
            name: v.name.clone(),
            kind: a.vars[col].kind,
            rms: w.normalized_rms * scale_of(&mine.data[1]),
            max: w.max_abs_error,
            scale,
            level: a.data[col].iter().fold(0.0f64, |m, x| m.max(x.abs())),
        });
    }
    Ok(out)
}

/// Run one deck through both simulators and judge it (see the module docs).
fn evaluate(deck: &Deck, dir: &Path) -> Outcome {
    let reference = match run_ngspice(dir, "ng", &deck.text(Flavour::Ngspice)) {
        Ok(w) => w,
        Err(e) => return Outcome::Skipped(e),
    };
    let tight = match run_ngspice(dir, "tight", &deck.text(Flavour::NgspiceTight)) {
        Ok(w) => w,
        Err(e) => return Outcome::Skipped(format!("tight run: {e}")),
    };
    let path = dir.join("ours.cir");
    if let Err(e) = std::fs::write(&path, deck.text(Flavour::Ours)) {
        return Outcome::OursFailed(format!("write {}: {e}", path.display()));
    }
    let ours = match hemospice::simulate_file(&path) {
        Ok(w) => w,
        Err(e) => return Outcome::OursFailed(e.to_string()),
    };
    let own = match errors(&reference, &tight) {
        Ok(e) => e,
        Err(e) => return Outcome::Skipped(format!("ngspice against itself: {e}")),
    };
    let mine = match errors(&ours, &tight) {
        Ok(e) => e,
        Err(e) => return Outcome::OursFailed(e),
    };
    let mut stats = Stats::default();
    for e in &own {
        stats.own_nrms = stats.own_nrms.max(e.rms / e.scale);
        stats.own_max = stats.own_max.max(e.max / e.scale);
    }
    let nrms_tol = (OWN_FACTOR * stats.own_nrms).max(NRMS_FLOOR);
    let max_tol = (OWN_FACTOR * stats.own_max).max(MAX_FLOOR);
    let mut worst: Option<(f64, String)> = None;
    for e in &mine {
        let (nrms, max, scale) = (e.rms / e.scale, e.max / e.scale, e.scale);
        stats.ours_nrms = stats.ours_nrms.max(nrms);
        stats.ours_max = stats.ours_max.max(max);
        let abstol = LEVEL_TOL * e.level
            + if e.kind == VarKind::Current {
                ABSTOL_I
            } else {
                ABSTOL_V
            };
        let allowed_rms = abstol + nrms_tol * scale;
        let allowed_max = abstol + max_tol * scale;
        let excess = (nrms * scale / allowed_rms).max(max * scale / allowed_max);
        stats.excess = stats.excess.max(excess);
        if excess > 1.0 && worst.as_ref().is_none_or(|(w, _)| excess > *w) {
            worst = Some((
                excess,
                format!(
                    "{}: nrms {nrms:.3e}, max {max:.3e} of scale {scale:.3e} \
                     (ngspice's own worst: nrms {:.3e}, max {:.3e})",
                    e.name, stats.own_nrms, stats.own_max
                ),
            ));
        }
    }
    match worst {
        Some((_, why)) => Outcome::Disagree(why),
        None => Outcome::Agree(stats),
    }
}

/// Union-find over node names.
#[derive(Default)]
struct Nets {
    parent: std::collections::HashMap<String, String>,
}

impl Nets {
    fn root(&mut self, node: &str) -> String {
        let mut n = node.to_string();
        loop {
            let p = self
                .parent
                .entry(n.clone())
                .or_insert_with(|| n.clone())
                .clone();
            if p == n {
                return n;
            }
            n = p;
        }
    }

    /// Joins the two nets; false when they were already one.
    fn join(&mut self, a: &str, b: &str) -> bool {
        let (ra, rb) = (self.root(a), self.root(b));
        self.parent.insert(ra.clone(), rb.clone());
        ra != rb
    }
}

/// The generator's guarantees, checked on a deck's element lines: every node has a DC path
/// to ground (through R, L, D, sidiode or V) and no loop is made of V sources and inductors
/// only. The shrinker keeps only decks that still satisfy them.
fn well_posed(deck: &Deck) -> bool {
    let (mut dc, mut vl) = (Nets::default(), Nets::default());
    let mut nodes = Vec::new();
    for line in deck.items.iter().flat_map(|i| &i.ours) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let (Some(name), Some(a), Some(b)) = (f.first(), f.get(1), f.get(2)) else {
            continue;
        };
        let (a, b) = (a.to_ascii_lowercase(), b.to_ascii_lowercase());
        let (a, b) = (a.as_str(), b.as_str());
        nodes.extend([a.to_string(), b.to_string()]);
        let kind = name.chars().next().unwrap_or(' ').to_ascii_uppercase();
        if "RLDVA".contains(kind) {
            dc.join(a, b);
        }
        if "LV".contains(kind) && !vl.join(a, b) {
            return false;
        }
    }
    let ground = dc.root("0");
    nodes.iter().all(|n| dc.root(n) == ground)
}

/// Drop items while the deck keeps failing the same way, stays well-posed and ngspice still
/// runs it.
fn shrink(deck: &Deck, original: &Outcome, dir: &Path) -> (Deck, Outcome) {
    let mut best = deck.clone();
    let mut best_outcome = evaluate(&best, dir);
    if !best_outcome.same_kind(original) {
        return (best, best_outcome);
    }
    loop {
        let mut progressed = false;
        let mut i = 0;
        while i < best.items.len() {
            let mut trial = best.clone();
            trial.items.remove(i);
            if !well_posed(&trial) {
                i += 1;
                continue;
            }
            let outcome = evaluate(&trial, dir);
            if outcome.same_kind(original) {
                best = trial;
                best_outcome = outcome;
                progressed = true;
            } else {
                i += 1;
            }
        }
        if !progressed {
            return (best, best_outcome);
        }
    }
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn generator_is_deterministic_and_well_formed() {
    for seed in 0..200 {
        let a = generate(seed);
        let b = generate(seed);
        assert_eq!(a.text(Flavour::Ours), b.text(Flavour::Ours), "seed {seed}");
        assert_eq!(a.text(Flavour::Ngspice), b.text(Flavour::Ngspice));
        // Every deck hemospice can load (parse + elaborate, incl. its floating-node and
        // V/L-loop checks) and the ngspice deck differs only in written-out PWL.
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("ours.cir");
        std::fs::write(&path, a.text(Flavour::Ours)).expect("write deck");
        let loaded = hemospice::load(&path)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}\n{}", a.text(Flavour::Ours)));
        assert!(loaded.circuit.nodes.len() >= 2, "seed {seed}");
        assert!(
            loaded.warnings.is_empty(),
            "seed {seed}: {:?}\n{}",
            loaded.warnings,
            a.text(Flavour::Ours)
        );
        assert!(well_posed(&a), "seed {seed}:\n{}", a.text(Flavour::Ours));
        for item in &a.items {
            assert_eq!(item.ours.len(), item.theirs.len());
        }
    }
    assert_ne!(
        generate(1).text(Flavour::Ours),
        generate(2).text(Flavour::Ours)
    );
}

#[test]
fn well_posed_rejects_floating_nodes_and_vl_loops() {
    let deck = |lines: &[&str]| Deck {
        title: "t".into(),
        items: lines
            .iter()
            .map(|l| Item::same(vec![l.to_string()]))
            .collect(),
        models: Vec::new(),
        tstep: 1e-6,
        tstop: 1e-4,
        gear: false,
    };
    assert!(well_posed(&deck(&["V1 a 0 1", "R1 a b 1k", "C1 b 0 1n"])));
    assert!(!well_posed(&deck(&["V1 a 0 1", "C1 a b 1n", "C2 b 0 1n"])));
    assert!(!well_posed(&deck(&["V1 a 0 1", "L1 a b 1m", "L2 b 0 1m"])));
    assert!(!well_posed(&deck(&["I1 0 a 1m", "C1 a 0 1n"])));
}

#[test]
fn random_decks_agree_with_ngspice() {
    if !have_ngspice() {
        return;
    }
    let count = env_u64("DIFF_DECKS", 240);
    let first = env_u64("DIFF_SEED", 1);
    let all = std::env::var("DIFF_ALL").as_deref() == Ok("1");
    let next = AtomicU64::new(first);
    let results: Mutex<Vec<(u64, Outcome)>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                let dir = tempfile::tempdir().expect("temp dir");
                loop {
                    let seed = next.fetch_add(1, Ordering::Relaxed);
                    if seed >= first + count {
                        break;
                    }
                    let work = match std::env::var_os("DIFF_KEEP") {
                        Some(keep) => Path::new(&keep).join(format!("seed{seed}")),
                        None => dir.path().to_path_buf(),
                    };
                    std::fs::create_dir_all(&work).expect("work dir");
                    let outcome = evaluate(&generate(seed), &work);
                    results.lock().expect("results").push((seed, outcome));
                }
            });
        }
    });
    let mut results = results.into_inner().expect("results");
    results.sort_by_key(|(seed, _)| *seed);

    let mut agreed: Vec<Stats> = Vec::new();
    let mut skipped = Vec::new();
    let mut failed = Vec::new();
    for (seed, outcome) in results {
        match outcome {
            Outcome::Agree(s) => agreed.push(s),
            Outcome::Skipped(why) => skipped.push(format!("seed {seed}: {why}")),
            other if KNOWN_DISAGREEMENTS.contains(&seed) && !all => {
                eprintln!("  known disagreement, seed {seed}: {other}");
            }
            other => failed.push((seed, other)),
        }
    }
    let pct = |f: fn(&Stats) -> f64, q: f64| -> f64 {
        let mut v: Vec<f64> = agreed.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.get(((v.len() as f64 - 1.0) * q) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    eprintln!(
        "differential: {count} decks, {} agree, {} failed, {} skipped (ngspice could not run them)",
        agreed.len(),
        failed.len(),
        skipped.len()
    );
    for (label, f) in [
        (
            "ngspice own nrms",
            (|s: &Stats| s.own_nrms) as fn(&Stats) -> f64,
        ),
        ("ngspice own max ", |s| s.own_max),
        ("hemospice nrms  ", |s| s.ours_nrms),
        ("hemospice max   ", |s| s.ours_max),
        ("excess          ", |s| s.excess),
    ] {
        eprintln!(
            "  {label}: median {:.2e}  90% {:.2e}  max {:.2e}",
            pct(f, 0.5),
            pct(f, 0.9),
            pct(f, 1.0)
        );
    }
    for s in &skipped {
        eprintln!("  skipped {s}");
    }
    if let Some((seed, outcome)) = failed.first() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (small, small_outcome) = shrink(&generate(*seed), outcome, dir.path());
        let list: Vec<String> = failed
            .iter()
            .map(|(s, o)| format!("seed {s}: {o}"))
            .collect();
        panic!(
            "{} of {count} random decks disagree with ngspice:\n{}\n\nseed {seed} shrunk to \
             ({small_outcome}):\n--- hemospice deck ---\n{}--- ngspice deck ---\n{}",
            failed.len(),
            list.join("\n"),
            small.text(Flavour::Ours),
            small.text(Flavour::Ngspice)
        );
    }
    assert!(
        agreed.len() >= 200,
        "only {} decks compared (the rest skipped); need at least 200",
        agreed.len()
    );
}
