//! The built-in rooms plan end to end as `uvbot plan` plans them (at a coarse density, to keep the suite fast):
//! every reachable point meets its target on the verified plan, unreachable points
//! are named, and the same seed gives byte-identical files.
#![allow(clippy::unwrap_used)]

mod common;

use uvbot_plan::{output, plan, plan_where, PlanSettings};

fn coarse(name: &str, seed: u64) -> uvbot_scene::Scene {
    let mut s = uvbot_scene::builtin(name).unwrap().unwrap();
    s.points_per_m2 = 40.0;
    s.seed = seed;
    s
}

#[test]
fn both_rooms_meet_every_reachable_target() {
    for name in uvbot_scene::BUILTIN_NAMES {
        let scene = coarse(name, 1);
        // the plan `uvbot plan` ships: only stops the base can drive to
        let room = uvbot_mission::Room::new(&scene).unwrap();
        let p = plan_where(
            &scene,
            &PlanSettings::default(),
            &|q| room.admissible(q),
            &(),
        )
        .unwrap();
        let solids = common::solids(&scene);
        let mut unreachable = vec![false; p.points.points.len()];
        for &r in &p.solution.unreachable_rows {
            unreachable[r] = true;
        }
        let mut met = 0;
        for (k, pt) in p.points.points.iter().enumerate() {
            if !unreachable[k] {
                // the solver's result on its own matrix (the matrix itself is
                // checked against physics in oracle.rs and matrix.rs)
                let dose: f64 = p
                    .matrix
                    .row(k)
                    .map(|(j, v)| v * p.solution.dwell_s[j])
                    .sum();
                assert!(
                    dose >= pt.target_j_per_m2 * (1.0 - 1e-6),
                    "{name}: point {k} {dose} < {}",
                    pt.target_j_per_m2
                );
                met += 1;
            }
        }
        // an unreachable point is one that even every column at its upper
        // bound cannot bring to target, by the dense row (no entry dropped)
        let rows: Vec<usize> = p.solution.unreachable_rows.clone();
        let dense = uvbot_dose::DoseMatrixSettings {
            relative_drop: 0.0,
            ..Default::default()
        };
        let pos: Vec<_> = rows
            .iter()
            .map(|&i| p.points.points[i].position_m)
            .collect();
        let nor: Vec<_> = rows.iter().map(|&i| p.points.points[i].normal).collect();
        let (full, _) =
            uvbot_dose::DoseMatrix::assemble(&pos, &nor, &p.emitters, &scene, &dense, &|_| {})
                .unwrap();
        for (k, &i) in rows.iter().enumerate() {
            let at_ub: f64 = full.row(k).map(|(j, v)| v * p.upper_bound_s[j]).sum();
            assert!(
                at_ub < p.points.points[i].target_j_per_m2,
                "{name}: point {i} is reachable"
            );
        }
        // how much is unreachable today, at this density: a regression fails
        let share = rows.len() as f64 / p.points.points.len() as f64;
        eprintln!(
            "{name}: {} of {} points unreachable ({:.1} %)",
            rows.len(),
            p.points.points.len(),
            100.0 * share
        );
        assert!(
            share < [0.07, 0.195][(*name == "clinic-room") as usize],
            "{name}: {:.1} % unreachable",
            100.0 * share
        );
        assert!(met + rows.len() == p.points.points.len());
        for (j, &dt) in p.solution.dwell_s.iter().enumerate() {
            assert!(
                dt >= p.lower_bound_s[j] * (1.0 - 1e-9) && dt <= p.upper_bound_s[j] * (1.0 + 1e-9)
            );
        }
        // every stop lasts at least as long as the arm sweeps there (the back
        // lamps burn throughout), and the UV time is the stops' time
        let mut arm_at = vec![0.0; p.arm.stops.len()];
        let mut stop_t = vec![f64::NAN; p.arm.stops.len()];
        for (c, col) in p.columns.iter().enumerate() {
            match *col {
                uvbot_plan::Column::Segment(k) => {
                    arm_at[p.arm.segments[k].stop] += p.solution.dwell_s[c]
                }
                uvbot_plan::Column::Stop(k) => stop_t[k] = p.solution.dwell_s[c],
            }
        }
        for (k, (a, t)) in arm_at.iter().zip(&stop_t).enumerate() {
            assert!(
                *t >= a * (1.0 - 1e-6),
                "{name}: stop {k} lasts {t} s < its sweeps' {a} s"
            );
            // and the back lamps burn alone at most max_stop_dwell_s there
            let m = scene.standards.max_stop_dwell_s;
            assert!(
                *t <= (a + m) * (1.0 + 1e-6) + 1e-6,
                "{name}: stop {k} lasts {t} s > its sweeps' {a} s + {m} s"
            );
        }
        // with no standing time allowed, every stop is exactly its sweeps
        if *name == "clinic-room" {
            let mut tight = coarse(name, 1);
            tight.standards.max_stop_dwell_s = 0.0;
            let q = uvbot_plan::plan(&tight, &PlanSettings::default(), &()).unwrap();
            let mut arm_at = vec![0.0; q.arm.stops.len()];
            for (c, col) in q.columns.iter().enumerate() {
                if let uvbot_plan::Column::Segment(k) = *col {
                    arm_at[q.arm.segments[k].stop] += q.solution.dwell_s[c];
                }
            }
            for (c, col) in q.columns.iter().enumerate() {
                if let uvbot_plan::Column::Stop(k) = *col {
                    let t = q.solution.dwell_s[c];
                    assert!(
                        (t - arm_at[k]).abs() <= 1e-6 * t.max(1.0),
                        "stop {k}: {t} vs {}",
                        arm_at[k]
                    );
                }
            }
        }
        // the arm: at every checkpoint of every segment the joints put the
        // head on its path, within limits, well-conditioned, clear of the
        // scene, the chassis and itself; timed at the LP's dwell, no joint
        // exceeds its speed limit
        let arm = uvbot_arm::Arm::for_robot(&scene.robot).unwrap();
        let thr = arm.map.settings.min_manipulability;
        for (c, col) in p.columns.iter().enumerate() {
            let uvbot_plan::Column::Segment(k) = *col else {
                continue;
            };
            let seg = &p.arm.segments[k];
            let stop = p.arm.stops[seg.stop].pose;
            let world_from_base = arm.world_from_base(&stop);
            let n = seg.joints.q.len() - 1;
            for (i, q) in seg.joints.q.iter().enumerate() {
                let want = seg.start.lerp_slerp(&seg.end, i as f64 / n as f64);
                let head =
                    world_from_base * arm.chain.flange(q).unwrap() * arm.chain.flange_from_head;
                assert!((head.translation.vector - want.translation.vector).norm() < 1e-6);
                let z = uvbot_core::Vector3::z();
                assert!((head.rotation * z).angle(&(want.rotation * z)) < 1e-6);
                assert!(arm.chain.within_limits(q));
                assert!(arm.chain.manipulability(q).unwrap() >= thr);
                // clear of the room's true solids by an exact capsule test
                // (the planner's own check samples spheres along each link)
                for c in arm.chain.link_capsules(q).unwrap() {
                    let (a, b) = (world_from_base * c.a, world_from_base * c.b);
                    let (id, d) = common::capsule_clearance(
                        &solids,
                        [a.x, a.y, a.z],
                        [b.x, b.y, b.z],
                        c.radius_m,
                    );
                    assert!(d > 0.0, "{name}: segment {k}: a link touches {id}");
                }
                let h = head.translation.vector;
                let d = common::point_clearance(&solids, [h.x, h.y, h.z]);
                assert!(
                    d >= scene.robot.clearance_m - 1e-9,
                    "{name}: head {d} m from an object"
                );
            }
            // the arm's move onto the segment, from the last one at this stop
            if k > 0 && p.arm.segments[k - 1].stop == seg.stop {
                let mut at = p.arm.segments[k - 1].joints.q_end();
                let clear = |q: &[f64; 6]| arm.is_clear(&scene, &world_from_base, &stop, q);
                for q in seg.joints.approach.iter().chain([&seg.joints.q_start()]) {
                    assert!(
                        arm.moves_clear(&at, q, &clear),
                        "{name}: transit into segment {k} collides"
                    );
                    at = *q;
                }
            }
            let dwell = p.solution.dwell_s[c];
            assert!(dwell >= seg.joints.min_dwell_s * (1.0 - 1e-9));
            for w in seg.joints.timed(dwell).windows(2) {
                for (j, joint) in arm.chain.joints.iter().enumerate() {
                    let speed = (w[1].1[j] - w[0].1[j]).abs() / (w[1].0 - w[0].0);
                    assert!(
                        speed <= joint.max_speed_rad_per_s * (1.0 + 1e-9),
                        "{name}: joint {j} at {speed} rad/s"
                    );
                }
            }
        }
    }
}

#[test]
fn same_seed_same_bytes() {
    let dir = std::env::temp_dir().join(format!("uvbot-determinism-{}", std::process::id()));
    let mut files = Vec::new();
    for run in 0..2 {
        let scene = coarse("clinic-room", 7);
        let p = plan(&scene, &PlanSettings::default(), &()).unwrap();
        let s = output::summarize(&scene, &p, 1e-3);
        let d = dir.join(run.to_string());
        output::write_plan(&scene, &p, &s, &d).unwrap();
        files.push(
            ["plan.json", "points.csv", "cards.csv"].map(|f| std::fs::read(d.join(f)).unwrap()),
        );
    }
    assert!(
        files[0] == files[1],
        "outputs differ between runs with the same seed"
    );
    std::fs::remove_dir_all(&dir).ok();
}
