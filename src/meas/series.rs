//! The measurements over one sampled waveform `y(x)` (`x` the plot's scale: time,
//! frequency, the swept value), as ngspice 39's `com_measure2.c` computes them, so that the
//! same samples give the same numbers:
//!
//! - **crossing** ([`when`]): walks the samples inside the window and counts the crossings
//!   of a level (or of a second vector); the first sample fixes the side, a sample at or
//!   beyond the level on the other side is a crossing, located by linear interpolation
//!   between the two samples. `RISE=n`/`FALL=n`/`CROSS=n` return the n-th, `LAST` the last,
//!   none the first. In a transient, samples before `TD` are skipped; in a `.dc` sweep the
//!   window is `[FROM, TO]` and the count restarts where a nested sweep returns to its
//!   start; elsewhere samples before `FROM` are skipped and the walk stops past `TO`
//!   (`TO = 0`: no end);
//! - **value at** ([`at`]): linear interpolation in the first segment that contains the
//!   point (in a `.dc` sweep, a falling segment too);
//! - **MIN, MAX** (and where they are), **AVG** ([`extremum`], [`average`]): over the
//!   samples inside the window, no interpolation at its edges; AVG is the trapezoidal
//!   integral divided by the span of those samples;
//! - **RMS, INTEG** ([`integral`]): the samples inside the window, the edges interpolated
//!   when they fall between samples, integrated with Simpson's 3/8 rule where three
//!   consecutive steps are equal (to 100 ulps), Simpson's 1/3 rule where two are, the
//!   trapezoidal rule elsewhere; RMS is the square root of the integral of y² over the span;
//! - **DERIV** ([`slope`]; ngspice 39 has none): the slope of the linear interpolant at the
//!   point, that of the segment that [`at`] would interpolate in.

/// Which analysis the samples come from: they differ in how the window applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    Tran,
    Ac,
    Dc,
}

/// A window: `TD=`, `FROM=`, `TO=` as ngspice defaults them (0, and ±1e99 in a `.dc`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    pub td: f64,
    pub from: f64,
    pub to: f64,
}

impl Window {
    /// ngspice's defaults for a domain.
    pub fn default_for(domain: Domain) -> Self {
        match domain {
            Domain::Dc => Window {
                td: 0.0,
                from: -1e99,
                to: 1e99,
            },
            _ => Window {
                td: 0.0,
                from: 0.0,
                to: 0.0,
            },
        }
    }
}

/// Which crossing: ngspice's `m_rise`, `m_fall`, `m_cross`, each −1 when not asked for and
/// [`LAST`] for `=LAST`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Count {
    pub rise: i64,
    pub fall: i64,
    pub cross: i64,
}

/// `RISE=LAST` and the like.
pub const LAST: i64 = -2;
/// Not asked for.
pub const DEFAULT: i64 = -1;

impl Default for Count {
    fn default() -> Self {
        Count {
            rise: DEFAULT,
            fall: DEFAULT,
            cross: DEFAULT,
        }
    }
}

/// The level a crossing is measured against: a constant, or a second waveform.
#[derive(Debug, Clone, Copy)]
pub enum Against<'a> {
    Value(f64),
    Series(&'a [f64]),
}

