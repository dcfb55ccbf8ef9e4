//! Bode plots of a complex (`.ac`) plot: magnitude over phase against a logarithmic
//! frequency axis, one PNG.
//!
//! For each vector `x(f) = re + j·im`: the magnitude is `20·log10|x|` in dB ([`Magnitude::Db`],
//! the default) or `|x|` in the vector's unit ([`Magnitude::Linear`]); the phase is
//! `atan2(im, re)` in degrees, in (−180°, 180°], the same value the CSV writer gives. Points
//! at frequencies ≤ 0 (no place on a log axis) or with a non-finite value are left out.
//! Vertical grey lines can mark chosen frequencies (e.g. the harmonics of the heart rate).

use super::plot::{draw_error, draw_lines, register_dejavu, Units, MAX_SERIES};
use super::{VarKind, Waveforms};
use crate::error::Error;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// How the magnitude panel shows `|x|`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Magnitude {
    /// `20·log10|x|`, dB.
    #[default]
    Db,
    /// `|x|` in the vector's unit.
    Linear,
}

/// Appearance of a Bode plot.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeOptions {
    /// Figure title; `None` uses the waveforms' (deck) title.
    pub title: Option<String>,
    pub magnitude: Magnitude,
    pub units: Units,
    /// y label of the magnitude panel in place of the one `units` and `magnitude` give.
    pub magnitude_label: Option<String>,
    /// Frequencies (Hz) marked with vertical lines, and the legend entry of the marks.
    pub markers: Vec<f64>,
    pub markers_label: String,
    /// Size of the whole image in pixels.
    pub width: u32,
    pub height: u32,
}

impl Default for BodeOptions {
    fn default() -> Self {
        BodeOptions {
            title: None,
            magnitude: Magnitude::Db,
            units: Units::Si,
            magnitude_label: None,
            markers: Vec::new(),
            markers_label: String::new(),
            width: 1200,
            height: 900,
        }
    }
}

/// One vector's magnitude and phase points, `(f, value)`.
struct Bode {
    name: String,
    magnitude: Vec<(f64, f64)>,
    phase: Vec<(f64, f64)>,
}

/// Magnitude (as `opts` asks) and phase in degrees of `re + j·im`.
pub fn magnitude_phase(re: f64, im: f64, magnitude: Magnitude) -> (f64, f64) {
    let modulus = re.hypot(im);
    let shown = match magnitude {
        Magnitude::Db => 20.0 * modulus.log10(),
        Magnitude::Linear => modulus,
    };
    (shown, im.atan2(re).to_degrees())
}

