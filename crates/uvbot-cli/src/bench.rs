//! `uvbot bench`: speed figures printed, never asserted.

use std::time::Instant;

use anyhow::Result;
use uvbot_dose::{DoseMatrix, DoseMatrixSettings};
use uvbot_mission::PlanSettings;
use uvbot_optimize::{LpSettings, Strategy};

/// A table 4 m × 2 m × 5 cm in a 8 m × 6 m room: one object of 16.6 m², sampled at `density`
/// (600 per m² ≈ 10⁴ points, 6000 ≈ 10⁵).
fn table_scene(density: f64) -> Result<uvbot_scene::Scene> {
    let src = format!(
        "name = \"bench-table\"\n[room]\nfloor_polygon_m = [[0,0],[8,0],[8,6],[0,6]]\nheight_m = 3\n\
         [sampling]\npoints_per_m2 = {density}\nseed = 1\n\
         [[objects]]\nid = \"table\"\nclass = \"table\"\nposition_m = [4, 3, 0.75]\n\
         geometry = {{ type = \"box\", size_m = [4.0, 2.0, 0.05] }}\n"
    );
    Ok(uvbot_scene::parse_scene(
        &src,
        "<bench>",
        std::path::Path::new("."),
    )?)
}

pub fn run(quick: bool) -> Result<()> {
    println!("uvbot bench — {} threads", rayon_threads());
    // 1. dose-matrix assembly on the patient ward, with and without shadows
    let ward = uvbot_scene::builtin("patient-ward").expect("built-in")?;
    let plan = uvbot_mission::plan(&ward, &PlanSettings::default(), &())?;
    let points = plan.points.positions();
    let normals = plan.points.normals();
    for occlusion in [false, true] {
        let settings = DoseMatrixSettings {
            occlusion,
            ..DoseMatrixSettings::default()
        };
        let t = Instant::now();
        let (m, stats) =
            DoseMatrix::assemble(&points, &normals, &plan.emitters, &ward, &settings, &|_| {})?;
        let secs = t.elapsed().as_secs_f64();
        println!(
            "dose matrix, patient ward, occlusion {:<5}: {} points × {} emitters = {} pairs in {:.2} s → {:.2e} pairs/s; {} nonzeros, {} rays ({:.2e} rays/s)",
            occlusion,
            points.len(),
            plan.emitters.len(),
            stats.pairs_evaluated,
            secs,
            stats.pairs_evaluated as f64 / secs,
            m.nnz(),
            stats.rays_cast,
            stats.rays_cast as f64 / secs
        );
    }
    // 2. the LP at 10⁴ and 10⁵ points: constraint generation vs the direct solve
    let sizes: &[f64] = if quick { &[150.0] } else { &[600.0, 6_000.0] };
    for &density in sizes {
        let scene = table_scene(density)?;
        let settings = PlanSettings {
            dose: DoseMatrixSettings {
                occlusion: false,
                ..DoseMatrixSettings::default()
            },
            ..PlanSettings::default()
        };
        let plan = uvbot_mission::plan(&scene, &settings, &())?;
        let problem = plan.dwell_problem();
        let mut results = Vec::new();
        for strategy in [Strategy::ConstraintGeneration, Strategy::Direct] {
            let t = Instant::now();
            let sol = uvbot_optimize::solve(
                &problem,
                &LpSettings {
                    strategy,
                    ..LpSettings::default()
                },
            )?;
            let secs = t.elapsed().as_secs_f64();
            println!(
                "LP {:>7} points × {:>5} columns, {:>9} nonzeros, {:?}: {:.2} s, {} rows in last LP, {} rounds, objective {:.6} s, {:?}",
                plan.matrix.rows,
                plan.matrix.cols,
                plan.matrix.nnz(),
                strategy,
                secs,
                sol.rows_in_lp,
                sol.rounds,
                sol.total_s,
                sol.status
            );
            results.push((secs, sol.total_s));
        }
        println!(
            "   speed-up {:.1}×, objectives differ by {:.2e} relative",
            results[1].0 / results[0].0,
            (results[0].1 - results[1].1).abs() / results[1].1
        );
    }
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
