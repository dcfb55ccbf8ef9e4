//! Table 1 of Mirzaee et al. (per-segment R, C, L of 28 vessel rows, 36 vessels with the
//! duplicated left/right rows), the geometry reconstructed from it (radius, segment length) and
//! the default topology (which vessel hangs where).
//!
//! Units as printed in the paper: R in "kΩ" (= Pa·s/ml), C in "µF" (= 1e-3 ml/Pa), L in "µH"
//! (= Pa·s²/ml); radius and segment length in cm. `lumped` converts them to netlist units.

/// Where a vessel's inlet is attached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Attach {
    /// The aortic root node (behind the aortic valve).
    AorticRoot,
    /// The output node of the parent's last segment.
    End(&'static str),
    /// The output node of the parent's segment `k` (1-based).
    After(&'static str, usize),
}

/// One vessel: a Table 1 row (per-segment values), its geometry and where it attaches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vessel {
    /// Node/element name stem, e.g. `thoracic` (segment k's output node is `thoracic_k`).
    pub key: &'static str,
    /// Name as in Table 1 (with side).
    pub name: &'static str,
    /// Table 1 row number.
    pub row: u8,
    /// Number of identical segments `n`.
    pub segments: usize,
    /// Per-segment resistance, Table 1 "kΩ" (Pa·s/ml).
    pub r_table: f64,
    /// Per-segment compliance, Table 1 "µF" (1e-3 ml/Pa).
    pub c_table: f64,
    /// Per-segment inertance, Table 1 "µH" (Pa·s²/ml).
    pub l_table: f64,
    /// Lumen radius, cm (reconstructed from R and L).
    pub radius_cm: f64,
    /// Length of one segment, cm.
    pub segment_length_cm: f64,
    pub attach: Attach,
}

const fn v(
    key: &'static str,
    name: &'static str,
    row: u8,
    segments: usize,
    table: [f64; 3],
    geometry: [f64; 2],
    attach: Attach,
) -> Vessel {
    Vessel {
        key,
        name,
        row,
        segments,
        r_table: table[0],
        c_table: table[1],
        l_table: table[2],
        radius_cm: geometry[0],
        segment_length_cm: geometry[1],
        attach,
    }
}

use Attach::{After, AorticRoot, End};

