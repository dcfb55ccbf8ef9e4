//! Analyses: operating point and transient. SKELETON: the engine lands here.

use crate::circuit::Circuit;
use crate::error::SimError;
use crate::output::OutputSink;

/// Counters of a finished transient run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TranStats {
    pub accepted_steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
}

/// Run the circuit's `.tran`, streaming every accepted point (from TSTART on) into `sink`.
/// On failure the points computed so far have been pushed and `sink.finish()` called.
pub fn transient(circuit: &Circuit, sink: &mut dyn OutputSink) -> Result<TranStats, SimError> {
    let _ = (circuit, sink);
    Err(SimError {
        message: "transient analysis not implemented yet".into(),
        time: None,
        step: None,
        element: None,
    })
}
