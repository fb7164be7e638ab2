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

/// A 4 × 4 m room, the door at y = 0, a bedside cabinet 2 cm from the walls
/// of the far corner: its back and one side face the walls, where no head
/// fits.
fn corner_room() -> uvbot_scene::Scene {
    let s = r#"name = "corner"
[room]
floor_polygon_m = [[0, 0], [4, 0], [4, 4], [0, 4]]
height_m = 2.6
[sampling]
points_per_m2 = 100
[[objects]]
id = "door"
class = "door"
position_m = [1.0, 0.02, 0]
geometry = { type = "box", size_m = [0.9, 0.04, 2.0] }
[[objects]]
id = "bedside-cabinet"
class = "bedside_cabinet"
position_m = [3.755, 3.755, 0]
geometry = { type = "box", size_m = [0.45, 0.45, 0.8] }
[[cards]]
id = "top"
object = "bedside-cabinet"
position_m = [3.755, 3.755, 0.8]
normal = [0, 0, 1]
[[cards]]
id = "back"
object = "bedside-cabinet"
position_m = [3.755, 3.98, 0.4]
normal = [0, 1, 0]
"#;
    uvbot_scene::parse_scene(s, "corner.toml", std::path::Path::new(".")).unwrap()
}

#[test]
fn a_bedside_cabinet_in_its_corner_is_pulled_into_the_open_and_its_back_then_reached() {
    let scene = corner_room();
    let area: f64 = uvbot_surface::sample_scene(&scene)
        .points
        .iter()
        .filter(|p| p.hotspot)
        .map(|p| p.area_m2)
        .sum();
    let prep = prepare::suggest(&scene, &MissionSettings::default()).unwrap();
    // the faces toward the walls, as much of them as the sampler keeps
    // (it drops what lies in contact), are out of reach
    assert!(
        prep.blocked_m2 > 0.25 * area,
        "{prep:?}, cabinet {area:.2} m²"
    );
    assert_eq!(prep.moves.len(), 1, "{prep:?}");
    let m = &prep.moves[0];
    assert_eq!(m.piece, "bedside-cabinet");
    assert!(m.to.starts_with("into the open"), "{m}");
    assert!(m.cards.contains(&"back".to_string()), "{m}");
    assert!(prep.blocked_prepared_m2 < 0.1 * area, "{prep:?}");
    // where it then stands: clear of the walls by the open gap, on the floor
    let prepared = prep.apply(&scene).unwrap();
    let (lo, hi) = prepared.objects[prepared.object_index("bedside-cabinet").unwrap()].bounds();
    let least = prepare::OPEN_GAPS_M
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    for d in [lo.x, lo.y, 4.0 - hi.x, 4.0 - hi.y] {
        assert!(d >= least - 1e-9, "{lo:?} {hi:?}");
    }
}