/// All 36 vessels, parents before children (the order the deck lists them in).
pub const VESSELS: [Vessel; 36] = [
    v(
        "asc_aorta",
        "ascending aorta",
        1,
        27,
        [0.000411, 0.044883, 0.007286],
        [1.449, 0.204],
        AorticRoot,
    ),
    v(
        "brachiocephalic",
        "brachiocephalic",
        8,
        1,
        [0.144677, 0.079312, 0.469379],
        [0.62, 2.4],
        End("asc_aorta"),
    ),
    v(
        "brachial_r",
        "R brachial (subclavian to brachial)",
        9,
        8,
        [1.78196, 0.060436, 2.40721],
        [0.40, 5.125],
        End("brachiocephalic"),
    ),
    v(
        "radial_r",
        "R radial",
        13,
        5,
        [63.76945, 0.002583, 13.70198],
        [0.16, 4.64],
        End("brachial_r"),
    ),
    v(
        "ulnar_r",
        "R ulnar",
        14,
        5,
        [20.8499, 0.005343, 7.783999],
        [0.21, 4.58],
        End("brachial_r"),
    ),
    v(
        "carotid_r",
        "R common carotid",
        10,
        6,
        [0.973559, 0.033019, 1.315159],
        [0.40, 2.8],
        End("brachiocephalic"),
    ),
    v(
        "ext_carotid_r",
        "R external carotid",
        15,
        5,
        [5.174922, 0.004234, 2.724107],
        [0.25, 2.26],
        End("carotid_r"),
    ),
    v(
        "int_carotid_r",
        "R internal carotid",
        16,
        5,
        [3.778271, 0.010145, 2.871731],
        [0.30, 3.44],
        End("carotid_r"),
    ),
    v(
        "carotid_l",
        "L common carotid",
        11,
        5,
        [0.764939, 0.025943, 1.033339],
        [0.40, 2.2],
        End("asc_aorta"),
    ),
    v(
        "ext_carotid_l",
        "L external carotid",
        18,
        5,
        [5.174922, 0.004234, 2.724107],
        [0.25, 2.26],
        End("carotid_l"),
    ),
    v(
        "int_carotid_l",
        "L internal carotid",
        17,
        5,
        [3.778271, 0.010145, 2.871731],
        [0.30, 3.44],
        End("carotid_l"),
    ),
    v(
        "brachial_l",
        "L brachial (subclavian to brachial)",
        12,
        1,
        [12.72576, 0.586882, 18.9344],
        [0.42, 44.4],
        End("asc_aorta"),
    ),
    v(
        "radial_l",
        "L radial",
        19,
        5,
        [21.12304, 0.005413, 7.885973],
        [0.21, 4.64],
        End("brachial_l"),
    ),
    v(
        "ulnar_l",
        "L ulnar",
        20,
        5,
        [62.94484, 0.00255, 13.5248],
        [0.16, 4.58],
        End("brachial_l"),
    ),
    v(
        "thoracic",
        "thoracic aorta",
        2,
        5,
        [0.025155, 0.430674, 0.243014],
        [1.07, 3.70],
        End("asc_aorta"),
    ),
    v(
        "coeliac",
        "coeliac",
        21,
        1,
        [0.384992, 0.010925, 0.494247],
        [0.39, 1.0],
        End("thoracic"),
    ),
    v(
        "abd_upper",
        "abdominal aorta, upper",
        3,
        2,
        [0.033444, 0.151642, 0.213599],
        [0.87, 2.15],
        End("thoracic"),
    ),
    v(
        "sup_mesenteric",
        "superior mesenteric",
        23,
        1,
        [1.407178, 0.07666, 2.195783],
        [0.43, 5.4],
        After("abd_upper", 1),
    ),
    v(
        "renal_l",
        "L renal",
        22,
        1,
        [5.284447, 0.01138, 3.008844],
        [0.26, 2.7],
        End("abd_upper"),
    ),
    v(
        "renal_r",
        "R renal",
        22,
        1,
        [5.284447, 0.01138, 3.008844],
        [0.26, 2.7],
        End("abd_upper"),
    ),
    v(
        "abd_lower",
        "abdominal aorta, lower",
        4,
        3,
        [0.270026, 0.087308, 0.740451],
        [0.57, 3.20],
        End("abd_upper"),
    ),
    v(
        "inf_mesenteric",
        "inferior mesenteric",
        24,
        1,
        [61.85005, 0.00501, 13.28906],
        [0.16, 4.5],
        After("abd_lower", 2),
    ),
    v(
        "iliac_l",
        "L common iliac",
        5,
        6,
        [0.390519, 0.069687, 0.890459],
        [0.52, 3.20],
        End("abd_lower"),
    ),
    v(
        "profunda_l",
        "L profunda femoris",
        25,
        1,
        [38.62573, 0.00921, 17.22063],
        [0.23, 12.1],
        End("iliac_l"),
    ),
    v(
        "femoral_l",
        "L femoral",
        6,
        5,
        [23.19873, 0.014663, 11.27735],
        [0.24, 8.64],
        End("iliac_l"),
    ),
    v(
        "ant_tibial_prox_l",
        "L anterior tibial, proximal",
        7,
        1,
        [46.97287, 0.000277, 6.686321],
        [0.13, 1.5],
        End("femoral_l"),
    ),
    v(
        "ant_tibial_l",
        "L anterior tibial",
        27,
        1,
        [2700.264, 0.002839, 224.8185],
        [0.099, 29.5],
        End("ant_tibial_prox_l"),
    ),
    v(
        "post_tibial_l",
        "L posterior tibial",
        26,
        1,
        [258.7192, 0.012262, 70.875],
        [0.18, 30.6],
        End("femoral_l"),
    ),
    v(
        "peroneal_l",
        "L peroneal (\"Proneal\")",
        28,
        1,
        [980.1671, 0.005771, 139.5212],
        [0.13, 31.3],
        End("femoral_l"),
    ),
    v(
        "iliac_r",
        "R common iliac",
        5,
        6,
        [0.390519, 0.069687, 0.890459],
        [0.52, 3.20],
        End("abd_lower"),
    ),
    v(
        "profunda_r",
        "R profunda femoris",
        25,
        1,
        [38.62573, 0.00921, 17.22063],
        [0.23, 12.1],
        End("iliac_r"),
    ),
    v(
        "femoral_r",
        "R femoral",
        6,
        5,
        [23.19873, 0.014663, 11.27735],
        [0.24, 8.64],
        End("iliac_r"),
    ),
    v(
        "ant_tibial_prox_r",
        "R anterior tibial, proximal",
        7,
        1,
        [46.97287, 0.000277, 6.686321],
        [0.13, 1.5],
        End("femoral_r"),
    ),
    v(
        "ant_tibial_r",
        "R anterior tibial",
        27,
        1,
        [2700.264, 0.002839, 224.8185],
        [0.099, 29.5],
        End("ant_tibial_prox_r"),
    ),
    v(
        "post_tibial_r",
        "R posterior tibial",
        26,
        1,
        [258.7192, 0.012262, 70.875],
        [0.18, 30.6],
        End("femoral_r"),
    ),
    v(
        "peroneal_r",
        "R peroneal (\"Proneal\")",
        28,
        1,
        [980.1671, 0.005771, 139.5212],
        [0.13, 31.3],
        End("femoral_r"),
    ),
];

