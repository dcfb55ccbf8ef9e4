//! Running a sweep: one healthy deck built and elaborated once; every stenosed point either
//! a transient of that circuit with only the stenosed segment's R, L and C changed (linear
//! stenosis model), or a deck of its own (Young–Tsai model: the stenosis is a behavioural
//! source whose coefficients and nodes the healthy circuit does not have).
//!
//! 1. Build the arterial deck (AST, no text) for the settings' heart and elaborate it once.
//! 2. Run the healthy baseline (the deck's full cycle count from its initial conditions):
//!    its last cycle gives every vessel's 0 % row and the peak flow through each stenosed
//!    segment (at which the linear model's expansion loss is linearised, as `hemospice
//!    arterial --stenosis` does: `arterial::expansion`), its final state the warm start.
//!    Every shard with stenosed points runs it, before the parallel points.
//! 3. For a warm start (linear model only), a copy of the circuit whose initial conditions
//!    (every node voltage, capacitor voltage and inductor current, with UIC) are that final
//!    state and whose `.tran` runs `cycles` periods. The heart and wall-motion waveforms are
//!    periodic from t = 0 and the baseline ends on a whole period, so the restart is in phase.
//! 4. The points run in parallel on a rayon pool of `jobs` threads.
//!    - Linear model: each worker assembles one [`Prepared`] system of the circuit
//!      (numbering, sparsity pattern, symbolic factorisation) and reuses it for all its
//!      points: a point sets the stenosed segment's R, L and C with `Prepared::set_*`, runs,
//!      and restores the healthy values. The engine rebuilds its value arrays in a fixed
//!      order, so a restored system is bit-identical to a fresh one.
//!    - Young–Tsai model: each point builds, elaborates and prepares the stenosed deck (what
//!      `hemospice arterial --stenosis-model young-tsai --stenosis …` writes) and runs it.
//!
//!    Either way a point's numbers depend on its own circuit only, not on which points a
//!    worker ran before, so results do not depend on the thread count and shard + merge
//!    equals the unsharded run exactly.

use super::plan::{Point, Shard, Start, SweepSettings, VesselSweep};
use super::probe::ProbeSink;
use super::report::{sort_rows, Row, Site, SweepResult, Tracked, FORMAT};
use crate::analysis::Prepared;
use crate::arterial::expansion::{flow_vector, peak_flow};
use crate::arterial::{
    build_deck, stenosis_segment_values, ArterialOptions, Stenosis, StenosisMode, StenosisModel,
};
use crate::circuit::elaborate::elaborate;
use crate::circuit::{Circuit, Node};
use crate::error::{Error, SimError};
use crate::metrics::{cycle_metrics, ml_per_s_to_l_per_min, CycleMetrics};
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;

/// Fixed probes reported for every point besides upstream and downstream:
/// (location, node).
pub const EXTRA_PROBES: [(&str, &str); 2] = [("femoral", "femoral_r_5"), ("radial", "radial_r_5")];

/// The LV pressure and the aortic-valve sensor (its current is minus the flow).
pub const HEART_PROBES: [&str; 2] = ["v(lv)", "i(vlv)"];

