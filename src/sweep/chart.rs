//! PNG charts of a sweep, as the paper's Figs 15–19: systolic pressure upstream and
//! downstream of the stenosis against percent obstruction, the healthy (0 %) values drawn as
//! thin horizontal lines. One chart per vessel (`sbp_<key>.png`) and all of them on one
//! image (`sbp_overview.png`).

use super::report::SweepResult;
use crate::error::Error;
use crate::output::plot::{draw_error, register_dejavu};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const UPSTREAM: RGBColor = RGBColor(213, 94, 0);
const DOWNSTREAM: RGBColor = RGBColor(0, 114, 178);

/// One vessel's two SBP curves.
struct Curves {
    title: String,
    upstream: Vec<(f64, f64)>,
    downstream: Vec<(f64, f64)>,
    up_label: String,
    down_label: String,
}

fn curves(result: &SweepResult) -> Vec<Curves> {
    result
        .settings
        .vessels
        .iter()
        .map(|v| {
            let curve = |location: &str| {
                let rows = result.curve(&v.key, location);
                let label = rows.first().map(|r| r.probe.clone()).unwrap_or_default();
                (
                    rows.iter().map(|r| (r.percent, r.sbp_mmhg)).collect(),
                    label,
                )
            };
            let (upstream, up) = curve("upstream");
            let (downstream, down) = curve("downstream");
            Curves {
                title: format!("{} segment {}", v.key, v.segment),
                upstream,
                downstream,
                up_label: format!("upstream {up}"),
                down_label: format!("downstream {down}"),
            }
        })
        .collect()
}

/// Write one chart per vessel and the overview into `dir`; returns the files written.
pub fn write_charts(
    result: &SweepResult,
    dir: &Path,
    grading: &str,
) -> Result<Vec<PathBuf>, Error> {
    let all = curves(result);
    let mut written = Vec::new();
    for (c, v) in all.iter().zip(&result.settings.vessels) {
        let path = dir.join(format!("sbp_{}.png", v.key));
        vessel_chart(&path, c, grading)?;
        written.push(path);
    }
    let path = dir.join("sbp_overview.png");
    overview_chart(&path, &all, grading)?;
    written.push(path);
    Ok(written)
}

fn vessel_chart(path: &Path, c: &Curves, grading: &str) -> Result<(), Error> {
    register_dejavu(path)?;
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let title = format!("Systolic pressure vs stenosis ({grading}): {}", c.title);
    draw(&root, &title, c, 22, grading).map_err(|e| draw_error(path, e))?;
    root.present().map_err(|e| draw_error(path, e))
}

fn overview_chart(path: &Path, all: &[Curves], grading: &str) -> Result<(), Error> {
    register_dejavu(path)?;
    let columns = all.len().clamp(1, 3);
    let rows = all.len().div_ceil(columns).max(1);
    let size = (600 * columns as u32, 420 * rows as u32 + 40);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let body = root
        .titled(
            "Systolic pressure against percent stenosis",
            ("sans-serif", 26),
        )
        .map_err(|e| draw_error(path, e))?;
    for (area, c) in body.split_evenly((rows, columns)).iter().zip(all) {
        draw(area, &c.title, c, 18, grading).map_err(|e| draw_error(path, e))?;
    }
    root.present().map_err(|e| draw_error(path, e))
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    c: &Curves,
    title_size: u32,
    grading: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let all = c.upstream.iter().chain(&c.downstream);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut x_max: f64 = 10.0;
    for &(p, v) in all {
        lo = lo.min(v);
        hi = hi.max(v);
        x_max = x_max.max(p);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", title_size))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-2.0..x_max + 5.0, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc(format!("stenosis (% of {grading})"))
        .y_desc("systolic pressure (mmHg)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    for (points, colour, label) in [
        (&c.upstream, UPSTREAM, &c.up_label),
        (&c.downstream, DOWNSTREAM, &c.down_label),
    ] {
        if let Some(&(_, healthy)) = points.iter().find(|(p, _)| *p == 0.0) {
            chart.draw_series(LineSeries::new(
                [(-2.0, healthy), (x_max + 5.0, healthy)],
                colour.mix(0.35).stroke_width(1),
            ))?;
        }
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))?
            .label(label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart.draw_series(
            points
                .iter()
                .map(|&(p, v)| Circle::new((p, v), 4, colour.filled())),
        )?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}
