//! The linear controlled sources, all constant stamps (set up once, never loaded):
//!
//! | element | unknowns | stamp |
//! |---|---|---|
//! | `E` gain μ, branch j | `v_a − v_b − μ·(v_c − v_d) = 0` | incidence of j; −μ at (j,c), +μ at (j,d) |
//! | `G` gm | current gm·(v_c − v_d) from a through it to b | +gm (a,c), −gm (a,d), −gm (b,c), +gm (b,d) |
//! | `F` gain β, control branch k | current β·i_k from a through it to b | +β (a,k), −β (b,k) |
//! | `H` r, branch j, control branch k | `v_a − v_b − r·i_k = 0` | incidence of j; −r at (j,k) |
//!
//! `c`, `d` are the controlling nodes; `k` the branch unknown of the controlling element.

use super::Setup;
use crate::analysis::system::numbering::Unknowns;
use crate::circuit::Circuit;

/// Stamp every controlled source into the setup's constants.
pub fn setup(circuit: &Circuit, unknowns: &Unknowns, setup: &mut Setup) -> Result<(), String> {
    for (k, e) in circuit.vcvs.iter().enumerate() {
        let j = unknowns.vcvs_base + k;
        setup.incidence(setup.terminals(&e.nodes), j);
        let [c, d] = e.control.map(|n| setup.unknown(n));
        setup.constant(j, c, -e.gain);
        setup.constant(j, d, e.gain);
    }
    for g in &circuit.vccs {
        let t = setup.terminals(&g.nodes);
        let [c, d] = g.control.map(|n| setup.unknown(n));
        for (row, sign) in [(t.a, 1.0), (t.b, -1.0)] {
            setup.constant(row, c, sign * g.gain);
            setup.constant(row, d, -sign * g.gain);
        }
    }
    let control = |name: &str, source| {
        unknowns
            .branch_of(source)
            .ok_or_else(|| format!("{name}: its controlling element has no branch current"))
    };
    for f in &circuit.cccs {
        let t = setup.terminals(&f.nodes);
        let k = control(&f.name, f.source)?;
        setup.constant(t.a, k, f.gain);
        setup.constant(t.b, k, -f.gain);
    }
    for (i, h) in circuit.ccvs.iter().enumerate() {
        let j = unknowns.ccvs_base + i;
        setup.incidence(setup.terminals(&h.nodes), j);
        let k = control(&h.name, h.source)?;
        setup.constant(j, k, -h.gain);
    }
    Ok(())
}
