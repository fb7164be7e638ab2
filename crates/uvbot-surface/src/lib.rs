//! Surface points: every target object's surface sampled (seeded;
//! stratified on box and cylinder faces, see [`sample_scene`]), each point
//! with its outward normal, its share of the area,
//! its object, its hotspot tag and its dose target.
//!
//! Owns: sampling of primitive and mesh surfaces, the contact filter (faces
//! resting on the floor, against a wall or inside another object are not
//! exposed surface and are dropped, counted per object). Later: the octree
//! reconstruction from depth frames. Does not own: doses.
//!
//! Units: metres, m², J/m² for targets.
#![warn(missing_docs)]

pub mod exposed;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use uvbot_core::{Point3, UnitVector3, Vector3};
use uvbot_scene::{triangle_area, Object, Scene, Shape};

/// How far off the surface the contact filter looks, m.
pub const CONTACT_PROBE_M: f64 = 0.01;

/// One sampled surface point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SurfacePoint {
    /// Position, m.
    pub position_m: Point3,
    /// Outward unit normal.
    pub normal: UnitVector3,
    /// Share of its object's surface area, m².
    pub area_m2: f64,
    /// Index of the object in the scene.
    pub object: u32,
    /// Whether the object is a hotspot.
    pub hotspot: bool,
    /// Planning dose target, J/m².
    pub target_j_per_m2: f64,
}

/// All sampled points of a scene, with per-object counts.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SurfacePoints {
    /// The points, object by object in scene order.
    pub points: Vec<SurfacePoint>,
    /// Per object: points dropped by the contact filter.
    pub dropped_contact: Vec<usize>,
    /// Per object: the area those points stood for, m².
    pub dropped_contact_m2: Vec<f64>,
    /// Per object: points no free point of the room sees, dropped
    /// ([`exposed`]: internal layers, faces enclosed by other geometry).
    pub dropped_enclosed: Vec<usize>,
    /// Per object: the area those points stood for, m².
    pub dropped_enclosed_m2: Vec<f64>,
    /// Per object: points whose normal faced into the geometry and was
    /// turned toward free space (inconsistent winding).
    pub normals_flipped: Vec<usize>,
}

impl SurfacePoints {
    /// Positions of all points.
    pub fn positions(&self) -> Vec<Point3> {
        self.points.iter().map(|p| p.position_m).collect()
    }
    /// Normals of all points.
    pub fn normals(&self) -> Vec<UnitVector3> {
        self.points.iter().map(|p| p.normal).collect()
    }
}

/// Samples every target object of the scene at `scene.points_per_m2`.
///
/// Boxes and cylinders are sampled *stratified*: each face is cut into
/// cells of equal area, about one per `1 / density` m², and each cell gets
/// one point at a seeded random place in it, so no part of a face is
/// farther from a point than about a cell's diameter (random sampling
/// leaves holes several times the mean spacing). Meshes get
/// `round(area × density)` area-weighted random points. Each object draws
/// from its own seeded stream, so one object's sampling does not depend on
/// the others.
///
/// Then only real, exposed surface is kept ([`exposed`]): a point no free
/// point of the room sees is dropped, a point seen only from behind has its
/// normal turned; both counted per object.
pub fn sample_scene(scene: &Scene) -> SurfacePoints {
    let n_obj = scene.objects.len();
    let mut out = SurfacePoints {
        points: Vec::new(),
        dropped_contact: vec![0; n_obj],
        dropped_contact_m2: vec![0.0; n_obj],
        dropped_enclosed: vec![0; n_obj],
        dropped_enclosed_m2: vec![0.0; n_obj],
        normals_flipped: vec![0; n_obj],
    };
    for (i, obj) in scene.objects.iter().enumerate() {
        if !obj.target {
            continue;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(
            scene.seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(i as u64 + 1)),
        );
        let target = if obj.hotspot {
            scene.standards.hotspot_target_j_per_m2
        } else {
            scene.standards.other_target_j_per_m2
        };
        for (p, normal, share) in sample_stratified(obj, scene.points_per_m2, &mut rng) {
            out.points.push(SurfacePoint {
                position_m: p,
                normal,
                area_m2: share,
                object: i as u32,
                hotspot: obj.hotspot,
                target_j_per_m2: target,
            });
        }
    }
    // first which way each point faces free space, then the contact filter
    // on the normal as turned (an inward normal must not read as contact)
    let candidates: Vec<(Point3, UnitVector3)> = out
        .points
        .iter()
        .map(|p| (p.position_m, p.normal))
        .collect();
    let seen = exposed::exposure(scene, &candidates);
    let mut kept = Vec::with_capacity(out.points.len());
    for (mut p, mut e) in out.points.into_iter().zip(seen) {
        let o = p.object as usize;
        // boxes' and cylinders' normals are outward by construction: only a
        // mesh's can be wrong
        let mesh = matches!(
            scene.objects[o].shape,
            Shape::Mesh { .. } | Shape::Cloud { .. }
        );
        if e == exposed::Exposure::Flipped {
            if mesh {
                p.normal = -p.normal;
            } else {
                e = exposed::Exposure::Enclosed;
            }
        }
        if is_contact(scene, o, &p.position_m, &p.normal) {
            out.dropped_contact[o] += 1;
            out.dropped_contact_m2[o] += p.area_m2;
            continue;
        }
        match e {
            exposed::Exposure::Exposed => kept.push(p),
            exposed::Exposure::Flipped => {
                out.normals_flipped[o] += 1;
                kept.push(p);
            }
            exposed::Exposure::Enclosed => {
                out.dropped_enclosed[o] += 1;
                out.dropped_enclosed_m2[o] += p.area_m2;
            }
        }
    }
    out.points = kept;
    out
}

