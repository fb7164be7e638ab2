use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use brute::{brute_force, brute_force_general, unreachable_by_brute_force};

/// A small random instance: `m` rows over `n` columns, 30 % zeros and
/// never an empty row; targets; lower bounds of 0 or 0.1 s.
fn random_instance(
    rng: &mut ChaCha8Rng,
    n: usize,
    m: usize,
) -> (Vec<Vec<f64>>, Vec<f64>, Vec<f64>) {
    let dense: Vec<Vec<f64>> = (0..m)
        .map(|_| {
            let mut r: Vec<f64> = (0..n)
                .map(|_| {
                    if rng.random::<f64>() < 0.3 {
                        0.0
                    } else {
                        rng.random_range(0.01..2.0)
                    }
                })
                .collect();
            if r.iter().all(|v| *v == 0.0) {
                r[rng.random_range(0..n)] = rng.random_range(0.01..2.0);
            }
            r
        })
        .collect();
    let b: Vec<f64> = (0..m).map(|_| rng.random_range(0.5..50.0)).collect();
    let lb: Vec<f64> = (0..n)
        .map(|_| if rng.random::<bool>() { 0.1 } else { 0.0 })
        .collect();
    (dense, b, lb)
}

#[test]
fn matches_brute_force_on_small_random_instances() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for case in 0..300 {
        let n = rng.random_range(1..=4);
        let m = rng.random_range(1..=7);
        let (dense, b, lb) = random_instance(&mut rng, n, m);
        let ub = vec![f64::INFINITY; n];
        let matrix = DoseMatrix::from_dense(&dense);
        let problem = DwellProblem {
            matrix: &matrix,
            target_j_per_m2: &b,
            lower_bound_s: &lb,
            upper_bound_s: &ub,
            cost: &[],
            couplings: &[],
            shortfall_price: &[],
        };
        for strategy in [Strategy::Direct, Strategy::ConstraintGeneration] {
            let settings = LpSettings {
                strategy,
                initial_rows: 1,
                rows_per_round: 1,
                ..LpSettings::default()
            };
            let sol = solve(&problem, &settings).unwrap();
            assert_eq!(sol.status, DwellStatus::Optimal);
            // no upper bounds: every row (none is empty) can be met
            assert!(sol.unreachable_rows.is_empty(), "case {case}");
            assert!(unreachable_by_brute_force(&dense, &b, &lb, &ub, &[]).is_empty());
            // the brute force over the rows the solve kept, and it must find a vertex
            let kept: Vec<usize> = (0..dense.len())
                .filter(|i| !sol.unreachable_rows.contains(i))
                .collect();
            let a_kept: Vec<Vec<f64>> = kept.iter().map(|&i| dense[i].clone()).collect();
            let b_kept: Vec<f64> = kept.iter().map(|&i| b[i]).collect();
            let reference = brute_force(&a_kept, &b_kept, &lb, &ub);
            assert!(reference.is_finite(), "case {case}: no vertex");
            assert!(
                (sol.total_s - reference).abs() <= 1e-6 * reference.max(1.0),
                "case {case} {strategy:?}: {} vs brute force {reference}",
                sol.total_s
            );
        }
    }
}

#[test]
fn infeasible_rows_are_named_and_the_rest_is_solved() {
    let dense = vec![
        vec![1.0, 0.0],
        vec![0.0, 0.0], // nothing doses this point
        vec![0.5, 2.0],
        vec![0.0, 0.0], // nor this one
    ];
    let matrix = DoseMatrix::from_dense(&dense);
    let b = [10.0, 5.0, 10.0, 1.0];
    let lb = [0.1, 0.1];
    let ub = [f64::INFINITY; 2];
    let problem = DwellProblem {
        matrix: &matrix,
        target_j_per_m2: &b,
        lower_bound_s: &lb,
        upper_bound_s: &ub,
        cost: &[],
        couplings: &[],
        shortfall_price: &[],
    };
    let sol = solve(&problem, &LpSettings::default()).unwrap();
    // the LP over the reachable rows is solved to optimality; the rest is its own result
    assert_eq!(sol.status, DwellStatus::Optimal);
    assert_eq!(sol.unreachable_rows, vec![1, 3]);
    // row 0 forces x0 = 10, then row 2 is met: 5 + 2·x1 ≥ 10 → x1 = 2.5
    assert!((sol.dwell_s[0] - 10.0).abs() < 1e-6);
    assert!((sol.dwell_s[1] - 2.5).abs() < 1e-6);
}