/// Where `y` crosses the level (see the module doc); `None` when it does not.
pub fn when(
    domain: Domain,
    x: &[f64],
    y: &[f64],
    level: Against<'_>,
    count: Count,
    window: Window,
) -> Option<f64> {
    #[derive(PartialEq, Clone, Copy)]
    enum Side {
        Above,
        Below,
    }
    let level_at = |i: usize| match level {
        Against::Value(v) => v,
        Against::Series(s) => s.get(i).copied().unwrap_or(f64::NAN),
    };
    let (mut rise, mut fall, mut cross) = (0i64, 0i64, 0i64);
    let mut side = Side::Below;
    let mut pending = false;
    let mut measured = None;
    let (mut prev, mut prev_level, mut prev_x) = (0.0, 0.0, 0.0);
    let mut first = 0usize;
    let mut td = window.td;
    for (i, (&xi, &value)) in x.iter().zip(y).enumerate() {
        let lvl = level_at(i);
        if domain == Domain::Dc && i == 0 {
            td = xi;
        }
        match domain {
            Domain::Tran if xi < td => continue,
            Domain::Ac if xi < 0.0 => continue,
            _ => {}
        }
        if domain == Domain::Dc {
            if xi < window.from || xi > window.to {
                continue;
            }
        } else {
            if xi < window.from {
                continue;
            }
            if window.to != 0.0 && xi > window.to {
                break;
            }
        }
        if first > 1 && domain == Domain::Dc && td == xi {
            first = 1;
        }
        let crossing_at = |prev: f64, prev_level: f64, prev_x: f64| match level {
            Against::Value(v) => prev_x + (v - prev) * (xi - prev_x) / (value - prev),
            Against::Series(_) => {
                prev_x + (prev_level - prev) * (xi - prev_x) / (value - prev - lvl + prev_level)
            }
        };
        if first == 1 {
            cross = 0;
            if value < lvl {
                side = Side::Below;
                if prev >= prev_level {
                    fall = 1;
                    cross = 1;
                }
            } else {
                side = Side::Above;
                if prev < prev_level {
                    rise = 1;
                    cross = 1;
                }
            }
        }
        if first > 1 {
            if side == Side::Below && value >= lvl {
                side = Side::Above;
                cross += 1;
                rise += 1;
                if count.fall != LAST {
                    pending = true;
                }
            } else if side == Side::Above && value <= lvl {
                side = Side::Below;
                cross += 1;
                fall += 1;
                if count.rise != LAST {
                    pending = true;
                }
            }
            if cross == count.cross || rise == count.rise || fall == count.fall {
                return Some(crossing_at(prev, prev_level, prev_x));
            }
            if pending {
                let none_asked = count == Count::default();
                let last_asked = count.cross == LAST || count.rise == LAST || count.fall == LAST;
                if none_asked {
                    return Some(crossing_at(prev, prev_level, prev_x));
                } else if last_asked {
                    measured = Some(crossing_at(prev, prev_level, prev_x));
                }
                pending = false;
            }
        }
        first += 1;
        prev = value;
        prev_level = match level {
            Against::Value(v) => v,
            Against::Series(_) => lvl,
        };
        prev_x = xi;
    }
    measured.filter(|v: &f64| !v.is_nan())
}

/// The segment `[i−1, i]` that holds `point` (see the module doc).
fn segment(domain: Domain, x: &[f64], point: f64) -> Option<usize> {
    (1..x.len()).find(|&i| {
        let (a, b) = (x[i - 1], x[i]);
        (a <= point && b >= point) || (domain == Domain::Dc && a >= point && b <= point)
    })
}

/// `y` at `point`, interpolated linearly.
pub fn at(domain: Domain, x: &[f64], y: &[f64], point: f64) -> Option<f64> {
    let i = segment(domain, x, point)?;
    let (pv, v) = (*y.get(i - 1)?, *y.get(i)?);
    let value = pv + (point - x[i - 1]) * (v - pv) / (x[i] - x[i - 1]);
    (!value.is_nan()).then_some(value)
}

/// The slope of the linear interpolant at `point`.
pub fn slope(domain: Domain, x: &[f64], y: &[f64], point: f64) -> Option<f64> {
    let i = segment(domain, x, point)?;
    let value = (*y.get(i)? - *y.get(i - 1)?) / (x[i] - x[i - 1]);
    value.is_finite().then_some(value)
}

/// Whether sample `x` lies inside the window; `Err(())` once past its end (not in `.dc`).
fn inside(domain: Domain, window: &Window, x: f64) -> Result<bool, ()> {
    if domain == Domain::Dc {
        return Ok(x >= window.from && x <= window.to);
    }
    if x < window.from {
        return Ok(false);
    }
    if window.to != 0.0 && x > window.to {
        return Err(());
    }
    Ok(true)
}

/// The samples inside the window, in order.
fn windowed<'a>(
    domain: Domain,
    x: &'a [f64],
    y: &'a [f64],
    window: Window,
) -> impl Iterator<Item = (f64, f64)> + 'a {
    x.iter()
        .zip(y)
        .map(|(&x, &y)| (x, y))
        .map_while(move |(x, y)| inside(domain, &window, x).ok().map(|ok| (ok, x, y)))
        .filter(|(ok, _, _)| *ok)
        .map(|(_, x, y)| (x, y))
}

