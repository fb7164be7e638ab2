//! A room given as one mesh (`[room.mesh]`): the file is split into parts
//! (an OBJ's objects and groups, `o` / `g`; otherwise its connected
//! components), the parts named by the `shell` patterns are the room itself
//! and the rest become objects, classed by the `parts` rules.
//!
//! **Derived from the shell** (documented rules):
//! - the floor polygon is the outline of the shell's floor: its faces
//!   within 5° of horizontal and within [`FLOOR_BAND_M`] of the shell's
//!   lowest point, welded, their boundary edges chained into loops; the
//!   loop of largest area, counter-clockwise, simplified by Douglas–Peucker
//!   at [`OUTLINE_TOLERANCE_M`] (holes in the floor are ignored: what
//!   stands there should be a part of its own);
//! - the height is the top of the shell;
//! - the floor must be at z = 0 (within [`FLOOR_BAND_M`]): the mesh is in
//!   room coordinates and is not moved.
//!
//! Parts split by connected components are named after the file (`scan-1`,
//! `scan-2`, …) and are never matched by name. If no part matches a shell
//! pattern, the shell is the part whose bounds
//! cover at least 90 % of the whole mesh's extent in x and in y (the
//! largest such), as a scan's room component does.

pub use crate::names::name_matches;
use std::collections::HashMap;
use std::path::Path;

use serde::Serialize;
use uvbot_core::Point3;

use crate::format::RoomMeshFile;
use crate::locate::{locate, FieldPath};
use crate::mesh::{load_mesh, RawMesh};
use crate::parse::Checker;
use crate::scene::triangle_area;
use crate::SceneError;

/// The floor's faces lie within this height of the shell's lowest point,
/// and the floor must be this close to z = 0, m.
pub const FLOOR_BAND_M: f64 = 0.05;
/// The floor outline is simplified to within this distance, m.
pub const OUTLINE_TOLERANCE_M: f64 = 0.02;

/// What was derived from a room mesh and what was set aside: for the
/// summary and the plan's JSON.
#[derive(Debug, Clone, Serialize)]
pub struct RoomMeshReport {
    /// The mesh file.
    pub file: String,
    /// `"OBJ objects and groups"` or `"connected components"`.
    pub split_by: String,
    /// Parts found.
    pub parts: usize,
    /// The parts taken as the room's shell, and how they were chosen.
    pub shell_parts: Vec<String>,
    /// `"by name"` or `"by extent"`.
    pub shell_chosen: String,
    /// Triangles of the shell (not targets).
    pub shell_triangles: usize,
    /// Zero-area triangles dropped.
    pub degenerate_triangles: usize,
    /// Corners of the derived floor polygon (0 when it was given).
    pub floor_corners: usize,
    /// Area of the floor polygon, m².
    pub floor_area_m2: f64,
    /// The derived height, m (or the given one).
    pub height_m: f64,
}

/// A part of the room mesh that becomes an object.
pub(crate) struct Part {
    pub(crate) name: String,
    pub(crate) triangles: Vec<[Point3; 3]>,
}

/// The room derived from its mesh.
pub(crate) struct DerivedRoom {
    pub(crate) floor_polygon_m: Vec<[f64; 2]>,
    pub(crate) height_m: f64,
    pub(crate) parts: Vec<Part>,
    pub(crate) report: RoomMeshReport,
}

/// Named runs of a mesh's triangles: `(name, triangle range)`.
type Runs = [(String, std::ops::Range<usize>)];

