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

/// xorshift64: reproducible values in [0, 1) (also the other modules' tests' generator).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Stamps (row, column, value; index `n` is ground) of a random MNA-like network and its
/// size: `nodes` nodes chained to ground plus random links (the links chosen by
/// `structure_seed`, so the pattern repeats), and `sources` (at most `nodes`) voltage-source branches at nodes 0, 1, … (zero
/// diagonals). Conductances come from `values`, spread over `decades`.
fn mna_network(
    structure_seed: u64,
    values: &mut Rng,
    nodes: usize,
    sources: usize,
    decades: f64,
) -> (usize, Vec<(usize, usize, f64)>) {
    let mut links = Rng(structure_seed);
    let n = nodes + sources;
    let mut stamps = Vec::new();
    let mut conductance = |a: usize, b: usize, g: f64| {
        stamps.extend([(a, a, g), (b, b, g), (a, b, -g), (b, a, -g)]);
    };
    for i in 0..nodes {
        let g = 10f64.powf((values.next() - 0.5) * decades);
        conductance(i, if i == 0 { n } else { i - 1 }, g);
        let j = (links.next() * nodes as f64) as usize;
        let g = 10f64.powf((values.next() - 0.5) * decades);
        if j != i {
            conductance(i, j, g);
        }
    }
    for k in 0..sources {
        let (a, branch) = (k, nodes + k);
        stamps.extend([(a, branch, 1.0), (branch, a, 1.0)]);
    }
    (n, stamps)
}

/// The pattern of `stamps` and a value array filler for stamps with the same positions.
fn pattern_of(n: usize, stamps: &[(usize, usize, f64)]) -> (Pattern, Vec<EntryId>) {
    let mut b = PatternBuilder::new(n);
    let ids = stamps.iter().map(|&(r, c, _)| b.entry(r, c)).collect();
    (b.build(), ids)
}

fn values_of(pattern: &Pattern, ids: &[EntryId], stamps: &[(usize, usize, f64)]) -> Vec<f64> {
    let mut values = vec![0.0; pattern.values_len()];
    for (id, &(_, _, v)) in ids.iter().zip(stamps) {
        values[pattern.slot(*id)] += v;
    }
    values
}

/// Normwise backward error of `x` for `A·x = b` (A given by its stamps): ‖A·x − b‖∞ /
/// (‖A‖∞·‖x‖∞ + ‖b‖∞). Small whatever the conditioning when the solve is stable.
fn backward_error(n: usize, stamps: &[(usize, usize, f64)], x: &[f64], b: &[f64]) -> f64 {
    let mut residual = b[..n].to_vec();
    let mut row_sums = vec![0.0f64; n];
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    for &(r, c, v) in stamps.iter().filter(|s| s.0 < n && s.1 < n) {
        a[(r, c)] += v;
    }
    for r in 0..n {
        for c in 0..n {
            residual[r] -= a[(r, c)] * x[c];
            row_sums[r] += a[(r, c)].abs();
        }
    }
    let norm = |v: &[f64]| v[..n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    norm(&residual) / (norm(&row_sums) * norm(x) + norm(b))
}

/// Matrices of one pattern whose conductances change by up to twelve decades between
/// factorisations, so that kept pivots go bad: every solve (dense and one-hot right-hand
/// sides) is backward stable, both the
/// refactorisation and its fallback to pivoting are exercised, and factorisations cached
/// under keys keep their own values while others are made.
#[test]
fn refactorisations_stay_accurate_when_pivots_change() {
    let mut values_rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut totals = LuStats::default();
    for trial in 0..30u64 {
        let (nodes, sources) = (4 + trial as usize % 23, 1 + trial as usize % 4);
        let seed = 0x1234_5678 + trial;
        let (n, first) = mna_network(seed, &mut values_rng, nodes, sources, 6.0);
        let (pattern, ids) = pattern_of(n, &first);
        let mut lu = SparseLu::new(pattern.clone()).unwrap();
        let mut keyed = Vec::new();
        for round in 0..8u64 {
            let decades = if round % 2 == 0 { 2.0 } else { 12.0 };
            let (_, stamps) = mna_network(seed, &mut values_rng, nodes, sources, decades);
            let values = values_of(&pattern, &ids, &stamps);
            if round % 3 == 0 {
                lu.factor(&values).unwrap();
            } else {
                lu.factor_keyed((round, 0), &values).unwrap();
                keyed.push((round, stamps.clone()));
            }
            // Dense right-hand sides, and ones with a single non-zero (the solve then skips
            // zero columns).
            let lone = (values_rng.next() * n as f64) as usize;
            let b: Vec<f64> = (0..n)
                .map(|i| match round % 4 < 2 {
                    true => values_rng.next() - 0.5,
                    false => f64::from(u8::from(i == lone)),
                })
                .chain([0.0])
                .collect();
            let mut x = b.clone();
            lu.solve(&mut x).unwrap_or_else(|e| {
                panic!("trial {trial} round {round}: {e:?} {:?} {x:?}", lu.stats())
            });
            let error = backward_error(n, &stamps, &x, &b);
            assert!(
                error < 1e-13,
                "trial {trial} round {round}: backward error {error:e}"
            );
        }
        for (key, stamps) in &keyed {
            assert!(lu.activate((*key, 0)), "trial {trial}: key {key} cached");
            let b: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).chain([0.0]).collect();
            let mut x = b.clone();
            lu.solve(&mut x).unwrap();
            let error = backward_error(n, stamps, &x, &b);
            assert!(
                error < 1e-13,
                "trial {trial} key {key}: backward error {error:e}"
            );
        }
        let s = lu.stats();
        totals.refactored += s.refactored;
        totals.pivoting += s.pivoting;
        totals.pivot_fallbacks += s.pivot_fallbacks;
    }
    assert!(totals.refactored > 0, "{totals:?}");
    assert!(totals.pivot_fallbacks > 0, "{totals:?}");
    assert_eq!(totals.pivoting, 30 + totals.pivot_fallbacks, "{totals:?}");
}

