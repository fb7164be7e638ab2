//! Whoever walks in is seen, whatever the robot faces (issue 28, items 1
//! and 2): at every stop of Armbot-H's and the Towerbot's missions in the
//! built-in rooms, a person stepping through the doorway is confirmed by
//! the interlock's scanners (the front one and the rear one,
//! `InterlockSettings::rear_lidar`) within 0.5 s, wherever the door lies
//! from the robot. The front scanner alone leaves stops where the doorway
//! is in its blind sector behind (counted, so the check is not idle): the
//! rear one is what closes them. Each stop's scans are the simulator's,
//! read against the robot's own LiDAR map, as on a mission.
#![allow(clippy::unwrap_used)]

use uvbot_core::{Pose2, TruePose};

mod common;
use uvbot_localize::{OnboardSettings, PersonDetector};
use uvbot_mission::{run, InterlockSettings, MissionSettings, RobotKind, Room};
use uvbot_sense::{LidarSpec, Scan};
use uvbot_sim::{lidar_map, section::Section, Lidar, ParkedScanner, Present};

/// Within this many ticks (0.1 s each) a person in the doorway is confirmed.
const WITHIN_TICKS: usize = 5;

/// Where a person stands having just stepped through the scene's door:
/// 0.4 m in from the door's middle, towards the room's centre; facing in.
/// Where the robot parked at `stop` stands there, she stops short of it: the
/// farthest point in, on that line, 0.15 m or more from the chassis (her legs
/// and a little room); `None` if that is less than a step (0.25 m) in: the
/// chassis fills the doorway, and she is still in the door's own cells of the
/// map, which the scanners cannot tell her from. The door's motion sensor
/// sees her there (`InterlockSettings::door_sensor_m`; `tests/interlock.rs`
/// and the interlock's unit tests).
fn in_the_doorway(scene: &uvbot_scene::Scene, stop: Pose2) -> Option<([f64; 2], f64)> {
    let (door, heading) = door_line(scene);
    (0..=15)
        .map(|k| 0.4 - 0.01 * k as f64)
        .map(|d| [door[0] + d * heading.cos(), door[1] + d * heading.sin()])
        .find(|p| common::chassis_gap_m(scene, &stop, *p) >= 0.15)
        .map(|p| (p, heading))
}

/// The door's middle and the heading from it to the room's centre.
fn door_line(scene: &uvbot_scene::Scene) -> ([f64; 2], f64) {
    let door = scene.objects.iter().find(|o| o.class == "door").unwrap();
    let (lo, hi) = door.bounds();
    let d = [0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y)];
    let n = scene.floor_polygon_m.len() as f64;
    let c = scene
        .floor_polygon_m
        .iter()
        .fold([0.0, 0.0], |a, v| [a[0] + v[0] / n, a[1] + v[1] / n]);
    (d, (c[1] - d[1]).atan2(c[0] - d[0]))
}

/// Ticks until the detector, fed the scans of `specs` from a robot parked
/// at `stop`, confirms the person at `person`; `None` within 20 ticks.
fn ticks_to_confirm(
    scene: &uvbot_scene::Scene,
    detector: &mut PersonDetector,
    specs: &[LidarSpec],
    stop: Pose2,
    person: ([f64; 2], f64),
) -> Option<usize> {
    detector.tracks.clear();
    let mut lidars: Vec<Lidar> = (specs.iter().enumerate())
        .map(|(k, s)| Lidar::new(scene, *s, 11 + k as u64))
        .collect();
    let sensors: Vec<Pose2> = lidars.iter().map(|l| l.spec.sensor_pose(stop)).collect();
    let mut scanners: Vec<ParkedScanner> = (lidars.iter_mut())
        .map(|l| ParkedScanner::new(l, TruePose::new(stop)))
        .collect();
    let present = [Present {
        index: 0,
        position_m: person.0,
        heading_rad: person.1,
    }];
    (1..=20).find(|_| {
        let scans: Vec<Scan> = scanners.iter_mut().map(|s| s.scan(&present)).collect();
        let views: Vec<(Pose2, &Scan)> = sensors.iter().copied().zip(&scans).collect();
        detector.update_from(&views)
    })
}

#[test]
fn a_person_in_the_doorway_is_seen_from_every_stop() {
    let interlock = InterlockSettings::default();
    let front = OnboardSettings::default().lidar;
    let rear = interlock.rear_lidar.expect("a rear scanner by default");
    let (mut stops, mut blind_in_front, mut blocked, mut moved_up) = (0, 0, 0, 0);
    let far_away = Pose2::new(-100.0, -100.0, 0.0);
    for name in uvbot_scene::BUILTIN_NAMES {
        let mut scene = uvbot_scene::builtin(name).unwrap().unwrap();
        scene.points_per_m2 = 40.0;
        let room = Room::new(&scene).unwrap();
        let section = Section::of(&scene, front.mount_height_m);
        let map = lidar_map(&section, OnboardSettings::default().map_resolution_m);
        let mut detector = PersonDetector::new(&map, interlock.detector);
        let settings = MissionSettings::default();
        for robot in [RobotKind::ArmbotH, RobotKind::Towerbot] {
            let m = run(&scene, &room, robot, &settings, &()).unwrap();
            for &stop in &m.stops {
                let Some(person) = in_the_doorway(&scene, stop) else {
                    // nobody gets past the robot: nothing to see
                    blocked += 1;
                    continue;
                };
                stops += 1;
                moved_up += usize::from(person.0 != in_the_doorway(&scene, far_away).unwrap().0);
                let both = ticks_to_confirm(&scene, &mut detector, &[front, rear], stop, person);
                assert!(
                    both.is_some_and(|t| t <= WITHIN_TICKS),
                    "{name} {}: a person in the doorway at {:?} unseen from {stop:?} ({both:?} ticks)",
                    robot.name(),
                    person.0
                );
                let alone = ticks_to_confirm(&scene, &mut detector, &[front], stop, person);
                blind_in_front += usize::from(alone.is_none_or(|t| t > WITHIN_TICKS));
            }
        }
    }
    eprintln!(
        "{stops} stops ({moved_up} where she stops short of the robot; {blocked} where the robot \
         fills the doorway); the front scanner alone misses the doorway from {blind_in_front}"
    );
    assert!(blind_in_front > 0, "the rear scanner made no difference");
}
