#![allow(clippy::unwrap_used)]
//! A stop in a gap barely wider than the chassis' turning circle, the next
//! goal behind it: the controller turns on the spot to face its path
//! instead of backing along it into a corner where it cannot turn round
//! (issue 14, parking in corridors).

use uvbot_nav::dwa::{drive, DwaSettings, LegStatus};
use uvbot_nav::Pose2;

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

#[test]
fn a_goal_behind_a_tight_start_is_reached_by_turning_first() {
    let scene =
        uvbot_scene::parse_scene(SCENE, "corridor.toml", std::path::Path::new(".")).unwrap();
    let room = uvbot_mission::mission::Room::new(&scene).unwrap();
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
