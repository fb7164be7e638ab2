//! Stops where only the back lamps work (issue 11): offered beside the
//! arm's stops, they never lengthen the plan, take on no point the arm's
//! stops cannot dose, and each one kept is given at least the time it is
//! worth; on the ward, Armbot-H's plan (hotspots swept) gets shorter.
#![allow(clippy::unwrap_used)]

use uvbot_plan::{plan_where, ArmObjects, LampStops, PlanSettings, Policy, LAMP_STOP_WORTH_S};

#[test]
fn lamp_only_stops_shorten_the_plan_and_take_on_nothing_new() {
    let mut scene = uvbot_scene::builtin("patient-ward").unwrap().unwrap();
    scene.points_per_m2 = 100.0;
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let plan_with = |lamp_stops| {
        let s = PlanSettings {
            policy: Policy {
                arm_objects: ArmObjects::Hotspots,
                lamp_stops,
                ..Policy::default()
            },
            ..Default::default()
        };
        plan_where(&scene, &s, &|q| room.admissible(q), &()).unwrap()
    };
    let (off, on) = (plan_with(LampStops::Off), plan_with(LampStops::Offered));
    let lamp_only: Vec<usize> = (0..on.arm.stops.len())
        .filter(|&k| on.arm.stops[k].object.is_none())
        .collect();
    assert!(off.arm.stops.iter().all(|s| s.object.is_some()));
    assert!(!lamp_only.is_empty(), "no lamp-only stop kept");
    // the arm's stops at the paper's aim are the same, in the same order,
    // lamp-only ones after (stops with only fallback-aim segments are the
    // LP's to drop, as lamp-only ones)
    let primary = uvbot_arm::sweep::Aim::straight(scene.robot.standoff_m);
    let paper_stops = |p: &uvbot_plan::Plan| {
        let mut k: Vec<usize> = p
            .arm
            .segments
            .iter()
            .filter(|s| s.aim == primary)
            .map(|s| s.stop)
            .collect();
        k.dedup();
        k.iter().map(|&k| p.arm.stops[k]).collect::<Vec<_>>()
    };
    assert_eq!(paper_stops(&on), paper_stops(&off));
    let first_lamp_only = on
        .arm
        .stops
        .iter()
        .position(|s| s.object.is_none())
        .unwrap();
    assert!(on.arm.stops[first_lamp_only..]
        .iter()
        .all(|s| s.object.is_none()));
    // each kept one is worth its drive
    for (c, col) in on.columns.iter().enumerate() {
        if let uvbot_plan::Column::Stop(k) = *col {
            if lamp_only.contains(&k) {
                assert!(
                    on.solution.dwell_s[c] >= LAMP_STOP_WORTH_S,
                    "{}",
                    on.solution.dwell_s[c]
                );
            }
        }
    }
    // the same points are taken on (up to entries dropped below 1e-3 of a
    // row's largest, which the lamp-only columns can change)
    let a: std::collections::BTreeSet<_> = off.solution.unreachable_rows.iter().collect();
    let b: std::collections::BTreeSet<_> = on.solution.unreachable_rows.iter().collect();
    let differ = a.symmetric_difference(&b).count();
    assert!(
        differ * 200 <= a.len().max(1) + 200,
        "{differ} rows differ of {}",
        a.len()
    );
    // every point taken on meets its target, on the plan's own matrix
    let dose = on.matrix.mul(&on.solution.dwell_s);
    for (i, d) in dose.iter().enumerate() {
        if !b.contains(&i) {
            assert!(*d >= on.target_j_per_m2[i] * (1.0 - 1e-6), "row {i}: {d}");
        }
    }
    // never longer (a superset of columns on the same rows), here shorter
    let (t_off, t_on) = (off.uv_time_s(), on.uv_time_s());
    eprintln!(
        "Armbot-H plan of the ward: {t_off:.0} s without lamp-only stops, {t_on:.0} s with {}",
        lamp_only.len()
    );
    assert!(t_on <= t_off * (1.0 + 1e-3), "{t_on} > {t_off}");
    assert!(t_on < 0.95 * t_off, "{t_on} vs {t_off}");
}

