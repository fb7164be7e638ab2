//! Soft targets: a closed form and the brute force of the parent module.

use super::*;

#[test]
fn a_soft_target_is_met_exactly_when_meeting_it_is_cheaper_than_its_shortfall() {
    // one point, one tube at 2 W/m², target 100 J/m²: meeting it takes 50 s,
    // leaving it short costs price × 100
    let matrix = DoseMatrix::from_dense(&[vec![2.0]]);
    for (price, met) in [(0.49, false), (0.51, true)] {
        let problem = DwellProblem {
            matrix: &matrix,
            target_j_per_m2: &[100.0],
            lower_bound_s: &[0.0],
            upper_bound_s: &[f64::INFINITY],
            cost: &[],
            couplings: &[],
            shortfall_price: &[price],
        };
        let sol = solve(&problem, &LpSettings::default()).unwrap();
        assert_eq!(sol.status, DwellStatus::Optimal);
        if met {
            assert!((sol.dwell_s[0] - 50.0).abs() < 1e-6, "{:?}", sol.dwell_s);
            assert!(sol.short_rows.is_empty());
        } else {
            assert!(sol.dwell_s[0].abs() < 1e-6, "{:?}", sol.dwell_s);
            assert_eq!(sol.short_rows, vec![0]);
            // the dual of a short row is its price
            assert!((sol.row_dual_s_per_j_m2[0] - price).abs() < 1e-6);
        }
    }
}

#[test]
fn soft_targets_match_brute_force_on_small_random_instances() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut short_seen, mut soft_met_seen) = (0, 0);
    for case in 0..200 {
        let n = rng.random_range(1..=3);
        let m = rng.random_range(1..=4);
        let (dense, b, lb) = random_instance(&mut rng, n, m);
        let ub = vec![f64::INFINITY; n];
        let price: Vec<f64> = (0..m)
            .map(|_| {
                if rng.random::<f64>() < 0.2 {
                    f64::INFINITY
                } else {
                    rng.random_range(0.05..3.0)
                }
            })
            .collect();
        let matrix = DoseMatrix::from_dense(&dense);
        let problem = DwellProblem {
            matrix: &matrix,
            target_j_per_m2: &b,
            lower_bound_s: &lb,
            upper_bound_s: &ub,
            cost: &[],
            couplings: &[],
            shortfall_price: &price,
        };
        // the reference: variables (x, u_soft), A x + u ≥ b, u ≥ 0, cost 1 and p
        let soft: Vec<usize> = (0..m).filter(|&i| price[i].is_finite()).collect();
        let vars = n + soft.len();
        let a_ref: Vec<Vec<f64>> = (0..m)
            .map(|i| {
                let mut r = dense[i].clone();
                r.extend(soft.iter().map(|&s| if s == i { 1.0 } else { 0.0 }));
                r
            })
            .collect();
        let mut lb_ref = lb.clone();
        lb_ref.extend(std::iter::repeat_n(0.0, soft.len()));
        let mut cost_ref = vec![1.0; n];
        cost_ref.extend(soft.iter().map(|&i| price[i]));
        let reference = brute_force_general(
            &a_ref,
            &b,
            &lb_ref,
            &vec![f64::INFINITY; vars],
            &[],
            &cost_ref,
        );
        assert!(reference.is_finite(), "case {case}: no vertex");
        for strategy in [Strategy::Direct, Strategy::ConstraintGeneration] {
            let settings = LpSettings {
                strategy,
                initial_rows: 1,
                rows_per_round: 1,
                ..LpSettings::default()
            };
            let sol = solve(&problem, &settings).unwrap();
            assert_eq!(sol.status, DwellStatus::Optimal, "case {case}");
            let dose = matrix.mul(&sol.dwell_s);
            let penalty: f64 = (0..m)
                .filter(|&i| price[i].is_finite())
                .map(|i| price[i] * (b[i] - dose[i]).max(0.0))
                .sum();
            let got = sol.total_s + penalty;
            assert!(
                (got - reference).abs() <= 1e-6 * reference.max(1.0),
                "case {case} {strategy:?}: {got} against brute force {reference}"
            );
            for i in 0..m {
                let d = sol.row_dual_s_per_j_m2[i];
                assert!(
                    d <= price[i] * (1.0 + 1e-6),
                    "case {case}: dual {d} > price"
                );
                if sol.short_rows.contains(&i) {
                    assert!(price[i].is_finite(), "case {case}: a hard row is short");
                    assert!(dose[i] < b[i], "case {case}: a short row is met");
                    assert!((d - price[i]).abs() <= 1e-5 * price[i], "case {case}: {d}");
                    short_seen += 1;
                } else {
                    assert!(dose[i] >= b[i] * (1.0 - 1e-6), "case {case}: row {i} unmet");
                    if price[i].is_finite() && dose[i] > 0.0 {
                        soft_met_seen += 1;
                    }
                }
            }
        }
    }
    // both outcomes occur, so that the test can fail either way
    assert!(
        short_seen > 50 && soft_met_seen > 50,
        "{short_seen} / {soft_met_seen}"
    );
}
