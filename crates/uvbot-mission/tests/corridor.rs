#![allow(clippy::unwrap_used)]
//! A stop in a gap barely wider than the chassis' turning circle, the next
//! goal behind it: the controller turns on the spot to face its path
//! instead of backing along it into a corner where it cannot turn round
//! (issue 14, parking in corridors).

use uvbot_core::Pose2;
use uvbot_nav::dwa::{drive, DwaSettings, LegStatus};

const SCENE: &str = r#"
name = "corridor"
[room]
floor_polygon_m = [[0, 0], [4.2, 0], [4.2, 4.0], [0, 4.0]]
height_m = 2.7
[[objects]]
id = "bed"
class = "bed"
position_m = [2.1, 2.47, 0.0]
geometry = { type = "box", size_m = [2.1, 1.1, 0.6] }
[[objects]]
id = "door"
class = "door"
position_m = [0.8, 0.02, 0.0]
geometry = { type = "box", size_m = [0.9, 0.04, 2.0] }
"#;

/// The same room with the bed's rail on the corridor side as the hotspot,
/// and its card (issue 14's reproduction).
const RAIL: &str = r#"
[[objects]]
id = "rail-back"
class = "bed_rail"
position_m = [2.1, 3.0, 0.6]
geometry = { type = "box", size_m = [1.4, 0.03, 0.3] }
[[cards]]
id = "1"
object = "rail-back"
position_m = [2.1, 3.015, 0.75]
normal = [0, 1, 0]
"#;

#[test]
fn a_goal_behind_a_tight_start_is_reached_by_turning_first() {
    let scene =
        uvbot_scene::parse_scene(SCENE, "corridor.toml", std::path::Path::new(".")).unwrap();
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let grid = room.grid();
    let collides = |p: &Pose2| {
        room.footprint
            .collides(&room.map, &room.field, p.x_m, p.y_m, p.yaw_rad)
    };
    // in the 1.05 m gap between the wall and the bed's end, facing north;
    // the goal is south of it, facing south
    let start = Pose2::new(0.51, 2.30, 1.54);
    let goal = Pose2::new(0.7, 1.1, 4.71);
    let leg = drive(&grid, &room.footprint, start, goal, &DwaSettings::default());
    assert_eq!(
        leg.status,
        LegStatus::Reached,
        "ended at {:?}",
        leg.trajectory.last()
    );
    assert!(leg.trajectory.iter().all(|p| !collides(p)));
    // it turned on the spot first: the heading swung round before it moved
    let moved = leg
        .trajectory
        .iter()
        .position(|p| p.distance(&start) > 0.01)
        .unwrap();
    let turned = uvbot_core::wrap_angle(leg.trajectory[moved].yaw_rad - start.yaw_rad).abs();
    assert!(turned > 2.0, "turned {turned} rad before moving");
}

#[test]
fn every_leg_of_both_arm_robots_is_driven_in_the_corridor_room() {
    // issue 14's scene: stops are admitted only where the base can turn
    // (exactly: the disc of the half diagonal against the cells) or reach
    // such a spot straight along its heading, the test the controller
    // turns by. Once, Armbot-F was Stuck on 8 legs in a row from one stop
    // in the gap, and Armbot-H on its last leg home from it
    let src = format!("{SCENE}{RAIL}");
    let scene = uvbot_scene::parse_scene(&src, "corridor.toml", std::path::Path::new(".")).unwrap();
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let settings = uvbot_mission::MissionSettings::default();
    for kind in [
        uvbot_mission::RobotKind::ArmbotH,
        uvbot_mission::RobotKind::ArmbotF,
    ] {
        let m = uvbot_mission::run(&scene, &room, kind, &settings, &()).unwrap();
        let failed: Vec<_> = m
            .legs
            .iter()
            .filter(|l| l.status != LegStatus::Reached)
            .map(|l| (l.from, l.to, l.status))
            .collect();
        assert!(failed.is_empty(), "{kind:?}: {failed:?}");
        assert!(m.legs.len() > 5, "{kind:?}: {} legs", m.legs.len());
        // the rail's card: planned to the 22 mJ/cm² target, it may read
        // under the 25 of HCR (the report says so), but it is dosed
        let card = m.card_dose_j_per_m2[0];
        assert!(
            card >= 0.99 * scene.standards.hotspot_target_j_per_m2,
            "{kind:?}: {card}"
        );
    }
}

#[test]
fn a_plan_carried_out_by_execute_is_the_mission_of_that_plan() {
    // `execute` takes a plan as given (in `compare --perceive`, one made on
    // the perceived scene) and drives, lights and scores it on the truth.
    // Given the plan a mission makes, it must be that mission, figure for
    // figure: the same tour, ET, cards and cards at the true poses
    use uvbot_mission::{self as mission, MissionSettings, RobotKind};
    let src = format!("{SCENE}{RAIL}");
    let scene = uvbot_scene::parse_scene(&src, "corridor.toml", std::path::Path::new(".")).unwrap();
    let room = mission::Room::new(&scene).unwrap();
    let settings = MissionSettings::default();
    let m = mission::run(&scene, &room, RobotKind::ArmbotH, &settings, &()).unwrap();
    // as `run` plans for Armbot-H
    let h = settings.plan_in(RobotKind::ArmbotH, &room).unwrap();
    let plan = uvbot_plan::plan_where(&scene, &h, &|p| room.admissible(p), &()).unwrap();
    let ex = mission::execute(
        &scene,
        mission::Rooms::same(&room),
        &plan,
        &plan.points,
        &settings,
        &(),
    )
    .unwrap();
    assert_eq!(ex.legs.len(), m.legs.len());
    assert_eq!(ex.legs_reached(), m.legs_reached());
    assert_eq!(ex.missed_stops, m.missed_stops);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
    assert!(
        close(ex.execution_time_s(), m.execution_time_s()),
        "{} against {}",
        ex.execution_time_s(),
        m.execution_time_s()
    );
    assert!(close(ex.time.driving_s, m.drive_time_s()));
    assert!(close(ex.time.arm_transit_s, m.arm_transit_s()));
    assert!(close(
        ex.time.arm_sweeping_s + ex.time.lamps_alone_s,
        m.uv_time_s()
    ));
    let (a, b) = (ex.truth.as_ref().unwrap(), m.truth.as_ref().unwrap());
    assert_eq!(a.card_dose_j_per_m2.len(), b.card_dose_j_per_m2.len());
    for (x, y) in a.card_dose_j_per_m2.iter().zip(&b.card_dose_j_per_m2) {
        assert!(close(*x, *y), "{x} against {y}");
    }
    assert_eq!(a.stop_error_m, b.stop_error_m);
    assert!(close(a.margin, b.margin));
    assert_eq!(ex.cards.hotspot_cards_ok, m.coverage.hotspot_cards_ok);
}
