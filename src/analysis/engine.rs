//! Engine options: the fast paths of the engine, each of which can be switched off.
//!
//! They are the engine's own, not the deck's (`.options` is [`crate::circuit::SimOptions`]):
//! every fast path computes the same answer as the plain method, within the integration's
//! tolerances, and the test `engine_options::fast_paths_change_no_result` runs every
//! `netlists/*.cir` with all of them off and all on and compares the two runs.
//!
//! - `series_nodes`: a node between one resistor and one inductor leaves the matrix and is
//!   restored after each solve ([`super::series`]).
//! - `branch_elimination`: in a transient, inductor branch rows leave the matrix, replaced by
//!   their companion conductance ([`super::elimination`]).
//! - `reduced_newton`: a nearly linear circuit's Newton runs on its junction voltages alone
//!   ([`super::reduced`]).
//! - `restart_classification`: breakpoints of voltage sources that feed the circuit only
//!   through resolved inductors do not restart the integration ([`super::breakpoints`]);
//!   off, every breakpoint restarts, as in SPICE.
//! - `ringing_guard`: a trapezoidal step that rings after a junction switched makes the next
//!   step a gear-2 restart ([`super::ringing`]).
//! - `snap_guard`: a trapezoidal step that catches a diode's snap-off mid-collapse is
//!   retried centred on it ([`super::ringing`]).

/// Which fast paths the engine takes (all by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EngineOptions {
    pub series_nodes: bool,
    pub branch_elimination: bool,
    pub reduced_newton: bool,
    pub restart_classification: bool,
    pub ringing_guard: bool,
    pub snap_guard: bool,
}

impl EngineOptions {
    /// Every fast path on (the default).
    pub const ALL: EngineOptions = EngineOptions {
        series_nodes: true,
        branch_elimination: true,
        reduced_newton: true,
        restart_classification: true,
        ringing_guard: true,
        snap_guard: true,
    };

    /// Every fast path off: the plain SPICE methods, for cross-checks.
    pub const NONE: EngineOptions = EngineOptions {
        series_nodes: false,
        branch_elimination: false,
        reduced_newton: false,
        restart_classification: false,
        ringing_guard: false,
        snap_guard: false,
    };
}

impl Default for EngineOptions {
    fn default() -> Self {
        EngineOptions::ALL
    }
}
