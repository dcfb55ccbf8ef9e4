//! Device physics as pure functions: each module states its constitutive law and evaluates it;
//! the engine (`crate::analysis`) owns the matrix stamps, the state history and integration.
//!
//! - [`diode`]: Shockley junction with series resistance, depletion and diffusion charge,
//!   breakdown, and `pnjlim` Newton limiting (ngspice `D` model semantics).
//! - [`sidiode`]: XSPICE `sidiode` ideal diode (piecewise-linear with smoothed corners).
//! - [`breaks`]: breakpoints in time of sources and of behavioural expressions of time;
//! - [`source`]: independent-source waveforms (DC, PULSE, SIN, PWL with `td=`/`r=`) and their
//!   breakpoints.

pub mod breaks;
pub mod diode;
pub mod sidiode;
pub mod source;
