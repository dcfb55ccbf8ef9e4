//! Running a sweep: one deck built and elaborated once, every point a transient of that
//! circuit with only the stenosed segment's R, L and C changed.
//!
//! 1. Build the default arterial deck (AST, no text) and elaborate it once.
//! 2. Run the healthy baseline (the deck's full cycle count from its initial conditions):
//!    its last cycle gives every vessel's 0 % rows and the peak flow through each stenosed
//!    segment (at which its expansion loss is linearised, as `hemospice arterial
//!    --stenosis` does: `arterial::expansion`), its final state the warm start. Every shard
//!    with stenosed points runs it, before the parallel points.
//! 3. For a warm start, a copy of the circuit whose initial conditions (every node voltage,
//!    capacitor voltage and inductor current, with UIC) are that final state and whose
//!    `.tran` runs `cycles` periods. The heart and wall-motion waveforms are periodic from
//!    t = 0 and the baseline ends on a whole period, so the restart is in phase.
//! 4. The points run in parallel on a rayon pool of `jobs` threads. Each worker assembles
//!    one [`Prepared`] system of the circuit (numbering, sparsity pattern, symbolic
//!    factorisation) and reuses it for all its points: a point sets the stenosed segment's
//!    R, L and C with `Prepared::set_*`, runs, and restores the healthy values. The engine
//!    rebuilds its value arrays in a fixed order, so a restored system is bit-identical to a
//!    fresh one and results do not depend on which points a worker ran before (shard + merge
//!    equals the unsharded run exactly).

use super::plan::{Point, Shard, Start, SweepSettings, VesselSweep};
use super::probe::ProbeSink;
use super::report::{sort_rows, Row, SweepResult, FORMAT};
use crate::analysis::Prepared;
use crate::arterial::expansion::{flow_vector, peak_flow};
use crate::arterial::{build_deck, stenosis_segment_values, ArterialOptions, StenosisMode};
use crate::circuit::elaborate::elaborate;
use crate::circuit::{Circuit, Node};
use crate::error::{Error, SimError};
use crate::metrics::cycle_metrics;
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;

/// Fixed probes reported for every point besides upstream and downstream:
/// (location, node).
pub const EXTRA_PROBES: [(&str, &str); 2] = [("femoral", "femoral_r_5"), ("radial", "radial_r_5")];

/// The location names, in row order.
pub const LOCATIONS: [&str; 4] = ["upstream", "downstream", "femoral", "radial"];

/// A vessel sweep resolved against the elaborated circuit.
struct Target<'s> {
    sweep: &'s VesselSweep,
    resistor: usize,
    inductor: usize,
    capacitor: usize,
    /// (location, vector name) pairs.
    probes: Vec<(&'static str, String)>,
    /// The stenosed segment's flow vector (its inductor current).
    flow: String,
}

fn find(names: impl Iterator<Item = String>, wanted: &str, what: &str) -> Result<usize, Error> {
    let wanted = wanted.to_ascii_lowercase();
    names
        .into_iter()
        .position(|n| n == wanted)
        .ok_or_else(|| Error::Usage(format!("sweep: the deck has no {what} '{wanted}'")))
}

fn node_name(circuit: &Circuit, node: Node) -> String {
    node.and_then(|i| circuit.nodes.get(i))
        .cloned()
        .unwrap_or_else(|| "0".into())
}

impl<'s> Target<'s> {
    fn resolve(
        circuit: &Circuit,
        sweep: &'s VesselSweep,
        mode: StenosisMode,
    ) -> Result<Self, Error> {
        let names = stenosis_segment_values(&sweep.key, sweep.segment, 0.0, mode, 0.0)
            .map_err(Error::Usage)?;
        let resistor = find(
            circuit.resistors.iter().map(|r| r.name.clone()),
            &names.resistor,
            "resistor",
        )?;
        let inductor = find(
            circuit.inductors.iter().map(|l| l.name.clone()),
            &names.inductor,
            "inductor",
        )?;
        let capacitor = find(
            circuit.capacitors.iter().map(|c| c.name.clone()),
            &names.capacitor,
            "capacitor",
        )?;
        let upstream = node_name(circuit, circuit.resistors[resistor].nodes[0]);
        let downstream = node_name(circuit, circuit.capacitors[capacitor].nodes[0]);
        let mut probes = vec![
            ("upstream", format!("v({upstream})")),
            ("downstream", format!("v({downstream})")),
        ];
        probes.extend(
            EXTRA_PROBES
                .iter()
                .map(|&(loc, node)| (loc, format!("v({node})"))),
        );
        Ok(Target {
            sweep,
            resistor,
            inductor,
            capacitor,
            probes,
            flow: flow_vector(&sweep.key, sweep.segment),
        })
    }
}

