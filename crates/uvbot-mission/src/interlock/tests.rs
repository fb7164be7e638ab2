//! The interlock's unit tests: who is presumed still in the room, what
//! the door's sensor sees.
#![allow(clippy::unwrap_used)]

use super::*;

fn watch_last_seen(at: &[[f64; 2]]) -> Watch {
    Watch {
        people: Vec::new(),
        pauses: Vec::new(),
        false_alarms: 0,
        gave_up: 0,
        was_seen: false,
        last_seen: at.to_vec(),
        lost_inside: false,
        came_in: false,
    }
}

#[test]
fn a_person_lost_from_view_is_gone_only_beside_a_door() {
    // the clinic's door spans x 0.9–1.8 m at y 0–0.04 m
    let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    let s = InterlockSettings::default();
    let exits = exits(&scene);
    assert_eq!(exits.len(), 1);
    let (lo, hi) = exits[0];
    assert!((lo[0] - 0.9).abs() < 1e-9 && (hi[0] - 1.8).abs() < 1e-9);
    // distances to the box, by hand
    assert_eq!(box_distance_m(&[1.2, 0.02], &lo, &hi), 0.0);
    assert!((box_distance_m(&[1.2, 0.54], &lo, &hi) - 0.5).abs() < 1e-9);
    assert!((box_distance_m(&[0.6, -0.4], &lo, &hi) - 0.5).abs() < 1e-9);
    // in the doorway or a stride from it: gone; farther in: presumed inside
    for (p, inside) in [
        ([1.0, 0.3], false),
        ([1.2, 0.53], false),
        ([1.2, 0.55], true),
        ([1.0, 1.9], true),
        ([3.0, 0.02], true),
    ] {
        assert_eq!(
            watch_last_seen(&[p]).lost_far_from_exits(&scene, &s),
            inside,
            "{p:?}"
        );
    }
    // of two tracks, one far in is enough
    assert!(watch_last_seen(&[[1.0, 0.3], [1.0, 1.9]]).lost_far_from_exits(&scene, &s));
}

#[test]
fn the_door_sensor_sees_who_opens_the_door_and_tells_in_from_out_by_what_came_before() {
    let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    let s = InterlockSettings::default();
    let at = |p: [f64; 2]| Present {
        index: 0,
        position_m: p,
        heading_rad: 0.0,
    };
    // the door spans x 0.9–1.8 m at y 0–0.04 m; its sensor reaches 0.6 m in
    assert_eq!(
        door_tripped(&scene, &s, &[at([1.2, 0.5])]),
        Some([1.35, 0.02])
    );
    assert_eq!(door_tripped(&scene, &s, &[at([1.2, 0.7])]), None);
    assert_eq!(door_tripped(&scene, &s, &[at([2.45, 0.3])]), None);
    assert_eq!(door_tripped(&scene, &s, &[]), None);
    let off = InterlockSettings {
        door_sensor_m: None,
        ..InterlockSettings::default()
    };
    assert_eq!(door_tripped(&scene, &off, &[at([1.2, 0.1])]), None);
    // the sensor alone, nobody known inside: someone came in, and stays
    // presumed in the room once out of its reach, though near the door
    let map = uvbot_map::GridMap::new(0.05, [0.0, 0.0], 10, 10, uvbot_map::Occupancy::Free);
    let detector = PersonDetector::new(&map, s.detector);
    let door = Some([1.35, 0.02]);
    let mut w = watch_last_seen(&[]);
    w.sighting(true, &detector, door, &scene, &s);
    w.sighting(true, &detector, door, &scene, &s);
    w.sighting(false, &detector, None, &scene, &s);
    assert!(
        w.lost_inside,
        "came in through the door unseen: presumed inside"
    );
    // the door again while someone is presumed inside: they went out
    w.sighting(true, &detector, door, &scene, &s);
    w.sighting(false, &detector, None, &scene, &s);
    assert!(!w.lost_inside, "out through the door: gone");
}
