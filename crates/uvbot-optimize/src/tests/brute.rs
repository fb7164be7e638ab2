//! The LP by brute force: vertex enumeration, for the tests to check the
//! solver against.

/// Exhaustive vertex enumeration: the optimum of a feasible bounded LP in
/// `n` variables lies at a vertex where `n` of the constraints are tight.
pub(super) fn brute_force(a: &[Vec<f64>], b: &[f64], lb: &[f64], ub: &[f64]) -> f64 {
    brute_force_general(a, b, lb, ub, &[], &vec![1.0; lb.len()])
}

/// The same with extra constraints `g·x ≥ h` and objective `cost·x`.
pub(super) fn brute_force_general(
    a: &[Vec<f64>],
    b: &[f64],
    lb: &[f64],
    ub: &[f64],
    extra: &[(Vec<f64>, f64)],
    cost: &[f64],
) -> f64 {
    let n = lb.len();
    // all constraints as g·x ≥ h
    let mut cons: Vec<(Vec<f64>, f64)> = a.iter().cloned().zip(b.iter().copied()).collect();
    cons.extend_from_slice(extra);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        cons.push((e.clone(), lb[j]));
        if ub[j].is_finite() {
            cons.push((e.iter().map(|v| -v).collect(), -ub[j]));
        }
    }
    let mut best = f64::INFINITY;
    let k = cons.len();
    let mut idx: Vec<usize> = (0..n).collect();
    loop {
        let mat = nalgebra::DMatrix::from_fn(n, n, |r, c| cons[idx[r]].0[c]);
        let rhs = nalgebra::DVector::from_fn(n, |r, _| cons[idx[r]].1);
        if let Some(x) = mat.lu().solve(&rhs) {
            let feasible = cons.iter().all(|(g, h)| {
                g.iter().zip(x.iter()).map(|(p, q)| p * q).sum::<f64>()
                    >= h - 1e-9 * h.abs().max(1.0)
            });
            if feasible {
                best = best.min(x.iter().zip(cost).map(|(p, q)| p * q).sum());
            }
        }
        // next combination
        let mut i = n;
        loop {
            if i == 0 {
                return best;
            }
            i -= 1;
            if idx[i] < k - n + i {
                idx[i] += 1;
                for t in i + 1..n {
                    idx[t] = idx[t - 1] + 1;
                }
                break;
            }
        }
    }
}

/// The rows no point of the feasible set meets, each found by the brute
/// force on that row alone (with the bounds and the extra constraints): the
/// rows a solve must call unreachable, found without its test `A_i·ub < D_i`.
pub(super) fn unreachable_by_brute_force(
    a: &[Vec<f64>],
    b: &[f64],
    lb: &[f64],
    ub: &[f64],
    extra: &[(Vec<f64>, f64)],
) -> Vec<usize> {
    let cost = vec![1.0; lb.len()];
    (0..a.len())
        .filter(|&i| brute_force_general(&a[i..=i], &b[i..=i], lb, ub, extra, &cost).is_infinite())
        .collect()
}
