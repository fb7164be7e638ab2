//! The room-preparation list on a room where one chair closes the way to a
//! sink: the chair is listed, moved aside, and the arm then reaches the
//! sink; in the same room without the chair nothing is listed.
#![allow(clippy::unwrap_used)]

use uvbot_mission::{prepare, MissionSettings};

/// A corridor-like room 1.6 m wide: the door at y = 0, a sink at the far
/// end; with `chair`, a chair in the middle of the way (0.55 m left on each
/// side, less than the 0.6 m chassis).
fn room(chair: bool) -> uvbot_scene::Scene {
    let mut s = String::from(
        r#"name = "corridor"
[room]
floor_polygon_m = [[0, 0], [1.6, 0], [1.6, 5.5], [0, 5.5]]
height_m = 2.6
[sampling]
points_per_m2 = 100
[[objects]]
id = "door"
class = "door"
position_m = [0.8, 0.02, 0]
geometry = { type = "box", size_m = [0.9, 0.04, 2.0] }
[[objects]]
id = "sink"
class = "sink"
position_m = [0.8, 5.2, 0]
geometry = { type = "box", size_m = [0.6, 0.5, 0.85] }
[[cards]]
id = "1"
object = "sink"
position_m = [0.8, 5.1, 0.85]
normal = [0, 0, 1]
"#,
    );
    if chair {
        s.push_str(
            r#"[[objects]]
id = "chair.seat"
class = "chair"
position_m = [0.8, 3.0, 0.42]
geometry = { type = "box", size_m = [0.5, 0.5, 0.05] }
[[objects]]
id = "chair.leg-1"
class = "chair_leg"
position_m = [0.6, 2.8, 0]
geometry = { type = "cylinder", radius_m = 0.02, height_m = 0.42 }
[[objects]]
id = "chair.leg-2"
class = "chair_leg"
position_m = [1.0, 3.2, 0]
geometry = { type = "cylinder", radius_m = 0.02, height_m = 0.42 }
"#,
        );
    }
    uvbot_scene::parse_scene(&s, "corridor.toml", std::path::Path::new(".")).unwrap()
}

#[test]
fn a_chair_in_the_way_is_listed_moved_and_the_sink_then_reached() {
    let settings = MissionSettings::default();
    let scene = room(true);
    let prep = prepare::suggest(&scene, &settings).unwrap();
    let sink_area = uvbot_surface::sample_scene(&scene)
        .points
        .iter()
        .filter(|p| scene.objects[p.object as usize].id == "sink")
        .map(|p| p.area_m2)
        .sum::<f64>();
    // the sink is out of reach behind the chair, and so is most of its area
    assert!(
        prep.blocked_m2 > 0.6 * sink_area,
        "{prep:?}, sink {sink_area:.2} m²"
    );
    assert_eq!(prep.moves.len(), 1, "{prep:?}");
    let m = &prep.moves[0];
    assert_eq!(m.piece, "chair");
    assert_eq!(m.parts.len(), 3);
    assert!(m.cards.contains(&"1".to_string()), "{m}");
    assert!(m.unlocks_hotspot_m2 > 0.5 * sink_area, "{m}");
    // moved aside, within the room, clear of the sink
    let prepared = prep.apply(&scene).unwrap();
    let seat = &prepared.objects[prepared.object_index("chair.seat").unwrap()];
    let (lo, hi) = seat.bounds();
    assert!(
        lo.x >= 0.0 && hi.x <= 1.6 && hi.y < 4.95 - 0.5,
        "{lo:?} {hi:?}"
    );
    assert!(
        prep.blocked_prepared_m2 < prep.blocked_m2 - 0.5 * sink_area,
        "{prep:?}"
    );
    assert!(m.to_string().starts_with("move chair "), "{m}");
    // nothing to move, nothing listed; the sink reached as it is
    let open = prepare::suggest(&room(false), &settings).unwrap();
    assert!(open.moves.is_empty(), "{open:?}");
    assert!(open.blocked_m2 < 0.3 * sink_area, "{open:?}");
}
