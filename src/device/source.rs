//! Independent-source waveforms (value in V or A against time in s) and their breakpoints,
//! with ngspice's argument defaults.
//!
//! - `PULSE(V1 V2 TD TR TF PW PER NP)`: with `τ = (t − TD) mod PER` in pulse number
//!   `k = ⌊(t − TD)/PER⌋`: `V1` for `t ≤ TD`, then a linear rise to `V2` over `TR`, `V2` for
//!   `PW`, a linear fall over `TF`, `V1` for the rest of the period; after `NP` pulses (`NP` 0 or
//!   absent: unlimited) it stays `V1`. Defaults: TD 0, TR and TF = TSTEP, PW and PER = TSTOP;
//!   like ngspice, a TR, TF, PW or PER written as 0 also takes its default. Without a `.tran`
//!   (TSTEP/TSTOP not positive) a missing TR/TF is an ideal step and a missing PW/PER infinite.
//! - `SIN(VO VA FREQ TD THETA PHASE)`: `VO + VA·sin(PHASE)` for `t ≤ TD` (as ngspice computes
//!   it), then `VO + VA·exp(−(t − TD)·THETA)·sin(2π·FREQ·(t − TD) + PHASE)`, PHASE in degrees.
//!   FREQ absent or 0 → 1/TSTOP.
//! - `PWL(t1 v1 t2 v2 …) [r=R] [td=TD]`: with `s = t − TD`: `v1` for `s ≤ t1`, linear between
//!   points, `vn` after `tn`. Equal consecutive times make a vertical step (the value at the
//!   step time is the earlier one, as in ngspice). With `r=R` (R one of the `ti`, not `tn`) the
//!   section `[R, tn]` repeats forever with period `P = tn − R`: for `s` in
//!   `(tn + (m−1)·P, tn + m·P]` the value is the base value at `s − m·P`, so **the value at the
//!   end of every period is `vn`**. (ngspice 39.3 gives `v(R)` there, and places breakpoints
//!   only at the unshifted, unrepeated `ti`; we give `vn` and return every corner of every
//!   period, shifted by TD.) `r=-1` means no repeat, as in ngspice.
//!
//! Breakpoints ([`Waveform::next_breakpoint`]): the corners of the waveform, where its slope
//! changes. "Strictly after `t`" means more than [`BREAKPOINT_RELTOL`]·max(|t|, |corner|) after
//! it, so a corner the engine has just reached (up to rounding in `TD + m·P + ti`) is never
//! returned again. Each call costs O(1) for PULSE/SIN and O(log n) for PWL.

/// Two times closer than this, relative to their magnitude, are the same breakpoint.
pub const BREAKPOINT_RELTOL: f64 = 1e-12;
/// Relative tolerance with which `r=` must match one of the PWL time points.
const REPEAT_MATCH_RELTOL: f64 = 1e-12;

#[derive(Debug, Clone, PartialEq)]
pub enum Waveform {
    Dc(f64),
    Pulse(Pulse),
    Sin(Sine),
    Pwl(Pwl),
}

/// `PULSE(...)` with every default resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Pulse {
    v1: f64,
    v2: f64,
    delay: f64,
    rise: f64,
    fall: f64,
    width: f64,
    /// `f64::INFINITY` when there is no `.tran` to take it from.
    period: f64,
    /// Number of pulses; `None` = unlimited.
    count: Option<u64>,
}

/// `SIN(...)` with every default resolved; phase in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Sine {
    offset: f64,
    amplitude: f64,
    frequency: f64,
    delay: f64,
    damping: f64,
    phase: f64,
}

/// `PWL(...)`: non-decreasing times, at least one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Pwl {
    times: Vec<f64>,
    values: Vec<f64>,
    delay: f64,
    /// Index of the first point of the repeated section `[R, tn]`.
    repeat_from: Option<usize>,
}