/// Draw the Bode plot of `vectors` (indices into `waves.vars`, not the frequency scale) of
/// the complex plot `waves` to a PNG at `path`.
pub fn bode_png(
    waves: &Waveforms,
    vectors: &[usize],
    path: &Path,
    opts: &BodeOptions,
) -> Result<(), Error> {
    let series = collect(waves, vectors, opts)?;
    register_dejavu(path)?;
    let title = opts.title.clone().unwrap_or_else(|| waves.title.clone());
    let root = BitMapBackend::new(path, (opts.width, opts.height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let body = root
        .titled(&title, ("sans-serif", 26))
        .map_err(|e| draw_error(path, e))?;
    let panels = body.split_evenly((2, 1));
    let label = opts
        .magnitude_label
        .clone()
        .unwrap_or_else(|| magnitude_label(waves, vectors, opts));
    let (Some(top), Some(bottom)) = (panels.first(), panels.get(1)) else {
        return Err(Error::Usage("plot: the image is too small".into()));
    };
    let magnitude: Vec<(&str, &[(f64, f64)])> = series
        .iter()
        .map(|s| (s.name.as_str(), s.magnitude.as_slice()))
        .collect();
    let phase: Vec<(&str, &[(f64, f64)])> = series
        .iter()
        .map(|s| (s.name.as_str(), s.phase.as_slice()))
        .collect();
    draw_panel(top, &magnitude, &label, opts).map_err(|e| draw_error(path, e))?;
    draw_panel(bottom, &phase, "phase (degrees)", opts).map_err(|e| draw_error(path, e))?;
    root.present().map_err(|e| draw_error(path, e))
}

fn collect(waves: &Waveforms, vectors: &[usize], opts: &BodeOptions) -> Result<Vec<Bode>, Error> {
    if !waves.is_complex() || waves.vars.first().map(|v| v.kind) != Some(VarKind::Frequency) {
        return Err(Error::Usage(format!(
            "Bode plot of '{}': not a small-signal (.ac) plot with complex values",
            waves.plotname
        )));
    }
    if vectors.is_empty() || vectors.len() > MAX_SERIES {
        return Err(Error::Usage(format!(
            "Bode plot: {} vectors asked for; between 1 and {MAX_SERIES} fit one chart",
            vectors.len()
        )));
    }
    let frequency = waves.data.first().map_or(&[][..], Vec::as_slice);
    let series: Vec<Bode> = vectors
        .iter()
        .map(|&index| {
            let (Some(var), Some(re), Some(im)) = (
                waves.vars.get(index).filter(|_| index > 0),
                waves.data.get(index),
                waves.imag.get(index),
            ) else {
                return Err(Error::Usage(format!(
                    "Bode plot: no vector number {index} (the plot has {})",
                    waves.vars.len()
                )));
            };
            let mut bode = Bode {
                name: var.name.clone(),
                magnitude: Vec::with_capacity(re.len()),
                phase: Vec::with_capacity(re.len()),
            };
            for ((&f, &re), &im) in frequency.iter().zip(re).zip(im) {
                let (m, p) = magnitude_phase(re, im, opts.magnitude);
                if f > 0.0 && f.is_finite() && m.is_finite() && p.is_finite() {
                    bode.magnitude.push((f, m));
                    bode.phase.push((f, p));
                }
            }
            Ok(bode)
        })
        .collect::<Result<_, _>>()?;
    if series.iter().all(|s| s.magnitude.is_empty()) {
        return Err(Error::Usage(format!(
            "Bode plot of '{}': no point at a positive frequency with a finite value",
            waves.plotname
        )));
    }
    Ok(series)
}

fn magnitude_label(waves: &Waveforms, vectors: &[usize], opts: &BodeOptions) -> String {
    let currents = vectors
        .iter()
        .filter_map(|&i| waves.vars.get(i))
        .all(|v| v.kind == VarKind::Current);
    let unit = match (opts.units, currents) {
        (Units::Si, false) => "V",
        (Units::Si, true) => "A",
        (Units::Arterial, false) => "mmHg",
        (Units::Arterial, true) => "ml/s",
        (Units::Model, _) => "model units",
    };
    match opts.magnitude {
        Magnitude::Db => format!("magnitude (dB re 1 {unit})"),
        Magnitude::Linear => format!("magnitude ({unit})"),
    }
}

/// The range of all points' values, widened by 5 % (or to a band when flat).
fn value_range(series: &[(&str, &[(f64, f64)])]) -> (f64, f64) {
    let (lo, hi) = series
        .iter()
        .flat_map(|(_, points)| points.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, v)| {
            (lo.min(v), hi.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let pad = if hi - lo > 1e-12 * lo.abs().max(hi.abs()) {
        0.05 * (hi - lo)
    } else {
        (0.05 * lo.abs()).max(1e-12)
    };
    (lo - pad, hi + pad)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[(&str, &[(f64, f64)])],
    y_label: &str,
    opts: &BodeOptions,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let points = || series.iter().flat_map(|(_, p)| p.iter());
    let f0 = points().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let f1 = points().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let (f0, f1) = if f1 > f0 {
        (f0, f1)
    } else {
        (f0 / 2.0, f0 * 2.0)
    };
    let (y0, y1) = value_range(series);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d((f0..f1).log_scale(), y0..y1)?;
    chart
        .configure_mesh()
        .y_labels(8)
        .x_desc("frequency (Hz)")
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    let marks: Vec<f64> = opts
        .markers
        .iter()
        .copied()
        .filter(|f| (f0..=f1).contains(f))
        .collect();
    let grey = RGBColor(150, 150, 150);
    for (k, &f) in marks.iter().enumerate() {
        let drawn = chart.draw_series(DashedLineSeries::new(
            [(f, y0), (f, y1)],
            6,
            4,
            grey.stroke_width(1),
        ))?;
        if k == 0 && !opts.markers_label.is_empty() {
            drawn
                .label(opts.markers_label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(1))
                });
        }
    }
    draw_lines(&mut chart, series)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn magnitude_and_phase_of_known_phasors() {
        let (db, phase) = magnitude_phase(0.0, -0.1, Magnitude::Db);
        assert!((db + 20.0).abs() < 1e-12 && (phase + 90.0).abs() < 1e-12);
        let (m, phase) = magnitude_phase(-3.0, 4.0, Magnitude::Linear);
        let expected = 180.0 - (4.0f64 / 3.0).atan().to_degrees();
        assert!((m - 5.0).abs() < 1e-12 && (phase - expected).abs() < 1e-12);
        assert_eq!(magnitude_phase(-1.0, 0.0, Magnitude::Linear).1, 180.0);
    }

    #[test]
    fn a_real_plot_is_refused() {
        let waves = Waveforms {
            title: "t".into(),
            plotname: "Transient Analysis".into(),
            vars: vec![
                super::super::Variable {
                    name: "time".into(),
                    kind: VarKind::Time,
                },
                super::super::Variable {
                    name: "v(a)".into(),
                    kind: VarKind::Voltage,
                },
            ],
            data: vec![vec![0.0, 1.0], vec![1.0, 2.0]],
            imag: Vec::new(),
        };
        let err = bode_png(&waves, &[1], Path::new("x.png"), &BodeOptions::default());
        assert!(err.is_err_and(|e| e.to_string().contains("not a small-signal")));
    }
}