/// The minimum (`max == false`) or maximum of the samples inside the window and where it
/// is (the last such sample on ties, as ngspice's `<=`/`>=` has it).
pub fn extremum(
    domain: Domain,
    x: &[f64],
    y: &[f64],
    window: Window,
    max: bool,
) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    for (xi, v) in windowed(domain, x, y, window) {
        best = match best {
            None => Some((v, xi)),
            Some((b, _)) if (max && v >= b) || (!max && v <= b) => Some((v, xi)),
            keep => keep,
        };
    }
    best.filter(|(v, _)| !v.is_nan())
}

/// The trapezoidal average of the samples inside the window, with the first sample's
/// position and the one ngspice prints as `to`: where its scan of the samples stopped, the
/// first sample past TO of a tran/ac window, else the last sample (a `.dc` scan reads every
/// one).
pub fn average(domain: Domain, x: &[f64], y: &[f64], window: Window) -> Option<(f64, f64, f64)> {
    let scanned = &x[..x.len().min(y.len())];
    let past_window = |&&xi: &&f64| domain != Domain::Dc && window.to != 0.0 && xi > window.to;
    let stopped_at = *scanned.iter().find(past_window).or(scanned.last())?;
    let mut samples = windowed(domain, x, y, window);
    let (x0, y0) = samples.next()?;
    let (mut sum, mut span, mut prev_x, mut prev_y) = (0.0, 0.0, x0, y0);
    for (xi, v) in samples {
        sum += 0.5 * (v + prev_y) * (xi - prev_x);
        span += xi - prev_x;
        prev_x = xi;
        prev_y = v;
    }
    let value = sum / span;
    (!value.is_nan()).then_some((value, x0, stopped_at))
}

/// ngspice's `AlmostEqualUlps`: equal, or within `max_ulps` representable doubles.
fn almost_equal_ulps(a: f64, b: f64, max_ulps: i64) -> bool {
    if a == b {
        return true;
    }
    let ordered = |v: f64| {
        let bits = v.to_bits() as i64;
        if bits < 0 {
            i64::MIN.wrapping_sub(bits)
        } else {
            bits
        }
    };
    ordered(a).wrapping_sub(ordered(b)).unsigned_abs() <= max_ulps as u64
}