/// The vessel with this key, if any.
pub fn vessel(key: &str) -> Option<&'static Vessel> {
    VESSELS.iter().find(|v| v.key == key)
}

/// Every vessel key, in deck order (for error messages).
pub fn vessel_keys() -> Vec<&'static str> {
    VESSELS.iter().map(|v| v.key).collect()
}

/// Total number of arterial RLC segments (135 for Table 1).
pub fn total_segments() -> usize {
    VESSELS.iter().map(|v| v.segments).sum()
}

/// The chain of vessels from the aortic root down to `key` (inclusive), each with the number of
/// its segments that lie on the path (all of them for ancestors attached at the end; `k` for a
/// child attached after segment `k`). `None` for an unknown key.
pub fn path_from_root(key: &str) -> Option<Vec<(&'static Vessel, usize)>> {
    let mut chain = Vec::new();
    let mut current = vessel(key)?;
    chain.push((current, current.segments));
    loop {
        let (parent, upto) = match current.attach {
            Attach::AorticRoot => break,
            Attach::End(p) => {
                let pv = vessel(p)?;
                (pv, pv.segments)
            }
            Attach::After(p, k) => (vessel(p)?, k),
        };
        chain.push((parent, upto));
        current = parent;
    }
    chain.reverse();
    Some(chain)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_36_vessels_and_135_segments() {
        assert_eq!(VESSELS.len(), 36);
        assert_eq!(total_segments(), 135);
    }

    #[test]
    fn keys_are_unique_and_parents_come_first() {
        for (i, v) in VESSELS.iter().enumerate() {
            assert!(VESSELS[..i].iter().all(|w| w.key != v.key), "{}", v.key);
            let parent = match v.attach {
                Attach::AorticRoot => continue,
                Attach::End(p) | Attach::After(p, _) => p,
            };
            let pi = VESSELS.iter().position(|w| w.key == parent);
            assert!(
                matches!(pi, Some(pi) if pi < i),
                "{} before {parent}",
                v.key
            );
            if let Attach::After(p, k) = v.attach {
                assert!(k >= 1 && k < vessel(p).map_or(0, |w| w.segments));
            }
        }
    }

    /// The reconstructed geometry reproduces Table 1 with R = 8μl/(πr⁴) (μ = 3.5 mPa·s) and
    /// L = 9ρl/(4πr²) (ρ = 1050 kg/m³) within the rounding of the printed radii.
    #[test]
    fn geometry_reproduces_table_r_and_l() {
        let mu = 3.5e-3;
        let rho = 1050.0;
        for v in &VESSELS {
            let r = v.radius_cm * 1e-2;
            let l = v.segment_length_cm * 1e-2;
            // Pa·s/m³ → Pa·s/ml is ×1e-6; Pa·s²/m³ → Pa·s²/ml likewise.
            let r_pa_s_ml = 8.0 * mu * l / (std::f64::consts::PI * r.powi(4)) * 1e-6;
            let l_pa_s2_ml = 9.0 * rho * l / (4.0 * std::f64::consts::PI * r * r) * 1e-6;
            let rel_r = (r_pa_s_ml / v.r_table - 1.0).abs();
            let rel_l = (l_pa_s2_ml / v.l_table - 1.0).abs();
            assert!(rel_r < 0.03, "{}: R {r_pa_s_ml} vs {}", v.key, v.r_table);
            assert!(rel_l < 0.015, "{}: L {l_pa_s2_ml} vs {}", v.key, v.l_table);
        }
    }

    #[test]
    fn path_to_femoral_runs_down_the_aorta() {
        let path = path_from_root("femoral_r").unwrap_or_default();
        let keys: Vec<_> = path.iter().map(|(v, _)| v.key).collect();
        assert_eq!(
            keys,
            [
                "asc_aorta",
                "thoracic",
                "abd_upper",
                "abd_lower",
                "iliac_r",
                "femoral_r"
            ]
        );
        let sma = path_from_root("sup_mesenteric").unwrap_or_default();
        assert_eq!(sma.get(2).map(|(v, k)| (v.key, *k)), Some(("abd_upper", 1)));
        assert!(path_from_root("nope").is_none());
    }
}
