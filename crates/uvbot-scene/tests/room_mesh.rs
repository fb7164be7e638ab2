#![allow(clippy::unwrap_used)]
//! Rooms given as one mesh: the floor polygon, height and objects derived
//! from a scanned-like mesh of a built-in room match the room it was made
//! from; a mesh without groups is split into its connected components;
//! what cannot be derived is an error naming the field.

use std::fmt::Write as _;

use uvbot_scene::format::SceneFile;
use uvbot_scene::synth::{box_grid, room_mesh, MeshedSettings};
use uvbot_scene::{load_scene, SceneError};

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("uvbot-room-mesh-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_clinic_as_one_scanned_mesh_gives_back_its_floor_height_and_objects() {
    let source = uvbot_scene::builtin_source("clinic-room").unwrap();
    let file: SceneFile = toml::from_str(source).unwrap();
    let settings = MeshedSettings {
        edge_m: 0.08,
        noise_m: 0.003,
        seed: 2,
        ..Default::default()
    };
    let (obj, scene_file) = room_mesh(&file, &settings).unwrap();
    let dir = temp("clinic");
    std::fs::write(dir.join("room.obj"), obj).unwrap();
    let path = dir.join("scene.toml");
    let text = toml::to_string(&scene_file).unwrap();
    assert!(!text.contains("floor_polygon_m") && scene_file.room.height_m.is_none());
    std::fs::write(&path, text).unwrap();
    let scene = load_scene(&path).unwrap();
    let original = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    // the polygon: the same corners within the noise and the outline tolerance
    assert_eq!(
        scene.floor_polygon_m.len(),
        original.floor_polygon_m.len(),
        "{:?}",
        scene.floor_polygon_m
    );
    for c in &original.floor_polygon_m {
        let d = scene
            .floor_polygon_m
            .iter()
            .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 0.01, "corner {c:?} off by {d}");
    }
    assert!((scene.height_m - original.height_m).abs() <= 0.0031);
    let report = scene.room_mesh.as_ref().unwrap();
    assert_eq!(report.split_by, "OBJ objects and groups");
    assert_eq!(report.shell_chosen, "by name");
    assert_eq!(
        report.shell_parts,
        ["floor", "ceiling", "wall-1", "wall-2", "wall-3", "wall-4"]
    );
    assert_eq!(report.parts, original.objects.len() + 6);
    // every object back, with its class and tier
    assert_eq!(scene.objects.len(), original.objects.len());
    for (m, o) in scene.objects.iter().zip(&original.objects) {
        assert_eq!(
            (&m.id, &m.class, m.hotspot, m.target),
            (&o.id, &o.class, o.hotspot, o.target)
        );
        assert!(m.mesh_geometry().unwrap().closed, "{}", m.id);
        let (lo, hi) = m.bounds();
        let (plo, phi) = o.bounds();
        for k in 0..3 {
            assert!(
                (lo[k] - plo[k]).abs() < 0.0031 && (hi[k] - phi[k]).abs() < 0.0031,
                "{}",
                m.id
            );
        }
    }
    assert_eq!(scene.cards.len(), original.cards.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A closed box room facing inward (one connected shell) with two boxes
/// in it, as one OBJ without groups.
fn ungrouped_room() -> String {
    let mut tris: Vec<[uvbot_core::Point3; 3]> = box_grid([5.0, 4.0, 2.6], 0.5)
        .into_iter()
        .map(|t| {
            let shift = uvbot_core::Vector3::new(2.5, 2.0, 0.0);
            [t[0] + shift, t[2] + shift, t[1] + shift]
        })
        .collect();
    for (x, y, size) in [(1.0, 1.0, [1.0, 0.6, 0.8]), (3.5, 2.5, [0.6, 0.6, 1.2])] {
        let shift = uvbot_core::Vector3::new(x, y, 0.0);
        tris.extend(
            box_grid(size, 0.2)
                .into_iter()
                .map(|t| t.map(|v| v + shift)),
        );
    }
    let mut text = String::new();
    for t in &tris {
        for v in t {
            let _ = writeln!(text, "v {} {} {}", v.x, v.y, v.z);
        }
    }
    for k in 0..tris.len() {
        let _ = writeln!(text, "f {} {} {}", 3 * k + 1, 3 * k + 2, 3 * k + 3);
    }
    text
}

#[test]
fn a_mesh_without_groups_is_split_into_components_and_classed_by_region() {
    let dir = temp("ungrouped");
    std::fs::write(dir.join("scan.obj"), ungrouped_room()).unwrap();
    let scene = "name = \"scan\"\n[room.mesh]\nfile = \"scan.obj\"\n\
                 [[room.mesh.parts]]\nregion_m = [[0, 0, 0], [2, 2, 2]]\nclass = \"bed\"\n\
                 [[room.mesh.parts]]\nname = \"scan-*\"\nclass = \"iv_pole\"\n";
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let s = load_scene(&dir.join("scene.toml")).unwrap();
    let report = s.room_mesh.as_ref().unwrap();
    assert_eq!(report.split_by, "connected components");
    assert_eq!(report.shell_chosen, "by extent");
    assert_eq!(report.shell_parts, ["scan-1"]);
    // the same file named `room.obj`: its components `room-1`, `room-2`, …
    // are named after the file, not matched by the default `room*`
    std::fs::write(dir.join("room.obj"), ungrouped_room()).unwrap();
    std::fs::write(
        dir.join("room.toml"),
        "name = \"room\"\n[room.mesh]\nfile = \"room.obj\"\n",
    )
    .unwrap();
    let r = load_scene(&dir.join("room.toml")).unwrap();
    let rr = r.room_mesh.as_ref().unwrap();
    assert_eq!(
        (rr.shell_chosen.as_str(), rr.shell_parts.as_slice()),
        ("by extent", ["room-1".to_string()].as_slice())
    );
    assert!(!r.objects.is_empty());
    assert_eq!(s.floor_polygon_m.len(), 4, "{:?}", s.floor_polygon_m);
    assert!((report.floor_area_m2 - 20.0).abs() < 1e-9);
    // OBJ coordinates are read as f32
    assert!((s.height_m - 2.6).abs() < 1e-6);
    let ids: Vec<(&str, &str, bool)> = s
        .objects
        .iter()
        .map(|o| (o.id.as_str(), o.class.as_str(), o.hotspot))
        .collect();
    // the default risk table: a bed is not high-touch (its rails are), an IV pole is
    assert_eq!(ids, [("scan-2", "bed", false), ("scan-3", "iv_pole", true)]);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn refused(dir: &std::path::Path, scene: &str) -> (String, String) {
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    match load_scene(&dir.join("scene.toml")) {
        Err(e @ SceneError::Mesh { .. }) => {
            let SceneError::Mesh { ref field, .. } = e else {
                unreachable!()
            };
            (e.to_string(), field.clone())
        }
        Err(e @ SceneError::Invalid { .. }) => {
            let SceneError::Invalid { ref field, .. } = e else {
                unreachable!()
            };
            (e.to_string(), field.clone())
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn what_cannot_be_derived_is_an_error_naming_the_field() {
    let dir = temp("errors");
    // lifted a metre: the floor is not at z = 0
    let lifted: String = ungrouped_room()
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(v) => {
                let c: Vec<f64> = v.split(' ').map(|x| x.parse().unwrap()).collect();
                format!("v {} {} {}\n", c[0], c[1], c[2] + 1.0)
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(dir.join("lifted.obj"), lifted).unwrap();
    let (msg, field) = refused(&dir, "name = \"x\"\n[room.mesh]\nfile = \"lifted.obj\"\n");
    assert_eq!(field, "room.mesh.file");
    assert!(
        msg.contains("z = 1.000") && msg.contains("room coordinates"),
        "{msg}"
    );
    // two loose boxes: no shell
    let boxes: String = ungrouped_room();
    let n_room = box_grid([5.0, 4.0, 2.6], 0.5).len();
    let loose: String = {
        let mut out = String::new();
        let lines: Vec<&str> = boxes.lines().collect();
        let verts: Vec<&str> = lines
            .iter()
            .filter(|l| l.starts_with("v "))
            .copied()
            .collect();
        for v in &verts[3 * n_room..] {
            out.push_str(v);
            out.push('\n');
        }
        for k in 0..(verts.len() / 3 - n_room) {
            let _ = writeln!(out, "f {} {} {}", 3 * k + 1, 3 * k + 2, 3 * k + 3);
        }
        out
    };
    std::fs::write(dir.join("loose.obj"), loose).unwrap();
    let (msg, field) = refused(&dir, "name = \"x\"\n[room.mesh]\nfile = \"loose.obj\"\n");
    assert_eq!(field, "room.mesh.file");
    assert!(
        msg.contains("no part is the room's shell") && msg.contains("loose-1, loose-2"),
        "{msg}"
    );
    // neither polygon nor mesh
    let (msg, field) = refused(&dir, "name = \"x\"\n[room]\nheight_m = 2.5\n");
    assert_eq!(field, "room.floor_polygon_m");
    assert!(msg.contains("[room.mesh]"), "{msg}");
    // a rule that names nothing
    std::fs::write(dir.join("scan.obj"), ungrouped_room()).unwrap();
    let (msg, field) = refused(
        &dir,
        "name = \"x\"\n[room.mesh]\nfile = \"scan.obj\"\n[[room.mesh.parts]]\nclass = \"bed\"\n",
    );
    assert_eq!(field, "room.mesh.parts[0]", "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_obj_is_split_by_its_materials_when_asked() {
    let dir = temp("materials");
    // the room's faces are listed first, then the boxes': reorder so that
    // the room's first half, the boxes, then its second half follow
    let text = ungrouped_room();
    let verts: Vec<&str> = text.lines().filter(|l| l.starts_with("v ")).collect();
    let faces: Vec<&str> = text.lines().filter(|l| l.starts_with("f ")).collect();
    let n_room = box_grid([5.0, 4.0, 2.6], 0.5).len();
    let n_first = box_grid([1.0, 0.6, 0.8], 0.2).len();
    let mut obj = String::from("mtllib room.mtl\n");
    for v in &verts {
        let _ = writeln!(obj, "{v}");
    }
    let half = n_room / 2;
    let runs: [(&str, std::ops::Range<usize>); 4] = [
        ("paint", 0..half),
        ("wood", n_room..n_room + n_first),
        ("steel", n_room + n_first..faces.len()),
        ("paint", half..n_room),
    ];
    for (m, r) in &runs {
        let _ = writeln!(obj, "usemtl {m}");
        for f in &faces[r.clone()] {
            let _ = writeln!(obj, "{f}");
        }
    }
    // a quad and a pentagon (2 and 3 triangles) under the wood, on the
    // first box's top
    let n = verts.len();
    let _ = writeln!(
        obj,
        "usemtl wood\nv 0.8 0.8 0.8\nv 1.2 0.8 0.8\nv 1.2 1.2 0.8\nv 0.8 1.2 0.8\nv 1.0 0.7 0.8\n\
         f {} {} {} {}\nf {} {} {} {} {}",
        n + 1,
        n + 2,
        n + 3,
        n + 4,
        n + 1,
        n + 5,
        n + 2,
        n + 3,
        n + 4
    );
    std::fs::write(dir.join("scan.obj"), &obj).unwrap();
    let mesh = uvbot_scene::mesh::load_mesh(&dir.join("scan.obj")).unwrap();
    let names: Vec<(&str, usize)> = mesh
        .materials
        .iter()
        .map(|(m, r)| (m.as_str(), r.len()))
        .collect();
    let n_second = faces.len() - n_room - n_first;
    assert_eq!(
        names,
        [
            ("paint", half),
            ("wood", n_first),
            ("steel", n_second),
            ("paint", n_room - half),
            ("wood", 5)
        ]
    );
    let scene = "name = \"scan\"\n[room.mesh]\nfile = \"scan.obj\"\nsplit = \"materials\"\n\
                 shell = [\"paint\"]\n\
                 [[room.mesh.parts]]\nname = \"wood\"\nclass = \"bed\"\n\
                 [[room.mesh.parts]]\nname = \"steel\"\nclass = \"iv_pole\"\n";
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let s = load_scene(&dir.join("scene.toml")).unwrap();
    let report = s.room_mesh.as_ref().unwrap();
    assert_eq!(report.split_by, "OBJ materials");
    assert_eq!(report.shell_parts, ["paint"]);
    assert!((report.floor_area_m2 - 20.0).abs() < 1e-9);
    let ids: Vec<(&str, &str, bool)> = s
        .objects
        .iter()
        .map(|o| (o.id.as_str(), o.class.as_str(), o.hotspot))
        .collect();
    assert_eq!(ids, [("wood", "bed", false), ("steel", "iv_pole", true)]);
    // the wood's two runs are one object: the box and the two extra faces
    assert_eq!(s.objects[0].triangles.len(), n_first + 5);
    // without `split`, an OBJ without groups is still cut into components
    std::fs::write(
        dir.join("scene.toml"),
        "name = \"scan\"\n[room.mesh]\nfile = \"scan.obj\"\n",
    )
    .unwrap();
    let s = load_scene(&dir.join("scene.toml")).unwrap();
    assert_eq!(s.room_mesh.unwrap().split_by, "connected components");
    // asked of a file without materials, or a split that does not exist
    std::fs::write(dir.join("plain.obj"), ungrouped_room()).unwrap();
    for (split, file, want) in [
        ("materials", "plain.obj", "has none"),
        (
            "layers",
            "scan.obj",
            "\"groups\", \"materials\" or \"components\"",
        ),
    ] {
        let (msg, field) = refused(
            &dir,
            &format!("name = \"x\"\n[room.mesh]\nfile = \"{file}\"\nsplit = \"{split}\"\n"),
        );
        assert_eq!(field, "room.mesh.split", "{msg}");
        assert!(msg.contains(want), "{msg}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The ward scanned with some of its objects through the floor and the
/// walls, as a real scan gives them; `moves`: (object id, new position).
fn scanned_ward(name: &str, moves: &[(&str, [f64; 3])]) -> Result<uvbot_scene::Scene, SceneError> {
    let mut file: SceneFile =
        toml::from_str(uvbot_scene::builtin_source("patient-ward").unwrap()).unwrap();
    for (id, p) in moves {
        file.objects
            .iter_mut()
            .find(|o| o.id == *id)
            .unwrap()
            .position_m = *p;
        file.cards.retain(|c| c.object != *id);
    }
    let settings = MeshedSettings {
        edge_m: 0.08,
        noise_m: 0.002,
        seed: 3,
        ..Default::default()
    };
    let (obj, scene_file) = room_mesh(&file, &settings).unwrap();
    let dir = temp(name);
    std::fs::write(dir.join("room.obj"), obj).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, toml::to_string(&scene_file).unwrap()).unwrap();
    load_scene(&path)
}

#[test]
fn a_scan_through_the_floor_and_walls_is_clipped_to_the_room_and_said_so() {
    // the wardrobe 4.4 cm and the curtain 17 cm through their walls (x = 0,
    // x = 3.5): a real hospital scan's figures
    let scene = scanned_ward(
        "clipped",
        &[
            ("wardrobe", [0.256, 1.4, 0.0]),
            ("curtain", [3.42, 3.3, 0.3]),
        ],
    )
    .unwrap();
    let cut: Vec<&str> = scene.clipped.iter().map(|c| c.object.as_str()).collect();
    assert_eq!(cut, ["wardrobe", "curtain"], "{:?}", scene.clipped);
    for (c, depth) in scene.clipped.iter().zip([0.044, 0.17]) {
        let reach = c.below_floor_m.max(c.through_walls_m);
        assert!((reach - depth).abs() < 0.006, "{c}");
        assert!(c.share > 0.0 && c.share < 0.5, "{c}");
        let o = &scene.objects[scene.object_index(&c.object).unwrap()];
        // what is left lies in the room, and with the cut makes the whole
        for v in o.triangles.iter().flatten() {
            assert!(
                v.z >= -1e-9 && v.x >= -1e-9 && v.x <= 3.5 + 1e-9,
                "{} at {v:?}",
                c.object
            );
        }
        let s = c.to_string();
        assert!(
            s.contains("clipped to the room") && s.contains(&c.object),
            "{s}"
        );
    }
    // the curtain's 17 cm of 50 through the wall: its cut is that share of
    // its four sides' and top's area, within the scan's noise
    let curtain = &scene.clipped[1];
    let (w, d, h) = (0.5, 0.08, 1.6);
    let total = 2.0 * (w * d + w * h + d * h);
    let outside = 0.17 / w * (2.0 * w * d + 2.0 * w * h) + d * h;
    assert!(
        (curtain.area_m2 - outside).abs() < 0.03 * total,
        "{curtain}: want {outside:.4} m²"
    );
    // an object mostly through the wall is refused, not clipped
    let e = scanned_ward("refused", &[("sink", [3.7, 1.6, 0.0])]).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("mostly inside the room") && msg.contains("sink"),
        "{msg}"
    );
}

#[test]
fn a_scanned_bed_below_the_floor_loses_its_sunk_part_only() {
    // a bed mesh 1.4 cm below the floor (a real scan's figure): its bottom
    // face and the lowest 1.4 cm of its sides cut away, nothing else
    let dir = temp("sunk");
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    let bed = uvbot_scene::synth::obj_text(&box_grid([1.0, 2.1, 0.6], 0.1), 0.0, &mut rng);
    std::fs::write(dir.join("bed.obj"), bed).unwrap();
    let text = "name = \"sunk\"\n[room]\nfloor_polygon_m = [[0, 0], [4, 0], [4, 5], [0, 5]]\nheight_m = 2.6\n\
        [[objects]]\nid = \"bed\"\nclass = \"bed\"\nposition_m = [2, 2.5, -0.014]\n\
        geometry = { type = \"mesh\", file = \"bed.obj\" }\n";
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let scene = load_scene(&dir.join("scene.toml")).unwrap();
    assert_eq!(scene.clipped.len(), 1);
    let c = &scene.clipped[0];
    assert!(
        (c.below_floor_m - 0.014).abs() < 1e-9 && c.through_walls_m == 0.0,
        "{c}"
    );
    // the bottom 1.0 × 2.1 and a 1.4 cm band of the sides, 2 × (1.0 + 2.1)
    let want = 1.0 * 2.1 + 0.014 * 2.0 * (1.0 + 2.1);
    assert!((c.area_m2 - want).abs() < 1e-6, "{c}: want {want}");
    let lo = scene.objects[0].bounds().0;
    assert!(lo.z.abs() < 1e-12, "{lo:?}");
}

#[test]
fn a_device_given_as_a_mesh_or_cloud_is_refused_before_reading() {
    let zero = std::path::Path::new("/dev/zero");
    if zero.exists() {
        let e = uvbot_scene::mesh::load_mesh(zero).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let e = uvbot_scene::cloud::load_cloud(zero).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
    }
}

/// The reference: the table of which pattern prefixes match which name
/// prefixes (dynamic programming, no backtracking).
fn matches_by_table(p: &[char], n: &[char]) -> bool {
    let mut t = vec![vec![false; n.len() + 1]; p.len() + 1];
    t[0][0] = true;
    for i in 1..=p.len() {
        for j in 0..=n.len() {
            t[i][j] = match p[i - 1] {
                '*' => t[i - 1][j] || (j > 0 && t[i][j - 1]),
                c => j > 0 && t[i - 1][j - 1] && (c == '?' || c.eq_ignore_ascii_case(&n[j - 1])),
            };
        }
    }
    t[p.len()][n.len()]
}

#[test]
fn name_patterns_match_as_the_table_says_and_never_backtrack_exponentially() {
    use rand::{Rng, SeedableRng};
    use uvbot_scene::room_mesh::name_matches;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let (pat, nam) = (['a', 'b', 'é', '*', '?'], ['a', 'B', 'b', 'é']);
    let (mut yes, mut cases) = (0, 0);
    for _ in 0..20_000 {
        let p: String = (0..rng.random_range(0..8))
            .map(|_| pat[rng.random_range(0..pat.len())])
            .collect();
        let n: String = (0..rng.random_range(0..10))
            .map(|_| nam[rng.random_range(0..nam.len())])
            .collect();
        let want = matches_by_table(
            &p.chars().collect::<Vec<_>>(),
            &n.chars().collect::<Vec<_>>(),
        );
        assert_eq!(name_matches(&p, &n), want, "`{p}` on `{n}`");
        yes += usize::from(want);
        cases += 1;
    }
    assert!(
        yes > cases / 10 && yes < cases * 9 / 10,
        "{yes} of {cases} match"
    );
    // a pattern that made the recursive matcher try every split of a
    // 50-character name (2⁵⁰ ways): answered at once
    let name = "a".repeat(50);
    assert!(!name_matches("*a*a*a*a*a*a*a*a*a*a*a*a*b", &name));
    assert!(name_matches("*a*a*a*a*a*a*a*a*a*a*a*a*", &name));
    // `?` is one character, not one byte
    assert!(name_matches("b?d", "béd"));
}
