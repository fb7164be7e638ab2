//! Scanned-like meshes of a scene's boxes and cylinders, for tests and the
//! bench: every face cut into a grid of triangles no longer than a given
//! edge (neighbouring faces cut their shared edge alike, so the mesh stays
//! closed), every welded vertex moved by seeded noise, written as OBJ files
//! in each object's own frame; the scene file is rewritten to use them.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::format::{GeometryFile, SceneFile};
use uvbot_core::Point3;

/// How a scene's solids are meshed.
#[derive(Debug, Clone, Copy)]
pub struct MeshedSettings {
    /// Longest triangle edge before noise, m.
    pub edge_m: f64,
    /// Each welded vertex moves by up to this much along each axis, m.
    pub noise_m: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Boxes at least 15 cm in every direction get an internal layer: a
    /// second box 3 cm inside (as scans of mattresses and upholstery
    /// have), part of the same mesh.
    pub internal_layers: bool,
    /// This share of the faces is wound inward, at random.
    pub turned_share: f64,
}

impl Default for MeshedSettings {
    fn default() -> Self {
        Self {
            edge_m: 0.08,
            noise_m: 0.003,
            seed: 1,
            internal_layers: false,
            turned_share: 0.0,
        }
    }
}

/// An object's solid as scanned: its grid, an internal layer when asked
/// and large enough, some faces turned.
fn scanned(
    geometry: &GeometryFile,
    settings: &MeshedSettings,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<[Point3; 3]>> {
    let mut tris = match *geometry {
        GeometryFile::Box { size_m } => {
            let mut t = box_grid(size_m, settings.edge_m);
            if settings.internal_layers && size_m.iter().all(|&s| s >= 0.15) {
                let inner = size_m.map(|s| s - 0.06);
                t.extend(
                    box_grid(inner, settings.edge_m)
                        .into_iter()
                        .map(|tri| tri.map(|v| v + uvbot_core::Vector3::new(0.0, 0.0, 0.03))),
                );
            }
            t
        }
        GeometryFile::Cylinder { radius_m, height_m } => {
            cylinder_grid(radius_m, height_m, settings.edge_m)
        }
        GeometryFile::Mesh { .. } | GeometryFile::Cloud { .. } => return None,
    };
    if settings.turned_share > 0.0 {
        for t in &mut tris {
            if rng.random_bool(settings.turned_share.clamp(0.0, 1.0)) {
                t.swap(1, 2);
            }
        }
    }
    Some(tris)
}

/// A face of a box: origin corner, the two edge vectors (`u × v` points
/// outward) and the cells along each.
type Face = (Point3, [f64; 3], [f64; 3], usize, usize);

/// A box `[x, y, z]` standing on the origin, each face a grid of cells no
/// longer than `edge_m`; triangles wind counter-clockwise seen from outside.
pub fn box_grid(size_m: [f64; 3], edge_m: f64) -> Vec<[Point3; 3]> {
    let n = size_m.map(|s| ((s / edge_m).ceil() as usize).max(1));
    let [hx, hy, h] = [0.5 * size_m[0], 0.5 * size_m[1], size_m[2]];
    let mut out = Vec::new();
    // each face: origin corner, two edge vectors (u × v points outward), counts
    let x = |t: f64| 2.0 * hx * t;
    let y = |t: f64| 2.0 * hy * t;
    let faces: [Face; 6] = [
        // +x: u = +y, v = +z
        (
            Point3::new(hx, -hy, 0.0),
            [0.0, y(1.0), 0.0],
            [0.0, 0.0, h],
            n[1],
            n[2],
        ),
        // −x: u = −y, v = +z
        (
            Point3::new(-hx, hy, 0.0),
            [0.0, -y(1.0), 0.0],
            [0.0, 0.0, h],
            n[1],
            n[2],
        ),
        // +y: u = −x, v = +z
        (
            Point3::new(hx, hy, 0.0),
            [-x(1.0), 0.0, 0.0],
            [0.0, 0.0, h],
            n[0],
            n[2],
        ),
        // −y: u = +x, v = +z
        (
            Point3::new(-hx, -hy, 0.0),
            [x(1.0), 0.0, 0.0],
            [0.0, 0.0, h],
            n[0],
            n[2],
        ),
        // top: u = +x, v = +y
        (
            Point3::new(-hx, -hy, h),
            [x(1.0), 0.0, 0.0],
            [0.0, y(1.0), 0.0],
            n[0],
            n[1],
        ),
        // bottom: u = +y, v = +x
        (
            Point3::new(-hx, -hy, 0.0),
            [0.0, y(1.0), 0.0],
            [x(1.0), 0.0, 0.0],
            n[1],
            n[0],
        ),
    ];
    for (o, u, v, nu, nv) in faces {
        let at = |i: usize, j: usize| {
            let (a, b) = (i as f64 / nu as f64, j as f64 / nv as f64);
            Point3::new(
                o.x + a * u[0] + b * v[0],
                o.y + a * u[1] + b * v[1],
                o.z + a * u[2] + b * v[2],
            )
        };
        for i in 0..nu {
            for j in 0..nv {
                let (p00, p10, p11, p01) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                out.push([p00, p10, p11]);
                out.push([p00, p11, p01]);
            }
        }
    }
    out
}

/// A vertical cylinder standing on the origin: sides a grid of cells no
/// longer than `edge_m` (at least 24 around), caps as rings of the same
/// count around.
pub fn cylinder_grid(radius_m: f64, height_m: f64, edge_m: f64) -> Vec<[Point3; 3]> {
    let around = ((std::f64::consts::TAU * radius_m / edge_m).ceil() as usize).max(24);
    let up = ((height_m / edge_m).ceil() as usize).max(1);
    let rings = ((radius_m / edge_m).ceil() as usize).max(1);
    let at = |k: usize, r: f64, z: f64| {
        let a = std::f64::consts::TAU * (k % around) as f64 / around as f64;
        Point3::new(r * a.cos(), r * a.sin(), z)
    };
    let mut out = Vec::new();
    for k in 0..around {
        for j in 0..up {
            let (z0, z1) = (
                height_m * j as f64 / up as f64,
                height_m * (j + 1) as f64 / up as f64,
            );
            let (a0, a1) = (at(k, radius_m, z0), at(k + 1, radius_m, z0));
            let (b0, b1) = (at(k, radius_m, z1), at(k + 1, radius_m, z1));
            out.push([a0, a1, b1]);
            out.push([a0, b1, b0]);
        }
        for (z, top) in [(height_m, true), (0.0, false)] {
            for r in 0..rings {
                let (r0, r1) = (
                    radius_m * r as f64 / rings as f64,
                    radius_m * (r + 1) as f64 / rings as f64,
                );
                let (i0, i1) = (at(k, r0, z), at(k + 1, r0, z));
                let (o0, o1) = (at(k, r1, z), at(k + 1, r1, z));
                let mut quad = if r == 0 {
                    vec![[i0, o0, o1]]
                } else {
                    vec![[i0, o0, o1], [i0, o1, i1]]
                };
                if !top {
                    for t in &mut quad {
                        t.swap(1, 2);
                    }
                }
                out.extend(quad);
            }
        }
    }
    out
}

/// Welded vertices (at 1 µm) and faces of a triangle soup.
fn weld(triangles: &[[Point3; 3]]) -> (Vec<Point3>, Vec<[usize; 3]>) {
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut vertices = Vec::new();
    let faces = triangles
        .iter()
        .map(|t| {
            t.map(|p| {
                let key = [p.x, p.y, p.z].map(|c| (c * 1e6).round() as i64);
                *index.entry(key).or_insert_with(|| {
                    vertices.push(p);
                    vertices.len() - 1
                })
            })
        })
        .collect();
    (vertices, faces)
}

/// An OBJ file of the triangles, welded, each vertex moved by up to
/// `noise_m` per axis.
pub fn obj_text(triangles: &[[Point3; 3]], noise_m: f64, rng: &mut ChaCha8Rng) -> String {
    let (vertices, faces) = weld(triangles);
    let mut text = String::new();
    for v in &vertices {
        let mut d = [0.0; 3];
        if noise_m > 0.0 {
            for c in &mut d {
                *c = rng.random_range(-noise_m..noise_m);
            }
        }
        let _ = writeln!(
            text,
            "v {:.6} {:.6} {:.6}",
            v.x + d[0],
            v.y + d[1],
            v.z + d[2]
        );
    }
    for f in &faces {
        let _ = writeln!(text, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    text
}

/// The scene with every box and cylinder replaced by a scanned-like mesh
/// written into `dir` (`<object id>.obj`, paths relative to a scene file
/// in `dir`); also the number of triangles written.
pub fn meshed(
    file: &SceneFile,
    dir: &Path,
    settings: &MeshedSettings,
) -> std::io::Result<(SceneFile, usize)> {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut out = file.clone();
    let mut count = 0;
    for o in &mut out.objects {
        let Some(tris) = scanned(&o.geometry, settings, &mut rng) else {
            continue;
        };
        count += tris.len();
        let name = format!("{}.obj", o.id);
        std::fs::write(dir.join(&name), obj_text(&tris, settings.noise_m, &mut rng))?;
        o.geometry = GeometryFile::Mesh {
            file: name,
            scale: 1.0,
        };
    }
    Ok((out, count))
}

/// A built-in room with its solids meshed ([`meshed`]): the files and
/// `scene.toml` written into `dir`, then loaded as a user's scene would be.
/// Also the number of triangles.
pub fn meshed_builtin(
    name: &str,
    dir: &Path,
    settings: &MeshedSettings,
) -> Result<(crate::Scene, usize), String> {
    let source = crate::builtin_source(name).ok_or_else(|| format!("no built-in room {name}"))?;
    let file: SceneFile = toml::from_str(source).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (out, triangles) =
        meshed(&file, dir, settings).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join("scene.toml");
    let text = toml::to_string(&out).map_err(|e| e.to_string())?;
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    let scene = crate::load_scene(&path).map_err(|e| e.to_string())?;
    Ok((scene, triangles))
}

/// A barycentric grid of a triangle, `k` cells along each edge (shared
/// edges cut with the same `k` match).
fn grid_triangle(t: [Point3; 3], k: usize) -> Vec<[Point3; 3]> {
    let at = |i: usize, j: usize| {
        t[0] + (t[1] - t[0]) * (i as f64 / k as f64) + (t[2] - t[0]) * (j as f64 / k as f64)
    };
    let mut out = Vec::with_capacity(k * k);
    for i in 0..k {
        for j in 0..k - i {
            out.push([at(i, j), at(i + 1, j), at(i, j + 1)]);
            if i + j + 1 < k {
                out.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }
    out
}

/// One scanned-like mesh of a whole room: `o floor`, `o wall-1` …, `o
/// ceiling` (faces toward the room) and every object as `o <id>`, all in
/// room coordinates with seeded noise; and the scene rewritten to read it
/// (`[room.mesh]` with one rule per object giving its class; no polygon, no
/// height, no `[[objects]]`). The floor polygon must be convex.
pub fn room_mesh(
    file: &SceneFile,
    settings: &MeshedSettings,
) -> Result<(String, SceneFile), String> {
    let poly = &file.room.floor_polygon_m;
    let height = file.room.height_m.ok_or("the scene has no height")?;
    let n = poly.len();
    let turn = |i: usize| {
        let [a, b, c] = [poly[i], poly[(i + 1) % n], poly[(i + 2) % n]];
        (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
    };
    let ccw = (0..n).all(|i| turn(i) > 0.0);
    if !(ccw || (0..n).all(|i| turn(i) < 0.0)) {
        return Err("room_mesh meshes convex floors only".into());
    }
    let mut groups = shell_groups(poly, height, ccw, settings.edge_m);
    let rules = object_groups(file, settings, &mut groups)?;
    let text = grouped_obj_text(&groups, settings);
    let mut scene = file.clone();
    scene.objects.clear();
    scene.room.floor_polygon_m.clear();
    scene.room.height_m = None;
    scene.room.mesh = Some(crate::format::RoomMeshFile {
        file: "room.obj".into(),
        scale: 1.0,
        shell: vec!["floor".into(), "wall-*".into(), "ceiling".into()],
        split: None,
        parts: rules,
    });
    Ok((text, scene))
}

/// Named triangle groups of a mesh.
type Groups = Vec<(String, Vec<[Point3; 3]>)>;

/// The shell of a convex floor `poly` (counter-clockwise when `ccw`) of
/// `height`: floor and ceiling as one fan, every triangle cut alike, and
/// one wall per edge, each facing the room, cut to `edge_m`.
fn shell_groups(poly: &[[f64; 2]], height: f64, ccw: bool, edge_m: f64) -> Groups {
    use uvbot_core::{Isometry3, Vector3};
    let n = poly.len();
    let p = |i: usize, z: f64| Point3::new(poly[i][0], poly[i][1], z);
    let mut groups: Vec<(String, Vec<[Point3; 3]>)> = Vec::new();
    // floor and ceiling: one fan, every triangle cut alike, facing the room
    let longest = (1..n - 1)
        .flat_map(|i| {
            [
                (p(0, 0.0) - p(i, 0.0)).norm(),
                (p(i, 0.0) - p(i + 1, 0.0)).norm(),
            ]
        })
        .fold(0.0f64, f64::max);
    let k = ((longest / edge_m).ceil() as usize).max(1);
    for (name, z, up) in [("floor", 0.0, true), ("ceiling", height, false)] {
        let mut tris = Vec::new();
        for i in 1..n - 1 {
            let mut t = [p(0, z), p(i, z), p(i + 1, z)];
            if up != ccw {
                t.swap(1, 2);
            }
            tris.extend(grid_triangle(t, k));
        }
        groups.push((name.into(), tris));
    }
    for i in 0..n {
        let j = (i + 1) % n;
        let len = (p(j, 0.0) - p(i, 0.0)).norm();
        let size = [len, 1.0, height];
        let cells = box_grid(size, edge_m);
        // the box's −y face stood up along the wall, facing into the room
        let dir = (p(j, 0.0) - p(i, 0.0)) / len;
        let yaw = dir.y.atan2(dir.x) + if ccw { 0.0 } else { std::f64::consts::PI };
        let mid = (p(i, 0.0).coords + p(j, 0.0).coords) * 0.5;
        let inward = if ccw {
            Vector3::new(-dir.y, dir.x, 0.0)
        } else {
            Vector3::new(dir.y, -dir.x, 0.0)
        };
        let pose = Isometry3::new(mid + inward * 0.5, Vector3::z() * yaw);
        let face: Vec<[Point3; 3]> = cells
            .into_iter()
            .filter(|t| t.iter().all(|v| (v.y + 0.5).abs() < 1e-12))
            .map(|t| t.map(|v| pose * v))
            .collect();
        // box faces wind outward (−y); the wall faces the room: +inward
        let face = face.into_iter().map(|t| [t[0], t[2], t[1]]).collect();
        groups.push((format!("wall-{}", i + 1), face));
    }
    groups
}

/// Each object of `file` as a scanned-like mesh group (appended to
/// `groups`), and the part rule that gives it back its id, class and tier.
fn object_groups(
    file: &SceneFile,
    settings: &MeshedSettings,
    groups: &mut Groups,
) -> Result<Vec<crate::format::PartRuleFile>, String> {
    use uvbot_core::{Isometry3, Vector3};
    let mut rules = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ 0x5eed);
    for o in &file.objects {
        let local = scanned(&o.geometry, settings, &mut rng)
            .ok_or_else(|| format!("{} is already a mesh", o.id))?;
        let pose = Isometry3::new(
            Vector3::from(o.position_m),
            Vector3::z() * o.yaw_deg.to_radians(),
        );
        groups.push((
            o.id.clone(),
            local.iter().map(|t| t.map(|v| pose * v)).collect(),
        ));
        rules.push(crate::format::PartRuleFile {
            name: Some(o.id.clone()),
            region_m: None,
            class: o.class.clone(),
            hotspot: o.hotspot,
            target: o.target,
        });
    }
    Ok(rules)
}

/// The groups as OBJ text, welded, each vertex moved by up to `noise_m`
/// (seeded; never below the floor).
fn grouped_obj_text(groups: &Groups, settings: &MeshedSettings) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut text =
        String::from("# a scanned-like room mesh made by uvbot_scene::synth::room_mesh\n");
    let mut base = 0;
    for (name, tris) in groups {
        let (vertices, faces) = weld(tris);
        let _ = writeln!(text, "o {name}");
        for v in &vertices {
            let d: [f64; 3] = std::array::from_fn(|_| {
                if settings.noise_m > 0.0 {
                    rng.random_range(-settings.noise_m..settings.noise_m)
                } else {
                    0.0
                }
            });
            let _ = writeln!(
                text,
                "v {:.6} {:.6} {:.6}",
                v.x + d[0],
                v.y + d[1],
                (v.z + d[2]).max(0.0)
            );
        }
        for f in &faces {
            let _ = writeln!(
                text,
                "f {} {} {}",
                base + f[0] + 1,
                base + f[1] + 1,
                base + f[2] + 1
            );
        }
        base += vertices.len();
    }
    text
}
