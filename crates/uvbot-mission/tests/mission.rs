#![allow(clippy::unwrap_used)]
//! The three robots on the clinic room: every pose driven, at every control
//! step, is clear of the room's true geometry by an exact test apart from the
//! planner's grid (parry's shapes: the chassis as a box against each object
//! as a box or a cylinder, and against the walls); the tour visits every
//! stop once; the believed state carries over; the true robot, driven on
//! its estimate, stays within centimetres; the same seed gives the same
//! mission. The figures are pinned in `headline.rs`.

mod common;

use common::{chassis_hits, solids};
use uvbot_core::Pose2;
use uvbot_mission::{run, MissionSettings, RobotKind, Room};
use uvbot_nav::dwa::LegStatus;

#[test]
fn three_robots_on_the_clinic_room() {
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 40.0;
    let room = Room::new(&scene).unwrap();
    let solids = solids(&scene);
    assert_eq!(chassis_hits(&scene, &solids, &room.start), None);
    // the oracle sees a collision where there is one
    let desk = scene.objects[scene.object_index("desk").unwrap()]
        .world_from_object
        .translation
        .vector;
    assert!(chassis_hits(&scene, &solids, &Pose2::new(desk.x, desk.y, 0.0)).is_some());
    assert!(chassis_hits(&scene, &solids, &Pose2::new(0.1, 2.0, 0.0)).is_some());
    let settings = MissionSettings {
        trajectory_every: 1,
        ..MissionSettings::default()
    };
    for robot in RobotKind::ALL {
        let m = run(&scene, &room, robot, &settings, &()).unwrap();
        // the loop starts and ends at the start and visits every stop once
        let mut visited: Vec<usize> = m.legs.iter().map(|l| l.to).collect();
        assert_eq!(visited.pop(), Some(0));
        visited.sort_unstable();
        assert_eq!(
            visited,
            (1..=m.stops.len()).collect::<Vec<_>>(),
            "{robot:?}"
        );
        let mut poses = 0;
        for leg in &m.legs {
            for p in &leg.trajectory {
                if let Some(what) = chassis_hits(&scene, &solids, p) {
                    panic!("{robot:?}: the chassis at {p:?} touches {what}");
                }
                poses += 1;
            }
            if leg.status == LegStatus::Reached {
                let (dx, dy) = (leg.end.x_m - leg.goal.x_m, leg.end.y_m - leg.goal.y_m);
                assert!(dx.hypot(dy) <= 0.05, "{robot:?}: {} m off", dx.hypot(dy));
            }
        }
        // consecutive control steps are close: no pose was skipped (one
        // step at full speed is the longest)
        let longest = settings.dwa.max_speed_m_per_s / settings.dwa.control_rate_hz;
        for leg in &m.legs {
            for w in leg.trajectory.windows(2) {
                assert!(w[1].distance(&w[0]) <= longest + 1e-9, "{robot:?}: a jump");
            }
        }
        eprintln!("{robot:?}: {poses} poses clear");
        // the robot drove on its estimate; the true robot stayed close
        let t = m.truth.as_ref().expect("localization is on by default");
        let l = &t.localization;
        assert!(
            2 * l.control_steps >= poses,
            "{robot:?}: {poses} poses, {l:?}"
        );
        assert!(
            l.error_mean_m < 0.08 && l.error_p95_m < 0.15,
            "{robot:?}: {l:?}"
        );
        assert!(l.amcl_updates > 10 && l.lost_steps == 0, "{robot:?}: {l:?}");
        assert!(
            t.stop_error_m.iter().all(|e| *e < 0.2),
            "{robot:?}: {:?}",
            t.stop_error_m
        );
        assert_eq!(t.stop_error_m.len(), m.stops.len() - m.missed_stops);
        // cards at the true poses: a few centimetres cost at most one card
        assert!(
            t.coverage.hotspot_cards_ok + 1 >= m.coverage.hotspot_cards_ok,
            "{robot:?}"
        );
        assert!((t.area.hotspot_share_true - t.area.hotspot_share_planned).abs() < 0.05);
        // the believed state carries over: each leg starts where the last ended
        assert_eq!(m.legs[0].trajectory[0], room.start);
        for w in m.legs.windows(2) {
            assert_eq!(w[1].trajectory[0], w[0].end);
        }
        // ET is its parts; the lamps' light is conserved: the energy the
        // surfaces take in (Σ area × dose) is at most what the lamps emit
        let tb = &m.time;
        let parts =
            tb.arm_sweeping_s + tb.lamps_alone_s + tb.driving_s + tb.arm_transit_s + tb.paused_s;
        assert!(
            (parts - m.execution_time_s()).abs() < 1e-6 * m.execution_time_s(),
            "{robot:?}"
        );
        assert!(
            (tb.arm_sweeping_s + tb.lamps_alone_s - m.uv_time_s()).abs() < 1e-6 * m.uv_time_s()
        );
        let cloud = m.dose_cloud.as_ref().unwrap();
        let absorbed: f64 = cloud
            .points
            .points
            .iter()
            .zip(&cloud.dose_j_per_m2)
            .map(|(p, d)| p.area_m2 * d)
            .sum();
        let e = &m.energy;
        assert!(
            absorbed > 0.0 && absorbed < e.emitted_j(),
            "{robot:?}: {absorbed} J of {}",
            e.emitted_j()
        );
        let needed: f64 = cloud
            .points
            .points
            .iter()
            .map(|p| p.area_m2 * p.target_j_per_m2)
            .sum();
        assert!((e.needed_j - needed).abs() < 1e-9 * needed);
        eprintln!(
            "{robot:?}: emitted {:.0} kJ, surfaces took {:.1} kJ, targets need {:.1} kJ",
            e.emitted_j() / 1e3,
            absorbed / 1e3,
            needed / 1e3
        );
        // same seed, same mission, byte for byte
        let again = run(&scene, &room, robot, &settings, &()).unwrap();
        assert_eq!(
            serde_json::to_string(&m).unwrap(),
            serde_json::to_string(&again).unwrap()
        );
    }
}

