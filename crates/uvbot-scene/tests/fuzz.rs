//! The fuzz suite of the scene and mesh readers: seeded structured
//! mutations of the built-in scenes (numbers replaced by NaN, ∞, 1e308,
//! 1e-300, strings, arrays; fields removed, repeated, added; arrays
//! lengthened; objects moved out of the room) and seeded random byte
//! mutations of the scene and mesh files. Every case must end in a scene
//! that keeps the format's promises (objects and cards inside the room,
//! finite values) or in an error that names the file and the line or the
//! field — never a panic, never a hang (each case is bounded by the
//! validation's limits).
#![allow(clippy::unwrap_used)]

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_scene::mesh::load_mesh_bytes;
use uvbot_scene::{builtin_source, parse_scene, parse_scene_bytes, SceneError};

const NAMES: [&str; 2] = ["patient-ward", "clinic-room"];

/// Byte ranges of the number literals in a TOML text.
fn numbers(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_comment = false;
    let mut in_string = false;
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            in_comment = false;
        } else if !in_comment && c == b'"' {
            in_string = !in_string;
        } else if !in_string && c == b'#' {
            in_comment = true;
        }
        let starts = !in_comment
            && !in_string
            && (c.is_ascii_digit() || c == b'-')
            && i > 0
            && matches!(b[i - 1], b' ' | b'[' | b',' | b'=');
        if starts {
            let j = (i + 1..b.len())
                .find(|&j| !(b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'-' | b'+')))
                .unwrap_or(b.len());
            out.push((i, j));
            i = j;
            continue;
        }
        i += 1;
    }
    out
}

const VALUES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-300",
    "-1e-300",
    "0",
    "-1",
    "0.0",
    "1e6",
    "\"2.7\"",
    "[1, 2]",
    "true",
    "{ a = 1 }",
    "9999999999999999999",
    "-0.0",
    "1e-12",
];

/// One structured mutation of a scene's text.
fn mutate(src: &str, rng: &mut ChaCha8Rng) -> String {
    let lines: Vec<&str> = src.lines().collect();
    let nums = numbers(src);
    match rng.random_range(0..8) {
        0 | 1 => {
            // a number replaced by an odd value
            let (a, b) = nums[rng.random_range(0..nums.len())];
            let v = VALUES[rng.random_range(0..VALUES.len())];
            format!("{}{v}{}", &src[..a], &src[b..])
        }
        2 => {
            // a number scaled far (objects through walls, tiny or huge sizes)
            let (a, b) = nums[rng.random_range(0..nums.len())];
            let x: f64 = src[a..b].parse().unwrap_or(1.0);
            let f = [10.0, 100.0, -1.0, 1e-6, 3.0, 1e200][rng.random_range(0..6)];
            format!("{}{}{}", &src[..a], x * f + 1.0, &src[b..])
        }
        3 => {
            // an array lengthened by a number or a string
            let ends: Vec<usize> = src.match_indices(']').map(|(i, _)| i).collect();
            let at = ends[rng.random_range(0..ends.len())];
            let extra = [", 1.5", ", \"junk\"", ", [0]", ", nan"][rng.random_range(0..4)];
            format!("{}{extra}{}", &src[..at], &src[at..])
        }
        4 => {
            // a line removed (a missing field)
            let k = rng.random_range(0..lines.len());
            lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n")
        }
        5 => {
            // a line repeated (a duplicate key or a repeated table)
            let k = rng.random_range(0..lines.len());
            let mut out: Vec<&str> = lines.clone();
            out.insert(k, lines[k]);
            out.join("\n")
        }
        6 => {
            // an unknown field, or a known one in the wrong table
            let k = rng.random_range(0..lines.len());
            let field = [
                "colour = \"red\"",
                "reach_m = 0.9",
                "height_m = 2.5",
                "id = \"x\"",
            ][rng.random_range(0..4)];
            let mut out: Vec<&str> = lines.clone();
            out.insert(k, field);
            out.join("\n")
        }
        _ => {
            // two mutations at once
            let once = mutate(src, rng);
            mutate(&once, rng)
        }
    }
}

/// The error names the file, and the line or the field.
fn assert_named(e: &SceneError, file: &str, case: &str) {
    let msg = e.to_string();
    assert!(
        msg.starts_with(file),
        "{case}: the error does not name the file: {msg}"
    );
    let located = match e {
        SceneError::Parse { line, .. } => line.is_some(),
        SceneError::Invalid { line, field, .. } => line.is_some() && !field.is_empty(),
        SceneError::Mesh { field, .. } => !field.is_empty(),
        SceneError::Io { .. } => true,
    };
    assert!(located, "{case}: the error names no line or field: {msg}");
}

/// How far outside the room an accepted scene may reach, m: the
/// containment check's 1 cm (what lies further is clipped or refused).
const OUTSIDE_M: f64 = 0.011;

