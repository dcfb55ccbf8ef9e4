//! Unit tests of the pattern and the sparse LU against a dense reference (nalgebra).

use super::*;

/// Dense reference: Gaussian elimination with partial pivoting (nalgebra).
fn dense_solve(n: usize, entries: &[(usize, usize, f64)], b: &[f64]) -> Vec<f64> {
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    for &(r, c, v) in entries {
        a[(r, c)] += v;
    }
    let x = a
        .lu()
        .solve(&nalgebra::DVector::from_column_slice(b))
        .unwrap();
    x.iter().copied().collect()
}

#[test]
fn sparse_lu_matches_dense_on_mna_with_zero_diagonal() {
    // 1 V source (branch 2) into R1 (n0-n1) and R2 (n1-gnd): zero diagonal at the branch row.
    let n = 3;
    let ground = n;
    let mut b = PatternBuilder::new(n);
    let stamps = [
        (0, 0, 1e-3),
        (0, 1, -1e-3),
        (1, 0, -1e-3),
        (1, 1, 1e-3 + 5e-4),
        (1, ground, 0.0),
        (0, 2, 1.0),
        (2, 0, 1.0),
    ];
    let ids: Vec<_> = stamps.iter().map(|&(r, c, _)| b.entry(r, c)).collect();
    let pattern = b.build();
    let mut values = vec![0.0; pattern.values_len()];
    for (id, &(_, _, v)) in ids.iter().zip(&stamps) {
        values[pattern.slot(*id)] += v;
    }
    let mut lu = SparseLu::new(pattern).unwrap();
    lu.factor(&values).unwrap();
    let mut rhs = vec![0.0, 0.0, 1.0, 0.0];
    lu.solve(&mut rhs).unwrap();
    let dense: Vec<_> = stamps
        .iter()
        .filter(|s| s.0 < n && s.1 < n)
        .copied()
        .collect();
    let expect = dense_solve(n, &dense, &[0.0, 0.0, 1.0]);
    for (x, e) in rhs.iter().zip(&expect) {
        assert!((x - e).abs() < 1e-12, "{x} vs {e}");
    }
    // v(n1) = 1 V · 2k/(1k+2k)
    assert!((rhs[1] - 2.0 / 3.0).abs() < 1e-12);
}

/// Random resistor networks with voltage-source branches (zero diagonals, so rows must
/// pivot) solve as the dense reference does, and repeated keyed factorisations reuse.
#[test]
fn random_mna_systems_match_dense_solutions() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for trial in 0..40 {
        let nodes = 3 + trial % 17;
        let sources = 1 + trial % 3;
        let n = nodes + sources;
        let mut stamps: Vec<(usize, usize, f64)> = Vec::new();
        let conductance = |a: usize, b: usize, g: f64, out: &mut Vec<_>| {
            out.push((a, a, g));
            out.push((b, b, g));
            out.push((a, b, -g));
            out.push((b, a, -g));
        };
        for i in 0..nodes {
            // A chain to ground keeps the network connected, plus random extra links.
            let g = 10f64.powf(next() * 6.0 - 3.0);
            conductance(i, if i == 0 { n } else { i - 1 }, g, &mut stamps);
            let j = (next() * nodes as f64) as usize;
            if j != i {
                conductance(i, j, 10f64.powf(next() * 6.0 - 3.0), &mut stamps);
            }
        }
        for k in 0..sources {
            let (a, branch) = (k, nodes + k);
            stamps.push((a, branch, 1.0));
            stamps.push((branch, a, 1.0));
        }
        let mut b = PatternBuilder::new(n);
        let ids: Vec<_> = stamps.iter().map(|&(r, c, _)| b.entry(r, c)).collect();
        let pattern = b.build();
        let mut values = vec![0.0; pattern.values_len()];
        for (id, &(_, _, v)) in ids.iter().zip(&stamps) {
            values[pattern.slot(*id)] += v;
        }
        let rhs_in: Vec<f64> = (0..n).map(|_| next() * 2.0 - 1.0).collect();
        let dense: Vec<_> = stamps
            .iter()
            .filter(|s| s.0 < n && s.1 < n)
            .copied()
            .collect();
        let expect = dense_solve(n, &dense, &rhs_in);
        let mut lu = SparseLu::new(pattern).unwrap();
        lu.factor_keyed((1, 0), &values).unwrap();
        for _ in 0..2 {
            assert!(lu.activate((1, 0)));
            let mut rhs = rhs_in.clone();
            rhs.push(0.0);
            lu.solve(&mut rhs).unwrap();
            let scale = expect.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (x, e) in rhs.iter().zip(&expect) {
                assert!((x - e).abs() <= 1e-9 * scale, "trial {trial}: {x} vs {e}");
            }
        }
    }
}

#[test]
fn singular_matrix_is_reported_not_panicked() {
    let mut b = PatternBuilder::new(2);
    let e = b.entry(0, 1);
    let pattern = b.build();
    let mut values = vec![0.0; pattern.values_len()];
    values[pattern.slot(e)] = 1.0;
    let mut lu = SparseLu::new(pattern).unwrap();
    let result = lu.factor(&values).and_then(|_| {
        let mut rhs = vec![1.0, 1.0, 0.0];
        lu.solve(&mut rhs)
    });
    assert!(result.is_err());
}
