//! Chamber activation functions A(t) ∈ [0, 1] (svZeroDSolver's `activation_function`), written
//! as ngspice behavioural-source expressions of `time`.
//!
//! The time within the cycle is `time − T·floor(time/T)`, which equals svZeroD's
//! `fmod(time, T)` for `time ≥ 0`. With t_c that time:
//! - `half_cosine` (t_active, t_twitch): A = ½ − ½cos(2π(t_c − t_active)/t_twitch) while
//!   0 ≤ t_c − t_active ≤ t_twitch, else 0.
//! - `piecewise_cosine` (contract_start t_C, relax_start t_R, contract_duration T_C,
//!   relax_duration T_R): with m_X = (time − t_X) mod T, A = ½(1 − cos(π·m_C/T_C)) while
//!   time ≥ t_C and m_C < T_C; else ½(1 + cos(π·m_R/T_R)) while time ≥ t_R and m_R < T_R;
//!   else 0 (svZeroD's `fmod` of a negative time gives a negative phase, which never
//!   activates: hence the `time ≥ t_X` terms).
//! - `two_hill` (t_shift, τ1, τ2, m1, m2): with s = (time − t_shift) mod T,
//!   g_i = (s/τ_i)^m_i, A = N·g1/(1 + g1)·1/(1 + g2), N normalising the peak to 1 over a
//!   scan of one period in steps of 10 µs (svZeroD's normalisation).
//! - `wrapping_cosine` (Tsa, tpwave, both fractions of T): the atrial cosine that wraps over
//!   the cycle boundary, A = ½(1 − cos(2π(t_c − t_p + T_sa)/T_sa)) for t_c ≤ t_p and
//!   ½(1 − cos(2π(t_c − t_p − (T − T_sa))/T_sa)) for t_c ≥ T − T_sa + t_p, with
//!   T_sa = Tsa·T and t_p = T/tpwave.
//!
//! `fourier` is not supported: its 25 coefficients are built into svZeroDSolver, not given in
//! the configuration.

use super::deck::term as num;
use super::json::{Node, Result};

#[derive(Debug, Clone, PartialEq)]
pub enum Activation {
    HalfCosine {
        t_active: f64,
        t_twitch: f64,
    },
    PiecewiseCosine {
        contract_start: f64,
        relax_start: f64,
        contract_duration: f64,
        relax_duration: f64,
    },
    TwoHill {
        t_shift: f64,
        tau_1: f64,
        tau_2: f64,
        m1: f64,
        m2: f64,
    },
    WrappingCosine {
        tsa: f64,
        tpwave: f64,
    },
}

impl Activation {
    pub fn read(node: &Node<'_>) -> Result<Activation> {
        let kind = node.get("type")?;
        let positive = |key: &str| -> Result<f64> {
            let v = node.get_number(key)?;
            if v > 0.0 {
                Ok(v)
            } else {
                Err(node.get(key)?.error(format!("{v} must be positive")))
            }
        };
        Ok(match kind.string()? {
            "half_cosine" => {
                node.only_keys(&["type", "t_active", "t_twitch"])?;
                Activation::HalfCosine {
                    t_active: node.get_number("t_active")?,
                    t_twitch: positive("t_twitch")?,
                }
            }
            "piecewise_cosine" => {
                node.only_keys(&[
                    "type",
                    "contract_start",
                    "relax_start",
                    "contract_duration",
                    "relax_duration",
                ])?;
                Activation::PiecewiseCosine {
                    contract_start: node.get_number("contract_start")?,
                    relax_start: node.get_number("relax_start")?,
                    contract_duration: positive("contract_duration")?,
                    relax_duration: positive("relax_duration")?,
                }
            }
            "two_hill" => {
                node.only_keys(&["type", "t_shift", "tau_1", "tau_2", "m1", "m2"])?;
                Activation::TwoHill {
                    t_shift: node.get_number("t_shift")?,
                    tau_1: positive("tau_1")?,
                    tau_2: positive("tau_2")?,
                    m1: node.get_number("m1")?,
                    m2: node.get_number("m2")?,
                }
            }
            "wrapping_cosine" => {
                node.only_keys(&["type", "Tsa", "tpwave"])?;
                Activation::WrappingCosine {
                    tsa: positive("Tsa")?,
                    tpwave: positive("tpwave")?,
                }
            }
            "fourier" => {
                return Err(kind.error(
                    "activation function fourier is not supported by hemospice zerod: its 25 \
                     coefficients are built into svZeroDSolver, not given in the configuration",
                ))
            }
            other => {
                return Err(kind.error(format!(
                    "unknown activation function {other} (half_cosine, piecewise_cosine, \
                     two_hill, wrapping_cosine)"
                )))
            }
        })
    }