/// Reads and splits the room mesh, derives the floor and height.
pub(crate) fn derive(
    c: &Checker,
    m: &RoomMeshFile,
    base_dir: &Path,
) -> Result<DerivedRoom, SceneError> {
    let path = FieldPath::default().key("room").key("mesh");
    let full = base_dir.join(&m.file);
    let fail = |reason: String| SceneError::Mesh {
        file: c.file.to_string(),
        line: locate(c.source, &path.clone().key("file")),
        field: path.clone().key("file").to_string(),
        mesh_file: full.display().to_string(),
        reason,
    };
    let scale = c.positive_upto(path.clone().key("scale"), m.scale, 1e6)?;
    let mesh = load_mesh(&full).map_err(&fail)?;
    let stem = full
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("part")
        .to_string();
    let named_runs = split_rule(c, m, &mesh, &full)?;
    let (mut parts, split_by, degenerate) = split_parts(&mesh, scale, &stem, named_runs);
    let n_parts = parts.len();
    // components are named after the file (`room-1`, `room-2`, …): a
    // pattern such as `room*` says nothing about them
    let named = split_by != "connected components";
    let (shell_idx, chosen) = choose_shell(&parts, &m.shell, named).map_err(&fail)?;
    let shell: Vec<[Point3; 3]> = shell_idx
        .iter()
        .flat_map(|&k| parts[k].triangles.iter().copied())
        .collect();
    let shell_parts: Vec<String> = shell_idx.iter().map(|&k| parts[k].name.clone()).collect();
    let floor = floor_outline(&shell).map_err(&fail)?;
    let height_m = shell
        .iter()
        .flatten()
        .map(|v| v.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut k = 0;
    parts.retain(|_| {
        k += 1;
        !shell_idx.contains(&(k - 1))
    });
    let area = polygon_area(&floor);
    Ok(DerivedRoom {
        report: RoomMeshReport {
            file: full.display().to_string(),
            split_by: split_by.into(),
            parts: n_parts,
            shell_parts,
            shell_chosen: chosen.into(),
            shell_triangles: shell.len(),
            degenerate_triangles: degenerate,
            floor_corners: floor.len(),
            floor_area_m2: area,
            height_m,
        },
        floor_polygon_m: floor,
        height_m,
        parts,
    })
}

/// How the mesh is split into parts, by `split`: its named runs (OBJ
/// objects and groups, or materials) with what they are, or `None` for
/// connected components (the default without names).
fn split_rule<'a>(
    c: &Checker,
    m: &RoomMeshFile,
    mesh: &'a RawMesh,
    full: &Path,
) -> Result<Option<(&'a Runs, &'static str)>, SceneError> {
    let split_path = FieldPath::default().key("room").key("mesh").key("split");
    Ok(match m.split.as_deref() {
        None if mesh.parts.len() > 1 => Some((&mesh.parts, "OBJ objects and groups")),
        None | Some("components") => None,
        Some("groups") => Some((&mesh.parts, "OBJ objects and groups")),
        Some("materials") if mesh.materials.is_empty() => {
            return Err(c.invalid(
                split_path,
                "an OBJ file with materials (`usemtl`) to split by",
                format!("\"materials\", but {} has none", full.display()),
            ));
        }
        Some("materials") => Some((&mesh.materials, "OBJ materials")),
        Some(other) => {
            return Err(c.invalid(
                split_path,
                "\"groups\", \"materials\" or \"components\"",
                format!("{other:?}"),
            ));
        }
    })
}