impl Waveform {
    /// `PULSE(V1 V2 TD TR TF PW PER NP)`; missing trailing args take ngspice defaults from
    /// the `.tran` TSTEP/TSTOP.
    pub fn pulse(args: &[f64], tstep: f64, tstop: f64) -> Result<Waveform, String> {
        check_arguments("PULSE", args, 2, 8)?;
        let arg = |i: usize| args.get(i).copied();
        // ngspice: absent or zero takes the default.
        let or_default = |i: usize, default: f64| match arg(i) {
            Some(x) if x != 0.0 => x,
            _ => default,
        };
        let step_default = if tstep > 0.0 && tstep.is_finite() {
            tstep
        } else {
            0.0
        };
        let stop_default = if tstop > 0.0 && tstop.is_finite() {
            tstop
        } else {
            f64::INFINITY
        };
        let pulse = Pulse {
            v1: args[0],
            v2: args[1],
            delay: arg(2).unwrap_or(0.0),
            rise: or_default(3, step_default),
            fall: or_default(4, step_default),
            width: or_default(5, stop_default),
            period: or_default(6, stop_default),
            count: match arg(7) {
                None => None,
                Some(0.0) => None,
                Some(np) if np > 0.0 && np.fract() == 0.0 => Some(np as u64),
                Some(np) => {
                    return Err(format!(
                        "PULSE: NP = {np} must be a whole number of pulses (0 = unlimited)"
                    ))
                }
            },
        };
        for (name, value) in [
            ("TR", pulse.rise),
            ("TF", pulse.fall),
            ("PW", pulse.width),
            ("PER", pulse.period),
        ] {
            if value < 0.0 {
                return Err(format!("PULSE: {name} = {value} must not be negative"));
            }
        }
        Ok(Waveform::Pulse(pulse))
    }

    /// `SIN(VO VA FREQ TD THETA PHASE)`.
    pub fn sin(args: &[f64], tstep: f64, tstop: f64) -> Result<Waveform, String> {
        let _ = tstep; // SIN has no TSTEP default.
        check_arguments("SIN", args, 2, 6)?;
        let arg = |i: usize| args.get(i).copied();
        let frequency = match arg(2) {
            Some(f) if f != 0.0 => f,
            _ if tstop > 0.0 && tstop.is_finite() => 1.0 / tstop,
            _ => 0.0,
        };
        Ok(Waveform::Sin(Sine {
            offset: args[0],
            amplitude: args[1],
            frequency,
            delay: arg(3).unwrap_or(0.0),
            damping: arg(4).unwrap_or(0.0),
            phase: arg(5).unwrap_or(0.0).to_radians(),
        }))
    }

    /// `PWL(t1 v1 …) [r=repeat] [td=delay]`.
    pub fn pwl(
        points: &[(f64, f64)],
        repeat: Option<f64>,
        delay: Option<f64>,
    ) -> Result<Waveform, String> {
        if points.is_empty() {
            return Err("PWL needs at least one (time, value) point".into());
        }
        for (i, &(t, v)) in points.iter().enumerate() {
            if !t.is_finite() || !v.is_finite() {
                return Err(format!("PWL point {} ({t}, {v}) is not finite", i + 1));
            }
        }
        for (i, pair) in points.windows(2).enumerate() {
            if pair[1].0 < pair[0].0 {
                return Err(format!(
                    "PWL times must not decrease: point {} is at t = {}, after t = {}",
                    i + 2,
                    pair[1].0,
                    pair[0].0
                ));
            }
        }
        let delay = delay.unwrap_or(0.0);
        if !delay.is_finite() || delay < 0.0 {
            return Err(format!("PWL td = {delay} must be a finite time >= 0"));
        }
        let times: Vec<f64> = points.iter().map(|p| p.0).collect();
        let values: Vec<f64> = points.iter().map(|p| p.1).collect();
        let repeat_from = match repeat {
            None => None,
            Some(-1.0) => None,
            Some(r) => Some(repeat_index(&times, r)?),
        };
        Ok(Waveform::Pwl(Pwl {
            times,
            values,
            delay,
            repeat_from,
        }))
    }

    /// Value at time `t` (s).
    pub fn value(&self, t: f64) -> f64 {
        self.value_hinted(t, &mut 0)
    }

