//! Spots (issue 11, `--spots`): column generation by the LP's duals. On the
//! ward they shorten Armbot-H's plan, take on no point the sweeps cannot
//! dose, meet every target, hold each spot at least Δt, and every spot is
//! where its joints put the head (the chain's forward kinematics, from
//! the stop it is worked from).
#![allow(clippy::unwrap_used)]

use uvbot_plan::{plan_where, Column, LampStops, PlanSettings, Policy, Spots};

#[test]
fn spots_shorten_the_plan_on_the_same_points_and_stand_where_the_joints_put_the_head() {
    let mut scene = uvbot_scene::builtin("patient-ward").unwrap().unwrap();
    scene.points_per_m2 = 100.0;
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let plan_with = |spots| {
        let s = PlanSettings {
            policy: Policy::armbot_h(LampStops::Offered, spots),
            ..Default::default()
        };
        plan_where(&scene, &s, &|q| room.admissible(q), &()).unwrap()
    };
    let (off, on) = (plan_with(Spots::Off), plan_with(Spots::Offered));
    let spots: Vec<usize> = (0..on.arm.segments.len())
        .filter(|&j| on.arm.segments[j].is_spot())
        .collect();
    assert!(off.arm.segments.iter().all(|s| !s.is_spot()));
    assert!(spots.len() >= 10, "{} spots kept", spots.len());
    // the same points taken on, each at its target on the plan's own matrix
    assert_eq!(on.solution.unreachable_rows, off.solution.unreachable_rows);
    let dose = on.matrix.mul(&on.solution.dwell_s);
    for (i, d) in dose.iter().enumerate() {
        let out = on.solution.unreachable_rows.binary_search(&i).is_ok()
            || on.solution.short_rows.contains(&i);
        assert!(
            out || *d >= on.target_j_per_m2[i] * (1.0 - 1e-6),
            "row {i}: {d}"
        );
    }
    // shorter (measured 22 % on this coarse ward, 6 880 -> 5 368 s, before
    // stops were turned on keeping the localization clearance; 3.4 % with
    // it, 9 128 -> 8 817 s: the left aisle's stops, where spots saved most,
    // are gone)
    let (t_off, t_on) = (off.uv_time_s(), on.uv_time_s());
    eprintln!(
        "Armbot-H plan of the ward at 100 points/m²: {t_off:.0} s, {t_on:.0} s with {} spots",
        spots.len()
    );
    assert!(t_on < 0.98 * t_off, "{t_on} vs {t_off}");
    // each spot held still, at least Δt, after its stop's other segments,
    // where the chain's FK at its joints puts the head
    let chain = uvbot_arm::Arm::for_robot(&scene.robot).unwrap().chain;
    let min_dwell = scene.standards.min_segment_dwell_s;
    for (c, col) in on.columns.iter().enumerate() {
        let Column::Segment(j) = *col else { continue };
        let s = &on.arm.segments[j];
        if !s.is_spot() {
            continue;
        }
        assert!(on.solution.dwell_s[c] >= min_dwell * (1.0 - 1e-6));
        assert_eq!(s.start, s.end);
        let next = on.arm.segments.get(j + 1);
        assert!(
            next.is_none_or(|n| n.stop != s.stop || n.is_spot()),
            "spot {j} amid sweeps"
        );
        let chassis = on.arm.stops[s.stop].pose.to_isometry();
        for q in &s.joints.q {
            let head = chassis * chain.head_in_chassis(q).unwrap();
            let gap = (head.translation.vector - s.start.translation.vector).norm();
            assert!(gap < 1e-6, "spot {j}: head {gap} m off");
            let (z, z0) = (
                head.rotation * uvbot_core::Vector3::z(),
                s.start.rotation * uvbot_core::Vector3::z(),
            );
            assert!(
                z.angle(&z0) < 1e-6,
                "spot {j}: facing {} rad off",
                z.angle(&z0)
            );
            let (x, x0) = (
                head.rotation * uvbot_core::Vector3::x(),
                s.start.rotation * uvbot_core::Vector3::x(),
            );
            assert!(x.dot(&x0).abs() > 1.0 - 1e-9, "spot {j}: tubes turned");
        }
    }
}
