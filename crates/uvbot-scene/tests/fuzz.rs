//! The fuzz suite of the scene and mesh readers: seeded structured
//! mutations of the built-in scenes (numbers replaced by NaN, ∞, 1e308,
//! 1e-300, strings, arrays; fields removed, repeated, added; arrays
//! lengthened; objects moved out of the room) and seeded random byte
//! mutations of the scene and mesh files. Every case must end in a scene
//! or in an error that names the file and the line or the field — never a
//! panic, never a hang (each case is bounded by the validation's limits).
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
                // what was accepted is sound: objects and cards inside the room
                for o in &s.objects {
                    for v in o.triangles.iter().flatten() {
                        assert!(v.z > -0.011 && v.z < s.height_m + 0.011, "case {case}");
                    }
                }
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
        if let Err(e) = parse_scene_bytes(&bytes, "room.toml", Path::new(".")) {
            assert_named(&e, "room.toml", &format!("case {case}"));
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