    /// [`value`](Self::value), a PWL's segment search starting at `hint`, the segment of
    /// the previous call (updated): a transient asks at times that only grow, so the segment
    /// is nearly always the same or the next one, and the binary search (a chain of
    /// dependent loads, a tenth of the arterial deck's right-hand-side assembly) is skipped.
    /// The segment found, and so the value, is the same for any hint.
    pub fn value_hinted(&self, t: f64, hint: &mut usize) -> f64 {
        match self {
            Waveform::Dc(v) => *v,
            Waveform::Pulse(p) => p.value(t),
            Waveform::Sin(s) => s.value(t),
            Waveform::Pwl(p) => p.value(t, hint),
        }
    }

    /// The value the transient operating point uses: the value at t = 0.
    pub fn dc_value(&self) -> f64 {
        self.value(0.0)
    }

    /// Whether the value is continuous in time — corners, but no steps —, which lets a
    /// corner pass without an integration restart (see [`crate::analysis::breakpoints`]).
    pub fn is_continuous(&self) -> bool {
        match self {
            Waveform::Dc(_) | Waveform::Sin(_) => true,
            Waveform::Pulse(p) => p.is_continuous(),
            Waveform::Pwl(p) => p.is_continuous(),
        }
    }

    /// The period of a waveform that repeats without end faster than `resolution` (the
    /// breakpoint resolution): its corners cannot be stepped on, only sampled.
    pub fn repeats_faster_than(&self, resolution: f64) -> Option<f64> {
        self.repeat_period().filter(|&period| period < resolution)
    }

    /// The period of a waveform that repeats without end (PULSE with PER and no NP, PWL with
    /// `r=`); `None` for anything else.
    fn repeat_period(&self) -> Option<f64> {
        match self {
            Waveform::Pulse(p) => {
                (p.count.is_none() && p.period.is_finite() && p.period > 0.0).then_some(p.period)
            }
            Waveform::Pwl(p) => p.repeat().map(|(_, period)| period),
            Waveform::Dc(_) | Waveform::Sin(_) => None,
        }
    }

    /// From when on the waveform repeats, and with which period (see [`Repetition`]).
    pub fn repetition(&self) -> Repetition {
        let constant = |from: f64| Repetition::Periodic { period: None, from };
        match self {
            Waveform::Dc(_) => constant(0.0),
            Waveform::Pulse(p) if p.v1 == p.v2 => constant(0.0),
            Waveform::Pulse(p) => match (p.count, p.period.is_finite() && p.period > 0.0) {
                (None, true) => Repetition::Periodic {
                    period: Some(p.period),
                    from: p.delay,
                },
                (Some(n), true) => constant(p.delay + n as f64 * p.period),
                (_, false) => constant(p.delay + p.rise + p.width + p.fall),
            },
            Waveform::Sin(s) if s.amplitude == 0.0 => constant(0.0),
            Waveform::Sin(s) if s.damping != 0.0 => Repetition::Aperiodic,
            Waveform::Sin(s) if s.frequency == 0.0 => constant(s.delay),
            Waveform::Sin(s) => Repetition::Periodic {
                period: Some(1.0 / s.frequency.abs()),
                from: s.delay,
            },
            Waveform::Pwl(p) => match p.repeat() {
                Some((from, period)) => Repetition::Periodic {
                    period: Some(period),
                    from: p.delay + p.times[from],
                },
                None => constant(p.delay + p.times.last().copied().unwrap_or(0.0)),
            },
        }
    }

    /// First breakpoint (waveform corner) strictly after `t`, if any (see the module doc for
    /// "strictly").
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        match self {
            Waveform::Dc(_) => None,
            Waveform::Pulse(p) => p.next_breakpoint(t),
            Waveform::Sin(s) => is_after(s.delay, t).then_some(s.delay),
            Waveform::Pwl(p) => p.next_breakpoint(t),
        }
    }
}

/// How a waveform repeats in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Repetition {
    /// From `from` on, the value repeats with `period` (`None`: it is constant from there).
    Periodic { period: Option<f64>, from: f64 },
    /// It never repeats (a damped sine).
    Aperiodic,
}

