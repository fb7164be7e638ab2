//! `run_all` (what `compare` runs: one assembly for both arm robots, the
//! three missions side by side) gives each robot the mission `run` gives
//! it alone, figure for figure.
#![allow(clippy::unwrap_used)]

use uvbot_mission::{run, run_all, MissionSettings, RobotKind, Room};

#[test]
fn run_all_is_each_robot_run_alone() {
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 40.0;
    let room = Room::new(&scene).unwrap();
    let settings = MissionSettings::default();
    let all = run_all(&scene, &room, &settings, &()).unwrap();
    assert_eq!(all.len(), RobotKind::ALL.len());
    for (m, &robot) in all.iter().zip(&RobotKind::ALL) {
        assert_eq!(m.robot, robot);
        let alone = run(&scene, &room, robot, &settings, &()).unwrap();
        // the LP's solves take the same path: equal to the last digit
        assert_eq!(
            serde_json::to_string(m).unwrap(),
            serde_json::to_string(&alone).unwrap(),
            "{robot:?}"
        );
    }
}
