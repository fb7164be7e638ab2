//! The true robot against the true room: a contact is the chassis' box
//! (its length, width and height, standing on the floor at the true pose)
//! meeting an object's own surface, lying inside an object's solid, or
//! crossing a wall. Measured against the objects' triangles, not a raster
//! of them: a 5 cm grid both invents contacts (a cell half covered is
//! wholly occupied) and misses them (a 3 cm pole between cell centres).
//! The arm's links, as capsules placed at the true pose, are met the same
//! way ([`Body::capsule_touches`]), and meet the floor and ceiling too.

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{intersection_test, PointQuery};
use parry3d_f64::shape::{Capsule, Cuboid, Segment, TriMesh, TriMeshFlags};
use uvbot_core::{Point3, Pose2};
use uvbot_scene::Scene;

/// One object as the chassis meets it.
struct Solid {
    /// Its index in the scene.
    object: usize,
    /// Axis-aligned bounds, m.
    lo: Point3,
    hi: Point3,
    /// Its triangles (oriented where closed, so that "inside" is known).
    mesh: TriMesh,
    /// Whether the mesh is closed and oriented (a point can be inside it).
    closed: bool,
}

/// What the chassis touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Touch {
    /// Object `k` of the scene.
    Object(usize),
    /// A wall (the chassis leaves the floor polygon).
    Wall,
    /// The floor (an arm link reaching down to it).
    Floor,
    /// The ceiling.
    Ceiling,
}

/// The true chassis and the true room's solids.
pub struct Body {
    solids: Vec<Solid>,
    ids: Vec<String>,
    floor: Vec<[f64; 2]>,
    height_m: f64,
    half: [f64; 3],
}

impl Body {
    /// The chassis of `scene`'s robot in `scene`.
    pub fn new(scene: &Scene) -> Body {
        let c = scene.robot.chassis_size_m;
        let solids = scene
            .objects
            .iter()
            .enumerate()
            .filter(|(_, o)| !o.triangles.is_empty())
            .filter_map(|(k, o)| {
                let (lo, hi) = o.bounds();
                let vertices: Vec<Vector> = o
                    .triangles
                    .iter()
                    .flatten()
                    .map(|v| Vector::new(v.x, v.y, v.z))
                    .collect();
                let indices: Vec<[u32; 3]> = (0..o.triangles.len() as u32)
                    .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                    .collect();
                let flags = TriMeshFlags::MERGE_DUPLICATE_VERTICES | TriMeshFlags::ORIENTED;
                let (mesh, closed) =
                    match TriMesh::with_flags(vertices.clone(), indices.clone(), flags) {
                        Ok(m) => (m, true),
                        Err(_) => (TriMesh::new(vertices, indices).ok()?, false),
                    };
                Some(Solid {
                    object: k,
                    lo,
                    hi,
                    mesh,
                    closed,
                })
            })
            .collect();
        Body {
            solids,
            ids: scene.objects.iter().map(|o| o.id.clone()).collect(),
            floor: scene.floor_polygon_m.clone(),
            height_m: scene.height_m,
            half: [c.x / 2.0, c.y / 2.0, c.z / 2.0],
        }
    }

    /// The name of what was touched: an object's id, or `wall`.
    pub fn name(&self, t: Touch) -> &str {
        match t {
            Touch::Object(k) => &self.ids[k],
            Touch::Wall => "wall",
            Touch::Floor => "floor",
            Touch::Ceiling => "ceiling",
        }
    }

    /// What the chassis at `pose` touches first (walls, then objects in
    /// scene order), or `None`.
    pub fn touches(&self, pose: Pose2) -> Option<Touch> {
        let (s, c) = pose.yaw_rad.sin_cos();
        let [hx, hy, hz] = self.half;
        let corners = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
            .map(|(a, b)| [pose.x_m + c * a - s * b, pose.y_m + s * a + c * b]);
        let off_floor = corners
            .iter()
            .any(|p| !uvbot_scene::point_in_polygon(&self.floor, p[0], p[1]));
        let wall_inside = self.floor.iter().any(|v| {
            let (dx, dy) = (v[0] - pose.x_m, v[1] - pose.y_m);
            (c * dx + s * dy).abs() < hx && (-s * dx + c * dy).abs() < hy
        });
        if off_floor || wall_inside {
            return Some(Touch::Wall);
        }
        let r = hx.hypot(hy);
        let iso = Pose::new(
            Vector::new(pose.x_m, pose.y_m, hz),
            Vector::new(0.0, 0.0, pose.yaw_rad),
        );
        let cuboid = Cuboid::new(Vector::new(hx, hy, hz));
        let centre = Vector::new(pose.x_m, pose.y_m, hz);
        self.solids
            .iter()
            .filter(|o| {
                // what hangs above the chassis, it drives under
                o.lo.z <= 2.0 * hz
                    && o.lo.x < pose.x_m + r
                    && o.hi.x > pose.x_m - r
                    && o.lo.y < pose.y_m + r
                    && o.hi.y > pose.y_m - r
            })
            .find(|o| {
                intersection_test(&iso, &cuboid, &Pose::IDENTITY, &o.mesh)
                    .is_ok_and(|i| i.intersecting)
                    || (o.closed && o.mesh.project_local_point(centre, true).is_inside)
            })
            .map(|o| Touch::Object(o.object))
    }

