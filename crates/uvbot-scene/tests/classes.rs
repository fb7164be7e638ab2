//! One test per class of bad input found by trying ~280 malformed inputs
//! (issue 9): each is refused with the file, the line and the field.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use uvbot_scene::{parse_scene, parse_scene_bytes, SceneError};

mod common;

/// The common scene plus a chair, for cards that name the wrong object.
fn good() -> String {
    common::GOOD.replace(
        "[[cards]]",
        "[[objects]]\nid = \"chair\"\nclass = \"chair\"\nposition_m = [1, 3, 0]\ngeometry = { type = \"box\", size_m = [0.5, 0.5, 0.45] }\n\n[[cards]]",
    )
}

fn refused(src: &str) -> (String, Option<usize>, String) {
    match parse_scene(src, "room.toml", Path::new(".")) {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("room.toml:"), "no file and line: {msg}");
            let (line, field) = match &e {
                SceneError::Invalid { line, field, .. } => (*line, field.clone()),
                SceneError::Parse { line, .. } => (*line, String::new()),
                SceneError::Mesh { line, field, .. } => (*line, field.clone()),
                SceneError::Io { .. } => (None, String::new()),
            };
            assert!(line.is_some(), "no line: {msg}");
            (msg, line, field)
        }
    }
}

fn with(old: &str, new: &str) -> String {
    let good = good();
    assert!(good.contains(old), "{old}");
    good.replacen(old, new, 1)
}

#[test]
fn the_good_scene_parses() {
    parse_scene(&good(), "room.toml", Path::new(".")).unwrap();
}

#[test]
fn extra_array_elements_are_refused_with_their_field() {
    let good = good();
    for (old, new, field) in [
        (
            "position_m = [2, 2, 0]",
            "position_m = [2, 2, 0, \"junk\"]",
            "objects[0].position_m",
        ),
        (
            "[[0, 0], [4, 0]",
            "[[0, 0, 1], [4, 0]",
            "room.floor_polygon_m[0]",
        ),
        (
            "normal = [0, 0, 1]",
            "normal = [0, 0, 1, 0]",
            "cards[0].normal",
        ),
        (
            "position_m = [2, 2, 0.7]",
            "position_m = [2, 2, 0.7, 1]",
            "cards[0].position_m",
        ),
        (
            "position_m = [2, 2, 0.7]",
            "position_m = [2, 2]",
            "cards[0].position_m",
        ),
    ] {
        let (msg, _, _) = refused(&with(old, new));
        assert!(msg.contains(field) && msg.contains("exactly"), "{msg}");
    }
    let (msg, _, _) = refused(&format!(
        "{good}[robot]\nchassis_size_m = [0.8, 0.6, 0.9, 1]\n"
    ));
    assert!(msg.contains("robot.chassis_size_m"), "{msg}");
    let (msg, _, _) = refused(&with(
        "height_m = 2.5",
        "height_m = 2.5\nstart_pose = { position_m = [0.5, 0.5, 0] }",
    ));
    assert!(msg.contains("room.start_pose.position_m"), "{msg}");
}