/// A 2×2 system whose kept pivot becomes tiny: the refactorisation notices and pivots
/// afresh, and the answer is the exact one.
#[test]
fn tiny_kept_pivot_falls_back_to_pivoting() {
    let mut b = PatternBuilder::new(2);
    let ids = [b.entry(0, 0), b.entry(0, 1), b.entry(1, 0), b.entry(1, 1)];
    let pattern = b.build();
    let matrix = |a: f64| {
        let mut v = vec![0.0; pattern.values_len()];
        for (id, x) in ids.iter().zip([a, 1.0, 1.0, 1.0]) {
            v[pattern.slot(*id)] = x;
        }
        v
    };
    let mut lu = SparseLu::new(pattern.clone()).unwrap();
    for (a, fallbacks) in [(4.0, 0), (3.0, 0), (1e-9, 1)] {
        lu.factor(&matrix(a)).unwrap();
        assert_eq!(lu.stats().pivot_fallbacks, fallbacks, "a = {a}");
        // [[a, 1], [1, 1]]·x = [1, 2]: x0 = 1/(1 − a), x1 = 2 − x0.
        let mut x = vec![1.0, 2.0, 0.0];
        lu.solve(&mut x).unwrap();
        let x0 = 1.0 / (1.0 - a);
        assert!(
            (x[0] - x0).abs() < 1e-12 && (x[1] - (2.0 - x0)).abs() < 1e-12,
            "{x:?}"
        );
    }
    assert_eq!(lu.stats().pivoting, 2);
}

/// A matrix that factored once, then the same pattern singular (a column all zero) or not
/// finite: an error, never a panic, and a good matrix afterwards solves again.
#[test]
fn singular_and_nan_refactorisations_are_reported() {
    let mut rng = Rng(77);
    let (n, stamps) = mna_network(5, &mut rng, 6, 2, 2.0);
    let (pattern, ids) = pattern_of(n, &stamps);
    let good = values_of(&pattern, &ids, &stamps);
    let mut lu = SparseLu::new(pattern.clone()).unwrap();
    lu.factor(&good).unwrap();
    let failed = |lu: &mut SparseLu, values: &[f64]| {
        let mut x = vec![1.0; n + 1];
        lu.factor(values).and_then(|_| lu.solve(&mut x)).is_err()
    };
    let mut zero_column = good.clone();
    for (id, s) in ids.iter().zip(&stamps) {
        if s.1 == 3 {
            zero_column[pattern.slot(*id)] = 0.0;
        }
    }
    assert!(failed(&mut lu, &zero_column));
    let mut nan = good.clone();
    nan[pattern.slot(ids[0])] = f64::NAN;
    assert!(failed(&mut lu, &nan));
    let b: Vec<f64> = (0..=n).map(|i| if i < n { 1.0 } else { 0.0 }).collect();
    let mut x = b.clone();
    lu.factor(&good).unwrap();
    lu.solve(&mut x).unwrap();
    assert!(backward_error(n, &stamps, &x, &b) < 1e-13);
}