/// A vessel sweep resolved against the elaborated circuit.
struct Target<'s> {
    sweep: &'s VesselSweep,
    resistor: usize,
    inductor: usize,
    capacitor: usize,
    /// Vector names of the upstream, downstream, femoral and radial probes.
    probes: [String; 4],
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
    /// Every vector a point reads.
    fn vectors(&self) -> Vec<String> {
        self.probes
            .iter()
            .cloned()
            .chain(HEART_PROBES.iter().map(|s| s.to_string()))
            .collect()
    }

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
        let probes = [
            format!("v({upstream})"),
            format!("v({downstream})"),
            format!("v({})", EXTRA_PROBES[0].1),
            format!("v({})", EXTRA_PROBES[1].1),
        ];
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
    let model = settings.model().map_err(Error::Usage)?;
    let options = ArterialOptions {
        cycles: settings.baseline_cycles,
        stenosis_mode: mode,
        heart: settings.heart_kind().map_err(Error::Usage)?,
        stenosis_model: model,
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
            .filter(|_| model == StenosisModel::Linear)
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
    let results: Vec<Row> = pool.install(|| match model {
        StenosisModel::Linear => stenosed
            .par_iter()
            .map_init(
                || Prepared::new(base),
                |prepared, &(vessel, percent)| {
                    let row = match prepared {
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
                    row
                },
            )
            .collect::<Result<_, Error>>(),
        StenosisModel::YoungTsai => stenosed
            .par_iter()
            .map(|&(vessel, percent)| {
                let row = run_rebuilt(&options, &targets[vessel], percent, period);
                progress();
                row
            })
            .collect::<Result<_, Error>>(),
    })?;
    rows.extend(results);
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
    let mut names: Vec<String> = targets
        .iter()
        .flat_map(|t| t.vectors().into_iter().chain([t.flow.clone()]))
        .collect();
    names.sort();
    names.dedup();
    let mut sink = ProbeSink::new(names, keep_last);
    Prepared::new(circuit)?
        .transient(&mut sink, &AtomicBool::new(false))
        .map_err(|e| point_error(e, "the healthy baseline"))?;
    Ok(sink)
}

/// Every vessel's 0 % row from the baseline run.
fn baseline_rows(targets: &[Target], sink: &ProbeSink, period: f64) -> Result<Vec<Row>, Error> {
    targets
        .iter()
        .map(|t| point_row(t, 0.0, sink, period).map_err(Error::Sim))
        .collect()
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
) -> Result<Row, Error> {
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
    let mut sink = ProbeSink::new(target.vectors(), false);
    let what = format!("{key} segment {} at {percent}%", target.sweep.segment);
    let outcome = prepared.transient(&mut sink, &AtomicBool::new(false));
    prepared.set_resistance(target.resistor, base.resistors[target.resistor].resistance);
    prepared.set_inductance(target.inductor, base.inductors[target.inductor].inductance);
    prepared.set_capacitance(
        target.capacitor,
        base.capacitors[target.capacitor].capacitance,
    );
    outcome.map_err(|e| point_error(e, &what))?;
    point_row(target, percent, &sink, period).map_err(Error::Sim)
}

/// One Young–Tsai point: the stenosed deck of `healthy`'s options, built and run alone.
fn run_rebuilt(
    healthy: &ArterialOptions,
    target: &Target,
    percent: f64,
    period: f64,
) -> Result<Row, Error> {
    let key = &target.sweep.key;
    let options = ArterialOptions {
        stenoses: vec![Stenosis {
            key: key.clone(),
            segment: Some(target.sweep.segment),
            percent,
        }],
        ..healthy.clone()
    };
    let deck = build_deck(&options)?;
    let (circuit, _warnings) = elaborate(&deck)?;
    let mut sink = ProbeSink::new(target.vectors(), false);
    let what = format!("{key} segment {} at {percent}%", target.sweep.segment);
    Prepared::new(&circuit)
        .and_then(|mut p| p.transient(&mut sink, &AtomicBool::new(false)))
        .map_err(|e| point_error(e, &what))?;
    point_row(target, percent, &sink, period).map_err(Error::Sim)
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

/// Last-full-cycle metrics of `values` (named `name` in errors).
fn metrics(
    sink: &ProbeSink,
    name: &str,
    values: &[f64],
    period: f64,
) -> Result<CycleMetrics, SimError> {
    cycle_metrics(&sink.time, values, period).ok_or_else(|| {
        plain_error(format!(
            "sweep: {name} does not span a full {period} s cycle"
        ))
    })
}

fn series<'a>(sink: &'a ProbeSink, name: &str) -> Result<&'a [f64], SimError> {
    sink.series(name)
        .ok_or_else(|| plain_error(format!("sweep: the run saved no {name}")))
}

/// Last-full-cycle metrics of the saved vector `name`.
fn probe_metrics(sink: &ProbeSink, name: &str, period: f64) -> Result<CycleMetrics, SimError> {
    metrics(sink, name, series(sink, name)?, period)
}

/// The row of one simulation: last-full-cycle metrics of `target`'s probes (see
/// [`super::report`] for what each field means).
fn point_row(
    target: &Target,
    percent: f64,
    sink: &ProbeSink,
    period: f64,
) -> Result<Row, SimError> {
    let site = |name: &String| -> Result<Site, SimError> {
        let m = probe_metrics(sink, name, period)?;
        Ok(Site {
            probe: name.clone(),
            sbp_mmhg: m.last.max,
            dbp_mmhg: m.last.min,
            map_mmhg: m.last.mean,
            sbp_change_mmhg: m.change.map(|c| c.max),
            dbp_change_mmhg: m.change.map(|c| c.min),
            map_change_mmhg: m.change.map(|c| c.mean),
        })
    };
    let [up, down, femoral, radial] = &target.probes;
    let gradient: Vec<f64> = series(sink, up)?
        .iter()
        .zip(series(sink, down)?)
        .map(|(u, d)| u - d)
        .collect();
    let gradient = metrics(sink, "the translesional gradient", &gradient, period)?;
    let lv = probe_metrics(sink, HEART_PROBES[0], period)?;
    let sensor = probe_metrics(sink, HEART_PROBES[1], period)?;
    let aortic_flow = -sensor.last.mean;
    let (upstream, downstream) = (site(up)?, site(down)?);
    let mut row = Row {
        vessel: target.sweep.key.clone(),
        segment: target.sweep.segment,
        percent,
        pd_pa: downstream.map_mmhg / upstream.map_mmhg,
        upstream,
        downstream,
        femoral: site(femoral)?,
        radial: site(radial)?,
        mean_gradient_mmhg: Tracked {
            value: gradient.last.mean,
            change: gradient.change.map(|c| c.mean),
        },
        peak_gradient_mmhg: Tracked {
            value: gradient.last.max,
            change: gradient.change.map(|c| c.max),
        },
        lv_peak_mmhg: Tracked {
            value: lv.last.max,
            change: lv.change.map(|c| c.max),
        },
        stroke_volume_ml: aortic_flow * period,
        cardiac_output_l_per_min: ml_per_s_to_l_per_min(aortic_flow),
        max_change_mmhg: None,
        converged: false,
    };
    row.judge_convergence();
    Ok(row)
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
