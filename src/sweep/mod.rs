//! Stenosis sweeps over the arterial model (either heart, either stenosis law): for each
//! vessel, one segment narrowed to each of a list of percentages, with systolic, diastolic and
//! mean pressure read at the node feeding the segment (`upstream`), its output node
//! (`downstream`) and two fixed probes, the translesional gradient, pd/pa, the LV peak,
//! stroke volume and cardiac output, each pressure with its cycle-to-cycle change — the
//! paper's Figs 15–19 as data.
//!
//! - [`plan`]: what is swept ([`SweepSettings`], the paper's defaults, percent lists) and the
//!   deterministic list of points, sliced by [`Shard`] for runs across machines;
//! - [`engine`]: runs the points in parallel (rayon): on one elaborated circuit, changing only
//!   the stenosed segment's R, L and C (linear model), or one deck per point (Young–Tsai);
//! - [`probe`]: an output sink that keeps only the probed vectors (and the final state);
//! - [`report`]: `sweep.csv` / `sweep.json`, reading them back, and merging shards;
//! - [`chart`]: SBP/MAP and pd/pa against percent, one PNG per vessel and an overview.

pub mod chart;
pub mod engine;
pub mod plan;
pub mod probe;
pub mod report;

pub use engine::run_sweep;
pub use plan::{Shard, Start, SweepSettings, VesselSweep};
pub use report::{merge, Row, SweepResult};
