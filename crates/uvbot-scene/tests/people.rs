//! People in a scene: their walks read and interpolated, and every bad path
//! named by its field and line (a walk through a wall among them).
#![allow(clippy::unwrap_used)]

use std::path::Path;

use uvbot_scene::{parse_scene, SceneError};

/// An L-shaped room: the corner at (3, 3) juts in.
const L_ROOM: &str = r#"name = "l"
[room]
floor_polygon_m = [[0, 0], [6, 0], [6, 3], [3, 3], [3, 6], [0, 6]]
height_m = 2.5

[[people]]
id = "nurse"
path = [
  { t_s = 600, position_m = [0.5, 0.5] },
  { t_s = 604, position_m = [2.5, 2.5] },
  { t_s = 664, position_m = [2.5, 2.5] },
  { t_s = 670, position_m = [5.5, 1.0] },
]
"#;

fn err(src: &str) -> (usize, String, String) {
    match parse_scene(src, "l.toml", Path::new(".")).expect_err("must be rejected") {
        SceneError::Invalid {
            line, field, value, ..
        } => (line.unwrap_or(0), field, value),
        e => panic!("not a field error: {e}"),
    }
}

#[test]
fn a_walk_is_interpolated_and_standing_keeps_its_heading() {
    let s = parse_scene(L_ROOM, "l.toml", Path::new(".")).unwrap();
    let p = &s.people[0];
    assert_eq!(p.eye_height_m, 1.6);
    assert_eq!(p.span_s(), (600.0, 670.0));
    assert!(p.at(599.9).is_none() && p.at(670.1).is_none());
    let (q, h) = p.at(602.0).unwrap();
    assert!((q[0] - 1.5).abs() < 1e-12 && (q[1] - 1.5).abs() < 1e-12);
    assert!((h - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    // standing between 604 and 664 s: where it stopped, facing as it walked
    let (q, h) = p.at(630.0).unwrap();
    assert_eq!(q, [2.5, 2.5]);
    assert!((h - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    let (q, _) = p.at(670.0).unwrap();
    assert_eq!(q, [5.5, 1.0]);
}

#[test]
fn every_bad_path_is_named() {
    // through the corner of the L: both ends on the floor, the walk not
    let through = L_ROOM.replace(
        "  { t_s = 664, position_m = [2.5, 2.5] },\n  { t_s = 670, position_m = [5.5, 1.0] },\n",
        "  { t_s = 608, position_m = [5.5, 1.0] },\n  { t_s = 612, position_m = [1.0, 5.5] },\n",
    );
    let (line, field, value) = err(&through);
    assert_eq!(field, "people[0].path[3].position_m");
    assert!(
        value.contains("through the wall from [6, 3] to [3, 3]"),
        "{value}"
    );
    assert_eq!(line, 12);
    let cases = [
        (
            L_ROOM.replace("[5.5, 1.0]", "[7.0, 1.0]"),
            "people[0].path[3].position_m",
            "[7, 1]",
        ),
        (
            L_ROOM.replace("t_s = 664", "t_s = 603"),
            "people[0].path[2].t_s",
            "603",
        ),
        (
            L_ROOM.replace("t_s = 604", "t_s = 600.5"),
            "people[0].path[1].t_s",
            "m/s",
        ),
        (
            L_ROOM.replace("t_s = 600,", "t_s = -1,"),
            "people[0].path[0].t_s",
            "-1",
        ),
        (
            L_ROOM.replace("id = \"nurse\"", "id = \"nurse\"\neye_height_m = 3"),
            "people[0].eye_height_m",
            "3",
        ),
        (
            L_ROOM.replace("id = \"nurse\"", "id = \"\""),
            "people[0].id",
            "\"\"",
        ),
    ];
    for (src, want_field, want_value) in cases {
        let (line, field, value) = err(&src);
        assert_eq!(field, want_field, "{value}");
        assert!(value.contains(want_value), "{field}: {value}");
        assert!(line > 0, "{field}: no line");
    }
    // one waypoint: a person must enter and leave
    let one = L_ROOM.replace(
        "  { t_s = 604, position_m = [2.5, 2.5] },\n  { t_s = 664, position_m = [2.5, 2.5] },\n  { t_s = 670, position_m = [5.5, 1.0] },\n",
        "",
    );
    let (_, field, value) = err(&one);
    assert_eq!(field, "people[0].path");
    assert!(value.contains("1 waypoints"), "{value}");
}