/// After enough solves the next factorisation also tries the other column ordering: it
/// keeps whichever fills less (never more than COLAMD alone on the same matrix) and counts
/// as one pivoting factorisation; a factorisation cached before is either dropped (the
/// ordering changed) or still solves correctly, and refactoring it works.
#[test]
fn other_ordering_is_tried_after_enough_solves() {
    let mut rng = Rng(4242);
    let (n, first) = mna_network(99, &mut rng, 40, 3, 3.0);
    let (pattern, ids) = pattern_of(n, &first);
    let first_values = values_of(&pattern, &ids, &first);
    let mut lu = SparseLu::new(pattern.clone()).unwrap();
    lu.factor_keyed((7, 0), &first_values).unwrap();
    let b: Vec<f64> = (0..=n).map(|i| if i < n { 1.0 } else { 0.0 }).collect();
    let mut x = b.clone();
    while lu.stats().solves < super::lu::EXPLORE_AFTER_SOLVES {
        x.copy_from_slice(&b);
        lu.solve(&mut x).unwrap();
    }
    let (_, second) = mna_network(99, &mut rng, 40, 3, 3.0);
    let values = values_of(&pattern, &ids, &second);
    lu.factor(&values).unwrap();
    assert_eq!(lu.stats().pivoting, 2, "{:?}", lu.stats());
    let (l, u) = lu.factor_nonzeros().unwrap();
    let mut colamd_only = SparseLu::new(pattern.clone()).unwrap();
    colamd_only.factor(&values).unwrap();
    let (cl, cu) = colamd_only.factor_nonzeros().unwrap();
    assert!(l + u <= cl + cu, "{l} + {u} vs COLAMD {cl} + {cu}");
    x.copy_from_slice(&b);
    lu.solve(&mut x).unwrap();
    assert!(backward_error(n, &second, &x, &b) < 1e-13);
    let reordered = l + u < cl + cu;
    assert_eq!(lu.activate((7, 0)), !reordered);
    if reordered {
        lu.factor_keyed((7, 0), &first_values).unwrap();
    }
    x.copy_from_slice(&b);
    lu.solve(&mut x).unwrap();
    assert!(backward_error(n, &first, &x, &b) < 1e-13);
    // Later factorisations refactor over the kept structure.
    lu.factor(&values).unwrap();
    assert_eq!(lu.stats().pivoting, 2, "{:?}", lu.stats());
}

/// The dense solve gives the counted solve's result bit for bit, on dense right-hand sides
/// and on one-hot ones (where the counted solve takes its by-column path).
#[test]
fn dense_solve_is_the_counted_solve_bit_for_bit() {
    let mut values = Rng(0x05ee_d0fd_e45e);
    let mut moved = 0;
    for trial in 0..30u64 {
        let (n, stamps) = mna_network(
            trial,
            &mut values,
            4 + trial as usize % 40,
            1 + trial as usize % 3,
            6.0,
        );
        let (pattern, ids) = pattern_of(n, &stamps);
        let matrix = values_of(&pattern, &ids, &stamps);
        let mut lu = SparseLu::new(pattern.clone()).unwrap();
        lu.factor(&matrix).unwrap();
        // The same matrix solving in a vector of twice the size: unknown i at entry
        // 2·(n − 1 − i) + 1, the even entries the caller's own.
        let embedding: Vec<usize> = (0..n).map(|i| 2 * (n - 1 - i) + 1).collect();
        let mut embedded = SparseLu::new_embedded(pattern, &embedding).unwrap();
        embedded.factor(&matrix).unwrap();
        moved += lu.moved_entries();
        let dense: Vec<f64> = (0..n).map(|_| values.next() * 2.0 - 1.0).collect();
        let one_hot: Vec<f64> = (0..n).map(|i| if i == n / 2 { 1.0 } else { 0.0 }).collect();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for rhs_in in [dense, one_hot] {
            let mut counted = rhs_in.clone();
            counted.push(0.0);
            let mut known_dense = counted.clone();
            lu.solve(&mut counted).unwrap();
            lu.solve_dense(&mut known_dense).unwrap();
            assert_eq!(bits(&counted), bits(&known_dense), "trial {trial}");

            let mut wide = vec![f64::NAN; 2 * n + 1];
            for (i, &e) in embedding.iter().enumerate() {
                wide[e] = rhs_in[i];
            }
            wide[2 * n] = 0.0;
            let mut wide_counted = wide.clone();
            embedded.solve(&mut wide_counted).unwrap();
            embedded.solve_dense(&mut wide).unwrap();
            assert_eq!(bits(&wide_counted), bits(&wide), "trial {trial}, embedded");
            let solved: Vec<f64> = embedding.iter().map(|&e| wide[e]).collect();
            assert_eq!(
                bits(&solved),
                bits(&counted[..n]),
                "trial {trial}, embedded"
            );
            let mut own = wide[..2 * n].iter().step_by(2);
            assert!(own.all(|v| v.is_nan()), "trial {trial}: own entries kept");
        }
    }
    assert!(moved > 0, "no trial pivoted off the diagonal");
}