/// How many simulations [`run_sweep`] performs for `settings` and `shard` (for a progress bar).
pub fn simulation_count(settings: &SweepSettings, shard: Option<Shard>) -> usize {
    let points = settings.points();
    let owned = (0..points.len())
        .filter(|&p| shard.is_none_or(|s| s.owns(p)))
        .count();
    let baseline_owned = shard.is_none_or(|s| s.owns(0));
    let needs_baseline = owned > 0;
    owned - usize::from(baseline_owned) + usize::from(needs_baseline)
}

/// Run the points of `settings` that `shard` owns (all when `None`) on `jobs` threads,
/// calling `progress` after each simulation. Rows come back in canonical order.
pub fn run_sweep(
    settings: &SweepSettings,
    shard: Option<Shard>,
    jobs: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<SweepResult, Error> {
    settings.validate().map_err(Error::Usage)?;
    let mode = settings.mode().map_err(Error::Usage)?;
    let options = ArterialOptions {
        cycles: settings.baseline_cycles,
        stenosis_mode: mode,
        ..ArterialOptions::default()
    };
    let period = options.period();
    let deck = build_deck(&options)?;
    let (circuit, _warnings) = elaborate(&deck)?;
    let targets: Vec<Target> = settings
        .vessels
        .iter()
        .map(|v| Target::resolve(&circuit, v, mode))
        .collect::<Result<_, _>>()?;
    let points = settings.points();
    let owned: Vec<(usize, Point)> = points
        .iter()
        .copied()
        .enumerate()
        .filter(|&(p, _)| shard.is_none_or(|s| s.owns(p)))
        .collect();
    let stenosed: Vec<(usize, f64)> = owned
        .iter()
        .filter_map(|&(_, p)| match p {
            Point::Stenosed { vessel, percent } => Some((vessel, percent)),
            Point::Baseline => None,
        })
        .collect();
    let baseline_owned = owned.iter().any(|&(_, p)| p == Point::Baseline);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::Usage(format!("sweep: cannot start {jobs} threads: {e}")))?;
    let mut rows = Vec::new();
    let mut warm = None;
    let mut flows = Vec::new();
    if baseline_owned || !stenosed.is_empty() {
        let is_warm = matches!(settings.start, Start::Warm { .. });
        let sink = run_baseline(&circuit, &targets, is_warm)?;
        progress();
        if baseline_owned {
            rows.extend(baseline_rows(&targets, &sink, period)?);
        }
        flows = targets
            .iter()
            .map(|t| {
                sink.series(&t.flow)
                    .and_then(|q| peak_flow(&sink.time, q, period))
                    .ok_or_else(|| {
                        Error::Sim(plain_error(format!(
                            "sweep: the healthy run has no full cycle of {}",
                            t.flow
                        )))
                    })
            })
            .collect::<Result<_, _>>()?;
        if let Start::Warm { cycles } = settings.start {
            let end = f64::from(settings.baseline_cycles) * period;
            warm = Some(warm_circuit(&circuit, &sink, end, cycles, period).map_err(Error::Sim)?);
        }
    }
    let base = warm.as_ref().unwrap_or(&circuit);
    let results: Vec<Vec<Row>> = pool.install(|| {
        stenosed
            .par_iter()
            .map_init(
                || Prepared::new(base),
                |prepared, &(vessel, percent)| {
                    let rows = match prepared {
                        Ok(prepared) => {
                            let point = PointSpec {
                                target: &targets[vessel],
                                percent,
                                mode,
                                healthy_peak_flow: flows[vessel],
                            };
                            run_point(prepared, base, &point, period)
                        }
                        Err(e) => Err(Error::Sim(e.clone())),
                    };
                    progress();
                    rows
                },
            )
            .collect::<Result<_, Error>>()
    })?;
    rows.extend(results.into_iter().flatten());
    sort_rows(settings, &mut rows);
    Ok(SweepResult {
        format: FORMAT.into(),
        settings: settings.clone(),
        shard,
        points_total: points.len(),
        rows,
    })
}

/// The healthy deck's run, keeping every target's probes and segment flow (and the final
/// state if `keep_last`).
fn run_baseline(
    circuit: &Circuit,
    targets: &[Target],
    keep_last: bool,
) -> Result<ProbeSink, Error> {
    let names: Vec<String> = targets
        .iter()
        .flat_map(|t| {
            t.probes
                .iter()
                .map(|(_, n)| n.clone())
                .chain([t.flow.clone()])
        })
        .collect();
    let mut sink = ProbeSink::new(names, keep_last);
    Prepared::new(circuit)?
        .transient(&mut sink, &AtomicBool::new(false))
        .map_err(|e| point_error(e, "the healthy baseline"))?;
    Ok(sink)
}

/// Every vessel's 0 % rows from the baseline run.
fn baseline_rows(targets: &[Target], sink: &ProbeSink, period: f64) -> Result<Vec<Row>, Error> {
    let mut rows = Vec::new();
    for t in targets {
        rows.extend(point_rows(t, 0.0, sink, period).map_err(Error::Sim)?);
    }
    Ok(rows)
}