/// The integral of `y` (`squared`: of y²) over the window, its edges interpolated, with
/// where it starts and ends (see the module doc).
pub fn integral(x: &[f64], y: &[f64], window: Window, squared: bool) -> Option<(f64, f64, f64)> {
    let interpolate = |i: usize, point: f64| {
        let slope = (y[i] - y[i - 1]) / (x[i] - x[i - 1]);
        y[i - 1] + slope * (point - x[i - 1])
    };
    let f = |v: f64| if squared { v * v } else { v };
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let mut start = None;
    let mut end = None;
    for i in 0..x.len().min(y.len()) {
        let (mut xi, mut v) = (x[i], y[i]);
        if xi < window.from {
            continue;
        }
        if window.to != 0.0 && xi > window.to {
            if i > 0 && !almost_equal_ulps(xi, window.to, 100) {
                v = interpolate(i, window.to);
                xi = window.to;
            }
            xs.push(xi);
            ys.push(f(v));
            end = Some(xi);
            break;
        }
        if start.is_none() {
            if window.from != 0.0 && i > 0 && !almost_equal_ulps(xi, window.from, 100) {
                v = interpolate(i, window.from);
                xi = window.from;
            }
            start = Some(xi);
        }
        xs.push(xi);
        ys.push(f(v));
    }
    let start = start?;
    let end = end.or_else(|| x.last().copied())?;
    let n = xs.len();
    let width = |i: usize| match i + 1 < n {
        true => xs[i + 1] - xs[i],
        false => 0.0,
    };
    let mut sum = 0.0;
    let mut i = 0;
    while i + 1 < n {
        if almost_equal_ulps(width(i), width(i + 1), 100)
            && almost_equal_ulps(width(i), width(i + 2), 100)
            && i + 3 < n
        {
            sum += 3.0 * width(i) * (ys[i] + 3.0 * (ys[i + 1] + ys[i + 2]) + ys[i + 3]) / 8.0;
            i += 3;
        } else if almost_equal_ulps(width(i), width(i + 1), 100) && i + 2 < n {
            sum += width(i) * (ys[i] + 4.0 * ys[i + 1] + ys[i + 2]) / 3.0;
            i += 2;
        } else {
            sum += width(i) * (ys[i] + ys[i + 1]) / 2.0;
            i += 1;
        }
    }
    let value = match squared {
        true => (sum / (end - start)).sqrt(),
        false => sum,
    };
    (!value.is_nan()).then_some((value, start, end))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        let y = x.iter().map(|t| 2.0 * t).collect();
        (x, y)
    }

    #[test]
    fn crossings_of_a_sine_are_counted_in_order() {
        let x: Vec<f64> = (0..=400).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|t| (2.0 * std::f64::consts::PI * t).sin())
            .collect();
        let w = Window::default_for(Domain::Tran);
        let level = Against::Value(0.5);
        let rise = |n| Count {
            rise: n,
            ..Count::default()
        };
        // sin(2πt) = 0.5 rising at t = 1/12 + k.
        for k in 1..=4 {
            let t = when(Domain::Tran, &x, &y, level, rise(k), w).unwrap();
            assert!((t - (1.0 / 12.0 + (k - 1) as f64)).abs() < 2e-4, "{k}: {t}");
        }
        let last = when(Domain::Tran, &x, &y, level, rise(LAST), w).unwrap();
        assert!((last - (3.0 + 1.0 / 12.0)).abs() < 2e-4);
        assert_eq!(when(Domain::Tran, &x, &y, level, rise(5), w), None);
    }

    #[test]
    fn a_ramp_is_interpolated_exactly() {
        let (x, y) = ramp();
        let d = Domain::Tran;
        assert!((at(d, &x, &y, 0.35).unwrap() - 0.7).abs() < 1e-15);
        assert!((slope(d, &x, &y, 0.35).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(at(d, &x, &y, 1.5), None);
        let w = Window::default_for(d);
        let (avg, from, to) = average(d, &x, &y, w).unwrap();
        assert!((avg - 1.0).abs() < 1e-12 && from == 0.0 && to == 1.0);
        // ngspice's `to`: the sample its scan stopped at, the first past TO (0.6), or the
        // last one when a `.dc` scan reads them all.
        let window = Window { to: 0.55, ..w };
        let (avg, _, to) = average(d, &x, &y, window).unwrap();
        assert!((avg - 0.5).abs() < 1e-12 && to == x[6], "{avg} {to}");
        let dc = Window {
            from: 0.2,
            to: 0.55,
            ..Window::default_for(Domain::Dc)
        };
        let (avg, _, to) = average(Domain::Dc, &x, &y, dc).unwrap();
        assert!((avg - 0.7).abs() < 1e-12 && to == 1.0, "{avg} {to}");
        // ∫0..1 2t dt = 1. For (2t)² the ten equal steps go to three 3/8-rule panels, exact
        // for a quadratic (∫0..0.9 4t² = 0.972), and one trapezoid (0.1·(3.24 + 4)/2).
        assert!((integral(&x, &y, w, false).unwrap().0 - 1.0).abs() < 1e-12);
        let rms = integral(&x, &y, w, true).unwrap().0;
        assert!((rms - (0.972f64 + 0.362).sqrt()).abs() < 1e-12, "{rms}");
        let window = Window {
            from: 0.25,
            to: 0.75,
            ..w
        };
        let (v, start, end) = integral(&x, &y, window, false).unwrap();
        assert!(
            (v - 0.5).abs() < 1e-12 && start == 0.25 && end == 0.75,
            "{v}"
        );
        assert_eq!(extremum(d, &x, &y, w, true), Some((2.0, 1.0)));
        assert_eq!(extremum(d, &x, &y, w, false), Some((0.0, 0.0)));
    }
}
