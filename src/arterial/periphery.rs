//! What Table 1 lacks: the peripheral beds, the venous and pulmonary return, the atria.
//!
//! Each bed is a 3-element windkessel from a leaf node to the systemic venous node `venous`
//! (the paper's "Vcc3"): `Rprox_<bed>` to node `<bed>_wk`, `Cwk_<bed>` to ground there, then
//! `Rdist_<bed>` to `venous`. Its total resistance is R = (MAP − P_venous) / (share·CO) with the
//! design values below; the proximal part is `PROXIMAL_IMPEDANCE_FACTOR` × the characteristic
//! impedance of the feeding segment, and the peripheral compliance
//! `PERIPHERAL_COMPLIANCE` (ml/mmHg) is split in proportion to the flow shares (so every bed
//! has the same R_dist·C time constant).
//!
//! Return path, the same for both hearts (mmHg, ml, s):
//! - systemic veins C 20.5, R 0.075 to the right atrium (Korakianitis & Shi 2006);
//! - atria passive C 4 each;
//! - pulmonary circulation with the three compartments of Ursino 1998 (also Albanese et al.
//!   2016, Table 1): arteries `Cpa` 0.76 at the pulmonary valve, `Rpa` + `Lpa` 1.8e-4 to the
//!   peripheral compartment `Cpp` 5.8, `Rpp` to the veins `Cpv` 25.37, `Rpv` 0.0056 to the
//!   left atrium. The resistances are lowered from Ursino's total 0.118 mmHg·s/ml (2 Wood
//!   units) to 0.0716 (1.2 Wood units; a normal adult has 1–2, 1 Wood unit = 0.06
//!   mmHg·s/ml), which with the elastance heart gives a pulmonary artery of 22/11 mmHg
//!   (normal ≈ 25/10). The split `Rpa` 0.016 : `Rpp` 0.05 is chosen for the prescribed-pressure
//!   (PWL) heart, which cannot conserve volume: its mean pulmonary-valve flow follows the
//!   impedance the RV source sees, and with `Rpa` 0.016 it equals the aortic flow within 1 %
//!   (test `default_deck_balances_its_flows`). The valve faces `Cpa` behind no resistance, as
//!   in Ursino's model; the small `Cpa` keeps the opening transient below the aortic peak
//!   flow (a 3.8 ml/mmHg compliance there drew a 960 ml/s spike from the RV source).

/// Design mean arterial pressure for sizing the beds, mmHg.
pub const DESIGN_MAP: f64 = 90.0;
/// Design systemic venous pressure, mmHg (what the venous node settles at: the tricuspid
/// valve only drains it during RV diastole, at 7 mmHg plus the drops of R_venous and valve).
pub const DESIGN_P_VENOUS: f64 = 15.0;
/// Design cardiac output, ml/s (5.5 L/min), chosen so that the ascending aorta's diastolic
/// pressure is ≈ 68 mmHg (paper Fig. 13); `arterial::default_deck_passes_the_papers_verification`
/// holds it within 63–73 mmHg.
pub const DESIGN_CO: f64 = 91.5;
/// R_proximal = this × the characteristic impedance √(L/C) of the segment feeding the bed
/// (a half-matched termination: fewer reflections than a bare RC, some left for the dicrotic
/// wave), at most `MAX_PROXIMAL_FRACTION` of the bed's resistance.
pub const PROXIMAL_IMPEDANCE_FACTOR: f64 = 0.5;
pub const MAX_PROXIMAL_FRACTION: f64 = 0.9;
/// Total peripheral (bed) compliance, ml/mmHg.
pub const PERIPHERAL_COMPLIANCE: f64 = 0.2;

/// A peripheral bed: its name, the vessel whose last node feeds it, and its share of cardiac
/// output in percent before normalisation (the list sums to 102.5 %; shares are divided by it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bed {
    pub name: &'static str,
    pub vessel: &'static str,
    pub share_percent: f64,
}

const fn bed(name: &'static str, vessel: &'static str, share_percent: f64) -> Bed {
    Bed {
        name,
        vessel,
        share_percent,
    }
}

/// Resting flow shares (Williams & Leggett 1989; ADAN56): kidneys 21 %, legs 18 % (per leg:
/// profunda 4.5, posterior tibial 2, peroneal 1.5, anterior tibial 1), coeliac 12 % plus
/// intercostals 3 %, internal iliacs 11.5 % (at the common-iliac ends), superior mesenteric
/// 11 %, brain (internal carotids) 11 %, arms 9 % (radial = ulnar), external carotids 5 %,
/// inferior mesenteric 1 %.
pub const BEDS: [Bed; 23] = [
    bed("radial_r", "radial_r", 2.25),
    bed("ulnar_r", "ulnar_r", 2.25),
    bed("ext_carotid_r", "ext_carotid_r", 2.5),
    bed("int_carotid_r", "int_carotid_r", 5.5),
    bed("ext_carotid_l", "ext_carotid_l", 2.5),
    bed("int_carotid_l", "int_carotid_l", 5.5),
    bed("radial_l", "radial_l", 2.25),
    bed("ulnar_l", "ulnar_l", 2.25),
    bed("coeliac", "coeliac", 15.0),
    bed("sup_mesenteric", "sup_mesenteric", 11.0),
    bed("renal_l", "renal_l", 10.5),
    bed("renal_r", "renal_r", 10.5),
    bed("inf_mesenteric", "inf_mesenteric", 1.0),
    bed("int_iliac_l", "iliac_l", 5.75),
    bed("profunda_l", "profunda_l", 4.5),
    bed("ant_tibial_l", "ant_tibial_l", 1.0),
    bed("post_tibial_l", "post_tibial_l", 2.0),
    bed("peroneal_l", "peroneal_l", 1.5),
    bed("int_iliac_r", "iliac_r", 5.75),
    bed("profunda_r", "profunda_r", 4.5),
    bed("ant_tibial_r", "ant_tibial_r", 1.0),
    bed("post_tibial_r", "post_tibial_r", 2.0),
    bed("peroneal_r", "peroneal_r", 1.5),
];