/// One stenosed point: the vessel, its percentage and grading, and the healthy peak flow
/// through the segment (from the baseline).
struct PointSpec<'t, 's> {
    target: &'t Target<'s>,
    percent: f64,
    mode: StenosisMode,
    healthy_peak_flow: f64,
}

/// One stenosed point on a worker's system of `base`: set the segment, run, restore.
fn run_point(
    prepared: &mut Prepared,
    base: &Circuit,
    point: &PointSpec,
    period: f64,
) -> Result<Vec<Row>, Error> {
    let (target, percent) = (point.target, point.percent);
    let key = &target.sweep.key;
    let values = stenosis_segment_values(
        key,
        target.sweep.segment,
        percent,
        point.mode,
        point.healthy_peak_flow,
    )
    .map_err(Error::Usage)?;
    prepared.set_resistance(target.resistor, values.r);
    prepared.set_inductance(target.inductor, values.l);
    prepared.set_capacitance(target.capacitor, values.c);
    let names = target.probes.iter().map(|(_, n)| n.clone()).collect();
    let mut sink = ProbeSink::new(names, false);
    let what = format!("{key} segment {} at {percent}%", target.sweep.segment);
    let outcome = prepared.transient(&mut sink, &AtomicBool::new(false));
    prepared.set_resistance(target.resistor, base.resistors[target.resistor].resistance);
    prepared.set_inductance(target.inductor, base.inductors[target.inductor].inductance);
    prepared.set_capacitance(
        target.capacitor,
        base.capacitors[target.capacitor].capacitance,
    );
    outcome.map_err(|e| point_error(e, &what))?;
    point_rows(target, percent, &sink, period).map_err(Error::Sim)
}

fn point_error(e: SimError, what: &str) -> Error {
    Error::Sim(SimError {
        message: format!("sweep point {what}: {}", e.message),
        ..e
    })
}

fn plain_error(message: String) -> SimError {
    SimError {
        message,
        time: None,
        step: None,
        element: None,
    }
}

/// The rows of one simulation: last-full-cycle metrics of each probe of `target`.
fn point_rows(
    target: &Target,
    percent: f64,
    sink: &ProbeSink,
    period: f64,
) -> Result<Vec<Row>, SimError> {
    target
        .probes
        .iter()
        .map(|(location, name)| {
            let values = sink.series(name).unwrap_or_default();
            let m = cycle_metrics(&sink.time, values, period).ok_or_else(|| {
                plain_error(format!(
                    "sweep: {name} does not span a full {period} s cycle"
                ))
            })?;
            Ok(Row {
                vessel: target.sweep.key.clone(),
                segment: target.sweep.segment,
                percent,
                location: (*location).to_string(),
                probe: name.clone(),
                sbp_mmhg: m.last.max,
                dbp_mmhg: m.last.min,
                map_mmhg: m.last.mean,
                pp_mmhg: m.last.pulse,
                sbp_change_mmhg: m.change.map(|c| c.max),
            })
        })
        .collect()
}

/// `circuit` restarted from the state in `state`'s last row (which must be at `end`, a whole
/// number of periods), running `cycles` periods and saving the last two (or one).
fn warm_circuit(
    circuit: &Circuit,
    state: &ProbeSink,
    end: f64,
    cycles: u32,
    period: f64,
) -> Result<Circuit, SimError> {
    let at = state.last_value("time").unwrap_or(f64::NAN);
    if (at - end).abs() > 1e-9 * end.max(1.0) {
        return Err(plain_error(format!(
            "sweep: the healthy run ended at t = {at} s, not at {end} s"
        )));
    }
    let voltage = |node: Node| -> Result<f64, SimError> {
        match node {
            None => Ok(0.0),
            Some(_) => {
                let name = format!("v({})", node_name(circuit, node));
                state
                    .last_value(&name)
                    .ok_or_else(|| plain_error(format!("sweep: warm start needs {name}")))
            }
        }
    };
    let mut warm = circuit.clone();
    warm.initial_conditions = (0..circuit.nodes.len())
        .map(|i| Ok((i, voltage(Some(i))?)))
        .collect::<Result<_, SimError>>()?;
    for c in &mut warm.capacitors {
        c.ic = Some(voltage(c.nodes[0])? - voltage(c.nodes[1])?);
    }
    for l in &mut warm.inductors {
        let name = format!("i({})", l.name);
        l.ic = Some(
            state
                .last_value(&name)
                .ok_or_else(|| plain_error(format!("sweep: warm start needs {name}")))?,
        );
    }
    let tran = warm
        .tran
        .as_mut()
        .ok_or_else(|| plain_error("sweep: the deck has no .tran".into()))?;
    tran.tstop = f64::from(cycles) * period;
    tran.tstart = f64::from(cycles.saturating_sub(2)) * period;
    tran.uic = true;
    Ok(warm)
}