/// Whether `(x, y)` lies in the polygon or within `tol` of its boundary,
/// written apart from the scene's own containment test (crossings for the
/// inside, the distance to each edge for the margin).
fn in_polygon(poly: &[[f64; 2]], x: f64, y: f64, tol: f64) -> bool {
    let mut inside = false;
    let mut near = false;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        if (a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
            inside = !inside;
        }
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let t = (((x - a[0]) * ex + (y - a[1]) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
        near |= (a[0] + t * ex - x).hypot(a[1] + t * ey - y) <= tol;
    }
    inside || near
}

/// What an accepted scene promises, checked on every one: a sampling
/// density that is finite and positive; every object's vertices finite and
/// inside the room (floor polygon and height, within [`OUTSIDE_M`]); every
/// card on an object of the scene, its reading point inside the room, its
/// normal of unit length.
fn assert_sound(s: &uvbot_scene::Scene, case: &str) {
    assert!(
        s.points_per_m2.is_finite() && s.points_per_m2 > 0.0,
        "{case}"
    );
    assert!(s.height_m.is_finite() && s.height_m > 0.0, "{case}");
    let inside = |p: &uvbot_core::Point3| {
        p.iter().all(|c| c.is_finite())
            && p.z > -OUTSIDE_M
            && p.z < s.height_m + OUTSIDE_M
            && in_polygon(&s.floor_polygon_m, p.x, p.y, OUTSIDE_M)
    };
    for o in &s.objects {
        for v in o.triangles.iter().flatten() {
            assert!(
                inside(v),
                "{case}: {} has a vertex at {v:?}, outside the room",
                o.id
            );
        }
    }
    for c in &s.cards {
        assert!(c.object < s.objects.len(), "{case}: card {}", c.id);
        assert!(
            inside(&c.reading_point_m),
            "{case}: card {} reads outside the room",
            c.id
        );
        assert!(
            (c.normal.norm() - 1.0).abs() < 1e-9,
            "{case}: card {} normal {:?} at {:?}",
            c.id,
            c.normal,
            c.position_m
        );
    }
}

#[test]
fn structured_mutations_of_the_built_in_scenes_end_in_a_scene_or_a_named_error() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut ok, mut refused) = (0, 0);
    for case in 0..5000 {
        let name = NAMES[case % 2];
        let src = mutate(builtin_source(name).unwrap(), &mut rng);
        match parse_scene(&src, "room.toml", Path::new(".")) {
            Ok(s) => {
                ok += 1;
                assert_sound(&s, &format!("case {case}"));
            }
            Err(e) => {
                refused += 1;
                assert_named(&e, "room.toml", &format!("case {case}"));
            }
        }
    }
    println!("structured: {ok} accepted, {refused} refused");
    assert!(
        refused > 2500 && ok > 500,
        "{ok} accepted, {refused} refused"
    );
}

#[test]
fn random_byte_mutations_of_the_built_in_scenes_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..2000 {
        let mut bytes = builtin_source(NAMES[case % 2]).unwrap().as_bytes().to_vec();
        for _ in 0..rng.random_range(1..6) {
            let at = rng.random_range(0..bytes.len());
            match rng.random_range(0..3) {
                0 => bytes[at] = rng.random(),
                1 => {
                    bytes.remove(at);
                }
                _ => bytes.insert(at, rng.random()),
            }
        }
        match parse_scene_bytes(&bytes, "room.toml", Path::new(".")) {
            Ok(s) => assert_sound(&s, &format!("bytes case {case}")),
            Err(e) => assert_named(&e, "room.toml", &format!("case {case}")),
        }
    }
}

const OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
const PLY: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

fn binary_stl() -> Vec<u8> {
    let tris = [
        [[0f32, 0., 0.], [0., 1., 0.], [1., 0., 0.]],
        [[0., 0., 0.], [1., 0., 0.], [0., 0., 1.]],
        [[0., 0., 0.], [0., 0., 1.], [0., 1., 0.]],
        [[1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
    ];
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

#[test]
fn mesh_readers_take_any_bytes_without_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let stl = binary_stl();
    let sources: [(&str, &[u8]); 3] = [
        ("obj", OBJ.as_bytes()),
        ("ply", PLY.as_bytes()),
        ("stl", &stl),
    ];
    for (ext, good) in sources {
        let m = load_mesh_bytes(good, ext).unwrap_or_else(|e| panic!("{ext}: {e}"));
        assert_eq!(m.triangles.len(), 4, "{ext}");
    }
    let mut refused = 0;
    for case in 0..3000 {
        let (ext, good) = sources[case % 3];
        let mut bytes = good.to_vec();
        for _ in 0..rng.random_range(1..5) {
            let at = rng.random_range(0..bytes.len());
            match rng.random_range(0..4) {
                0 => bytes[at] = rng.random(),
                1 => {
                    bytes.remove(at);
                }
                2 => bytes.insert(at, rng.random()),
                _ => bytes.insert(at, b"-0123456789 \n"[rng.random_range(0..13)]),
            }
        }
        match load_mesh_bytes(&bytes, ext) {
            Ok(m) => {
                // whatever is accepted indexes its own vertices and is finite
                let n = m.vertices.len() as u32;
                assert!(m.triangles.iter().flatten().all(|&i| i < n), "case {case}");
                assert!(m.vertices.iter().all(|v| v.iter().all(|c| c.is_finite())));
            }
            Err(e) => {
                refused += 1;
                assert!(!e.is_empty(), "case {case}");
            }
        }
    }
    assert!(refused > 300, "{refused}");
}
