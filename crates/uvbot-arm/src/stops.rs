//! Base stops: chassis poses in free space, and the geometry the stop
//! choice needs (footprints, overlap, the head kept off the chassis).

use uvbot_core::{Point3, Pose2};
use uvbot_scene::{point_in_polygon, Object, Robot, Scene, Shape};

/// Corners of the chassis footprint at `pose`.
pub fn chassis_corners(pose: &Pose2, robot: &Robot) -> [[f64; 2]; 4] {
    let (hl, hw) = (0.5 * robot.chassis_size_m.x, 0.5 * robot.chassis_size_m.y);
    let t = pose.to_isometry();
    [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)].map(|(x, y)| {
        let p = t * Point3::new(x, y, 0.0);
        [p.x, p.y]
    })
}

/// The footprint of an object on the floor as convex pieces (one for a box,
/// cylinder or mesh; a square per occupied 10-cm cell for a cloud), none if it
/// does not reach below the chassis top (higher objects do not block the
/// chassis).
pub fn object_footprint(obj: &Object, chassis_height_m: f64) -> Vec<Vec<[f64; 2]>> {
    let (lo, hi) = obj.bounds();
    if lo.z >= chassis_height_m {
        return Vec::new();
    }
    let pts: Vec<[f64; 2]> = match &obj.shape {
        Shape::Cloud { voxels, .. } => return cloud_footprint(voxels, chassis_height_m),
        Shape::Box { .. } | Shape::Cylinder { .. } => {
            // the shape's vertices at its base: box corners or the prism ring
            obj.triangles.iter().flatten().map(|v| [v.x, v.y]).collect()
        }
        Shape::Mesh { .. } => {
            vec![[lo.x, lo.y], [hi.x, lo.y], [hi.x, hi.y], [lo.x, hi.y]]
        }
    };
    vec![convex_hull(pts)]
}

/// A cloud's footprint: one square per 10-cm floor cell under a voxel that starts below the
/// chassis top (a scattered cloud is not its hull).
fn cloud_footprint(
    voxels: &uvbot_scene::cloud::Voxels,
    chassis_height_m: f64,
) -> Vec<Vec<[f64; 2]>> {
    const CELL_M: f64 = 0.1;
    let mut cells: Vec<[i64; 2]> = voxels
        .centres()
        .filter(|c| c.z - 0.5 * voxels.edge_m < chassis_height_m)
        .map(|c| [(c.x / CELL_M).floor() as i64, (c.y / CELL_M).floor() as i64])
        .collect();
    cells.sort_unstable();
    cells.dedup();
    cells
        .into_iter()
        .map(|[i, j]| {
            let (x, y) = (i as f64 * CELL_M, j as f64 * CELL_M);
            vec![
                [x, y],
                [x + CELL_M, y],
                [x + CELL_M, y + CELL_M],
                [x, y + CELL_M],
            ]
        })
        .collect()
}

/// Monotone-chain convex hull, counter-clockwise.
pub fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Separating-axis test of two convex polygons, each inflated by `margin_m`
/// along every axis tested.
pub fn convex_overlap(a: &[[f64; 2]], b: &[[f64; 2]], margin_m: f64) -> bool {
    for poly in [a, b] {
        for i in 0..poly.len() {
            let p = poly[i];
            let q = poly[(i + 1) % poly.len()];
            let (nx, ny) = (q[1] - p[1], p[0] - q[0]);
            let len = (nx * nx + ny * ny).sqrt();
            if len == 0.0 {
                continue;
            }
            let proj = |s: &[[f64; 2]]| {
                s.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        let d = (v[0] * nx + v[1] * ny) / len;
                        (lo.min(d), hi.max(d))
                    })
            };
            let (a0, a1) = proj(a);
            let (b0, b1) = proj(b);
            if a1 + margin_m < b0 || b1 + margin_m < a0 {
                return false;
            }
        }
    }
    true
}

/// Whether the chassis at `pose` stands in free space: inside the room and
/// at least `margin_m` from every object that reaches below its top.
pub fn chassis_is_free(
    scene: &Scene,
    footprints: &[Vec<[f64; 2]>],
    pose: &Pose2,
    margin_m: f64,
) -> bool {
    let fp = chassis_corners(pose, &scene.robot);
    // corners (and the corners pushed out by the margin) inside the floor,
    // no floor corner inside the chassis
    let inside = fp.iter().all(|c| {
        [
            (0.0, 0.0),
            (margin_m, 0.0),
            (-margin_m, 0.0),
            (0.0, margin_m),
            (0.0, -margin_m),
        ]
        .iter()
        .all(|(dx, dy)| scene.floor_contains(c[0] + dx, c[1] + dy))
    }) && !scene
        .floor_polygon_m
        .iter()
        .any(|v| point_in_polygon(&fp, v[0], v[1]));
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for c in &fp {
        for k in 0..2 {
            lo[k] = lo[k].min(c[k] - margin_m);
            hi[k] = hi[k].max(c[k] + margin_m);
        }
    }
    let near = |f: &Vec<[f64; 2]>| {
        (0..2).all(|k| f.iter().any(|v| v[k] >= lo[k]) && f.iter().any(|v| v[k] <= hi[k]))
    };
    inside
        && footprints
            .iter()
            .filter(|f| near(f))
            .all(|f| !convex_overlap(&fp, f, margin_m))
}

/// Whether the head at `head` is outside the chassis at `pose` (inflated
/// by the clearance).
pub fn head_clear_of_chassis(robot: &Robot, pose: &Pose2, head: &Point3) -> bool {
    let local = pose.to_isometry().inverse_transform_point(head);
    let c = robot.clearance_m;
    !(local.x.abs() < 0.5 * robot.chassis_size_m.x + c
        && local.y.abs() < 0.5 * robot.chassis_size_m.y + c
        && local.z < robot.chassis_size_m.z + c)
}
