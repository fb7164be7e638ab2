//! Which sampled points are real, exposed surface: the visibility test
//! from free space.
//!
//! **The test.** From a point, [`RAYS`] rays spread evenly over the
//! hemisphere of its normal (a Fibonacci spiral, the same for every point
//! in its own frame) start [`START_M`] off the surface and run [`REACH_M`].
//! A ray *escapes* when it stays inside the room (between floor and ceiling,
//! inside the walls) and meets nothing (the scene's BVH), and its end is in
//! free space (inside no closed solid). A point with an escaping ray is
//! exposed: some free point of the room, 30 cm off, sees it. A point with
//! none is enclosed (an internal layer, a face inside or against other
//! geometry) and is not a target.
//!
//! **Normals.** When no ray escapes along the normal but one does along the
//! opposite side, the face was wound inward (meshes from scans and CAD
//! often are): its normal is turned toward free space and the point kept.

use rayon::prelude::*;
use uvbot_core::{LineOfSight, Point3, UnitVector3, Vector3};
use uvbot_scene::Scene;

/// Rays per side of a point.
pub const RAYS: usize = 16;
/// Rays start this far off the surface, m.
pub const START_M: f64 = 0.002;
/// A ray escapes when it runs this far into free space, m: the arm's
/// standoff, so that an escaping ray reaches where a lamp could be, not
/// only a crack.
pub const REACH_M: f64 = 0.3;

/// What the test says of a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exposure {
    /// Seen from free space along its normal.
    Exposed,
    /// Seen only from the other side: its normal should be turned.
    Flipped,
    /// Seen from neither side.
    Enclosed,
}

/// The [`RAYS`] directions of the hemisphere around +z.
fn hemisphere() -> [Vector3; RAYS] {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    std::array::from_fn(|k| {
        // heights spread evenly in (0, 1): even in solid angle
        let z = 1.0 - (k as f64 + 0.5) / RAYS as f64;
        let r = (1.0 - z * z).sqrt();
        let a = golden * k as f64;
        Vector3::new(r * a.cos(), r * a.sin(), z)
    })
}

fn escapes(scene: &Scene, p: &Point3, n: &Vector3, dirs: &[Vector3; RAYS]) -> bool {
    let a = uvbot_core::any_orthogonal(n);
    let b = n.cross(&a);
    let start = p + n * START_M;
    dirs.iter().any(|d| {
        let dir = a * d.x + b * d.y + n * d.z;
        let end = start + dir * REACH_M;
        end.z > 0.0
            && end.z < scene.height_m
            && scene.floor_contains(end.x, end.y)
            && !scene.objects.iter().any(|o| o.contains(&end))
            && scene.is_clear(&start, &end)
    })
}

/// The exposure of every point (in parallel; the same answer on any thread
/// count).
pub fn exposure(scene: &Scene, points: &[(Point3, UnitVector3)]) -> Vec<Exposure> {
    let dirs = hemisphere();
    points
        .par_iter()
        .map(|(p, n)| {
            let n = n.into_inner();
            if escapes(scene, p, &n, &dirs) {
                Exposure::Exposed
            } else if escapes(scene, p, &-n, &dirs) {
                Exposure::Flipped
            } else {
                Exposure::Enclosed
            }
        })
        .collect()
}
