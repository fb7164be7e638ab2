//! The fallback aims (issue 11): where the paper's 30 cm straight over the
//! surface is blocked or out of reach, the sweep tries other standoffs and
//! leans. Against the paper's aim alone, on the ward's hotspots: the
//! hotspot points no column can dose shrink, none is newly lost, and the
//! planned doses are met on the plan's own matrix.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeSet;
use uvbot_plan::{plan_where, ArmObjects, PlanSettings, Policy};

#[test]
fn fallback_aims_reach_hotspot_surface_the_papers_aim_leaves() {
    let mut scene = uvbot_scene::builtin("patient-ward").unwrap().unwrap();
    scene.points_per_m2 = 100.0;
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let plan_with = |paper_aim_only| {
        let s = PlanSettings {
            policy: Policy {
                arm_objects: ArmObjects::Hotspots,
                ..Policy::default()
            },
            paper_aim_only,
            ..Default::default()
        };
        plan_where(&scene, &s, &|q| room.admissible(q), &()).unwrap()
    };
    let (paper, richer) = (plan_with(true), plan_with(false));
    let primary = uvbot_arm::sweep::Aim::straight(scene.robot.standoff_m);
    assert!(paper.arm.segments.iter().all(|s| s.aim == primary));
    let fallback = richer
        .arm
        .segments
        .iter()
        .filter(|s| s.aim != primary)
        .count();
    let unreachable_hot = |p: &uvbot_plan::Plan| -> BTreeSet<usize> {
        p.solution
            .unreachable_rows
            .iter()
            .copied()
            .filter(|&i| p.points.points[i].hotspot)
            .collect()
    };
    let (a, b) = (unreachable_hot(&paper), unreachable_hot(&richer));
    let newly = b.difference(&a).count();
    eprintln!(
        "{fallback} of {} segments at a fallback aim; hotspot points no column can dose: {} → {} ({newly} new)",
        richer.arm.segments.len(),
        a.len(),
        b.len()
    );
    assert!(fallback > 50, "{fallback}");
    assert!(newly * 100 <= a.len(), "{newly} hotspot points lost");
    // measured: 121 → 48, none new
    assert!(b.len() * 2 <= a.len(), "{} against {}", b.len(), a.len());
    // every point taken on meets its target, on the plan's own matrix
    // (but those left short at their price, which the plan lists)
    let dose = richer.matrix.mul(&richer.solution.dwell_s);
    let out: BTreeSet<usize> = (richer.solution.unreachable_rows.iter())
        .chain(&richer.solution.short_rows)
        .copied()
        .collect();
    for (i, d) in dose.iter().enumerate() {
        if !out.contains(&i) {
            assert!(
                *d >= richer.target_j_per_m2[i] * (1.0 - 1e-6),
                "row {i}: {d}"
            );
        }
    }
}