#[test]
fn offered_stops_are_kept_only_where_worth_it_and_swept_whole() {
    // Armbot-H with the other objects' stops offered: the bed's stops reach
    // the rails, which the rails' own stops leave out
    let mut scene = uvbot_scene::builtin("patient-ward").unwrap().unwrap();
    scene.points_per_m2 = 100.0;
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let plan_with = |arm_objects| {
        let s = PlanSettings {
            policy: Policy {
                arm_objects,
                ..Policy::default()
            },
            ..Default::default()
        };
        plan_where(&scene, &s, &|q| room.admissible(q), &()).unwrap()
    };
    let (own, offered) = (
        plan_with(ArmObjects::Hotspots),
        plan_with(ArmObjects::Offered),
    );
    let robot = &scene.robot;
    let mut kept = 0;
    for (c, col) in offered.columns.iter().enumerate() {
        match *col {
            uvbot_plan::Column::Stop(k) => {
                let Some(o) = offered.arm.stops[k].object else {
                    continue;
                };
                if !scene.objects[o].hotspot {
                    kept += 1;
                    assert!(offered.solution.dwell_s[c] >= LAMP_STOP_WORTH_S);
                }
            }
            uvbot_plan::Column::Segment(j) => {
                // every segment of a kept stop is swept, at most at the head's speed cap
                let s = &offered.arm.segments[j];
                let floor = (s.length_m() / robot.max_head_speed_m_per_s)
                    .max(scene.standards.min_segment_dwell_s);
                assert!(offered.solution.dwell_s[c] >= floor * (1.0 - 1e-9));
            }
        }
    }
    assert!(kept > 0, "no offered stop kept");
    // hotspot points: the offered stops take on more, never fewer
    let unreachable_hot = |p: &uvbot_plan::Plan| {
        p.solution
            .unreachable_rows
            .iter()
            .filter(|&&i| p.points.points[i].hotspot)
            .copied()
            .collect::<std::collections::BTreeSet<_>>()
    };
    let (a, b) = (unreachable_hot(&own), unreachable_hot(&offered));
    let newly = b.difference(&a).count();
    eprintln!(
        "offered stops kept: {kept}; hotspot points no column can dose: {} → {} ({newly} new)",
        a.len(),
        b.len()
    );
    assert!(newly * 100 <= a.len(), "{newly} hotspot points lost");
    // 121 → 60 before the fallback aims, which leave the hotspots' own
    // stops 48 (the offered ones take 36); 49 → 38 with the closed-form IK;
    // 64 → 52 with stops turned on keeping the localization clearance
    assert!(
        b.len() * 6 <= a.len() * 5,
        "{} against {}",
        b.len(),
        a.len()
    );
    // other surfaces: nothing taken on that the hotspots' own stops cannot dose
    let taken_other = |p: &uvbot_plan::Plan| {
        (0..p.points.points.len())
            .filter(|i| !p.points.points[*i].hotspot && p.target_j_per_m2[*i] > 0.0)
            .filter(|i| p.solution.unreachable_rows.binary_search(i).is_err())
            .collect::<std::collections::BTreeSet<_>>()
    };
    let extra = taken_other(&offered).difference(&taken_other(&own)).count();
    assert!(
        extra * 100 <= taken_other(&own).len(),
        "{extra} other points taken on"
    );
}

#[test]
fn the_plans_lp_solved_again_gives_its_optimum() {
    // Armbot-H on the clinic: rows not taken on, priced hotspot rows and
    // dropped stops; Plan::dwell_problem is the LP the plan solved, so a
    // fresh solve of it finds the same optimum (export-lp writes it)
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 100.0;
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let s = PlanSettings {
        policy: Policy {
            arm_objects: ArmObjects::Offered,
            ..Policy::default()
        },
        ..Default::default()
    };
    let plan = plan_where(&scene, &s, &|q| room.admissible(q), &()).unwrap();
    let priced = plan
        .shortfall_price
        .iter()
        .filter(|p| p.is_finite())
        .count();
    let not_taken = (0..plan.target_j_per_m2.len())
        .filter(|&i| plan.target_j_per_m2[i] > 0.0 && plan.lp_target_j_per_m2[i] == 0.0)
        .count();
    assert!(
        priced > 0 && not_taken > 0,
        "{priced} priced, {not_taken} not taken"
    );
    let again = uvbot_optimize::solve(&plan.dwell_problem(), &s.lp).unwrap();
    let (a, b) = (plan.solution.total_s, again.total_s);
    assert!(
        (a - b).abs() <= 1e-5 * a,
        "{a} s planned, {b} s solved again"
    );
}