#[test]
fn built_in_rooms_leave_every_free_stop_reachable() {
    // a stop the arm planner may choose (chassis free by the exact test) must
    // be one the base can drive to: no enclosed pockets in the built-in rooms
    for name in uvbot_scene::BUILTIN_NAMES {
        let scene = uvbot_scene::builtin(name).unwrap().unwrap();
        let room = Room::new(&scene).unwrap();
        let footprints: Vec<_> = scene
            .objects
            .iter()
            .flat_map(|o| uvbot_arm::stops::object_footprint(o, scene.robot.chassis_size_m.z))
            .collect();
        let (mut free, mut grid_free, mut connected, mut admissible) = (0, 0, 0, 0);
        for i in 0..60 {
            for j in 0..60 {
                for h in 0..8 {
                    let p = uvbot_core::Pose2 {
                        x_m: 0.1 * i as f64,
                        y_m: 0.1 * j as f64,
                        yaw_rad: h as f64 * std::f64::consts::FRAC_PI_4,
                    };
                    if !uvbot_arm::stops::chassis_is_free(&scene, &footprints, &p, 0.05) {
                        continue;
                    }
                    free += 1;
                    grid_free += usize::from(!room.footprint.collides(
                        &room.map,
                        &room.field,
                        p.x_m,
                        p.y_m,
                        p.yaw_rad,
                    ));
                    connected += usize::from(room.near_connected(p.x_m, p.y_m));
                    admissible += usize::from(room.admissible(&p));
                }
            }
        }
        assert!(free > 500, "{name}: {free}");
        assert_eq!(
            grid_free, free,
            "{name}: the grid refuses poses the exact test accepts"
        );
        assert_eq!(
            connected, free,
            "{name}: free stops in pockets the base cannot drive into"
        );
        // the controller parks straight along a stop's heading; most free
        // stops allow that
        assert!(
            admissible * 10 >= free * 8,
            "{name}: only {admissible} of {free} stops can be parked on"
        );
    }
}

