//! Results in svZeroDSolver's output layout, written as its CSV and as pandas' `to_json`
//! (the form of svZeroD's reference results), and read back from either JSON form.
//!
//! - vessel-based (default): `name, time, flow_in, flow_out, pressure_in, pressure_out` per
//!   vessel block (`BloodVessel`, `BloodVesselCRL`, `PiecewiseValve`,
//!   `LinearElastanceChamber`) and output time;
//! - variable-based (`output_variable_based`): `name, time, y` per variable (`flow:A:B`,
//!   `pressure:A:B`, then internal variables such as `pressure_c:OUT`, `Vc:LV`);
//! - `output_derivative` adds `d_…` (or `ydot`) columns: the derivative svZeroD's
//!   generalized-α integrator reports, applied to our solution sampled at its steps:
//!   ẏ_{n+1} = ((y_{n+1} − y_n)/dt − (1 − γ)·ẏ_n)/γ with γ = ½ + α_m − α_f,
//!   α_m = (3 − ρ∞)/(2(1 + ρ∞)), α_f = 1/(1 + ρ∞), from ẏ_0 = 0 (with `rho_infty` 0 that
//!   is the backward difference over one step; it is first order in dt, not the exact
//!   derivative);
//! - `output_mean_only` writes one row per vessel or variable: the mean over the output
//!   points, with an empty time.

use super::emit::Imported;
use super::layout::Samples;
use crate::output::Waveforms;
use serde_json::{Map, Value};
use std::fmt::Write;

/// One table of results.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names after `name` and `time`.
    pub columns: Vec<String>,
    pub rows: Vec<Row>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub name: String,
    /// `None` for mean-only rows.
    pub time: Option<f64>,
    pub values: Vec<f64>,
}

const VESSEL_COLUMNS: [&str; 4] = ["flow_in", "flow_out", "pressure_in", "pressure_out"];

/// Sample a simulation of `imported` onto svZeroD's output and lay it out as svZeroD would.
pub fn table(imported: &Imported, waves: &Waveforms, sim: &super::config::SimParams) -> Table {
    let timing = &imported.timing;
    let layout = &imported.layout;
    // A simulation that stopped early gives the points it reached.
    let end = waves
        .data
        .first()
        .and_then(|t| t.last())
        .copied()
        .unwrap_or(f64::NEG_INFINITY);
    let output: Vec<(usize, f64)> = timing
        .output()
        .into_iter()
        .filter(|&(i, _)| timing.time(i) <= end * (1.0 + 1e-12))
        .collect();
    let times: Vec<f64> = output.iter().map(|&(i, _)| timing.time(i)).collect();
    let mut samples = layout.sample(waves, &times);
    if !imported.steady {
        // svZeroD reports its initial state at t = 0 as given.
        for (k, &(i, _)) in output.iter().enumerate() {
            if i == 0 {
                for (values, var) in samples.values.iter_mut().zip(&layout.variables) {
                    values[k] = var.initial;
                }
            }
        }
    }
    let derivatives = sim
        .output_derivative
        .then(|| derivative(layout, waves, timing, &output, sim.rho_infty));
    let labels: Vec<f64> = output.iter().map(|&(_, t)| t).collect();
    let (mut columns, series): (Vec<String>, Vec<(String, Vec<usize>)>) =
        if sim.output_variable_based {
            (
                vec!["y".to_string()],
                layout
                    .variables
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (v.name.clone(), vec![i]))
                    .collect(),
            )
        } else {
            (
                VESSEL_COLUMNS.iter().map(|c| c.to_string()).collect(),
                layout
                    .vessels
                    .iter()
                    .map(|r| {
                        (
                            r.name.clone(),
                            vec![r.flow_in, r.flow_out, r.pressure_in, r.pressure_out],
                        )
                    })
                    .collect(),
            )
        };
    if sim.output_derivative {
        let d: Vec<String> = if sim.output_variable_based {
            vec!["ydot".into()]
        } else {
            VESSEL_COLUMNS.iter().map(|c| format!("d_{c}")).collect()
        };
        columns.extend(d);
    }
    let value = |vars: &[usize], k: usize| -> Vec<f64> {
        let mut v: Vec<f64> = vars.iter().map(|&i| samples.values[i][k]).collect();
        if let Some(d) = &derivatives {
            v.extend(vars.iter().map(|&i| d.values[i][k]));
        }
        v
    };
    let mut rows = Vec::new();
    for (name, vars) in &series {
        if sim.output_mean_only {
            let n = labels.len().max(1) as f64;
            let mut sum = vec![0.0; columns.len()];
            for k in 0..labels.len() {
                for (s, x) in sum.iter_mut().zip(value(vars, k)) {
                    *s += x;
                }
            }
            rows.push(Row {
                name: name.clone(),
                time: None,
                values: sum.into_iter().map(|s| s / n).collect(),
            });
        } else {
            for (k, &t) in labels.iter().enumerate() {
                rows.push(Row {
                    name: name.clone(),
                    time: Some(t),
                    values: value(vars, k),
                });
            }
        }
    }
    Table { columns, rows }
}

