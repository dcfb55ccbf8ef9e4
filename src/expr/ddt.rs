//! The memory of one `ddt(x)` call: ngspice 39's time derivative of a B-source expression
//! (`PTddt`, `ptfuncs.c`), a difference of the argument's values at the starts of the last
//! time points, lagged by one point.
//!
//! ngspice records, at the first evaluation at each time t_k later than every time seen
//! before, the argument's value a_k there; that evaluation reads the solution of the point
//! before (Newton starts from it), so a_k = x(t_{k−1}) for an argument without `time`. Then
//!
//! ```text
//! ddt = (a_k − a_{k−1}) / (t_{k−1} − t_{k−2})     from the third such time on, else 0
//! ```
//!
//! which for a_k = x(t_{k−1}) is the backward difference (x(t_{k−1}) − x(t_{k−2})) /
//! (t_{k−1} − t_{k−2}): the slope over the last accepted step. The value is held for every
//! further evaluation at t_k and at any earlier time (the retry of a rejected step keeps the
//! value computed for the rejected time). Its derivative with respect to the unknowns is 0:
//! ngspice's symbolic derivative of `ddt` is the constant 0, so a `ddt` enters Newton as a
//! known value. At t = 0 (the operating point of a transient) and outside a transient
//! (`.op`, `.dc`, `.ac`) the value is 0.

/// One `ddt` call's record, ngspice's seven numbers (t0, a0, t1, a1, t2, a2, value) and
/// the count of times recorded.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct DdtCell {
    /// Latest time recorded and the argument there.
    t0: f64,
    a0: f64,
    /// The time before it and the argument there.
    t1: f64,
    a1: f64,
    /// The time before that.
    t2: f64,
    value: f64,
    recorded: u32,
}

impl DdtCell {
    /// The value the call has now.
    pub(crate) fn value(&self) -> f64 {
        self.value
    }

    /// The first evaluation at `time` of a transient, the argument being `arg`: record it
    /// when `time` is later than every time recorded (see the module documentation).
    pub(crate) fn record(&mut self, time: f64, arg: f64) {
        if time == 0.0 {
            // ngspice stores the argument at t = 0 where the next record overwrites it.
            self.a1 = arg;
            return;
        }
        if time <= self.t0 {
            return;
        }
        self.t2 = self.t1;
        self.t1 = self.t0;
        self.a1 = self.a0;
        self.t0 = time;
        self.a0 = arg;
        if self.recorded > 1 {
            self.value = (self.a0 - self.a1) / (self.t1 - self.t2);
        } else {
            self.value = 0.0;
            self.a1 = arg;
        }
        self.recorded += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagged_backward_difference_from_the_third_time_on() {
        let mut c = DdtCell::default();
        c.record(0.0, 5.0);
        assert_eq!(c.value(), 0.0);
        // x = 3·t, recorded one point late: a_k = x(t_{k−1}).
        let times = [0.1, 0.3, 0.4, 0.8];
        let mut previous = 0.0;
        let mut values = Vec::new();
        for t in times {
            c.record(t, 3.0 * previous);
            values.push(c.value());
            previous = t;
        }
        assert_eq!(values[..2], [0.0, 0.0]);
        // (x(0.3) − x(0.1)) / (0.3 − 0.1) = 3 at t = 0.4, and (x(0.4) − x(0.3)) / 0.1 at 0.8.
        assert!((values[2] - 3.0).abs() < 1e-12, "{values:?}");
        assert!((values[3] - 3.0).abs() < 1e-12, "{values:?}");
    }

    #[test]
    fn a_time_not_later_than_the_last_keeps_the_value() {
        let mut c = DdtCell::default();
        for (t, a) in [(1.0, 0.0), (2.0, 1.0), (3.0, 3.0)] {
            c.record(t, a);
        }
        let v = c.value();
        assert_eq!(v, (3.0 - 1.0) / (2.0 - 1.0));
        c.record(2.5, 100.0);
        c.record(3.0, -100.0);
        assert_eq!(c.value(), v);
    }
}
