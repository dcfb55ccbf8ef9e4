//! Command-line subcommands: each module holds one subcommand's clap arguments and a short
//! adapter over the library. `execute` returns the exit code on success paths (0, or 1 for a
//! failed comparison) and an [`Error`](crate::error::Error) otherwise.

pub mod arterial;
pub mod check;
pub mod compare;
pub mod demo;
pub mod metrics;
pub mod plot;
pub mod run;
pub mod sweep;