#[test]
fn geometry_outside_the_room_is_refused() {
    let good = good();
    for (old, new, what) in [
        // half through the wall at x = 4
        ("position_m = [2, 2, 0]", "position_m = [3.8, 2, 0]", "outside the walls"),
        // yawed through the wall: a 2.4 m box turned 45° at 1.2 m from it
        (
            "position_m = [1, 3, 0]\ngeometry = { type = \"box\", size_m = [0.5, 0.5, 0.45] }",
            "position_m = [3.3, 1.5, 0]\nyaw_deg = 45\ngeometry = { type = \"box\", size_m = [2.4, 0.2, 0.45] }",
            "outside the walls",
        ),
        // a table at z = 5 m in a 2.5 m room
        ("position_m = [2, 2, 0]", "position_m = [2, 2, 5]", "above the ceiling"),
        // a ceiling lower than the furniture
        ("height_m = 2.5", "height_m = 0.5", "above the ceiling"),
        ("position_m = [2, 2, 0]", "position_m = [2, 2, -0.3]", "below the floor"),
    ] {
        let (msg, _, field) = refused(&with(old, new));
        assert!(msg.contains(what), "{msg}");
        assert!(field.ends_with("position_m"), "{field}");
    }
    let (msg, _, field) = refused(&with("height_m = 2.5", "height_m = 1e308"));
    assert_eq!(field, "room.height_m", "{msg}");
    let (msg, _, field) = refused(&format!("{good}[robot]\nback_lamp_height_m = 2.4\n"));
    assert_eq!(field, "robot.back_lamp_height_m", "{msg}");
    // the back tubes stand on the chassis: insets up to half its length and width
    let (msg, _, field) = refused(&format!("{good}[robot]\nback_lamp_rear_inset_m = 0.45\n"));
    assert_eq!(field, "robot.back_lamp_rear_inset_m", "{msg}");
    let (msg, _, field) = refused(&format!("{good}[robot]\nback_lamp_side_inset_m = -0.01\n"));
    assert_eq!(field, "robot.back_lamp_side_inset_m", "{msg}");
    // a bow tie
    let (msg, _, field) = refused(&with(
        "[[0, 0], [4, 0], [4, 4], [0, 4]]",
        "[[0, 0], [4, 4], [4, 0], [0, 4]]",
    ));
    assert_eq!(field, "room.floor_polygon_m", "{msg}");
    assert!(msg.contains("simple polygon"), "{msg}");
}

#[test]
fn cards_must_sit_on_their_own_object() {
    let (msg, _, field) = refused(&with(
        "position_m = [2, 2, 0.7]",
        "position_m = [2, 2, 2.7]",
    ));
    assert_eq!(field, "cards[0].position_m", "{msg}");
    assert!(msg.contains("2.000 m"), "{msg}");
    // on the chair's seat, but naming the table
    let (msg, _, field) = refused(&with(
        "position_m = [2, 2, 0.7]",
        "position_m = [1, 3, 0.45]",
    ));
    assert_eq!(field, "cards[0].object", "{msg}");
    assert!(msg.contains("`chair`"), "{msg}");
    // 1.5 cm above the table is on it
    parse_scene(
        &with("position_m = [2, 2, 0.7]", "position_m = [2, 2, 0.715]"),
        "room.toml",
        Path::new("."),
    )
    .unwrap();
}

#[test]
fn work_is_bounded_before_anything_is_allocated() {
    let good = good();
    let (msg, _, field) = refused(&with(
        "size_m = [1.0, 0.6, 0.7]",
        "size_m = [1e308, 1e308, 1e308]",
    ));
    assert_eq!(field, "objects[0].geometry.size_m[0]", "{msg}");
    // a huge object that fits a huge room: too many surface points
    let big = good
        .replace(
            "[[0, 0], [4, 0], [4, 4], [0, 4]]",
            "[[0, 0], [99, 0], [99, 99], [0, 99]]",
        )
        .replace("height_m = 2.5", "height_m = 20");
    let big = big
        .replace("position_m = [2, 2, 0]", "position_m = [49.5, 49.5, 0]")
        .replace("position_m = [2, 2, 0.7]", "position_m = [49.5, 49.5, 19]");
    let (msg, _, field) = refused(&format!(
        "{}[sampling]\npoints_per_m2 = 1e6\n",
        big.replace("size_m = [1.0, 0.6, 0.7]", "size_m = [90, 90, 19]")
    ));
    assert_eq!(field, "objects[0].geometry.size_m", "{msg}");
    assert!(msg.contains("surface points"), "{msg}");
    for f in ["row_spacing_m", "segment_length_m"] {
        let (msg, _, field) = refused(&format!("{good}[robot]\n{f} = 1e-6\n"));
        assert_eq!(field, format!("robot.{f}"), "{msg}");
    }
    // the smallest allowed spacing on a room of furniture: the sweep estimate
    let (msg, _, _) = refused(&format!(
        "{}[robot]\nrow_spacing_m = 0.01\nsegment_length_m = 0.01\n",
        big.replace("size_m = [1.0, 0.6, 0.7]", "size_m = [30, 30, 5]")
            .replace("[49.5, 49.5, 19]", "[49.5, 49.5, 5]")
    ));
    assert!(msg.contains("sweep segments"), "{msg}");
}