/// Whether `corner` lies strictly after `t`, beyond rounding (see [`BREAKPOINT_RELTOL`]).
fn is_after(corner: f64, t: f64) -> bool {
    corner - t > BREAKPOINT_RELTOL * corner.abs().max(t.abs())
}

fn check_arguments(kind: &str, args: &[f64], min: usize, max: usize) -> Result<(), String> {
    if args.len() < min || args.len() > max {
        return Err(format!(
            "{kind} takes {min} to {max} arguments, got {}",
            args.len()
        ));
    }
    if let Some(x) = args.iter().find(|x| !x.is_finite()) {
        return Err(format!("{kind} argument {x} is not a finite number"));
    }
    Ok(())
}

/// Index of the PWL point `r=` names; the error says why when it names none usable.
fn repeat_index(times: &[f64], r: f64) -> Result<usize, String> {
    let (first, last) = match (times.first(), times.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => return Err("PWL needs at least one (time, value) point".into()),
    };
    let scale = (last - first).abs().max(r.abs());
    let matches = |t: f64| (t - r).abs() <= REPEAT_MATCH_RELTOL * scale.max(t.abs());
    if matches(last) {
        return Err(format!(
            "PWL r= {r} equals the last time point: the repeat period would be zero"
        ));
    }
    // With a vertical step at R, repeat from its first point.
    times.iter().position(|&t| matches(t)).ok_or_else(|| {
        format!("PWL r = {r} must equal one of the time points (from {first} to {last})")
    })
}

impl Pulse {
    fn value(&self, t: f64) -> f64 {
        let local = t - self.delay;
        if local <= 0.0 {
            return self.v1;
        }
        // As ngspice: a time exactly one period on is still the first period's end.
        let (k, tau) = if self.period.is_finite() && self.period > 0.0 && local > self.period {
            let k = (local / self.period).floor();
            (k, local - k * self.period)
        } else {
            (0.0, local)
        };
        if self.count.is_some_and(|n| k >= n as f64) {
            return self.v1;
        }
        let (rise_end, fall_start) = (self.rise, self.rise + self.width);
        let fall_end = fall_start + self.fall;
        if tau >= fall_end {
            self.v1
        } else if tau >= rise_end && tau <= fall_start {
            self.v2
        } else if tau < rise_end {
            self.v1 + (self.v2 - self.v1) * tau / self.rise
        } else {
            self.v2 + (self.v1 - self.v2) * (tau - fall_start) / self.fall
        }
    }

    /// No ideal edge, and every pulse over before the next begins (else the period's start
    /// cuts it off).
    fn is_continuous(&self) -> bool {
        let edges_ramp = self.rise > 0.0 && self.fall > 0.0;
        let fits = !self.period.is_finite() || self.rise + self.width + self.fall <= self.period;
        self.v1 == self.v2 || (edges_ramp && fits)
    }

    /// Corner offsets within one period, ascending, the period's end excluded.
    fn corner_offsets(&self) -> [f64; 4] {
        let rise_end = self.rise;
        let fall_start = rise_end + self.width;
        [0.0, rise_end, fall_start, fall_start + self.fall]
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let periodic = self.period.is_finite() && self.period > 0.0;
        let local = t - self.delay;
        let k0 = if periodic {
            (local / self.period).floor().max(0.0) - 1.0
        } else {
            0.0
        };
        let offsets = self.corner_offsets();
        // Rounding can put `t` in the period before or after its true one: scan three.
        for step in 0..3 {
            let k = (k0 + step as f64).max(0.0);
            if self.count.is_some_and(|n| k >= n as f64) {
                return None;
            }
            let start = if periodic {
                self.delay + k * self.period
            } else {
                self.delay
            };
            for &offset in &offsets {
                // Corners past the period's end are cut off (the next period starts there).
                if periodic && offset >= self.period {
                    break;
                }
                let corner = start + offset;
                if is_after(corner, t) {
                    return Some(corner);
                }
            }
            if !periodic {
                return None;
            }
        }
        None
    }
}

impl Sine {
    fn value(&self, t: f64) -> f64 {
        let local = t - self.delay;
        if local <= 0.0 {
            return self.offset + self.amplitude * self.phase.sin();
        }
        let angle = 2.0 * std::f64::consts::PI * self.frequency * local + self.phase;
        self.offset + self.amplitude * (-local * self.damping).exp() * angle.sin()
    }
}

