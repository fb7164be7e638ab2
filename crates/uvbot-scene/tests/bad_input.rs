//! Malformed scenes give errors that name the file, the line and the field.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use uvbot_scene::{parse_scene, SceneError};

mod common;
use common::GOOD;

fn err(src: &str) -> SceneError {
    parse_scene(src, "room.toml", Path::new(".")).expect_err("must be rejected")
}

#[test]
fn the_good_scene_parses() {
    let s = parse_scene(GOOD, "room.toml", Path::new(".")).unwrap();
    assert_eq!(s.objects.len(), 1);
    assert!(
        s.objects[0].hotspot,
        "tables are hotspots by the default risk table"
    );
}

#[test]
fn unknown_field_names_line_and_field() {
    let e = err(&GOOD.replace("class = \"table\"", "class = \"table\"\ncolour = \"red\""));
    let msg = e.to_string();
    assert!(
        matches!(e, SceneError::Parse { line: Some(9), .. }),
        "{msg}"
    );
    assert!(
        msg.contains("room.toml:9") && msg.contains("colour"),
        "{msg}"
    );
}

#[test]
fn wrong_type_names_line() {
    let e = err(&GOOD.replace("height_m = 2.5", "height_m = \"tall\""));
    let msg = e.to_string();
    assert!(
        matches!(e, SceneError::Parse { line: Some(4), .. }),
        "{msg}"
    );
}

#[test]
fn negative_length_names_the_field() {
    let e = err(&GOOD.replace("size_m = [1.0, 0.6, 0.7]", "size_m = [1.0, -0.6, 0.7]"));
    match &e {
        SceneError::Invalid {
            file,
            line,
            field,
            value,
            ..
        } => {
            assert_eq!(file, "room.toml");
            assert_eq!(*line, Some(10));
            assert_eq!(field, "objects[0].geometry.size_m[1]");
            assert_eq!(value, "-0.6");
        }
        other => panic!("wrong error {other}"),
    }
    assert!(e
        .to_string()
        .starts_with("room.toml:10: field `objects[0].geometry.size_m[1]`"));
}

#[test]
fn nan_is_rejected_with_its_field() {
    let e = err(&GOOD.replace("position_m = [2, 2, 0.7]", "position_m = [2, nan, 0.7]"));
    match e {
        SceneError::Invalid { line, field, .. } => {
            assert_eq!(field, "cards[0].position_m[1]");
            assert_eq!(line, Some(15));
        }
        other => panic!("wrong error {other}"),
    }
}

#[test]
fn missing_mesh_file_names_field_and_path() {
    let e = err(&GOOD.replace(
        r#"geometry = { type = "box", size_m = [1.0, 0.6, 0.7] }"#,
        r#"geometry = { type = "mesh", file = "no-such-chair.obj" }"#,
    ));
    match &e {
        SceneError::Mesh {
            line,
            field,
            mesh_file,
            ..
        } => {
            assert_eq!(*line, Some(10));
            assert_eq!(field, "objects[0].geometry.file");
            assert!(mesh_file.ends_with("no-such-chair.obj"));
        }
        other => panic!("wrong error {other}"),
    }
}

#[test]
fn card_on_unknown_object_and_object_outside_room() {
    let e = err(&GOOD.replace("object = \"table\"", "object = \"bed\""));
    assert!(e.to_string().contains("cards[0].object"), "{e}");
    let e = err(&GOOD.replace("position_m = [2, 2, 0]", "position_m = [9, 2, 0]"));
    assert!(e.to_string().contains("objects[0].position_m"), "{e}");
}

#[test]
fn meshes_load_from_obj_stl_and_ply() {
    let dir = std::env::temp_dir().join(format!("uvbot-mesh-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // one unit tetrahedron in each format (outward faces)
    std::fs::write(
        dir.join("t.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("t.ply"),
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
    )
    .unwrap();
    let stl = "solid t\n".to_string()
        + &[
            ([0., 0., -1.], [[0., 0., 0.], [0., 1., 0.], [1., 0., 0.]]),
            ([0., -1., 0.], [[0., 0., 0.], [1., 0., 0.], [0., 0., 1.]]),
            ([-1., 0., 0.], [[0., 0., 0.], [0., 0., 1.], [0., 1., 0.]]),
            (
                [0.577, 0.577, 0.577],
                [[1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
            ),
        ]
        .iter()
        .map(|(n, vs)| {
            let mut s = format!("facet normal {} {} {}\nouter loop\n", n[0], n[1], n[2]);
            for v in vs {
                s += &format!("vertex {} {} {}\n", v[0], v[1], v[2]);
            }
            s + "endloop\nendfacet\n"
        })
        .collect::<String>()
        + "endsolid t\n";
    std::fs::write(dir.join("t.stl"), stl).unwrap();
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let area = 1.5 + 0.5 * 3f64.sqrt();
    for f in ["t.obj", "t.stl", "t.ply"] {
        let src = GOOD
            .replace(
                r#"geometry = { type = "box", size_m = [1.0, 0.6, 0.7] }"#,
                &format!(r#"geometry = {{ type = "mesh", file = "{f}", scale = 0.5 }}"#),
            )
            // the card on the slanted face x + y + z = 0.5 of the tetrahedron
            .replace("position_m = [2, 2, 0.7]", "position_m = [2.2, 2.2, 0.1]");
        let s = parse_scene(&src, "room.toml", &dir).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(s.objects[0].triangles.len(), 4, "{f}");
        assert!(
            (s.objects[0].area_m2() - 0.25 * area).abs() < 1e-6,
            "{f}: {}",
            s.objects[0].area_m2()
        );
    }
    let src = GOOD.replace(
        r#"geometry = { type = "box", size_m = [1.0, 0.6, 0.7] }"#,
        r#"geometry = { type = "mesh", file = "bad.obj" }"#,
    );
    assert!(matches!(
        parse_scene(&src, "room.toml", &dir),
        Err(SceneError::Mesh { .. })
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_arm_mounted_off_the_chassis_top_and_the_old_reach_envelope_are_refused() {
    let with_robot = |robot: &str| format!("{GOOD}\n[robot]\n{robot}\n");
    let e = err(&with_robot("arm_mount_forward_m = 0.5"));
    match &e {
        SceneError::Invalid { line, field, .. } => {
            assert_eq!(field, "robot.arm_mount_forward_m");
            assert_eq!(*line, Some(19), "{e}");
        }
        other => panic!("wrong error {other}"),
    }
    assert!(e.to_string().contains("chassis top"), "{e}");
    // the chassis is 0.8 m long: 0.3 m ahead still stands on it
    parse_scene(
        &with_robot("arm_mount_forward_m = 0.3"),
        "room.toml",
        Path::new("."),
    )
    .unwrap();
    // the reach is the TM5-700's now, not a setting: named, not ignored
    let e = err(&with_robot("reach_m = 0.9"));
    assert!(e.to_string().contains("reach_m"), "{e}");
}

#[test]
fn the_documented_example_scene_parses() {
    let readme = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/README.md"
    ))
    .unwrap();
    let block = readme
        .split("```toml\n")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    let s = parse_scene(block, "scenes/README.md", Path::new(".")).unwrap();
    assert_eq!(s.name, "my-room");
    assert_eq!(s.standards.max_segment_dwell_s, 30.0);
}