/// svZeroD's ẏ (see the module docs) at every output step, from our solution at every one
/// of its steps.
fn derivative(
    layout: &super::layout::Layout,
    waves: &Waveforms,
    timing: &super::timing::Timing,
    output: &[(usize, f64)],
    rho: f64,
) -> Samples {
    let alpha_m = 0.5 * (3.0 - rho) / (1.0 + rho);
    let alpha_f = 1.0 / (1.0 + rho);
    let gamma = 0.5 + alpha_m - alpha_f;
    let last = output.last().map_or(0, |o| o.0);
    let grid: Vec<f64> = (0..=last).map(|i| timing.time(i)).collect();
    let y = layout.sample(waves, &grid);
    let values = y
        .values
        .iter()
        .map(|ys| {
            let mut yd = vec![0.0; ys.len()];
            for n in 1..ys.len() {
                yd[n] = ((ys[n] - ys[n - 1]) / timing.dt - (1.0 - gamma) * yd[n - 1]) / gamma;
            }
            output.iter().map(|&(i, _)| yd[i]).collect()
        })
        .collect();
    Samples {
        times: output.iter().map(|&(i, _)| timing.time(i)).collect(),
        values,
    }
}

impl Table {
    /// svZeroD's CSV (`%.16e` numbers, an empty time in mean rows).
    pub fn to_csv(&self) -> String {
        let mut out = format!("name,time,{}\n", self.columns.join(","));
        for r in &self.rows {
            out.push_str(&r.name);
            out.push(',');
            if let Some(t) = r.time {
                let _ = write!(out, "{t:.16e}");
            }
            for v in &r.values {
                let _ = write!(out, ",{v:.16e}");
            }
            out.push('\n');
        }
        out
    }