impl Pwl {
    /// The repeat period `tn − R` and the repeated section's first index, when repeating.
    fn repeat(&self) -> Option<(usize, f64)> {
        let from = self.repeat_from?;
        let (start, end) = (self.times.get(from)?, self.times.last()?);
        Some((from, end - start))
    }

    /// No vertical step (equal times, different values), and a repeated section that ends
    /// on the value it starts from.
    fn is_continuous(&self) -> bool {
        let points = self.times.iter().zip(&self.values);
        let no_step = points
            .clone()
            .zip(points.skip(1))
            .all(|((t0, v0), (t1, v1))| t0 != t1 || v0 == v1);
        let wraps = match (self.repeat_from, self.values.last()) {
            (Some(from), Some(last)) => self.values.get(from) == Some(last),
            _ => true,
        };
        no_step && wraps
    }

    fn value(&self, t: f64, hint: &mut usize) -> f64 {
        let mut s = t - self.delay;
        if let (Some((from, period)), Some(&end)) = (self.repeat(), self.times.last()) {
            if s > end {
                // s in (end + (m−1)·P, end + m·P] maps to s − m·P in (end − P, end]. A time
                // within rounding of a period's end counts as that end (value vn).
                let q = (s - end) / period;
                let m = (q - BREAKPOINT_RELTOL * q.max(1.0)).ceil();
                if m >= 1.0 {
                    let start = self.times.get(from).copied().unwrap_or(end);
                    s = (s - m * period).clamp(start, end);
                }
            }
        }
        self.base_value(s, hint)
    }

    /// Value of the unrepeated waveform at local time `s` (segment search from `hint`).
    fn base_value(&self, s: f64, hint: &mut usize) -> f64 {
        // First point at or after s; the segment (j−1, j) has t[j−1] < s ≤ t[j].
        let j = self.first_at_or_after(s, *hint);
        *hint = j;
        match (j.checked_sub(1), self.times.get(j)) {
            (Some(i), Some(&tj)) => {
                let (ti, vi, vj) = (self.times[i], self.values[i], self.values[j]);
                vi + (vj - vi) * (s - ti) / (tj - ti)
            }
            (None, _) => self.values.first().copied().unwrap_or(0.0),
            (Some(_), None) => self.values.last().copied().unwrap_or(0.0),
        }
    }