/// True surface area of an object, m² (exact for cylinders, not the prism's).
pub fn surface_area(obj: &Object) -> f64 {
    match &obj.shape {
        Shape::Cylinder { radius_m, height_m } => {
            std::f64::consts::TAU * radius_m * (radius_m + height_m)
        }
        _ => obj.area_m2(),
    }
}

/// A point whose outward neighbour is outside the room or inside another
/// object is a contact face (resting on the floor, against a wall, touching
/// another object): no light reaches it and no hand touches it.
pub fn is_contact(scene: &Scene, own: usize, p: &Point3, n: &UnitVector3) -> bool {
    let probe = p + n.into_inner() * CONTACT_PROBE_M;
    probe.z <= 0.0
        || probe.z >= scene.height_m
        || !scene.floor_contains(probe.x, probe.y)
        || scene
            .objects
            .iter()
            .enumerate()
            .any(|(k, o)| k != own && o.contains(&probe))
}

/// A point sample: position, outward normal, area share (m²).
type Sample = (Point3, UnitVector3, f64);

/// Points of one object with their area shares (see [`sample_scene`]).
fn sample_stratified(obj: &Object, density_per_m2: f64, rng: &mut ChaCha8Rng) -> Vec<Sample> {
    let mut out = Vec::new();
    match &obj.shape {
        Shape::Box { .. } => sample_box(obj, density_per_m2, rng, &mut out),
        Shape::Cylinder { radius_m, height_m } => {
            sample_cylinder(obj, (*radius_m, *height_m), density_per_m2, rng, &mut out)
        }
        Shape::Cloud { samples, .. } => thin_cloud(samples, density_per_m2, rng, &mut out),
        Shape::Mesh { .. } => sample_mesh(obj, density_per_m2, rng, &mut out),
    }
    out
}

/// A box's faces, each triangle cut into k² congruent sub-triangles
/// (k(k+1)/2 upright, k(k-1)/2 inverted), one uniform point in each.
fn sample_box(obj: &Object, density_per_m2: f64, rng: &mut ChaCha8Rng, out: &mut Vec<Sample>) {
    for t in &obj.triangles {
        let area = triangle_area(t);
        let k = ((area * density_per_m2).sqrt().round() as usize).max(1);
        let share = area / (k * k) as f64;
        let [a, b, c] = *t;
        let normal = UnitVector3::new_normalize((b - a).cross(&(c - a)));
        let at = |i: usize, j: usize| {
            a + (b - a) * (i as f64 / k as f64) + (c - a) * (j as f64 / k as f64)
        };
        // the k² congruent sub-triangles: k(k+1)/2 upright, k(k-1)/2 inverted
        for i in 0..k {
            for j in 0..k - i {
                out.push((
                    uniform_in(&[at(i, j), at(i + 1, j), at(i, j + 1)], rng),
                    normal,
                    share,
                ));
                if i + j + 2 <= k {
                    out.push((
                        uniform_in(&[at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)], rng),
                        normal,
                        share,
                    ));
                }
            }
        }
    }
}