#[test]
fn degenerate_meshes_are_an_error_naming_the_object() {
    let good = good();
    let dir = std::env::temp_dir().join(format!("uvbot-classes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        dir.join("cube.obj"),
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("neg.ply"),
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n",
    )
    .unwrap();
    let mesh = |file: &str, scale: f64| {
        good.replace(
            "geometry = { type = \"box\", size_m = [1.0, 0.6, 0.7] }",
            &format!("geometry = {{ type = \"mesh\", file = \"{file}\", scale = {scale:e} }}"),
        )
        .replace("[[cards]]\nid = \"1\"\nobject = \"table\"\nposition_m = [2, 2, 0.7]\nnormal = [0, 0, 1]\n", "")
    };
    for (file, scale) in [("flat.obj", 1.0), ("cube.obj", 1e-200)] {
        let e = parse_scene(&mesh(file, scale), "room.toml", &dir).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("objects[0].geometry.file") && msg.contains("zero area"),
            "{msg}"
        );
    }
    parse_scene(&mesh("cube.obj", 0.5), "room.toml", &dir).unwrap();
    let msg = parse_scene(&mesh("neg.ply", 1.0), "room.toml", &dir)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("-1") && msg.contains("objects[0].geometry.file"),
        "{msg}"
    );
    let msg = parse_scene(&mesh("none.stl", 1.0), "room.toml", &dir)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("no such file") && !msg.contains("os error"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn targets_are_ordered_and_ranged() {
    let good = good();
    let (msg, _, field) = refused(&format!("{good}[dose]\nhotspot_target_mj_per_cm2 = 4\n"));
    assert_eq!(field, "dose.hotspot_target_mj_per_cm2", "{msg}");
    let (msg, _, field) = refused(&format!(
        "{good}[dose]\nhotspot_target_mj_per_cm2 = 1e308\n"
    ));
    assert_eq!(field, "dose.hotspot_target_mj_per_cm2", "{msg}");
    assert!(msg.contains("1e308"), "{msg}");
}

#[test]
fn parser_messages_name_the_field_and_the_line() {
    let good = good();
    let (msg, line, _) = refused(&with("height_m = 2.5", "height_m = \"2.7\""));
    assert_eq!(line, Some(4));
    assert!(msg.contains("field `room.height_m`"), "{msg}");
    let (msg, _, _) = refused(&with("{ type = \"box\", size_m", "{ size_m"));
    assert!(
        msg.contains("objects[0].geometry") && msg.contains("type = \"box\""),
        "{msg}"
    );
    let (msg, _, _) = refused(&with(
        "class = \"table\"",
        "class = \"table\"\nclass = \"desk\"",
    ));
    assert!(msg.contains("duplicate key `class`"), "{msg}");
    let (msg, _, field) = refused(&with("normal = [0, 0, 1]", "normal = [1e-12, 0, 0]"));
    assert_eq!(field, "cards[0].normal");
    assert!(msg.contains("1e-12"), "{msg}");
    // a normal of huge finite components is a direction, not a zero vector
    let tall = parse_scene(
        &with("normal = [0, 0, 1]", "normal = [0, 1e300, 1e300]"),
        "room.toml",
        Path::new("."),
    )
    .unwrap();
    let n = tall.cards[0].normal;
    assert!(
        (n.y - 0.5f64.sqrt()).abs() < 1e-12 && (n.z - 0.5f64.sqrt()).abs() < 1e-12,
        "{n:?}"
    );
    let mut bytes = good.as_bytes().to_vec();
    let at = good.find("table").unwrap();
    bytes[at] = 0xff;
    let msg = parse_scene_bytes(&bytes, "room.toml", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("room.toml:7:") && msg.contains("UTF-8"),
        "{msg}"
    );
    let msg = uvbot_scene::resolve("patient-wrad")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("patient-ward") && msg.contains("clinic-room"),
        "{msg}"
    );
}