    /// The index of the first time point at or after `s` (`partition_point(ti < s)`): `hint`
    /// or `hint + 1` when one of them is it, else by binary search. For non-decreasing times
    /// `j` is that index exactly when every point before it is below `s` and none from it is
    /// (a NaN `s` fails the test and is searched).
    fn first_at_or_after(&self, s: f64, hint: usize) -> usize {
        let t = &self.times;
        let is_first = |j: usize| {
            j <= t.len() && (j == 0 || t[j - 1] < s) && t.get(j).is_none_or(|&tj| tj >= s)
        };
        match [hint, hint.saturating_add(1)]
            .into_iter()
            .find(|&j| is_first(j))
        {
            Some(j) => j,
            None => t.partition_point(|&ti| ti < s),
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let td = self.delay;
        // Corners of the base waveform (repetition 0), by binary search.
        let j = self.times.partition_point(|&ti| !is_after(td + ti, t));
        if let Some(&ti) = self.times.get(j) {
            return Some(td + ti);
        }
        let (from, period) = self.repeat()?;
        let section = self.times.get(from..)?;
        let start = *section.first()?;
        // Repetition m (m ≥ 1) has corners td + ti + m·P for ti in the section; t lies in
        // about repetition ⌊(t − td − start)/P⌋; rounding may put it one off either way.
        let m_guess = ((t - td - start) / period).floor().max(1.0);
        for step in 0..3 {
            let m = (m_guess - 1.0).max(1.0) + step as f64;
            let shift = td + m * period;
            let i = section.partition_point(|&ti| !is_after(shift + ti, t));
            if let Some(&ti) = section.get(i) {
                return Some(shift + ti);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The value with the segment search started anywhere equals the binary search's.
    #[test]
    fn hinted_pwl_lookup_matches_the_search_from_any_hint() {
        let points = [(0.0, 1.0), (0.1, 3.0), (0.1, -2.0), (0.25, 0.5), (0.4, 4.0)];
        let pwl = Waveform::pwl(&points, Some(0.1), Some(0.05)).unwrap();
        let mut carried = 0;
        for step in 0..2000 {
            let t = step as f64 * 7.3e-4;
            let searched = pwl.value_hinted(t, &mut { usize::MAX });
            assert_eq!(
                pwl.value_hinted(t, &mut carried).to_bits(),
                searched.to_bits()
            );
            for start in 0..=points.len() + 1 {
                let mut hint = start;
                assert_eq!(pwl.value_hinted(t, &mut hint).to_bits(), searched.to_bits());
            }
        }
        // Corners themselves, the vertical step and beyond the ends.
        for &t in &[-1.0, 0.05, 0.15, 0.3, 0.45, 10.0] {
            let searched = pwl.value_hinted(t, &mut { usize::MAX });
            assert_eq!(
                pwl.value_hinted(t, &mut 2).to_bits(),
                searched.to_bits(),
                "{t}"
            );
        }
        // At the vertical step's time the value is the earlier one.
        assert_eq!(pwl.value(0.15), 3.0);
    }

    /// Largest change of the value across any breakpoint up to `until` (±1e-9 s about it).
    fn largest_jump(w: &Waveform, until: f64) -> f64 {
        let mut jump: f64 = 0.0;
        let mut t = -1.0;
        while let Some(corner) = w.next_breakpoint(t).filter(|&c| c <= until) {
            jump = jump.max((w.value(corner + 1e-9) - w.value(corner - 1e-9)).abs());
            t = corner;
        }
        jump
    }

    #[test]
    fn continuity_is_what_the_values_at_the_corners_show() {
        let pwl = |points: &[(f64, f64)], r| Waveform::pwl(points, r, None).unwrap();
        let pulse = |args: &[f64]| Waveform::pulse(args, 1e-3, 10.0).unwrap();
        let cases = [
            (pwl(&[(0.0, 0.0), (1.0, 2.0), (2.0, 0.0)], None), true),
            (
                pwl(&[(0.0, 0.0), (1.0, 2.0), (1.0, 3.0), (2.0, 0.0)], None),
                false,
            ),
            // An equal time with an equal value is no step.
            (
                pwl(&[(0.0, 0.0), (1.0, 2.0), (1.0, 2.0), (2.0, 0.0)], None),
                true,
            ),
            (pwl(&[(0.0, 1.0), (0.5, 3.0), (1.0, 1.0)], Some(0.0)), true),
            // Repeating from 0.5 (value 3) after ending on 1: a step at every period's end.
            (pwl(&[(0.0, 1.0), (0.5, 3.0), (1.0, 1.0)], Some(0.5)), false),
            (pulse(&[0.0, 1.0, 0.1, 0.01, 0.02, 0.3, 1.0]), true),
            // A pulse longer than its period is cut off when the next one starts.
            (pulse(&[0.0, 1.0, 0.1, 0.01, 0.02, 0.3, 0.25]), false),
            (pulse(&[2.0, 2.0, 0.1, 0.01, 0.02, 0.3, 0.25]), true),
            (
                Waveform::sin(&[1.0, 2.0, 5.0, 0.3, 0.5, 40.0], 1e-3, 10.0).unwrap(),
                true,
            ),
        ];
        for (k, (w, continuous)) in cases.iter().enumerate() {
            assert_eq!(w.is_continuous(), *continuous, "case {k}");
            assert_eq!(largest_jump(w, 5.0) < 1e-6, *continuous, "case {k}");
        }
        // Without a .tran to take TR from, a missing rise is an ideal edge.
        let ideal = Waveform::pulse(&[0.0, 1.0, 0.1], 0.0, 0.0).unwrap();
        assert!(!ideal.is_continuous());
        assert!(largest_jump(&ideal, 5.0) > 0.5);
    }
}