/// A cylinder of radius and height `(r, h)`: the side as a grid over
/// (angle, height) with square-ish cells, the caps as rings of equal area
/// cut into sectors; one jittered point per cell.
fn sample_cylinder(
    obj: &Object,
    (r, h): (f64, f64),
    density_per_m2: f64,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<Sample>,
) {
    let tau = std::f64::consts::TAU;
    let pose = obj.world_from_object;
    let push = |local: Point3, n: Vector3, share: f64, out: &mut Vec<_>| {
        out.push((
            pose * local,
            UnitVector3::new_normalize(pose.rotation * n),
            share,
        ));
    };
    // the side: a grid over (angle, height) with square-ish cells
    let side = tau * r * h;
    let n = (side * density_per_m2).max(1.0);
    let na = ((n * tau * r / h).sqrt().round() as usize).max(3);
    let nz = ((n / na as f64).round() as usize).max(1);
    let share = side / (na * nz) as f64;
    for ia in 0..na {
        for iz in 0..nz {
            let a = tau * (ia as f64 + rng.random::<f64>()) / na as f64;
            let z = h * (iz as f64 + rng.random::<f64>()) / nz as f64;
            push(
                Point3::new(r * a.cos(), r * a.sin(), z),
                Vector3::new(a.cos(), a.sin(), 0.0),
                share,
                out,
            );
        }
    }
    // the caps: rings of equal area, each cut into sectors
    let cap = std::f64::consts::PI * r * r;
    let n = (cap * density_per_m2).max(1.0);
    let rings = ((n / std::f64::consts::PI).sqrt().round() as usize).max(1);
    for (z, nz) in [(h, 1.0), (0.0, -1.0)] {
        for ir in 0..rings {
            // ring ir spans r² in [ir, ir+1] / rings; sectors keep cells square-ish
            let sectors =
                (((2 * ir + 1) as f64 * n / (rings * rings) as f64).round() as usize).max(1);
            let share = cap / rings as f64 / sectors as f64;
            for is in 0..sectors {
                let rr = r * ((ir as f64 + rng.random::<f64>()) / rings as f64).sqrt();
                let a = tau * (is as f64 + rng.random::<f64>()) / sectors as f64;
                push(
                    Point3::new(rr * a.cos(), rr * a.sin(), z),
                    Vector3::new(0.0, 0.0, nz),
                    share,
                    out,
                );
            }
        }
    }
}

/// A cloud's own samples, thinned to the density: each kept with
/// probability q (its area divided by q), so the area is kept on average.
fn thin_cloud(
    samples: &[uvbot_scene::cloud::CloudSample],
    density_per_m2: f64,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<Sample>,
) {
    let area: f64 = samples.iter().map(|s| s.area_m2).sum();
    let q = (area * density_per_m2 / samples.len().max(1) as f64).min(1.0);
    for s in samples.iter() {
        if q >= 1.0 || rng.random::<f64>() < q {
            out.push((s.position_m, s.normal, s.area_m2 / q));
        }
    }
}

/// A mesh: area-weighted random points over its triangles.
fn sample_mesh(obj: &Object, density_per_m2: f64, rng: &mut ChaCha8Rng, out: &mut Vec<Sample>) {
    let area = surface_area(obj);
    let n = ((area * density_per_m2).round() as usize).max(1);
    let cumulative: Vec<f64> = obj
        .triangles
        .iter()
        .scan(0.0, |sum, t| {
            *sum += triangle_area(t);
            Some(*sum)
        })
        .collect();
    for _ in 0..n {
        let (p, normal) = sample_triangles(&obj.triangles, &cumulative, rng);
        out.push((p, normal, area / n as f64));
    }
}

/// A uniform point in a triangle.
fn uniform_in(t: &[Point3; 3], rng: &mut ChaCha8Rng) -> Point3 {
    let (r1, r2): (f64, f64) = (rng.random::<f64>().sqrt(), rng.random());
    let [a, b, c] = *t;
    Point3::from(a.coords * (1.0 - r1) + b.coords * (r1 * (1.0 - r2)) + c.coords * (r1 * r2))
}

