//! The dose matrix of an integrated plan against a dense assembly (no entry
//! dropped), and Armbot-F's grouped LP against the same LP grouped here by
//! hand.
#![allow(clippy::unwrap_used)]

use rand::{Rng, SeedableRng};
use uvbot_dose::{DoseMatrix, DoseMatrixSettings};
use uvbot_optimize::{DwellProblem, DwellStatus, LpSettings};
use uvbot_plan::{output, plan, solve_grouped, PlanSettings};

#[test]
fn the_sparse_matrix_is_the_dense_one_less_entries_under_the_drop_bound() {
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 40.0;
    let settings = PlanSettings::default();
    let p = plan(&scene, &settings, &()).unwrap();
    let dense_settings = DoseMatrixSettings {
        relative_drop: 0.0,
        ..settings.dose.clone()
    };
    let (dense, _) = DoseMatrix::assemble(
        &p.points.positions(),
        &p.points.normals(),
        &p.emitters,
        &scene,
        &dense_settings,
        &|_| {},
    )
    .unwrap();
    let summary = output::summarize(&scene, &p, settings.dose.relative_drop);
    let bound = uvbot_core::dose_j_per_m2(summary.dropped_dose_bound_mj_per_cm2);
    let x = &p.solution.dwell_s;
    let (mut kept, mut dropped) = (0usize, 0usize);
    for i in 0..dense.rows {
        let sparse: Vec<(usize, f64)> = p.matrix.row(i).collect();
        let full: Vec<(usize, f64)> = dense.row(i).collect();
        let row_max = full.iter().map(|e| e.1).fold(0.0, f64::max);
        let mut lost = 0.0;
        for &(j, v) in &full {
            match sparse.iter().find(|e| e.0 == j) {
                Some(&(_, s)) => {
                    assert!((s - v).abs() <= 1e-12 * v, "row {i} column {j}: {s} vs {v}");
                    kept += 1;
                }
                None => {
                    // under the row's threshold at assembly: relative_drop
                    // of its largest entry then, which a stop dropped since
                    // may have held
                    let below = p.matrix.drop_below_w_per_m2[i];
                    assert!(
                        v < below * (1.0 + 1e-12),
                        "row {i}: dropped {v} (largest left {row_max}), threshold {below}"
                    );
                    lost += v * x[j];
                    dropped += 1;
                }
            }
        }
        assert_eq!(
            sparse.len()
                + full
                    .iter()
                    .filter(|e| !sparse.iter().any(|s| s.0 == e.0))
                    .count(),
            full.len()
        );
        // the dose the plan leaves out is within the bound it reports
        assert!(
            lost <= bound,
            "row {i}: {lost} J/m² left out > bound {bound}"
        );
    }
    assert!(
        kept > 10_000 && dropped > 1_000,
        "{kept} kept, {dropped} dropped"
    );
}

#[test]
fn the_grouped_lp_is_the_lp_of_one_speed_per_group() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    for case in 0..60 {
        let (rows, cols) = (rng.random_range(4..30), rng.random_range(3..10));
        let dense: Vec<Vec<f64>> = (0..rows)
            .map(|_| {
                (0..cols)
                    .map(|_| {
                        if rng.random::<f64>() < 0.5 {
                            rng.random_range(0.05..2.0)
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        let matrix = DoseMatrix::from_dense(&dense);
        let target: Vec<f64> = (0..rows).map(|_| rng.random_range(1.0..10.0)).collect();
        let lb: Vec<f64> = (0..cols).map(|_| rng.random_range(0.1..0.5)).collect();
        let ub: Vec<f64> = (0..cols).map(|_| rng.random_range(20.0..40.0)).collect();
        let groups: Vec<(usize, f64)> = (0..cols)
            .map(|_| (rng.random_range(0..3), rng.random_range(0.05..0.2)))
            .collect();
        let problem = DwellProblem {
            matrix: &matrix,
            target_j_per_m2: &target,
            lower_bound_s: &lb,
            upper_bound_s: &ub,
            cost: &[],
            couplings: &[],
            shortfall_price: &[],
        };
        let lp = LpSettings::default();
        let sol = solve_grouped(&problem, &groups, &lp, &|_| {}, &[]).unwrap();
        assert_eq!(sol.status, DwellStatus::Optimal, "case {case}");
        // one speed per group: dwell / weight is the group's one variable
        for j in 0..cols {
            for k in 0..cols {
                if groups[j].0 == groups[k].0 {
                    let (sj, sk) = (sol.dwell_s[j] / groups[j].1, sol.dwell_s[k] / groups[k].1);
                    assert!(
                        (sj - sk).abs() <= 1e-9 * sj.max(1.0),
                        "case {case}: {sj} vs {sk}"
                    );
                }
            }
        }
        // the same LP grouped by hand: one column per group, A·w summed, the
        // bounds the tightest of its columns', the cost Σ w
        let ids: Vec<usize> = {
            let mut v: Vec<usize> = groups.iter().map(|g| g.0).collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let gi = |j: usize| ids.iter().position(|&g| g == groups[j].0).unwrap();
        let mut a = vec![vec![0.0; ids.len()]; rows];
        let (mut glb, mut gub, mut gcost) = (
            vec![0.0f64; ids.len()],
            vec![f64::INFINITY; ids.len()],
            vec![0.0; ids.len()],
        );
        for j in 0..cols {
            let (g, w) = (gi(j), groups[j].1);
            for i in 0..rows {
                a[i][g] += dense[i][j] * w;
            }
            glb[g] = glb[g].max(lb[j] / w);
            gub[g] = gub[g].min(ub[j] / w);
            gcost[g] += w;
        }
        for g in 0..ids.len() {
            gub[g] = gub[g].max(glb[g]);
        }
        let gm = DoseMatrix::from_dense(&a);
        let by_hand = uvbot_optimize::solve(
            &DwellProblem {
                matrix: &gm,
                target_j_per_m2: &target,
                lower_bound_s: &glb,
                upper_bound_s: &gub,
                cost: &gcost,
                couplings: &[],
                shortfall_price: &[],
            },
            &lp,
        )
        .unwrap();
        assert_eq!(
            sol.unreachable_rows, by_hand.unreachable_rows,
            "case {case}"
        );
        assert!(
            (sol.total_s - by_hand.total_s).abs() <= 1e-6 * by_hand.total_s.max(1.0),
            "case {case}: {} vs {}",
            sol.total_s,
            by_hand.total_s
        );
        // tying columns can only cost time: never below the free LP
        let free = uvbot_optimize::solve(&problem, &lp).unwrap();
        if free.unreachable_rows == sol.unreachable_rows {
            assert!(sol.total_s >= free.total_s * (1.0 - 1e-6), "case {case}");
        }
    }
}