    /// pandas' `DataFrame.to_json()`: one object per column, keyed by row number.
    pub fn to_json(&self) -> String {
        let mut root = Map::new();
        let key = |i: usize| i.to_string();
        let names: Map<String, Value> = self
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| (key(i), Value::from(r.name.clone())))
            .collect();
        root.insert("name".into(), Value::Object(names));
        let times: Map<String, Value> = self
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| (key(i), r.time.map_or(Value::Null, number)))
            .collect();
        root.insert("time".into(), Value::Object(times));
        for (c, column) in self.columns.iter().enumerate() {
            let values: Map<String, Value> = self
                .rows
                .iter()
                .enumerate()
                .map(|(i, r)| (key(i), number(r.values[c])))
                .collect();
            root.insert(column.clone(), Value::Object(values));
        }
        let mut text = serde_json::to_string(&Value::Object(root)).unwrap_or_default();
        text.push('\n');
        text
    }

    /// Read a table written by [`Table::to_json`] or by svZeroD's tests (pandas `to_json`,
    /// `columns` orientation). The message says what is wrong.
    pub fn from_json(text: &str) -> Result<Table, String> {
        let value: Value = serde_json::from_str(text).map_err(|e| {
            format!(
                "malformed JSON at line {} column {}: {e}",
                e.line(),
                e.column()
            )
        })?;
        let root = value
            .as_object()
            .ok_or("expected an object of columns (pandas to_json layout)")?;
        let column = |name: &str| -> Result<Vec<(usize, &Value)>, String> {
            let obj = root
                .get(name)
                .ok_or(format!("no `{name}` column"))?
                .as_object()
                .ok_or(format!("column `{name}`: expected an object keyed by row"))?;
            let mut rows: Vec<(usize, &Value)> = obj
                .iter()
                .map(|(k, v)| {
                    k.parse::<usize>()
                        .map(|i| (i, v))
                        .map_err(|_| format!("column `{name}`: row key `{k}` is not a number"))
                })
                .collect::<Result<_, _>>()?;
            rows.sort_by_key(|r| r.0);
            Ok(rows)
        };
        let names = column("name")?;
        let n = names.len();
        let times = column("time")?;
        if times.len() != n {
            return Err(format!(
                "column `time` has {} rows, `name` {n}",
                times.len()
            ));
        }
        let columns: Vec<String> = root
            .keys()
            .filter(|k| *k != "name" && *k != "time")
            .cloned()
            .collect();
        if columns.is_empty() {
            return Err("no value columns besides `name` and `time`".into());
        }
        let mut data = Vec::new();
        for c in &columns {
            let col = column(c)?;
            if col.len() != n {
                return Err(format!("column `{c}` has {} rows, `name` {n}", col.len()));
            }
            let values: Vec<f64> = col
                .iter()
                .map(|(i, v)| {
                    v.as_f64()
                        .ok_or(format!("column `{c}`, row {i}: expected a number"))
                })
                .collect::<Result<_, _>>()?;
            data.push(values);
        }
        let rows = (0..n)
            .map(|i| {
                Ok(Row {
                    name: names[i]
                        .1
                        .as_str()
                        .ok_or(format!(
                            "column `name`, row {}: expected a string",
                            names[i].0
                        ))?
                        .to_string(),
                    time: times[i].1.as_f64(),
                    values: data.iter().map(|col| col[i]).collect(),
                })
            })
            .collect::<Result<_, String>>()?;
        Ok(Table { columns, rows })
    }
}

fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trips_in_pandas_layout() {
        let t = Table {
            columns: vec!["flow_in".into(), "pressure_in".into()],
            rows: vec![
                Row {
                    name: "v0".into(),
                    time: Some(0.0),
                    values: vec![1.0, 2.5],
                },
                Row {
                    name: "v0".into(),
                    time: None,
                    values: vec![3.0, -4.0],
                },
            ],
        };
        let text = t.to_json();
        assert!(text.contains(r#""flow_in":{"0":1.0,"1":3.0}"#), "{text}");
        assert!(text.contains(r#""time":{"0":0.0,"1":null}"#), "{text}");
        let mut back = Table::from_json(&text).unwrap();
        back.columns.sort();
        assert_eq!(back.rows.len(), 2);
        assert_eq!(back.rows[1].time, None);
        let csv = t.to_csv();
        assert!(csv.starts_with("name,time,flow_in,pressure_in\nv0,0.0000000000000000e0,"));
        assert!(csv.contains("\nv0,,3.0000000000000000e0,"));
    }

    #[test]
    fn bad_tables_say_why() {
        assert!(Table::from_json("[1]").unwrap_err().contains("object"));
        assert!(Table::from_json(r#"{"name":{"0":"a"}}"#)
            .unwrap_err()
            .contains("time"));
    }
}
