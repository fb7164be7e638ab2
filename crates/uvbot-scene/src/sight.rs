//! Lines of sight through the room: shadow rays against the scene's BVH
//! (the objects and the walls), and the boxes that may hold what shadows
//! a surface point, so that a fan of rays meeting none of them is known
//! clear without a ray cast.

use parry3d_f64::partitioning::TraversalAction;
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::TriMesh;
use uvbot_core::{LineOfSight, Point3, UnitVector3};

use crate::Scene;

/// How far in front of a point's plane a box corner may stand and still
/// count as behind it, m: the rounding of coordinates of a few metres (a
/// face's own corners sit on the plane of its points).
const BEHIND_TOLERANCE_M: f64 = 1e-12;

impl LineOfSight for Scene {
    fn is_clear(&self, from: &Point3, to: &Point3) -> bool {
        let Some(bvh) = &self.bvh else { return true };
        let d = to - from;
        let ray = Ray::new(
            parry3d_f64::math::Vector::new(from.x, from.y, from.z),
            parry3d_f64::math::Vector::new(d.x, d.y, d.z),
        );
        // time of impact in units of |d|: stop just short of the target
        !any_hit(bvh, &ray, 1.0 - 1e-9)
    }

    /// Every object's bounds and every wall's, but those wholly behind the
    /// plane (all eight corners): the BVH holds nothing else. A box on the
    /// floor is behind the plane of each of its faces, so its own points
    /// never count it; a cylinder's bounds poke out in front of its curved
    /// side, so its points always count it (safe, only slower).
    fn occluders_in_front(&self, p: &Point3, n: &UnitVector3, out: &mut Vec<[Point3; 2]>) {
        out.clear();
        let in_front = |lo: &Point3, hi: &Point3| {
            (0..8).any(|c| {
                let corner = Point3::new(
                    if c & 1 == 0 { lo.x } else { hi.x },
                    if c & 2 == 0 { lo.y } else { hi.y },
                    if c & 4 == 0 { lo.z } else { hi.z },
                );
                (corner - p).dot(n) > BEHIND_TOLERANCE_M
            })
        };
        for o in &self.objects {
            let (lo, hi) = o.bounds();
            if in_front(&lo, &hi) {
                out.push([lo, hi]);
            }
        }
        let floor = &self.floor_polygon_m;
        for (i, &[x0, y0]) in floor.iter().enumerate() {
            let [x1, y1] = floor[(i + 1) % floor.len()];
            let lo = Point3::new(x0.min(x1), y0.min(y1), 0.0);
            let hi = Point3::new(x0.max(x1), y0.max(y1), self.height_m);
            if in_front(&lo, &hi) {
                out.push([lo, hi]);
            }
        }
    }
}

/// Whether `ray` meets any triangle of `mesh` before `max_toi`. parry's
/// `intersects_local_ray` on a mesh looks for the closest hit (a best-first
/// search over a heap); a shadow ray only needs to know of one, so this
/// walks the tree depth first and stops at the first triangle it meets.
/// The same answer (a triangle within `max_toi`), found sooner.
fn any_hit(mesh: &TriMesh, ray: &Ray, max_toi: f64) -> bool {
    let mut hit = false;
    mesh.bvh().traverse(|node| {
        if node.aabb().cast_local_ray(ray, max_toi, true).is_none() {
            return TraversalAction::Prune;
        }
        if let Some(leaf) = node.leaf_data() {
            if mesh.triangle(leaf).intersects_local_ray(ray, max_toi) {
                hit = true;
                return TraversalAction::EarlyExit;
            }
        }
        TraversalAction::Continue
    });
    hit
}

#[cfg(test)]
mod tests {
    use super::any_hit;
    use parry3d_f64::query::{Ray, RayCast};
    use rand::{Rng, SeedableRng};
    use uvbot_core::{boxes_meet, LineOfSight, Point3, UnitVector3, Vector3};

    fn random_point(rng: &mut impl Rng, scene: &crate::Scene) -> Point3 {
        let (lo, hi) = scene
            .floor_polygon_m
            .iter()
            .fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), &[x, y]| {
                ([lo[0].min(x), lo[1].min(y)], [hi[0].max(x), hi[1].max(y)])
            });
        Point3::new(
            rng.random_range(lo[0]..hi[0]),
            rng.random_range(lo[1]..hi[1]),
            rng.random_range(0.0..scene.height_m),
        )
    }

    #[test]
    fn any_hit_agrees_with_the_closest_hit_on_both_rooms() {
        // 20 000 random segments per room: the depth-first any-hit and
        // parry's best-first closest hit give the same answer, and both
        // kinds of answer occur often
        for name in crate::BUILTIN_NAMES {
            let scene = crate::builtin(name).unwrap().unwrap();
            let bvh = scene.bvh.as_ref().unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            let mut hits = 0;
            for _ in 0..20_000 {
                let (a, b) = (
                    random_point(&mut rng, &scene),
                    random_point(&mut rng, &scene),
                );
                let d = b - a;
                let ray = Ray::new(
                    parry3d_f64::math::Vector::new(a.x, a.y, a.z),
                    parry3d_f64::math::Vector::new(d.x, d.y, d.z),
                );
                let closest = bvh.intersects_local_ray(&ray, 1.0 - 1e-9);
                assert_eq!(
                    any_hit(bvh, &ray, 1.0 - 1e-9),
                    closest,
                    "{name}: {a} -> {b}"
                );
                hits += usize::from(closest);
            }
            assert!((2_000..18_000).contains(&hits), "{name}: {hits} hits");
        }
    }

    #[test]
    fn a_fan_meeting_no_occluder_box_is_clear() {
        // from points on the objects' faces: every fan of segments (the
        // point and two targets in front of its plane) whose bounding box
        // meets none of the point's occluder boxes is clear ray by ray,
        // and such fans are common
        for name in crate::BUILTIN_NAMES {
            let scene = crate::builtin(name).unwrap().unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            let (mut known, mut boxes) = (0, Vec::new());
            for _ in 0..4_000 {
                let o = &scene.objects[rng.random_range(0..scene.objects.len())];
                let t = o.triangles[rng.random_range(0..o.triangles.len())];
                let (u, v): (f64, f64) = (rng.random(), rng.random());
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let p = t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v;
                let Some(n) = UnitVector3::try_new((t[1] - t[0]).cross(&(t[2] - t[0])), 1e-12)
                else {
                    continue;
                };
                let origin = p + n.into_inner() * 1e-4;
                let target = |rng: &mut rand_chacha::ChaCha8Rng| {
                    let r = Vector3::new(rng.random(), rng.random(), rng.random())
                        - Vector3::repeat(0.5);
                    let d = r + n.into_inner() * (r.dot(&n).abs() + 0.05);
                    origin + d * rng.random_range(0.2..1.5)
                };
                let (a, b) = (target(&mut rng), target(&mut rng));
                scene.occluders_in_front(&p, &n, &mut boxes);
                let fan = [
                    Point3::from(origin.coords.inf(&a.coords).inf(&b.coords)),
                    Point3::from(origin.coords.sup(&a.coords).sup(&b.coords)),
                ];
                if boxes.iter().any(|bx| boxes_meet(bx, &fan, 1e-9)) {
                    continue;
                }
                known += 1;
                for k in 0..=10 {
                    let q = a + (b - a) * (k as f64 / 10.0);
                    assert!(scene.is_clear(&origin, &q), "{name}: {} {p} -> {q}", o.id);
                }
            }
            assert!(known > 400, "{name}: {known} fans known clear");
        }
    }
}