/// The mesh's parts at `scale`: its named runs merged by name (a blank
/// name is the file's `stem`), or its connected components named
/// `stem-1`, `stem-2`, …; degenerate triangles dropped (and counted),
/// empty parts too. Returns the parts, what split them, and the
/// degenerate count.
fn split_parts(
    mesh: &RawMesh,
    scale: f64,
    stem: &str,
    named_runs: Option<(&Runs, &'static str)>,
) -> (Vec<Part>, &'static str, usize) {
    let world = |t: &[u32; 3]| t.map(|k| Point3::from(mesh.vertices[k as usize].coords * scale));
    let mut degenerate = 0;
    let mut keep = |t: [Point3; 3]| {
        let ok = triangle_area(&t) > 0.0;
        degenerate += usize::from(!ok);
        ok
    };
    let (mut parts, split_by) = if let Some((runs, split_by)) = named_runs {
        let mut named: Vec<Part> = Vec::new();
        for (name, range) in runs {
            let name = if name.trim().is_empty() {
                stem.to_string()
            } else {
                name.trim().to_string()
            };
            let tris: Vec<[Point3; 3]> = mesh.triangles[range.clone()]
                .iter()
                .map(world)
                .filter(|t| keep(*t))
                .collect();
            match named.iter_mut().find(|p| p.name == name) {
                Some(p) => p.triangles.extend(tris),
                None => named.push(Part {
                    name,
                    triangles: tris,
                }),
            }
        }
        (named, split_by)
    } else {
        let tris: Vec<[Point3; 3]> = mesh
            .triangles
            .iter()
            .map(world)
            .filter(|t| keep(*t))
            .collect();
        let parts = components(&tris)
            .into_iter()
            .enumerate()
            .map(|(k, triangles)| Part {
                name: format!("{stem}-{}", k + 1),
                triangles,
            })
            .collect();
        (parts, "connected components")
    };
    parts.retain(|p| !p.triangles.is_empty());
    (parts, split_by, degenerate)
}

/// The shell's parts: those whose names (when the file named them) match
/// a `shell` pattern, else the one spanning the room ([`shell_by_extent`]);
/// with how they were chosen.
fn choose_shell(
    parts: &[Part],
    shell: &[String],
    named: bool,
) -> Result<(Vec<usize>, &'static str), String> {
    let by_name: Vec<usize> = (0..parts.len())
        .filter(|&k| named && shell.iter().any(|pat| name_matches(pat, &parts[k].name)))
        .collect();
    if !by_name.is_empty() {
        return Ok((by_name, "by name"));
    }
    match shell_by_extent(parts) {
        Some(k) => Ok((vec![k], "by extent")),
        None => {
            let names = parts
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            Err(format!(
                "no part is the room's shell: none matches {shell:?} and none spans 90 % of the room in x and y; \
                 parts found: {names}"
            ))
        }
    }
}

/// The part that spans ≥ 90 % of the whole mesh in x and y, the largest.
fn shell_by_extent(parts: &[Part]) -> Option<usize> {
    let bounds = |tris: &[[Point3; 3]]| {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for v in tris.iter().flatten() {
            for k in 0..2 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        [hi[0] - lo[0], hi[1] - lo[1]]
    };
    let all: Vec<[Point3; 3]> = parts
        .iter()
        .flat_map(|p| p.triangles.iter().copied())
        .collect();
    let whole = bounds(&all);
    (0..parts.len())
        .map(|k| (k, bounds(&parts[k].triangles)))
        .filter(|(_, e)| e[0] >= 0.9 * whole[0] && e[1] >= 0.9 * whole[1])
        .max_by(|a, b| (a.1[0] * a.1[1]).total_cmp(&(b.1[0] * b.1[1])))
        .map(|(k, _)| k)
}

/// Welded vertex keys at 1 µm.
fn key(p: &Point3) -> [i64; 3] {
    [p.x, p.y, p.z].map(|c| (c * 1e6).round() as i64)
}

/// The connected components of a triangle soup (triangles sharing a
/// welded vertex), in order of their first triangle.
fn components(tris: &[[Point3; 3]]) -> Vec<Vec<[Point3; 3]>> {
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut parent: Vec<usize> = Vec::new();
    fn find(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    let ids: Vec<[usize; 3]> = tris
        .iter()
        .map(|t| {
            t.map(|v| {
                *index.entry(key(&v)).or_insert_with(|| {
                    parent.push(parent.len());
                    parent.len() - 1
                })
            })
        })
        .collect();
    for f in &ids {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, f[0]), find(&mut parent, f[k]));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut slot: HashMap<usize, usize> = HashMap::new();
    let mut out: Vec<Vec<[Point3; 3]>> = Vec::new();
    for (t, f) in tris.iter().zip(&ids) {
        let root = find(&mut parent, f[0]);
        let s = *slot.entry(root).or_insert_with(|| {
            out.push(Vec::new());
            out.len() - 1
        });
        out[s].push(*t);
    }
    out
}

/// Twice the signed area of a polygon (positive counter-clockwise).
fn signed_area2(poly: &[[f64; 2]]) -> f64 {
    (0..poly.len())
        .map(|i| {
            let [x0, y0] = poly[i];
            let [x1, y1] = poly[(i + 1) % poly.len()];
            x0 * y1 - x1 * y0
        })
        .sum()
}

fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    0.5 * signed_area2(poly).abs()
}

/// The floor outline of the shell (module docs).
fn floor_outline(shell: &[[Point3; 3]]) -> Result<Vec<[f64; 2]>, String> {
    let floor = floor_faces(shell)?;
    let (points, boundary) = boundary_edges(&floor);
    let mut best = largest_loop(&points, &boundary);
    if best.len() < 3 {
        return Err("the floor's outline is not a closed loop".into());
    }
    if signed_area2(&best) < 0.0 {
        best.reverse();
    }
    Ok(simplify(&best, OUTLINE_TOLERANCE_M))
}

/// A welded vertex's key.
type Key = [i64; 3];

/// Each welded vertex's floor position.
type FloorPoints = HashMap<Key, [f64; 2]>;

/// The shell's floor: faces within 5° of horizontal within
/// `FLOOR_BAND_M` of its lowest point, which must be at z = 0.
fn floor_faces(shell: &[[Point3; 3]]) -> Result<Vec<&[Point3; 3]>, String> {
    let lowest = shell
        .iter()
        .flatten()
        .map(|v| v.z)
        .fold(f64::INFINITY, f64::min);
    if lowest.abs() > FLOOR_BAND_M {
        return Err(format!(
            "the shell's lowest point is at z = {lowest:.3} m; the floor must be at z = 0 (within {FLOOR_BAND_M} m): \
             give the mesh in room coordinates"
        ));
    }
    let level = 5f64.to_radians().cos();
    let floor: Vec<&[Point3; 3]> = shell
        .iter()
        .filter(|t| {
            let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
            n.z.abs() >= level * n.norm() && t.iter().all(|v| v.z <= lowest + FLOOR_BAND_M)
        })
        .collect();
    if floor.is_empty() {
        return Err(format!(
            "the shell has no floor: no face within 5° of horizontal within {FLOOR_BAND_M} m of its lowest point"
        ));
    }
    Ok(floor)
}

/// The floor's boundary edges (used by one floor face only), sorted, and
/// each welded vertex's floor position.
fn boundary_edges(floor: &[&[Point3; 3]]) -> (FloorPoints, Vec<(Key, Key)>) {
    let mut points: HashMap<[i64; 3], [f64; 2]> = HashMap::new();
    let mut edges: HashMap<([i64; 3], [i64; 3]), usize> = HashMap::new();
    for t in floor {
        for k in 0..3 {
            let (a, b) = (key(&t[k]), key(&t[(k + 1) % 3]));
            points.insert(a, [t[k].x, t[k].y]);
            let e = if a < b { (a, b) } else { (b, a) };
            *edges.entry(e).or_default() += 1;
        }
    }
    let mut boundary: Vec<([i64; 3], [i64; 3])> = edges
        .into_iter()
        .filter(|(_, n)| *n == 1)
        .map(|(e, _)| e)
        .collect();
    boundary.sort_unstable();
    (points, boundary)
}

/// Every loop of the boundary walked; the largest by area (empty: none).
fn largest_loop(points: &FloorPoints, boundary: &[(Key, Key)]) -> Vec<[f64; 2]> {
    let mut next: HashMap<Key, Vec<Key>> = HashMap::new();
    for &(a, b) in boundary {
        next.entry(a).or_default().push(b);
        next.entry(b).or_default().push(a);
    }
    let mut used: HashMap<([i64; 3], [i64; 3]), bool> = HashMap::new();
    let mut best: Vec<[f64; 2]> = Vec::new();
    for &(a, b) in boundary {
        if used.contains_key(&(a, b)) {
            continue;
        }
        let mut ring = vec![a];
        let (mut prev, mut at) = (a, b);
        used.insert((a, b), true);
        while at != a && ring.len() <= boundary.len() {
            ring.push(at);
            let Some(step) = next.get(&at).and_then(|n| {
                n.iter()
                    .copied()
                    .find(|&q| q != prev && !used.contains_key(&(at.min(q), at.max(q))))
            }) else {
                break;
            };
            used.insert((at.min(step), at.max(step)), true);
            prev = at;
            at = step;
        }
        if at != a {
            continue; // an open chain: not a loop
        }
        let poly: Vec<[f64; 2]> = ring.iter().map(|k| points[k]).collect();
        if polygon_area(&poly) > polygon_area(&best) {
            best = poly;
        }
    }
    best
}

/// Douglas–Peucker on a closed ring: from its outermost corner and the
/// corner farthest from that, two chains, each simplified.
fn simplify(ring: &[[f64; 2]], tol: f64) -> Vec<[f64; 2]> {
    // start at the corner farthest from the middle: a true corner, never a
    // point along a straight wall
    let n = ring.len();
    let (sx, sy) = ring
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
    let mid = [sx / n as f64, sy / n as f64];
    let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let start = (0..n)
        .max_by(|&i, &j| d2(mid, ring[i]).total_cmp(&d2(mid, ring[j])))
        .unwrap_or(0);
    let ring: Vec<[f64; 2]> = (0..n).map(|k| ring[(start + k) % n]).collect();
    let ring = &ring[..];
    let far = (1..n).max_by(|&i, &j| d2(ring[0], ring[i]).total_cmp(&d2(ring[0], ring[j])));
    let far = far.unwrap_or(0);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[far] = true;
    fn chain(ring: &[[f64; 2]], keep: &mut [bool], a: usize, b: usize, tol: f64) {
        let n = ring.len();
        let (pa, pb) = (ring[a % n], ring[b % n]);
        let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
        let len = dx.hypot(dy).max(1e-12);
        let mut worst = (0.0, None);
        for i in a + 1..b {
            let p = ring[i % n];
            let d = ((p[0] - pa[0]) * dy - (p[1] - pa[1]) * dx).abs() / len;
            if d > worst.0 {
                worst = (d, Some(i));
            }
        }
        if let (d, Some(i)) = worst {
            if d > tol {
                keep[i % n] = true;
                chain(ring, keep, a, i, tol);
                chain(ring, keep, i, b, tol);
            }
        }
    }
    chain(ring, &mut keep, 0, far, tol);
    chain(ring, &mut keep, far, n, tol);
    ring.iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect()
}

/// The parts as objects: ids from their names (made unique with `-2`,
/// `-3`, …), class and flags from the first rule that matches, meshes in
/// room coordinates.
pub(crate) fn objects(
    c: &Checker,
    m: &RoomMeshFile,
    parts: Vec<Part>,
    hotspot_classes: &[String],
) -> Result<Vec<crate::Object>, SceneError> {
    let path = FieldPath::default().key("room").key("mesh").key("parts");
    for (i, r) in m.parts.iter().enumerate() {
        if r.name.is_none() && r.region_m.is_none() {
            return Err(c.invalid(
                path.clone().index(i),
                "a rule with `name` (a pattern) or `region_m` (a box), or both",
                "neither",
            ));
        }
        if let Some(b) = r.region_m {
            for (k, corner) in b.iter().enumerate() {
                c.finite3(path.clone().index(i).key("region_m").index(k), *corner)?;
            }
        }
    }
    let mut out: Vec<crate::Object> = Vec::with_capacity(parts.len());
    for part in parts {
        let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        for v in part.triangles.iter().flatten() {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let mid = Point3::from((lo.coords + hi.coords) * 0.5);
        let rule = m.parts.iter().find(|r| {
            r.name.as_ref().is_none_or(|p| name_matches(p, &part.name))
                && r.region_m.is_none_or(|b| {
                    (0..3).all(|k| mid[k] >= b[0][k].min(b[1][k]) && mid[k] <= b[0][k].max(b[1][k]))
                })
        });
        let class = rule.map_or("unknown".to_string(), |r| r.class.clone());
        let hotspot = rule
            .and_then(|r| r.hotspot)
            .unwrap_or_else(|| hotspot_classes.iter().any(|h| h == &class));
        let target = rule.is_none_or(|r| r.target);
        let mut id = part.name.clone();
        let mut k = 1;
        while out.iter().any(|o| o.id == id) {
            k += 1;
            id = format!("{}-{k}", part.name);
        }
        out.push(crate::Object::new(
            id,
            class,
            hotspot,
            target,
            uvbot_core::Isometry3::identity(),
            crate::Shape::Mesh {
                file: std::path::PathBuf::from(&m.file),
            },
            part.triangles,
        ));
    }
    Ok(out)
}
