//! All integration tests, one binary made of modules (one per area).

mod analyses;
mod arterial;
mod bode;
mod cli;
mod companion_inductors;
mod corpus;
mod devices;
mod differential;
mod elaborate;
mod engine;
mod engine_options;
mod expr;
mod golden;
mod golden_analyses;
mod impedance;
mod output;
mod parse;
mod periodic;
mod readme;
mod robustness;
mod series_nodes;
mod support;
mod sweep;
mod syntax;
mod zerod;