/// Sum of the shares in [`BEDS`], percent.
pub fn share_total() -> f64 {
    BEDS.iter().map(|b| b.share_percent).sum()
}

/// A bed's windkessel values: (R_proximal, C, R_distal) in mmHg·s/ml and ml/mmHg.
pub fn windkessel(bed: &Bed) -> (f64, f64, f64) {
    let share = bed.share_percent / share_total();
    let total = (DESIGN_MAP - DESIGN_P_VENOUS) / (share * DESIGN_CO);
    let impedance = super::data::vessel(bed.vessel).map_or(0.0, |v| {
        let rlc = super::lumped::segment_rlc(v, 1.0);
        (rlc.l / rlc.c).sqrt()
    });
    let proximal = (PROXIMAL_IMPEDANCE_FACTOR * impedance).min(MAX_PROXIMAL_FRACTION * total);
    let round = |x: f64| super::lumped::round_sig(x, super::lumped::SIGNIFICANT_DIGITS);
    (
        round(proximal),
        round(PERIPHERAL_COMPLIANCE * share),
        round(total - proximal),
    )
}

/// Passive atrial compliance (each atrium), ml/mmHg.
pub const ATRIAL_COMPLIANCE: f64 = 4.0;
/// Aortic-root compliance behind the aortic valve, ml/mmHg (about one ascending segment).
pub const AORTIC_ROOT_COMPLIANCE: f64 = 0.006;
/// Systemic veins: C (ml/mmHg) and R to the right atrium (mmHg·s/ml).
pub const VENOUS_C: f64 = 20.5;
pub const VENOUS_R: f64 = 0.075;
/// Pulmonary arteries: C (ml/mmHg), R (mmHg·s/ml), L (mmHg·s²/ml).
pub const PULM_ART_C: f64 = 0.76;
pub const PULM_ART_R: f64 = 0.016;
pub const PULM_ART_L: f64 = 1.8e-4;
/// Pulmonary peripheral (arteriolar–capillary) compartment: C and R.
pub const PULM_PERIPHERAL_C: f64 = 5.8;
pub const PULM_PERIPHERAL_R: f64 = 0.05;
/// Pulmonary veins: C and R to the left atrium.
pub const PULM_VEIN_C: f64 = 25.37;
pub const PULM_VEIN_R: f64 = 0.0056;

/// Pulmonary vascular resistance, mmHg·s/ml.
pub fn pulmonary_resistance() -> f64 {
    PULM_ART_R + PULM_PERIPHERAL_R + PULM_VEIN_R
}

/// Wood units (mmHg·min/L) per mmHg·s/ml.
pub const WOOD_UNITS_PER_MMHG_S_PER_ML: f64 = 1.0 / 0.06;

/// Initial capacitor voltages (mmHg, used with UIC): the periodic state at the start of a
/// beat (end of diastole), measured in ngspice 39.3 after 40 beats of each heart's deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    /// Every arterial segment and the aortic root.
    pub arterial: f64,
    /// Windkessel capacitors.
    pub bed: f64,
    pub venous: f64,
    pub right_atrium: f64,
    pub pulm_artery: f64,
    pub pulm_peripheral: f64,
    pub pulm_vein: f64,
    pub left_atrium: f64,
}

/// With the prescribed-pressure (PWL) heart.
pub const INITIAL_PWL: InitialState = InitialState {
    arterial: 75.0,
    bed: 65.0,
    venous: 16.0,
    right_atrium: 8.0,
    pulm_artery: 15.0,
    pulm_peripheral: 15.0,
    pulm_vein: 12.5,
    left_atrium: 12.0,
};

/// With the elastance heart. In its closed loop these values also fix the blood volume
/// (see `elastance::stressed_volume`), and so the mean pressures.
pub const INITIAL_ELASTANCE: InitialState = InitialState {
    arterial: 70.5,
    bed: 66.0,
    venous: 17.0,
    right_atrium: 10.5,
    pulm_artery: 13.3,
    pulm_peripheral: 10.5,
    pulm_vein: 8.7,
    left_atrium: 8.6,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arterial::data::vessel;

    #[test]
    fn beds_sit_on_vessel_ends_and_total_about_one_mmhg_s_per_ml() {
        let mut conductance = 0.0;
        let mut compliance = 0.0;
        for b in &BEDS {
            assert!(vessel(b.vessel).is_some(), "{}", b.vessel);
            let (rp, c, rd) = windkessel(b);
            conductance += 1.0 / (rp + rd);
            compliance += c;
        }
        let tpr = 1.0 / conductance;
        let expected = (DESIGN_MAP - DESIGN_P_VENOUS) / DESIGN_CO;
        assert!((tpr / expected - 1.0).abs() < 1e-4, "{tpr} vs {expected}");
        assert!((0.7..1.1).contains(&tpr));
        assert!((compliance - PERIPHERAL_COMPLIANCE).abs() < 1e-4);
    }

    #[test]
    fn pulmonary_resistance_is_one_to_two_wood_units() {
        let wood = pulmonary_resistance() * WOOD_UNITS_PER_MMHG_S_PER_ML;
        assert!((1.0..=2.0).contains(&wood), "{wood} Wood units");
    }
}
