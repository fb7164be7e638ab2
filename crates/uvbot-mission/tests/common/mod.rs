//! Exact geometry of the room for the integration tests, apart from the
//! planner's grid and sphere checks: parry's shapes for the objects, the
//! chassis and the arm's link capsules.

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{distance, intersection_test};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, Shape};
use uvbot_core::Pose2;
use uvbot_scene::{point_in_polygon, Scene};

/// An object as an exact solid: its id, pose and shape.
pub type Solid = (String, Pose, Box<dyn Shape>);

/// The room's objects as exact solids, with their poses.
#[allow(dead_code)]
pub fn solids(scene: &Scene) -> Vec<Solid> {
    scene
        .objects
        .iter()
        .filter_map(|o| {
            let t = o.world_from_object.translation.vector;
            let yaw = o.world_from_object.rotation.euler_angles().2;
            match o.shape {
                uvbot_scene::Shape::Box { size_m } => Some((
                    o.id.clone(),
                    Pose::new(
                        Vector::new(t.x, t.y, t.z + 0.5 * size_m.z),
                        Vector::new(0.0, 0.0, yaw),
                    ),
                    Box::new(Cuboid::new(Vector::new(
                        0.5 * size_m.x,
                        0.5 * size_m.y,
                        0.5 * size_m.z,
                    ))) as Box<dyn Shape>,
                )),
                uvbot_scene::Shape::Cylinder { radius_m, height_m } => Some((
                    o.id.clone(),
                    // parry's cylinders stand along y: turn it up
                    Pose::new(
                        Vector::new(t.x, t.y, t.z + 0.5 * height_m),
                        Vector::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
                    ),
                    Box::new(Cylinder::new(0.5 * height_m, radius_m)) as Box<dyn Shape>,
                )),
                uvbot_scene::Shape::Mesh { .. } | uvbot_scene::Shape::Cloud { .. } => None,
            }
        })
        .collect()
}

/// Whether the chassis at `[x, y, yaw]` touches an object or leaves the floor.
#[allow(dead_code)]
pub fn chassis_hits(scene: &Scene, solids: &[Solid], p: &Pose2) -> Option<String> {
    let s = scene.robot.chassis_size_m;
    let (c, si) = (p.yaw_rad.cos(), p.yaw_rad.sin());
    for (dx, dy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let (lx, ly) = (0.5 * s.x * dx, 0.5 * s.y * dy);
        if !point_in_polygon(
            &scene.floor_polygon_m,
            p.x_m + c * lx - si * ly,
            p.y_m + si * lx + c * ly,
        ) {
            return Some("a wall".into());
        }
    }
    let pose = Pose::new(
        Vector::new(p.x_m, p.y_m, 0.5 * s.z),
        Vector::new(0.0, 0.0, p.yaw_rad),
    );
    let chassis = Cuboid::new(Vector::new(0.5 * s.x, 0.5 * s.y, 0.5 * s.z));
    solids
        .iter()
        .find(|(_, q, shape)| {
            intersection_test(&pose, &chassis, q, shape.as_ref())
                .unwrap()
                .intersecting
        })
        .map(|(id, _, _)| id.clone())
}

/// The nearest object to a capsule `a`–`b` of radius `r` (world frame),
/// with its distance (0 when they touch), m.
#[allow(dead_code)]
pub fn capsule_clearance(solids: &[Solid], a: [f64; 3], b: [f64; 3], r: f64) -> (String, f64) {
    let cap = Capsule::new(
        Vector::new(a[0], a[1], a[2]),
        Vector::new(b[0], b[1], b[2]),
        r,
    );
    let at = Pose::new(Vector::ZERO, Vector::ZERO);
    solids
        .iter()
        .map(|(id, q, shape)| {
            (
                id.clone(),
                distance(&at, &cap, q, shape.as_ref()).unwrap().distance,
            )
        })
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap_or_default()
}

/// Distance from a point to the nearest object, m.
#[allow(dead_code)]
pub fn point_clearance(solids: &[Solid], p: [f64; 3]) -> f64 {
    let at = Pose::new(Vector::new(p[0], p[1], p[2]), Vector::ZERO);
    solids
        .iter()
        .map(|(_, q, shape)| {
            distance(&at, &Ball::new(0.0), q, shape.as_ref())
                .unwrap()
                .distance
        })
        .fold(f64::INFINITY, f64::min)
}

/// The distance on the floor from `p` to the chassis of `scene`'s robot
/// standing at `at` (0 inside it), m.
#[allow(dead_code)]
pub fn chassis_gap_m(scene: &Scene, at: &Pose2, p: [f64; 2]) -> f64 {
    let [hx, hy] = [
        0.5 * scene.robot.chassis_size_m.x,
        0.5 * scene.robot.chassis_size_m.y,
    ];
    let (s, c) = at.yaw_rad.sin_cos();
    let (dx, dy) = (p[0] - at.x_m, p[1] - at.y_m);
    let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
    (u.abs() - hx).max(0.0).hypot((v.abs() - hy).max(0.0))
}