    /// What the capsule from `a` to `b` of `radius_m` (world frame: an arm
    /// link, inflated) touches first (the floor, the ceiling, the walls,
    /// then objects in scene order), or `None`. Walls are the floor
    /// polygon's edges standing from floor to ceiling: the capsule's axis
    /// must stay inside the polygon and `radius_m` from every edge.
    pub fn capsule_touches(&self, a: Point3, b: Point3, radius_m: f64) -> Option<Touch> {
        let r = radius_m;
        if a.z.min(b.z) - r < 0.0 {
            return Some(Touch::Floor);
        }
        if a.z.max(b.z) + r > self.height_m {
            return Some(Touch::Ceiling);
        }
        let inside = |p: &Point3| uvbot_scene::point_in_polygon(&self.floor, p.x, p.y);
        let flat = |x: f64, y: f64| Vector::new(x, y, 0.0);
        let axis = Segment::new(flat(a.x, a.y), flat(b.x, b.y));
        let near_wall = (0..self.floor.len()).any(|i| {
            let (p, q) = (self.floor[i], self.floor[(i + 1) % self.floor.len()]);
            let edge = Segment::new(flat(p[0], p[1]), flat(q[0], q[1]));
            let (la, le) =
                parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations(
                    &Pose::IDENTITY,
                    &axis,
                    &edge,
                );
            (axis.point_at(&la) - edge.point_at(&le)).length() < r
        });
        if !inside(&a) || !inside(&b) || near_wall {
            return Some(Touch::Wall);
        }
        let capsule = Capsule::new(Vector::new(a.x, a.y, a.z), Vector::new(b.x, b.y, b.z), r);
        self.solids
            .iter()
            .filter(|o| {
                (0..3).all(|k| a[k].min(b[k]) - r < o.hi[k] && a[k].max(b[k]) + r > o.lo[k])
            })
            .find(|o| {
                intersection_test(&Pose::IDENTITY, &capsule, &Pose::IDENTITY, &o.mesh)
                    .is_ok_and(|i| i.intersecting)
                    || (o.closed
                        && o.mesh
                            .project_local_point(Vector::new(a.x, a.y, a.z), true)
                            .is_inside)
            })
            .map(|o| Touch::Object(o.object))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn scene() -> Scene {
        let text = r#"
name = "t"
[room]
floor_polygon_m = [[0, 0], [4, 0], [4, 4], [0, 4]]
height_m = 2.5
[[objects]]
id = "cab"
class = "cabinet"
position_m = [2.0, 2.0, 0.0]
geometry = { type = "box", size_m = [0.4, 0.4, 0.8] }
[[objects]]
id = "pole"
class = "iv_pole"
position_m = [1.0, 3.0, 0.0]
geometry = { type = "cylinder", radius_m = 0.015, height_m = 1.8 }
[[objects]]
id = "lamp"
class = "lamp"
position_m = [3.0, 1.0, 1.5]
geometry = { type = "box", size_m = [0.3, 0.3, 0.1] }
"#;
        uvbot_scene::parse_scene(text, "t.toml", std::path::Path::new(".")).unwrap()
    }

    /// The chassis (0.8 × 0.6) against an axis-aligned box, by its closed
    /// form: the boxes overlap where the gaps on both axes are negative
    /// (heading 0), or by the separating-axis test of the two rectangles.
    fn rectangles_overlap(p: Pose2, cx: f64, cy: f64, hw: f64, hh: f64) -> bool {
        let (s, c) = p.yaw_rad.sin_cos();
        let (hx, hy) = (0.4, 0.3);
        let axes = [[c, s], [-s, c], [1.0, 0.0], [0.0, 1.0]];
        let (dx, dy) = (cx - p.x_m, cy - p.y_m);
        axes.iter().all(|a| {
            let ra = hx * (c * a[0] + s * a[1]).abs() + hy * (-s * a[0] + c * a[1]).abs();
            let rb = hw * a[0].abs() + hh * a[1].abs();
            (dx * a[0] + dy * a[1]).abs() < ra + rb
        })
    }

    #[test]
    fn contacts_agree_with_the_separating_axis_test() {
        use rand::{Rng, SeedableRng};
        let s = scene();
        let body = Body::new(&s);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut hits, mut n) = (0, 0);
        while n < 4000 {
            let p = Pose2::new(
                rng.random_range(1.2..2.8),
                rng.random_range(1.2..2.8),
                rng.random_range(-3.2..3.2),
            );
            let want = rectangles_overlap(p, 2.0, 2.0, 0.2, 0.2);
            // poses within 1 mm of touching are left out (a 48-gon, rounding)
            let near = |d: f64| {
                rectangles_overlap(p, 2.0, 2.0, 0.2 + d, 0.2 + d)
                    != rectangles_overlap(p, 2.0, 2.0, 0.2 - d, 0.2 - d)
            };
            if near(1e-3) || (p.x_m - 1.0).hypot(p.y_m - 3.0) < 0.6 {
                continue;
            }
            n += 1;
            hits += usize::from(want);
            assert_eq!(body.touches(p) == Some(Touch::Object(0)), want, "{p:?}");
        }
        assert!(hits > 500 && hits < 3500, "{hits} of {n} touch");
    }

