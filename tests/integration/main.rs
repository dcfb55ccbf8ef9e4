//! All integration tests, one binary made of modules (one per area).

mod arterial;
mod cli;
mod companion_inductors;
mod devices;
mod differential;
mod elaborate;
mod engine;
mod golden;
mod output;
mod parse;
mod robustness;
mod series_nodes;
mod support;
mod sweep;
mod zerod;