/// One area-weighted random point of a triangle list whose running area
/// sums are `cumulative` (a binary search, not a walk).
fn sample_triangles(
    tris: &[[Point3; 3]],
    cumulative: &[f64],
    rng: &mut ChaCha8Rng,
) -> (Point3, UnitVector3) {
    let total = cumulative.last().copied().unwrap_or(0.0);
    let pick = rng.random::<f64>() * total;
    let k = cumulative
        .partition_point(|&c| c <= pick)
        .min(tris.len() - 1);
    let chosen = &tris[k];
    let (r1, r2): (f64, f64) = (rng.random::<f64>().sqrt(), rng.random());
    let [a, b, c] = *chosen;
    let p =
        Point3::from(a.coords * (1.0 - r1) + b.coords * (r1 * (1.0 - r2)) + c.coords * (r1 * r2));
    let normal = UnitVector3::new_normalize((b - a).cross(&(c - a)));
    (p, normal)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where a point lies on a box or cylinder, in the object's frame, from
    /// its shape parameters alone: the face it is on and that face's outward
    /// normal, if it is on the surface (within 1e-9 m).
    fn face_of(obj: &Object, p: &Point3) -> Option<(usize, Vector3)> {
        let l = obj.world_from_object.inverse_transform_point(p);
        let on = |a: f64, b: f64| (a - b).abs() < 1e-9;
        match &obj.shape {
            Shape::Box { size_m } => {
                let h = [0.5 * size_m.x, 0.5 * size_m.y];
                let faces = [
                    (on(l.x, h[0]), Vector3::x()),
                    (on(l.x, -h[0]), -Vector3::x()),
                    (on(l.y, h[1]), Vector3::y()),
                    (on(l.y, -h[1]), -Vector3::y()),
                    (on(l.z, size_m.z), Vector3::z()),
                    (on(l.z, 0.0), -Vector3::z()),
                ];
                let inside = l.x.abs() <= h[0] + 1e-9
                    && l.y.abs() <= h[1] + 1e-9
                    && l.z >= -1e-9
                    && l.z <= size_m.z + 1e-9;
                faces
                    .iter()
                    .position(|f| f.0)
                    .filter(|_| inside)
                    .map(|k| (k, faces[k].1))
            }
            Shape::Cylinder { radius_m, height_m } => {
                let rho = l.x.hypot(l.y);
                if on(rho, *radius_m) && l.z >= -1e-9 && l.z <= height_m + 1e-9 {
                    Some((0, Vector3::new(l.x / rho, l.y / rho, 0.0)))
                } else if rho <= radius_m + 1e-9 && on(l.z, *height_m) {
                    Some((1, Vector3::z()))
                } else if rho <= radius_m + 1e-9 && on(l.z, 0.0) {
                    Some((2, -Vector3::z()))
                } else {
                    None
                }
            }
            Shape::Mesh { .. } | Shape::Cloud { .. } => None,
        }
    }

    #[test]
    fn points_lie_on_their_faces_facing_out_in_proportion_to_area() {
        for name in uvbot_scene::BUILTIN_NAMES {
            let scene = uvbot_scene::builtin(name).unwrap().unwrap();
            let a = sample_scene(&scene);
            assert_eq!(a.points, sample_scene(&scene).points, "deterministic");
            for (i, obj) in scene.objects.iter().enumerate() {
                let pts: Vec<_> = a.points.iter().filter(|p| p.object as usize == i).collect();
                // the count: the object's area (from its parameters) at the density
                let area = match &obj.shape {
                    Shape::Box { size_m: s } => 2.0 * (s.x * s.y + s.y * s.z + s.x * s.z),
                    Shape::Cylinder {
                        radius_m: r,
                        height_m: h,
                    } => std::f64::consts::TAU * r * (r + h),
                    Shape::Mesh { .. } | Shape::Cloud { .. } => continue,
                };
                let n = (pts.len() + a.dropped_contact[i]) as f64;
                let want = area * scene.points_per_m2;
                assert!(
                    (n - want).abs() <= 0.1 * want + 40.0,
                    "{name}/{}: {n} points for {want:.0}",
                    obj.id
                );
                for p in pts {
                    let (_, normal) = face_of(obj, &p.position_m).unwrap_or_else(|| {
                        panic!("{}: {} is off the surface", obj.id, p.position_m)
                    });
                    let world = obj.world_from_object.rotation * normal;
                    assert!(
                        (p.normal.into_inner() - world).norm() < 1e-9,
                        "{}: normal",
                        obj.id
                    );
                }
            }
            // boxes standing on the floor lose their bottom face
            if let Some(base) = scene.object_index("exam-table-base") {
                assert!(a.dropped_contact[base] > 0);
            }
        }
    }

    #[test]
    fn stratified_faces_have_no_large_holes() {
        // a 1 × 1 × 1 box at 400 points/m²: the largest distance from any
        // spot of its top to the nearest point, against random sampling of
        // the same count
        let src = "name = \"t\"\n[room]\nfloor_polygon_m = [[-5,-5],[5,-5],[5,5],[-5,5]]\nheight_m = 10\n[sampling]\npoints_per_m2 = 400\nseed = 3\n[[objects]]\nid = \"b\"\nclass = \"x\"\nposition_m = [0,0,1]\ngeometry = { type = \"box\", size_m = [1, 1, 1] }\n";
        let scene = uvbot_scene::parse_scene(src, "t", std::path::Path::new(".")).unwrap();
        let top: Vec<Point3> = sample_scene(&scene)
            .points
            .iter()
            .filter(|p| p.normal.z > 0.9)
            .map(|p| p.position_m)
            .collect();
        let obj = &scene.objects[0];
        let top_tris: Vec<[Point3; 3]> = obj
            .triangles
            .iter()
            .filter(|t| (t[1] - t[0]).cross(&(t[2] - t[0])).z > 0.0 && t[0].z > 1.9)
            .copied()
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let cumulative: Vec<f64> = top_tris
            .iter()
            .scan(0.0, |sum, t| {
                *sum += triangle_area(t);
                Some(*sum)
            })
            .collect();
        let random: Vec<Point3> = (0..top.len())
            .map(|_| sample_triangles(&top_tris, &cumulative, &mut rng).0)
            .collect();
        let hole = |pts: &[Point3]| {
            let mut worst: f64 = 0.0;
            for i in 0..=100 {
                for j in 0..=100 {
                    let q = Point3::new(-0.5 + i as f64 / 100.0, -0.5 + j as f64 / 100.0, 2.0);
                    let d = pts
                        .iter()
                        .map(|p| (p - q).norm())
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(d);
                }
            }
            worst
        };
        let (strat, rand) = (hole(&top), hole(&random));
        eprintln!(
            "largest hole: stratified {:.1} cm, random {:.1} cm ({} points)",
            100.0 * strat,
            100.0 * rand,
            top.len()
        );
        assert!((top.len() as f64 - 400.0).abs() <= 40.0, "{}", top.len());
        // one cell is ≈ 5 cm across (7 cm on its long side)
        assert!(strat < 0.075, "stratified hole {strat}");
        assert!(strat < 0.7 * rand, "stratified {strat} vs random {rand}");
    }

    #[test]
    fn box_face_shares_follow_area() {
        // a 1 × 2 × 3 box floating in the room: each face's point count follows its area
        let src = "name = \"t\"\n[room]\nfloor_polygon_m = [[-5,-5],[5,-5],[5,5],[-5,5]]\nheight_m = 10\n[sampling]\npoints_per_m2 = 20000\nseed = 3\n[[objects]]\nid = \"b\"\nclass = \"x\"\nposition_m = [0,0,1]\ngeometry = { type = \"box\", size_m = [1, 2, 3] }\n";
        let scene = uvbot_scene::parse_scene(src, "t", std::path::Path::new(".")).unwrap();
        let s = sample_scene(&scene);
        let total = s.points.len() as f64;
        let count =
            |f: &dyn Fn(&SurfacePoint) -> bool| s.points.iter().filter(|p| f(p)).count() as f64;
        let top = count(&|p| p.normal.z > 0.9) / total; // area 2 of 22
        let side_x = count(&|p| p.normal.x > 0.9) / total; // area 6 of 22
        assert!((top - 2.0 / 22.0).abs() < 0.01, "{top}");
        assert!((side_x - 6.0 / 22.0).abs() < 0.01, "{side_x}");
    }
}
