//! Independent-source waveforms. SKELETON: the device helper replaces this.

#[derive(Debug, Clone, PartialEq)]
pub enum Waveform {
    Dc(f64),
}

impl Waveform {
    /// `PULSE(V1 V2 TD TR TF PW PER NP)`; missing trailing args take ngspice defaults from
    /// the `.tran` TSTEP/TSTOP.
    pub fn pulse(args: &[f64], tstep: f64, tstop: f64) -> Result<Waveform, String> {
        let _ = (args, tstep, tstop);
        Err("SKELETON".into())
    }

    /// `SIN(VO VA FREQ TD THETA PHASE)`.
    pub fn sin(args: &[f64], tstep: f64, tstop: f64) -> Result<Waveform, String> {
        let _ = (args, tstep, tstop);
        Err("SKELETON".into())
    }

    /// `PWL(t1 v1 …) [r=repeat] [td=delay]`.
    pub fn pwl(
        points: &[(f64, f64)],
        repeat: Option<f64>,
        delay: Option<f64>,
    ) -> Result<Waveform, String> {
        let _ = (points, repeat, delay);
        Err("SKELETON".into())
    }

    /// Value at time `t` (s).
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Waveform::Dc(v) => {
                let _ = t;
                *v
            }
        }
    }

    /// Value at t = 0 (the transient operating point).
    pub fn dc_value(&self) -> f64 {
        self.value(0.0)
    }

    /// First breakpoint (waveform corner) strictly after `t`, if any.
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let _ = t;
        None
    }
}
