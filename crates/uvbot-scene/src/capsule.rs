//! Capsules against the scene, exactly: a segment swept by a ball (an arm
//! link inflated by its clearance) against each object's real shape
//! through parry — boxes as cuboids, cylinders as cylinders, meshes and
//! clouds as their triangles' BVH (`TriMesh`) — and against the walls,
//! the floor and the ceiling.

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::{Capsule, Cuboid, Cylinder};
use uvbot_core::Point3;

use crate::{Object, Robot, Scene, Shape};

impl Object {
    /// Whether the capsule from `a` to `b` of `radius_m` (world frame)
    /// touches the solid or lies inside it (closed meshes and clouds count
    /// their inside; an open mesh only its triangles).
    pub fn meets_capsule(&self, a: &Point3, b: &Point3, radius_m: f64) -> bool {
        let r = radius_m;
        let (lo, hi) = self.bounds();
        if (0..3).any(|k| a[k].min(b[k]) > hi[k] + r || a[k].max(b[k]) < lo[k] - r) {
            return false;
        }
        let local = |p: &Point3| self.world_from_object.inverse_transform_point(p);
        let v = |p: &Point3| Vector::new(p.x, p.y, p.z);
        match &self.shape {
            Shape::Box { size_m } => {
                // the box stands on its origin: centre it
                let lift = |p: Point3| Vector::new(p.x, p.y, p.z - 0.5 * size_m.z);
                let half = Vector::new(0.5 * size_m.x, 0.5 * size_m.y, 0.5 * size_m.z);
                hits(&Cuboid::new(half), lift(local(a)), lift(local(b)), r)
            }
            Shape::Cylinder {
                radius_m: rc,
                height_m,
            } => {
                // parry's cylinder is centred and stands along y: swap y and
                // z (a reflection, which keeps distances)
                let turn = |p: Point3| Vector::new(p.x, p.z - 0.5 * height_m, p.y);
                let cyl = Cylinder::new(0.5 * height_m, *rc);
                hits(&cyl, turn(local(a)), turn(local(b)), r)
            }
            Shape::Mesh { .. } => self
                .mesh_geometry()
                .is_some_and(|g| g.encloses(a) || hits(&g.trimesh, v(a), v(b), r)),
            Shape::Cloud { voxels, .. } => {
                voxels.contains(a)
                    || self
                        .mesh_geometry()
                        .is_some_and(|g| hits(&g.trimesh, v(a), v(b), r))
            }
        }
    }
}

impl Scene {
    /// Whether the capsule from `a` to `b` of `radius_m` keeps clear of
    /// every object ([`Object::meets_capsule`]), the walls, the floor and
    /// the ceiling. Exact: an arm link is checked as the capsule it is, not
    /// as balls along its axis.
    pub fn capsule_is_clear(&self, a: &Point3, b: &Point3, radius_m: f64) -> bool {
        let r = radius_m;
        let poly = &self.floor_polygon_m;
        a.z.min(b.z) > r
            && a.z.max(b.z) < self.height_m - r
            && self.floor_contains(a.x, a.y)
            && (0..poly.len()).all(|k| {
                let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
                segments_distance_2d([a.x, a.y], [b.x, b.y], p, q) > r
            })
            && !self.objects.iter().any(|o| o.meets_capsule(a, b, r))
    }
}

impl Robot {
    /// Whether a capsule from `a` to `b` of `radius_m`, in the chassis
    /// frame, meets the chassis: its box, taken down to a metre under the
    /// floor so that nothing passes beneath it.
    pub fn chassis_meets_capsule(&self, a: &Point3, b: &Point3, radius_m: f64) -> bool {
        let s = self.chassis_size_m;
        let below_m = 1.0;
        let centre_z = 0.5 * (s.z - below_m);
        let v = |p: &Point3| Vector::new(p.x, p.y, p.z - centre_z);
        let half = Vector::new(0.5 * s.x, 0.5 * s.y, 0.5 * (s.z + below_m));
        hits(&Cuboid::new(half), v(a), v(b), radius_m)
    }
}

/// Whether parry's capsule a–b of radius `r` meets `shape`, both in the
/// same frame (a pair parry cannot test counts as meeting).
fn hits(shape: &dyn parry3d_f64::shape::Shape, a: Vector, b: Vector, r: f64) -> bool {
    let capsule = Capsule::new(a, b, r);
    parry3d_f64::query::intersection_test(&Pose::IDENTITY, &capsule, &Pose::IDENTITY, shape)
        .map_or(true, |i| i.intersecting)
}

/// Distance between the plane segments a–b and p–q.
pub(crate) fn segments_distance_2d(a: [f64; 2], b: [f64; 2], p: [f64; 2], q: [f64; 2]) -> f64 {
    let cross = |o: [f64; 2], u: [f64; 2], w: [f64; 2]| {
        (u[0] - o[0]) * (w[1] - o[1]) - (u[1] - o[1]) * (w[0] - o[0])
    };
    let (d1, d2) = (cross(p, q, a), cross(p, q, b));
    let (d3, d4) = (cross(a, b, p), cross(a, b, q));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    let to_segment = |x: [f64; 2], s: [f64; 2], t: [f64; 2]| {
        let (dx, dy) = (t[0] - s[0], t[1] - s[1]);
        let l2 = dx * dx + dy * dy;
        let u = if l2 > 0.0 {
            (((x[0] - s[0]) * dx + (x[1] - s[1]) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (x[0] - s[0] - u * dx).hypot(x[1] - s[1] - u * dy)
    };
    to_segment(a, p, q)
        .min(to_segment(b, p, q))
        .min(to_segment(p, a, b))
        .min(to_segment(q, a, b))
}
