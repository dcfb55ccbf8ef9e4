//! PNG charts of a sweep, as the paper's Figs 15–19 and what a clinician reads: per vessel,
//! a top panel of systolic (solid) and mean (dashed) pressure upstream and downstream of the
//! stenosis against percent obstruction, the healthy (0 %) values as thin horizontal lines,
//! and a bottom panel of `pd_pa` with the 0.80 threshold. A point that is not converged
//! (see `report::CONVERGENCE_LIMIT_MMHG`) is marked with a red cross on both panels. One
//! chart per vessel (`sbp_<key>.png`) and all of them on one image (`sbp_overview.png`).

use super::report::{Row, SweepResult, CONVERGENCE_LIMIT_MMHG, PD_PA_THRESHOLD};
use crate::error::Error;
use crate::output::plot::{draw_error, register_dejavu};
use plotters::chart::SeriesAnno;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const UPSTREAM: RGBColor = RGBColor(213, 94, 0);
const DOWNSTREAM: RGBColor = RGBColor(0, 114, 178);
const RATIO: RGBColor = RGBColor(0, 158, 115);
const FLAG: RGBColor = RGBColor(204, 0, 0);

/// One pressure curve: label, colour, dashed, (percent, mmHg) points.
struct Pressure {
    label: String,
    colour: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

/// One vessel's curves.
struct Curves {
    title: String,
    pressures: Vec<Pressure>,
    pd_pa: Vec<(f64, f64)>,
    /// Percent of each point that is not converged.
    flagged: Vec<f64>,
}

fn curves(result: &SweepResult) -> Vec<Curves> {
    result
        .settings
        .vessels
        .iter()
        .map(|v| {
            let rows = result.curve(&v.key);
            let line = |f: fn(&Row) -> f64| rows.iter().map(|r| (r.percent, f(r))).collect();
            let probe = |f: fn(&Row) -> &str| rows.first().map_or("", |r| f(r)).to_string();
            let (up, down) = (probe(|r| &r.upstream.probe), probe(|r| &r.downstream.probe));
            Curves {
                title: format!("{} segment {}", v.key, v.segment),
                pressures: vec![
                    Pressure {
                        label: format!("SBP upstream {up}"),
                        colour: UPSTREAM,
                        dashed: false,
                        points: line(|r| r.upstream.sbp_mmhg),
                    },
                    Pressure {
                        label: format!("SBP downstream {down}"),
                        colour: DOWNSTREAM,
                        dashed: false,
                        points: line(|r| r.downstream.sbp_mmhg),
                    },
                    Pressure {
                        label: "MAP upstream".into(),
                        colour: UPSTREAM,
                        dashed: true,
                        points: line(|r| r.upstream.map_mmhg),
                    },
                    Pressure {
                        label: "MAP downstream".into(),
                        colour: DOWNSTREAM,
                        dashed: true,
                        points: line(|r| r.downstream.map_mmhg),
                    },
                ],
                pd_pa: line(|r| r.pd_pa),
                flagged: rows
                    .iter()
                    .filter(|r| !r.converged)
                    .map(|r| r.percent)
                    .collect(),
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
    let model = format!(
        "{} heart, {} stenosis",
        result.settings.heart, result.settings.stenosis_model
    );
    let mut written = Vec::new();
    for (c, v) in all.iter().zip(&result.settings.vessels) {
        let path = dir.join(format!("sbp_{}.png", v.key));
        register_dejavu(&path)?;
        {
            let root = BitMapBackend::new(&path, (900, 800)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| draw_error(&path, e))?;
            let title = format!("{} ({model}, {grading})", c.title);
            draw(&root, &title, c, 22, grading).map_err(|e| draw_error(&path, e))?;
            root.present().map_err(|e| draw_error(&path, e))?;
        }
        written.push(path);
    }
    let path = dir.join("sbp_overview.png");
    overview_chart(&path, &all, grading, &model)?;
    written.push(path);
    Ok(written)
}

fn overview_chart(path: &Path, all: &[Curves], grading: &str, model: &str) -> Result<(), Error> {
    register_dejavu(path)?;
    let columns = all.len().clamp(1, 3);
    let rows = all.len().div_ceil(columns).max(1);
    let size = (600 * columns as u32, 560 * rows as u32 + 40);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let body = root
        .titled(
            &format!("Pressures and pd/pa against percent stenosis ({model})"),
            ("sans-serif", 26),
        )
        .map_err(|e| draw_error(path, e))?;
    for (area, c) in body.split_evenly((rows, columns)).iter().zip(all) {
        draw(area, &c.title, c, 18, grading).map_err(|e| draw_error(path, e))?;
    }
    root.present().map_err(|e| draw_error(path, e))
}

fn range(values: impl Iterator<Item = f64>, min_pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(min_pad);
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    c: &Curves,
    title_size: u32,
    grading: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let x_max = c.pd_pa.iter().map(|p| p.0).fold(10.0, f64::max) + 5.0;
    let area = area.titled(title, ("sans-serif", title_size))?;
    let (top, bottom) = area.split_vertically(area.relative_to_height(0.62));
    let (lo, hi) = range(
        c.pressures
            .iter()
            .flat_map(|p| p.points.iter().map(|q| q.1)),
        1.0,
    );
    let mut chart = ChartBuilder::on(&top)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(-2.0..x_max, lo..hi)?;
    chart
        .configure_mesh()
        .y_desc("pressure (mmHg)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    for Pressure {
        label,
        colour,
        dashed,
        points,
    } in &c.pressures
    {
        let colour = *colour;
        if let Some(&(_, healthy)) = points.iter().find(|(p, _)| *p == 0.0) {
            chart.draw_series(LineSeries::new(
                [(-2.0, healthy), (x_max, healthy)],
                colour.mix(0.3).stroke_width(1),
            ))?;
        }
        let style = colour.stroke_width(2);
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
        };
        if *dashed {
            chart
                .draw_series(DashedLineSeries::new(points.iter().copied(), 6, 4, style))?
                .label(label.as_str())
                .legend(legend);
        } else {
            chart
                .draw_series(LineSeries::new(points.iter().copied(), style))?
                .label(label.as_str())
                .legend(legend);
        }
        chart.draw_series(
            points
                .iter()
                .map(|&(p, v)| Circle::new((p, v), 3, colour.filled())),
        )?;
        flag_points(&mut chart, points, &c.flagged)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;

    let (lo, hi) = range(
        c.pd_pa.iter().map(|p| p.1).chain([PD_PA_THRESHOLD, 1.0]),
        0.02,
    );
    let mut ratio = ChartBuilder::on(&bottom)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-2.0..x_max, lo..hi)?;
    ratio
        .configure_mesh()
        .x_desc(format!("stenosis (% of {grading})"))
        .y_desc("pd/pa (MAP down/up)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    ratio
        .draw_series(DashedLineSeries::new(
            [(-2.0, PD_PA_THRESHOLD), (x_max, PD_PA_THRESHOLD)],
            8,
            4,
            BLACK.mix(0.6).stroke_width(1),
        ))?
        .label(format!("{PD_PA_THRESHOLD:.2} clinical threshold"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
    ratio
        .draw_series(LineSeries::new(
            c.pd_pa.iter().copied(),
            RATIO.stroke_width(2),
        ))?
        .label("pd/pa")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RATIO.stroke_width(2)));
    ratio.draw_series(
        c.pd_pa
            .iter()
            .map(|&(p, v)| Circle::new((p, v), 3, RATIO.filled())),
    )?;
    if !c.flagged.is_empty() {
        flag_points(&mut ratio, &c.pd_pa, &c.flagged)?
            .label(format!(
                "not converged (change > {CONVERGENCE_LIMIT_MMHG} mmHg)"
            ))
            .legend(|(x, y)| Cross::new((x + 10, y), 5, FLAG.stroke_width(2)));
    }
    ratio
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A red cross on each point of `points` whose percent is in `flagged`.
fn flag_points<'a, 'b, DB: DrawingBackend + 'a>(
    chart: &'b mut Chart<'a, DB>,
    points: &[(f64, f64)],
    flagged: &[f64],
) -> Result<&'b mut SeriesAnno<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    chart.draw_series(
        points
            .iter()
            .filter(|(p, _)| flagged.contains(p))
            .map(|&(p, v)| Cross::new((p, v), 6, FLAG.stroke_width(2))),
    )
}