#[test]
fn constraint_generation_equals_the_direct_solve_on_dose_like_matrices() {
    // banded, decaying entries like a dose matrix: each point sees nearby segments
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (m, n) = (6_000, 300);
    let dense: Vec<Vec<f64>> = (0..m)
        .map(|i| {
            let centre = i as f64 / m as f64 * n as f64;
            (0..n)
                .map(|j| {
                    let d = (j as f64 - centre).abs();
                    if d < 12.0 {
                        rng.random_range(0.5..1.5) / (1.0 + d * d)
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let b: Vec<f64> = (0..m)
        .map(|i| if i % 3 == 0 { 220.0 } else { 50.0 })
        .collect();
    let lb = vec![0.1; n];
    let ub = vec![f64::INFINITY; n];
    let matrix = DoseMatrix::from_dense(&dense);
    let problem = DwellProblem {
        matrix: &matrix,
        target_j_per_m2: &b,
        lower_bound_s: &lb,
        upper_bound_s: &ub,
        cost: &[],
        couplings: &[],
        shortfall_price: &[],
    };
    let direct = solve(
        &problem,
        &LpSettings {
            strategy: Strategy::Direct,
            ..LpSettings::default()
        },
    )
    .unwrap();
    let events = std::sync::Mutex::new(Vec::new());
    let cg = solve_observed(
        &problem,
        &LpSettings {
            initial_rows: 300,
            rows_per_round: 300,
            // the working set only grows (checked below)
            drop_slack: false,
            ..LpSettings::default()
        },
        &|e| events.lock().unwrap().push(*e),
    )
    .unwrap();
    // the observer hears every round, then each of its iterations in order
    let events = events.into_inner().unwrap();
    let rounds: Vec<usize> = events
        .iter()
        .filter_map(|e| match e {
            LpEvent::Round { rows, .. } => Some(*rows),
            _ => None,
        })
        .collect();
    assert_eq!(rounds.len(), cg.rounds);
    assert!(rounds.windows(2).all(|w| w[0] < w[1]), "{rounds:?}");
    assert_eq!(rounds.last(), Some(&cg.rows_in_lp));
    let mut round = 0;
    let mut last_iteration = 0;
    let mut heard = 0;
    for e in &events {
        match *e {
            LpEvent::Round { round: r, .. } => {
                assert_eq!(r, round + 1);
                round = r;
                last_iteration = 0;
            }
            LpEvent::Iteration {
                round: r,
                iteration,
                gap_rel,
                ..
            } => {
                assert_eq!(r, round);
                assert!(iteration == 0 || iteration == last_iteration + 1);
                assert!(gap_rel.is_finite());
                last_iteration = iteration;
                heard += usize::from(iteration > 0);
            }
        }
    }
    assert_eq!(heard, cg.iterations as usize, "{events:?}");
    assert_eq!(direct.status, DwellStatus::Optimal);
    assert_eq!(cg.status, DwellStatus::Optimal);
    assert!(cg.rows_in_lp < direct.rows_in_lp);
    assert!(
        (cg.total_s - direct.total_s).abs() <= 1e-6 * direct.total_s,
        "{} vs {}",
        cg.total_s,
        direct.total_s
    );
    assert!(cg.verification.min_relative_slack >= -1e-6);
    // and with the defaults: the first working set spread over the
    // columns, slack rows dropped
    let spread = solve(&problem, &LpSettings::default()).unwrap();
    assert_eq!(spread.status, DwellStatus::Optimal);
    assert!(
        (spread.total_s - direct.total_s).abs() <= 1e-6 * direct.total_s,
        "{} vs {}",
        spread.total_s,
        direct.total_s
    );
}

#[test]
fn verification_catches_a_short_dose() {
    let matrix = DoseMatrix::from_dense(&[vec![1.0, 1.0]]);
    let problem = DwellProblem {
        matrix: &matrix,
        target_j_per_m2: &[10.0],
        lower_bound_s: &[0.1, 0.1],
        upper_bound_s: &[f64::INFINITY; 2],
        cost: &[],
        couplings: &[],
        shortfall_price: &[],
    };
    assert!(matches!(
        verify(&problem, &[4.0, 5.0], &[], 1e-6),
        Err(OptimizeError::VerificationFailed {
            what: "row",
            index: 0,
            ..
        })
    ));
    assert!(verify(&problem, &[5.0, 5.0], &[], 1e-6).is_ok());
    assert!(matches!(
        verify(&problem, &[0.05, 10.0], &[], 1e-6),
        Err(OptimizeError::VerificationFailed { what: "column", .. })
    ));
}

#[test]
fn mps_lists_every_row_column_and_bound() {
    let matrix = DoseMatrix::from_dense(&[vec![1.0, 0.0], vec![0.0, 0.0], vec![0.5, 2.0]]);
    let problem = DwellProblem {
        matrix: &matrix,
        target_j_per_m2: &[10.0, 5.0, 10.0],
        lower_bound_s: &[0.1, 0.0],
        upper_bound_s: &[f64::INFINITY, 3.0],
        cost: &[],
        couplings: &[],
        shortfall_price: &[],
    };
    let mut buf = Vec::new();
    write_mps(&problem, "t", &[1], &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.contains(" G P0\n") && text.contains(" G P2\n") && !text.contains(" G P1\n"));
    assert_eq!(text.matches(" LO BND ").count(), 2);
    assert!(text.contains(" UP BND S1 3e0\n") && !text.contains(" UP BND S0"));
    assert!(text.contains(" S1 P2 2e0\n"));
    assert!(text.trim_end().ends_with("ENDATA"));
}

#[test]
fn upper_bounds_bind_and_starved_rows_are_unreachable() {
    // row 2 could only be met with x1 = 1000 s, beyond its 60 s bound
    let dense = vec![vec![1.0, 0.1], vec![0.2, 1.0], vec![0.0, 0.01]];
    let matrix = DoseMatrix::from_dense(&dense);
    let problem = DwellProblem {
        matrix: &matrix,
        target_j_per_m2: &[10.0, 10.0, 10.0],
        lower_bound_s: &[0.1, 0.1],
        upper_bound_s: &[5.0, 60.0],
        cost: &[],
        couplings: &[],
        shortfall_price: &[],
    };
    let sol = solve(&problem, &LpSettings::default()).unwrap();
    // the LP over the reachable rows is solved to optimality; the rest is its own result
    assert_eq!(sol.status, DwellStatus::Optimal);
    assert_eq!(sol.unreachable_rows, vec![2]);
    // x0 capped at 5: row 0 needs 0.1·x1 ≥ 5 → x1 = 50; row 1: 1 + 50 ≥ 10
    let reference = brute_force(&dense[..2], &[10.0, 10.0], &[0.1, 0.1], &[5.0, 60.0]);
    assert!(
        (sol.total_s - reference).abs() < 1e-6 * reference,
        "{} vs {reference}",
        sol.total_s
    );
    assert!((sol.dwell_s[0] - 5.0).abs() < 1e-6 && (sol.dwell_s[1] - 50.0).abs() < 1e-5);
}

#[test]
fn couplings_and_costs_match_brute_force() {
    // a "stop" column covering its "segment" columns, as the mission uses
    // it: lamps on the chassis burn for the whole stop, the objective is
    // the stop time
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut checked = 0;
    let mut unreachable_seen = 0;
    for case in 0..200 {
        let parts = rng.random_range(1..=3);
        let n = parts + 1;
        let m = rng.random_range(1..=6);
        let dense: Vec<Vec<f64>> = (0..m)
            .map(|_| {
                (0..n)
                    .map(|_| {
                        if rng.random::<f64>() < 0.3 {
                            0.0
                        } else {
                            rng.random_range(0.01..2.0)
                        }
                    })
                    .collect()
            })
            .filter(|r: &Vec<f64>| r.iter().any(|v| *v > 0.0))
            .collect();
        if dense.is_empty() {
            continue;
        }
        let b: Vec<f64> = (0..dense.len())
            .map(|_| rng.random_range(0.5..20.0))
            .collect();
        let mut lb: Vec<f64> = (0..parts)
            .map(|_| if rng.random::<bool>() { 0.1 } else { 0.0 })
            .collect();
        let mut ub: Vec<f64> = (0..parts).map(|_| rng.random_range(5.0..40.0)).collect();
        let w: Vec<f64> = (0..parts).map(|_| rng.random_range(0.5..1.5)).collect();
        lb.push(lb.iter().zip(&w).map(|(l, w)| l * w).sum());
        ub.push(ub.iter().zip(&w).map(|(u, w)| u * w).sum::<f64>() + 30.0);
        let mut cost = vec![1e-3; parts];
        cost.push(1.0);
        // every other case caps the stop at its parts + 30 s (its upper bound's margin)
        let cap = (case % 2 == 1).then_some(30.0);
        let couplings = [Coupling {
            total: parts,
            parts: (0..parts).map(|j| (j, w[j])).collect(),
            cap_s: cap,
        }];
        let matrix = DoseMatrix::from_dense(&dense);
        let problem = DwellProblem {
            matrix: &matrix,
            target_j_per_m2: &b,
            lower_bound_s: &lb,
            upper_bound_s: &ub,
            cost: &cost,
            couplings: &couplings,
            shortfall_price: &[],
        };
        for strategy in [Strategy::Direct, Strategy::ConstraintGeneration] {
            let sol = solve(
                &problem,
                &LpSettings {
                    strategy,
                    initial_rows: 1,
                    rows_per_round: 1,
                    ..LpSettings::default()
                },
            )
            .unwrap();
            assert_eq!(sol.status, DwellStatus::Optimal, "case {case}");
            let mut g = vec![0.0; n];
            g[parts] = 1.0;
            for j in 0..parts {
                g[j] = -w[j];
            }
            let mut extra = vec![(g.clone(), 0.0)];
            if let Some(m) = cap {
                extra.push((g.iter().map(|v| -v).collect(), -m));
            }
            // the rows it calls unreachable are those no feasible point
            // meets alone, by the brute force
            let unmet = unreachable_by_brute_force(&dense, &b, &lb, &ub, &extra);
            assert_eq!(sol.unreachable_rows, unmet, "case {case}");
            unreachable_seen += unmet.len();
            // the brute force over the rows the solve kept (the rest is unreachable)
            let kept: Vec<usize> = (0..dense.len())
                .filter(|i| !sol.unreachable_rows.contains(i))
                .collect();
            let a_kept: Vec<Vec<f64>> = kept.iter().map(|&i| dense[i].clone()).collect();
            let b_kept: Vec<f64> = kept.iter().map(|&i| b[i]).collect();
            let want = brute_force_general(&a_kept, &b_kept, &lb, &ub, &extra, &cost);
            assert!(
                want.is_finite(),
                "case {case}: the brute force finds no vertex"
            );
            if let Some(m) = cap {
                let parts_s: f64 = (0..parts).map(|j| w[j] * sol.dwell_s[j]).sum();
                assert!(sol.dwell_s[parts] <= parts_s + m + 1e-6, "case {case}: cap");
            }
            assert!(
                (sol.total_s - want).abs() <= 1e-6 * want.max(1.0),
                "case {case} {strategy:?}: {} vs {want}",
                sol.total_s
            );
            let covered: f64 = (0..parts).map(|j| w[j] * sol.dwell_s[j]).sum();
            assert!(sol.dwell_s[parts] >= covered * (1.0 - 1e-9));
            checked += 1;
        }
    }
    assert!(checked > 200, "{checked}");
    // the draws leave some rows unreachable (targets to 20 against upper
    // bounds from 5 s): the check above was not idle
    assert!(unreachable_seen > 20, "{unreachable_seen} unreachable rows");
    // a coupling whose bounds do not cover its parts is refused
    let matrix = DoseMatrix::from_dense(&[vec![1.0, 1.0]]);
    let bad = [Coupling {
        total: 1,
        parts: vec![(0, 1.0)],
        cap_s: None,
    }];
    let problem = DwellProblem {
        matrix: &matrix,
        target_j_per_m2: &[1.0],
        lower_bound_s: &[0.5, 0.0],
        upper_bound_s: &[10.0, 10.0],
        cost: &[],
        couplings: &bad,
        shortfall_price: &[],
    };
    assert!(matches!(
        solve(&problem, &LpSettings::default()),
        Err(OptimizeError::Malformed(_))
    ));
}

/// The exported LP is the one solved: on seeded dose-like problems with
/// unreachable rows and couplings, the file read back and solved by one
/// plain clarabel solve (no screening, no constraint generation) has the
/// optimum `solve` printed, to 1e-6 relative.
#[test]
fn the_exported_lp_re_solved_from_the_file_has_the_same_optimum() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for case in 0..40 {
        let (rows, cols) = (rng.random_range(5..40), rng.random_range(2..9));
        let mut dense = vec![vec![0.0; cols + 1]; rows];
        for row in dense.iter_mut() {
            for v in row.iter_mut().take(cols) {
                if rng.random::<f64>() < 0.6 {
                    *v = rng.random_range(0.01..2.0);
                }
            }
            // the stop column (last) doses every row a little
            row[cols] = rng.random_range(0.0..0.05);
        }
        // some rows only a trickle reaches: unreachable at the bounds
        for row in dense.iter_mut().take(rows / 5) {
            for v in row.iter_mut() {
                *v *= 1e-4;
            }
        }
        let matrix = DoseMatrix::from_dense(&dense);
        let target: Vec<f64> = (0..rows).map(|_| rng.random_range(1.0..10.0)).collect();
        let mut lb: Vec<f64> = (0..cols).map(|_| rng.random_range(0.1..0.5)).collect();
        let mut ub: Vec<f64> = (0..cols).map(|_| rng.random_range(20.0..30.0)).collect();
        let cap: f64 = rng.random_range(0.0..50.0);
        lb.push(lb.iter().sum());
        ub.push(ub.iter().sum::<f64>() + cap);
        let mut cost = vec![1e-3; cols];
        cost.push(1.0);
        let couplings = [Coupling {
            total: cols,
            parts: (0..cols).map(|j| (j, 1.0)).collect(),
            cap_s: Some(cap),
        }];
        // odd cases: soft targets on about half the rows
        let price: Vec<f64> = (0..rows)
            .map(|_| {
                if case % 2 == 1 && rng.random::<bool>() {
                    rng.random_range(0.01..0.5)
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let problem = DwellProblem {
            matrix: &matrix,
            target_j_per_m2: &target,
            lower_bound_s: &lb,
            upper_bound_s: &ub,
            cost: &cost,
            couplings: &couplings,
            shortfall_price: &price,
        };
        let sol = solve(&problem, &LpSettings::default()).unwrap();
        assert_eq!(sol.status, DwellStatus::Optimal, "case {case}");
        let mut buf = Vec::new();
        write_mps(&problem, "t", &sol.unreachable_rows, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lp = read_mps(&text).unwrap();
        let soft_kept = (0..rows)
            .filter(|i| price[*i].is_finite() && !sol.unreachable_rows.contains(i))
            .count();
        assert_eq!(lp.columns.len(), cols + 1 + soft_kept);
        let (opt, _) = solve_program(&lp).unwrap_or_else(|e| panic!("case {case}: {e}"));
        let dose = matrix.mul(&sol.dwell_s);
        let penalty: f64 = (0..rows)
            .filter(|i| price[*i].is_finite() && !sol.unreachable_rows.contains(i))
            .map(|i| price[i] * (target[i] - dose[i]).max(0.0))
            .sum();
        let expected = sol.total_s + penalty;
        assert!(
            (opt - expected).abs() <= 1e-6 * expected.abs().max(1e-9),
            "case {case}: file {opt} vs printed {expected}"
        );
        // and the file holds every reachable row: without the exclusions it is infeasible
        if !sol.unreachable_rows.is_empty() && case % 2 == 0 {
            let mut all = Vec::new();
            write_mps(&problem, "t", &[], &mut all).unwrap();
            let lp = read_mps(&String::from_utf8(all).unwrap()).unwrap();
            assert!(solve_program(&lp).is_err(), "case {case}");
        }
    }
}

mod brute;
mod rows;
mod soft;
