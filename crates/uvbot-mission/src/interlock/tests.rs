//! The interlock's unit tests: who is presumed still in the room.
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