    /// The expression of A(`time`) for cardiac period `period`.
    pub fn expression(&self, period: f64) -> String {
        let t = num(period);
        let phase = |shift: f64| -> String {
            if shift == 0.0 {
                format!("(time-{t}*floor(time/{t}))")
            } else {
                let s = num(shift);
                format!("((time-{s})-{t}*floor((time-{s})/{t}))")
            }
        };
        let pi = std::f64::consts::PI;
        match *self {
            Activation::HalfCosine { t_active, t_twitch } => {
                let x = format!("({}-{})", phase(0.0), num(t_active));
                format!(
                    "(({x}>=0)&&({x}<={tw})) ? (0.5-0.5*cos({k}*{x})) : 0",
                    tw = num(t_twitch),
                    k = num(2.0 * pi / t_twitch)
                )
            }
            Activation::PiecewiseCosine {
                contract_start,
                relax_start,
                contract_duration,
                relax_duration,
            } => {
                let mc = phase(contract_start);
                let mr = phase(relax_start);
                format!(
                    "((time>={cs})&&({mc}<{cd})) ? (0.5*(1-cos({kc}*{mc}))) : \
                     (((time>={rs})&&({mr}<{rd})) ? (0.5*(1+cos({kr}*{mr}))) : 0)",
                    cs = num(contract_start),
                    rs = num(relax_start),
                    cd = num(contract_duration),
                    rd = num(relax_duration),
                    kc = num(pi / contract_duration),
                    kr = num(pi / relax_duration),
                )
            }
            Activation::TwoHill {
                t_shift,
                tau_1,
                tau_2,
                m1,
                m2,
            } => {
                let s = phase(t_shift);
                let norm = two_hill_normalisation(period, tau_1, tau_2, m1, m2);
                let g1 = format!("pow({s}/{},{})", num(tau_1), num(m1));
                let g2 = format!("pow({s}/{},{})", num(tau_2), num(m2));
                format!("{}*({g1}/(1+{g1}))/(1+{g2})", num(norm))
            }
            Activation::WrappingCosine { tsa, tpwave } => {
                let tc = phase(0.0);
                let t_sa = tsa * period;
                let tp = period / tpwave;
                let k = num(2.0 * pi / t_sa);
                format!(
                    "({tc}<={tp}) ? (0.5*(1-cos({k}*({tc}-{a})))) : \
                     (({tc}>={b}) ? (0.5*(1-cos({k}*({tc}-{c})))) : 0)",
                    tp = num(tp),
                    a = num(tp - t_sa),
                    b = num(period - t_sa + tp),
                    c = num(tp + period - t_sa),
                )
            }
        }
    }
}

/// 1 / max of g1/(1 + g1)·1/(1 + g2) over one period sampled every 10 µs, as svZeroD
/// normalises the two-hill function.
fn two_hill_normalisation(period: f64, tau_1: f64, tau_2: f64, m1: f64, m2: f64) -> f64 {
    let mut max = 0.0f64;
    let mut t = 0.0;
    while t < period {
        let g1 = (t / tau_1).powf(m1);
        let g2 = (t / tau_2).powf(m2);
        max = max.max(g1 / (1.0 + g1) / (1.0 + g2));
        t += 1e-5;
    }
    if max > 0.0 && max.is_finite() {
        1.0 / max
    } else {
        1.0
    }
}
