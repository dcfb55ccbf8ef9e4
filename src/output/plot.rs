//! PNG plots of waveforms: one chart ([`plot_png`]) or a grid of charts ([`plot_panels`]).
//!
//! Drawn with plotters' bitmap backend; text uses the DejaVu Sans font compiled into the
//! binary (the `dejavu` crate) and registered with plotters as `sans-serif`, so no system
//! font is needed. The x axis is time in seconds; the y label names the quantity and unit:
//! `V`/`A` for circuits ([`Units::Si`]) or `mmHg`/`ml/s` for the arterial model
//! ([`Units::Arterial`], whose netlists use 1 V = 1 mmHg and 1 A = 1 ml/s).
//! With no vectors requested, [`default_vectors`] picks the deck's first six node voltages,
//! in file order (the deck's own order: the nodes its author named first).
//! Series longer than four points per pixel column are thinned to each column's minimum and
//! maximum ([`decimate`]), which keeps every peak visible and the drawing fast.
//! Complex (`.ac`) plots are drawn as Bode plots by [`super::bode`].

use super::{VarKind, Waveforms};
use crate::error::Error;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::OnceLock;

/// At most this many series per chart: more are unreadable (and run out of colours).
pub const MAX_SERIES: usize = 8;
/// Default number of vectors when none are asked for.
pub const DEFAULT_VECTORS: usize = 6;

/// Colour-blind-friendly palette (Okabe–Ito, with black and grey), one per series.
const COLOURS: [RGBColor; MAX_SERIES] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(120, 120, 120),
];

/// How values are labelled on the y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Units {
    /// Voltage in V, current in A.
    #[default]
    Si,
    /// Pressure in mmHg, flow in ml/s (the arterial netlist's 1 V = 1 mmHg, 1 A = 1 ml/s).
    Arterial,
    /// Pressure and flow in the units of an imported model (svZeroD's configuration).
    Model,
}

/// Appearance of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// Figure title; `None` uses the waveforms' (deck) title.
    pub title: Option<String>,
    /// Show only the last this-many seconds of the run.
    pub last_seconds: Option<f64>,
    pub units: Units,
    /// Size of the whole image in pixels (for panels too: size it for the grid).
    pub width: u32,
    pub height: u32,
    /// Panel grid columns for [`plot_panels`].
    pub columns: usize,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            title: None,
            last_seconds: None,
            units: Units::Si,
            width: 1200,
            height: 800,
            columns: 2,
        }
    }
}

/// One sub-plot of [`plot_panels`]: a title and the vectors (indices into `waves.vars`).
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    pub title: String,
    pub waves: &'a Waveforms,
    pub vectors: Vec<usize>,
}

/// The vectors plotted when none are asked for: the first [`DEFAULT_VECTORS`] voltages.
pub fn default_vectors(waves: &Waveforms) -> Vec<usize> {
    waves
        .vars
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, v)| v.kind == VarKind::Voltage)
        .map(|(i, _)| i)
        .take(DEFAULT_VECTORS)
        .collect()
}

/// Plot `vectors` (indices into `waves.vars`, not the time scale) against time to a PNG.
pub fn plot_png(
    waves: &Waveforms,
    vectors: &[usize],
    path: &Path,
    opts: &PlotOptions,
) -> Result<(), Error> {
    let title = opts.title.clone().unwrap_or_else(|| waves.title.clone());
    let panel = Panel {
        title,
        waves,
        vectors: vectors.to_vec(),
    };
    let series = collect_series(&panel, opts)?;
    register_dejavu(path)?;
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    draw_chart(&root, &panel.title, &series, opts, 26).map_err(|e| draw_error(path, e))?;
    root.present().map_err(|e| draw_error(path, e))
}