    #[test]
    fn a_thin_pole_a_wall_and_what_hangs_above_the_chassis() {
        let s = scene();
        let body = Body::new(&s);
        // the pole 3 cm thick between the chassis' side and its centre
        assert_eq!(
            body.touches(Pose2::new(1.0, 2.75, 0.0)),
            Some(Touch::Object(1))
        );
        assert_eq!(body.touches(Pose2::new(1.0, 2.66, 0.0)), None);
        // the lamp at 1.5 m is over the 0.9 m chassis
        assert_eq!(body.touches(Pose2::new(3.0, 1.0, 0.3)), None);
        assert_eq!(body.touches(Pose2::new(0.35, 1.0, 0.0)), Some(Touch::Wall));
        assert_eq!(body.touches(Pose2::new(0.45, 1.0, 0.0)), None);
        // the chassis around the whole cabinet, and the cabinet's inside
        assert_eq!(
            body.touches(Pose2::new(2.0, 2.0, 0.0)),
            Some(Touch::Object(0))
        );
    }

    /// The distance from a point to the axis-aligned box `c ± h`.
    fn box_distance(p: Point3, c: [f64; 3], h: [f64; 3]) -> f64 {
        (0..3)
            .map(|k| ((p[k] - c[k]).abs() - h[k]).max(0.0).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Capsules against the room by closed forms: the floor and ceiling by
    /// the ends' heights, the square room's walls by the ends' distance to
    /// each side (inside a convex room the nearest point of a wall to a
    /// segment is at an end), the cabinet by the box distance of 4 001
    /// points along the axis. Poses within 1 mm of touching, and capsules
    /// near the pole or the lamp, are left out.
    #[test]
    fn capsules_agree_with_closed_forms() {
        use rand::{Rng, SeedableRng};
        let s = scene();
        let body = Body::new(&s);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut seen = std::collections::HashMap::new();
        let mut n = 0;
        while n < 3000 {
            // half of them about the cabinet
            let a = if n % 2 == 0 {
                Point3::new(
                    rng.random_range(1.5..2.5),
                    rng.random_range(1.5..2.5),
                    rng.random_range(0.1..1.2),
                )
            } else {
                Point3::new(
                    rng.random_range(0.0..4.0),
                    rng.random_range(0.0..4.0),
                    rng.random_range(0.0..2.5),
                )
            };
            let d = uvbot_core::Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let b = a + d.normalize() * rng.random_range(0.1..0.6);
            let r = rng.random_range(0.03..0.08);
            let along: Vec<Point3> = (0..=4000)
                .map(|i| a + (b - a) * (i as f64 / 4000.0))
                .collect();
            let far = |c: [f64; 3], h: [f64; 3]| {
                along
                    .iter()
                    .map(|p| box_distance(*p, c, h))
                    .fold(f64::INFINITY, f64::min)
            };
            // the pole and the lamp: keep well away
            if far([1.0, 3.0, 0.9], [0.015, 0.015, 0.9]) < r + 0.02
                || far([3.0, 1.0, 1.55], [0.15, 0.15, 0.05]) < r + 0.02
            {
                continue;
            }
            let wall = [a, b]
                .iter()
                .flat_map(|p| [p.x, p.y, 4.0 - p.x, 4.0 - p.y])
                .fold(f64::INFINITY, f64::min);
            let cab = far([2.0, 2.0, 0.4], [0.2, 0.2, 0.4]);
            let gaps = [a.z.min(b.z), 2.5 - a.z.max(b.z), wall, cab];
            if gaps.iter().any(|g| (g - r).abs() < 1e-3) {
                continue;
            }
            let want = [Touch::Floor, Touch::Ceiling, Touch::Wall, Touch::Object(0)]
                .into_iter()
                .zip(gaps)
                .find(|(_, g)| *g < r)
                .map(|(t, _)| t);
            assert_eq!(body.capsule_touches(a, b, r), want, "{a} → {b}, r {r}");
            *seen.entry(format!("{want:?}")).or_insert(0) += 1;
            n += 1;
        }
        // every outcome came up often
        assert_eq!(seen.len(), 5, "{seen:?}");
        assert!(seen.values().all(|&k| k > 30), "{seen:?}");
    }
}