fn clinic_with_room_lines(extra: &str) -> Result<uvbot_scene::Scene, uvbot_scene::SceneError> {
    let src = uvbot_scene::builtin_source("clinic-room").unwrap();
    let src = src.replacen("height_m = 2.7\n", &format!("height_m = 2.7\n{extra}"), 1);
    uvbot_scene::parse_scene(&src, "clinic-test.toml", std::path::Path::new("."))
}

#[test]
fn start_pose_in_collision_or_off_the_floor_is_a_clear_error() {
    // on the exam table (x 2.35–3.0, y 1.7–3.5)
    let scene =
        clinic_with_room_lines("start_pose = { position_m = [2.6, 2.6], yaw_deg = 90 }\n").unwrap();
    let e = Room::new(&scene)
        .err()
        .expect("start in collision must be refused");
    let msg = e.to_string();
    assert!(msg.contains("start pose") && msg.contains("2.60"), "{msg}");
    // off the floor: refused by the scene, with file, line and field
    let e = clinic_with_room_lines("start_pose = { position_m = [5.0, 1.0] }\n").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("clinic-test.toml:11:") && msg.contains("start_pose"),
        "{msg}"
    );
    // a free one is used as given
    let scene =
        clinic_with_room_lines("start_pose = { position_m = [1.3, 1.0], yaw_deg = 90 }\n").unwrap();
    let room = Room::new(&scene).unwrap();
    assert!(
        (room.start.x_m - 1.3).abs() < 1e-12
            && (room.start.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12
    );
}

#[test]
fn hotspots_off_the_map_or_walled_in_are_named() {
    use uvbot_map::{GridMap, Occupancy, RasterSettings};
    use uvbot_mission::Access;
    let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    let full = GridMap::from_scene(&scene, &RasterSettings::for_scene(&scene)).unwrap();
    let room = Room::with_map(&scene, full.clone()).unwrap();
    let arm = uvbot_arm::Arm::for_robot(&scene.robot).unwrap();
    assert!(room
        .hotspot_access(&scene, &arm)
        .iter()
        .all(|(_, a)| *a == Access::Reachable));
    // a map cut off at y = 2 m: the desk and the device lie beyond it
    let mut cut = full.clone();
    cut.height = (2.0 / cut.resolution_m) as usize;
    cut.cells.truncate(cut.width * cut.height);
    // is refused: a map must cover the floor it drives (the room is 4 m deep)
    match Room::with_map(&scene, cut) {
        Err(uvbot_mission::MissionError::MapDoesNotCover { corner, extent, .. }) => {
            assert!(corner[1] > extent[3], "{corner:?} {extent:?}");
        }
        other => panic!(
            "a map of half the room must be refused, got {:?}",
            other.err()
        ),
    }
    // the device walled in by an obstacle 1.6 m around it on the map (the
    // arm reaches ≈ 1.25 m from the chassis centre)
    let mut walled = full;
    let (lo, hi) = scene.objects[scene.object_index("device").unwrap()].bounds();
    for j in 0..walled.height {
        for i in 0..walled.width {
            let [x, y] = walled.center(i, j);
            let d = (lo.x - x)
                .max(x - hi.x)
                .max(0.0)
                .hypot((lo.y - y).max(y - hi.y).max(0.0));
            if d < 1.6 {
                walled.cells[j * walled.width + i] = Occupancy::Occupied;
            }
        }
    }
    let room = Room::with_map(&scene, walled).unwrap();
    let access = room.hotspot_access(&scene, &arm);
    assert_eq!(
        access.iter().find(|(o, _)| o == "device").unwrap().1,
        Access::Enclosed
    );
}