/// A grid of charts, `opts.columns` wide, each with its own title and series, under one
/// figure title (`opts.title`, or the first panel's deck title).
pub fn plot_panels(panels: &[Panel<'_>], path: &Path, opts: &PlotOptions) -> Result<(), Error> {
    if panels.is_empty() {
        return Err(Error::Usage("plot: no panels to draw".into()));
    }
    let all: Vec<Vec<Series>> = panels
        .iter()
        .map(|p| collect_series(p, opts))
        .collect::<Result<_, _>>()?;
    register_dejavu(path)?;
    let columns = opts.columns.clamp(1, panels.len());
    let rows = panels.len().div_ceil(columns);
    let title = opts.title.clone().unwrap_or_else(|| {
        panels
            .first()
            .map(|p| p.waves.title.clone())
            .unwrap_or_default()
    });
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let body = root
        .titled(&title, ("sans-serif", 28))
        .map_err(|e| draw_error(path, e))?;
    for ((area, panel), series) in body
        .split_evenly((rows, columns))
        .iter()
        .zip(panels)
        .zip(&all)
    {
        draw_chart(area, &panel.title, series, opts, 18).map_err(|e| draw_error(path, e))?;
    }
    root.present().map_err(|e| draw_error(path, e))
}

/// One named line, already cut to the time window, with its kind.
struct Series {
    name: String,
    kind: VarKind,
    points: Vec<(f64, f64)>,
}

fn collect_series(panel: &Panel<'_>, opts: &PlotOptions) -> Result<Vec<Series>, Error> {
    let waves = panel.waves;
    if panel.vectors.is_empty() {
        return Err(Error::Usage(format!(
            "plot '{}': no vectors to plot",
            panel.title
        )));
    }
    if panel.vectors.len() > MAX_SERIES {
        return Err(Error::Usage(format!(
            "plot '{}': {} vectors asked for, at most {MAX_SERIES} fit one chart",
            panel.title,
            panel.vectors.len()
        )));
    }
    let time = waves
        .data
        .first()
        .filter(|t| !t.is_empty())
        .ok_or_else(|| {
            Error::Usage(format!(
                "plot '{}': the results hold no points",
                panel.title
            ))
        })?;
    let t_end = time.last().copied().unwrap_or(0.0);
    let t_from = opts
        .last_seconds
        .map_or(f64::NEG_INFINITY, |span| t_end - span.abs());
    panel
        .vectors
        .iter()
        .map(|&index| {
            let (Some(var), Some(values)) = (waves.vars.get(index), waves.data.get(index)) else {
                return Err(Error::Usage(format!(
                    "plot '{}': no vector number {index} (the results have {})",
                    panel.title,
                    waves.vars.len()
                )));
            };
            let points: Vec<(f64, f64)> = time
                .iter()
                .zip(values)
                .filter(|(t, v)| **t >= t_from && t.is_finite() && v.is_finite())
                .map(|(&t, &v)| (t, v))
                .collect();
            let columns = opts.width.max(1) as usize;
            let points = if points.len() > 4 * columns {
                decimate(&points, columns)
            } else {
                points
            };
            Ok(Series {
                name: var.name.clone(),
                kind: var.kind,
                points,
            })
        })
        .collect()
}

/// Keep, of each of `buckets` equal runs of points, its minimum and maximum (in time order),
/// plus the very first and last points.
pub fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let size = points.len().div_ceil(buckets.max(1)).max(1);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.extend(points.first().copied());
    for chunk in points.chunks(size) {
        let lowest = chunk.iter().min_by(|a, b| a.1.total_cmp(&b.1));
        let highest = chunk.iter().max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(&lo), Some(&hi)) = (lowest, highest) {
            if lo.0 <= hi.0 {
                out.extend([lo, hi]);
            } else {
                out.extend([hi, lo]);
            }
        }
    }
    out.extend(points.last().copied());
    out
}

fn y_label(series: &[Series], units: Units) -> &'static str {
    let voltages = series.iter().any(|s| s.kind != VarKind::Current);
    let currents = series.iter().any(|s| s.kind == VarKind::Current);
    match (units, voltages, currents) {
        (Units::Si, true, false) => "voltage (V)",
        (Units::Si, false, true) => "current (A)",
        (Units::Si, _, _) => "value (V, A)",
        (Units::Arterial, true, false) => "pressure (mmHg)",
        (Units::Arterial, false, true) => "flow (ml/s)",
        (Units::Arterial, _, _) => "value (mmHg, ml/s)",
        (Units::Model, true, false) => "pressure (model units)",
        (Units::Model, false, true) => "flow (model units)",
        (Units::Model, _, _) => "value (model units)",
    }
}

/// Range of all points, widened by 5 % (or to a unit band when flat).
fn bounds(series: &[Series]) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for &(t, v) in series.iter().flat_map(|s| &s.points) {
        x = (x.0.min(t), x.1.max(t));
        y = (y.0.min(v), y.1.max(v));
    }
    (widen(x, 0.0), widen(y, 0.05))
}

fn widen((lo, hi): (f64, f64), margin: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) {
        let pad = (lo.abs() * 0.05).max(1e-12);
        return (lo - pad, hi + pad);
    }
    (lo - margin * span, hi + margin * span)
}

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    series: &[Series],
    opts: &PlotOptions,
    title_size: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ((x0, x1), (y0, y1)) = bounds(series);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", title_size))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_labels(6)
        .y_labels(8)
        .x_desc("time (s)")
        .y_desc(y_label(series, opts.units))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    let lines: Vec<(&str, &[(f64, f64)])> = series
        .iter()
        .map(|s| (s.name.as_str(), s.points.as_slice()))
        .collect();
    draw_lines(&mut chart, &lines)
}

/// Draw named lines in the palette's colours and their legend box in the upper right.
pub(crate) fn draw_lines<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    lines: &[(&str, &[(f64, f64)])],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for ((name, points), colour) in lines.iter().zip(COLOURS.iter().cycle()) {
        let colour = *colour;
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}

/// Register the bundled DejaVu Sans as plotters' `sans-serif` (once per process).
pub(crate) fn register_dejavu(path: &Path) -> Result<(), Error> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::io(
            path.display().to_string(),
            std::io::Error::other("the bundled DejaVu font could not be loaded"),
        ))
    }
}

pub(crate) fn draw_error<E: std::error::Error + Send + Sync>(
    path: &Path,
    e: DrawingAreaErrorKind<E>,
) -> Error {
    Error::io(
        path.display().to_string(),
        std::io::Error::other(e.to_string()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_in_time_order() {
        let mut points: Vec<(f64, f64)> = (0..10_000).map(|k| (k as f64, 0.0)).collect();
        points[4321].1 = 7.0;
        points[8765].1 = -3.0;
        let thin = decimate(&points, 100);
        assert!(thin.len() <= 202);
        assert!(thin.contains(&(4321.0, 7.0)) && thin.contains(&(8765.0, -3.0)));
        assert!(thin.windows(2).all(|w| w[0].0 <= w[1].0));
        assert_eq!(thin.first(), Some(&(0.0, 0.0)));
        assert_eq!(thin.last(), Some(&(9999.0, 0.0)));
    }
}
