//! The deck's header comment: provenance, the unit mapping, every default the generator chose,
//! the Table 1 quirks, and how to read the results. A reader of the `.cir` file needs nothing
//! else to know what was built.

use super::build::{initial_state, PlacedStenosis};
use super::cards::comment;
use super::elastance::{self as el, Chamber};
use super::expansion::KT;
use super::heart::{HeartKind, ValveKind, IDEAL_VALVE, SHOCKLEY_VALVE};
use super::periphery::{self as p};
use super::stenosis::StenosisModel;
use super::{wall_motion, young_tsai as yt, ArterialOptions};
use crate::parse::ast::Item;

fn params(list: &[(&str, f64)]) -> String {
    list.iter()
        .map(|(k, v)| format!("{k}={v:e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn heart_lines(opts: &ArterialOptions, volume_ml: f64) -> Vec<String> {
    let period = opts.period();
    match opts.heart {
        HeartKind::Pwl => vec![
            format!(
                "HEART: {} bpm (period {} s). Vlv 11->120 mmHg, Vrv 7->29 mmHg, PWL repeated with",
                opts.heart_rate_bpm, period
            ),
            "r=0 (ngspice 39.3 hangs when r = last point; with r=0 the value at the period end"
                .into(),
            "equals the first point, so the repeat is exact; TMAX 1 ms covers ngspice's missing"
                .into(),
            "breakpoints in later periods). Vlv/Vlv_fill (Vrv/Vrv_fill) share one waveform: i(vlv)"
                .into(),
            "is minus the aortic-valve flow, so cardiac output = mean(-i(vlv)); i(vrv) likewise"
                .into(),
            "for the pulmonary valve. Prescribed pressures cannot conserve volume: the loop's"
                .into(),
            "mean flows balance only through the pulmonary values below.".into(),
        ],
        HeartKind::Elastance => {
            let chamber = |c: &Chamber| {
                format!(
                    "  {}: Emax {} Emin {} mmHg/ml, V0 {} ml, V(0) {} ml",
                    c.name, c.emax, c.emin, c.v0, c.initial_volume
                )
            };
            vec![
                format!(
                    "HEART: {} bpm (period {} s). Time-varying elastance ventricles, P = E(t)*(V - V0),",
                    opts.heart_rate_bpm, period
                ),
                "E = Emin + (Emax-Emin)*act; act = double-Hill activation (Stergiopulos, Meister &".into(),
                format!(
                    "Westerhof 1996), Tmax {} s, shifted {} s; LV after Stergiopulos, RV after",
                    el::t_max(period),
                    el::SHIFT_S * period / super::heart::BASE_PERIOD_S
                ),
                "Korakianitis & Shi 2006:".into(),
                chamber(&el::LEFT),
                chamber(&el::RIGHT),
                "v(lv_vol), v(rv_vol): volumes in ml. i(vlv) is minus the aortic-valve flow and".into(),
                "i(vlv_fill) the mitral flow (rv likewise), as with the PWL heart.".into(),
                format!(
                    "BLOOD VOLUME: {volume_ml:.1} ml in the circuit (sum of C*v(0): vessels' stressed volume"
                ),
                "plus both ventricles' volumes). The loop is closed, so this volume is conserved".into(),
                "and, with the initial state below, sets the mean pressures.".into(),
            ]
        }
    }
}

fn stenosis_lines(opts: &ArterialOptions, stenoses: &[PlacedStenosis]) -> Vec<String> {
    if stenoses.is_empty() {
        return vec!["STENOSIS: none.".into()];
    }
    let mut lines: Vec<String> = stenoses
        .iter()
        .map(|placed| {
            let s = placed.stenosis;
            format!(
                "STENOSIS: {} segment {} at {}% ({:?} grading; L ~ r^-2, C ~ r^3).",
                s.key, s.segment, s.percent, opts.stenosis_mode
            )
        })
        .collect();
    match opts.stenosis_model {
        StenosisModel::Linear => lines.extend([
            "R ~ r^-4 plus the Young-Tsai expansion loss dP = k*Q|Q|, k = Kt*rho/(2*A0^2)*".into(),
            format!("(A0/A1-1)^2 (Kt {KT}, rho 1050 kg/m^3), linearised at the segment's peak"),
            "systolic flow Q_h in the healthy deck with these options (one run): the loss R".into(),
            "solves R = k*Q_h*2Z0/(2Z0+R) (the stenosis in series with its vessel's own".into(),
            "characteristic impedance Z0 = sqrt(L/C)), so R = sqrt(Z0^2+2*k*Q_h*Z0) - Z0.".into(),
            "Each stenosed segment's comment gives its Poiseuille and loss parts and Q_h.".into(),
        ]),
        StenosisModel::YoungTsai => lines.extend([
            "Young & Tsai 1973: the segment's R is replaced by a 0 V sensor Vst_<key>_<k> and".into(),
            "Bst_<key>_<k> with dP = Rv*Q + kt*|Q|*Q, Rv = Kv*mu/(2*pi*r0^3) = 8*mu*Ls/(pi*rs^4),".into(),
            format!(
                "Kv = 32*(Ls/D0)*(A0/As)^2, kt = Kt*rho/(2*A0^2)*(A0/As-1)^2; Kt {}, mu {} P (Table",
                yt::KT,
                yt::VISCOSITY_POISE
            ),
            format!(
                "1's R), rho {} g/cm^3. No Ku term: the segment's L already exceeds Ku*rho*Ls/A0.",
                yt::DENSITY_G_PER_CM3
            ),
            format!("abstol {} (ml/s) lets ngspice converge with the sensor chain.", yt::ABSTOL),
        ]),
    }
    lines
}

/// Header lines for `opts` (each becomes one `*` comment card); `volume_ml` is the blood
/// volume the circuit holds (stated for the closed elastance loop).
pub fn header(opts: &ArterialOptions, stenoses: &[PlacedStenosis], volume_ml: f64) -> Vec<Item> {
    let init = initial_state(opts.heart);
    let mut lines: Vec<String> = vec![
        "Generated by `hemospice arterial`; edit freely, or regenerate with the options below."
            .into(),
        "Source: M. R. Mirzaee, O. Ghasemalizadeh, B. Firoozabadi, M. Dandaneband, \"Systolic"
            .into(),
        "Pressure in Different Percents of Stenosis at Major Arteries\", Table 1 (36 vessels,"
            .into(),
        "per-segment R, C, L); topology, periphery, heart and wall motion are our defaults.".into(),
        String::new(),
        "UNITS: 1 V = 1 mmHg, 1 A = 1 ml/s, time in s (ohm = mmHg*s/ml, F = ml/mmHg,".into(),
        "H = mmHg*s^2/ml). From Table 1: R = R_kOhm/133.322, C = C_uF*0.133322,".into(),
        "L = L_uH/133.322 (Table 1 is in Pa*s/ml, 1e-3 ml/Pa, Pa*s^2/ml; the paper's own".into(),
        "unit list is off by 10x for C and 1e9 for L). Values rounded to 6 digits.".into(),
        "SEGMENT: R<key>_<k> in -> <key>_<k>_m, L<key>_<k> -> <key>_<k>, C<key>_<k> to ground;"
            .into(),
        "probe v(<key>_<k>), k counted from the heart. 135 arterial segments.".into(),
        "TABLE 1 QUIRKS kept as printed: L radial/L ulnar radii are swapped against the right"
            .into(),
        "arm (their values follow the swapped radii); R common carotid (6 x 2.8 cm) is longer"
            .into(),
        "than the left (5 x 2.2 cm).".into(),
        String::new(),
    ];
    lines.extend(heart_lines(opts, volume_ml));
    lines.extend([
        match opts.valves {
            ValveKind::Shockley => format!(
                "VALVES: Shockley diode D({}): ~1.5 mmHg drop at 500 ml/s, 1e-6 ml/s leak.",
                params(&SHOCKLEY_VALVE)
            ),
            ValveKind::Ideal => format!(
                "VALVES: ideal XSPICE sidiode({}).",
                params(&IDEAL_VALVE)
            ),
        },
        format!(
            "AORTIC ROOT: C {} ml/mmHg behind the aortic valve.",
            p::AORTIC_ROOT_COMPLIANCE
        ),
        "DAMPING: each ascending-aorta L has Rdamp = sqrt(L/C) in parallel: the 27 nearly".into(),
        "lossless 2 mm segments otherwise ring at ~250 Hz (ladder modes excited by the LV".into(),
        "waveform's corners; a real aorta's frequency-dependent viscous loss removes them).".into(),
        "R || L is L below 1/sqrt(LC) (~280 Hz) and R above: the heart's harmonics (<20 Hz)".into(),
        "see < 5e-3 mmHg*s/ml extra. No other vessel is damped.".into(),
        String::new(),
        "PERIPHERAL BEDS: 3-element windkessels to node venous (the paper's Vcc3), sized as".into(),
        format!(
            "R = (MAP - Pv)/(share*CO) with MAP {} mmHg, Pv {} mmHg, CO {} ml/s; R_proximal =",
            p::DESIGN_MAP,
            p::DESIGN_P_VENOUS,
            p::DESIGN_CO
        ),
        format!(
            "{} x the characteristic impedance sqrt(L/C) of the feeding segment (at most {}% of R);",
            p::PROXIMAL_IMPEDANCE_FACTOR,
            p::MAX_PROXIMAL_FRACTION * 100.0
        ),
        format!(
            "total bed compliance {} ml/mmHg split by share. Shares (percent, sum {},",
            p::PERIPHERAL_COMPLIANCE,
            p::share_total()
        ),
        "normalised to 100) in each bed's comment below.".into(),
        format!(
            "RETURN: veins C {} R {} (Korakianitis & Shi 2006); atria passive C {}. Pulmonary",
            p::VENOUS_C,
            p::VENOUS_R,
            p::ATRIAL_COMPLIANCE,
        ),
        format!(
            "(compartments of Ursino 1998): arteries C {} R {} L {}, periphery C {} R {}, veins",
            p::PULM_ART_C,
            p::PULM_ART_R,
            p::PULM_ART_L,
            p::PULM_PERIPHERAL_C,
            p::PULM_PERIPHERAL_R,
        ),
        format!(
            "C {} R {}: pulmonary vascular resistance {} mmHg*s/ml = {:.2} Wood units.",
            p::PULM_VEIN_C,
            p::PULM_VEIN_R,
            super::lumped::round_sig(p::pulmonary_resistance(), 6),
            p::pulmonary_resistance() * p::WOOD_UNITS_PER_MMHG_S_PER_ML
        ),
        String::new(),
    ]);
    if opts.wall_motion {
        lines.push(
            "WALL MOTION: series PWL sources Vwm_<key> at vessel inlets, zero-mean triangle".into(),
        );
        lines.push(format!(
            "(onset {} s + delay, rise {} s, fall {} s at 75 bpm). Amplitude and delay per vessel:",
            wall_motion::ONSET,
            wall_motion::RISE,
            wall_motion::FALL
        ));
        for (k, a) in wall_motion::SOURCES {
            let d = wall_motion::delay(k).unwrap_or(0.0);
            lines.push(format!("  {k}: {a} mmHg, delay {d:.4} s"));
        }
        lines.push(
            "Delay = LC transit time from the aortic root. Disable: --no-wall-motion.".into(),
        );
    } else {
        lines.push("WALL MOTION: off (--no-wall-motion).".into());
    }
    lines.extend(stenosis_lines(opts, stenoses));
    lines.extend([
        String::new(),
        format!(
            "INITIAL STATE: UIC with capacitor ic= near the periodic state: arteries {} mmHg,",
            init.arterial
        ),
        format!(
            "beds {}, veins {}, RA {}, pulmonary arteries {}, periphery {}, veins {}, LA {};",
            init.bed,
            init.venous,
            init.right_atrium,
            init.pulm_artery,
            init.pulm_peripheral,
            init.pulm_vein,
            init.left_atrium
        ),
        "inductor currents start at 0.".into(),
        format!(
            "ANALYSIS: {} cycles; the last two are saved (TSTART = (cycles-2)*period) so the",
            opts.cycles
        ),
        "cycle-to-cycle change can be checked; reltol 1e-4. Run: ngspice -n -b -r out.raw FILE"
            .into(),
    ]);
    let mut items = vec![comment(
        " ==================================================================================",
    )];
    items.extend(lines.into_iter().map(|l| {
        if l.is_empty() {
            comment("")
        } else {
            comment(format!(" {l}"))
        }
    }));
    items.push(comment(
        " ==================================================================================",
    ));
    items
}
