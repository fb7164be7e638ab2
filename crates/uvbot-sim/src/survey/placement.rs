//! Two ways to place a detection in the room, measured against the truth in simulation:
//! by the depth image (the median depth of the box's middle, [`uvbot_perception::instances::place`]), and the
//! paper's way — the 2-D LiDAR's points projected into the image, the median of those that fall
//! inside the box.
//!
//! **The survey rig's camera ← laser extrinsic**: the laser's scan plane is `mount_height_m`
//! (0.25 m) above the floor, `mount_forward_m` (0.35 m) ahead of the chassis centre, its x axis
//! along the chassis heading; the camera sits above the chassis centre at `height_m` (1.3 m),
//! its optical axis along the heading, pitched `pitch_deg` (30°) down, the image's x axis
//! horizontal. So a laser point `(r cos a, r sin a)` in the laser frame is, in the chassis frame,
//! `(0.35 + r cos a, r sin a, 0.25)`, and the camera pose of [`super::camera_pose`] maps it into
//! the image.

use nalgebra::{Isometry3, Point3, Vector3};
use uvbot_core::{EstimatedPose, Pose2, TruePose};

use uvbot_perception::tum::{Camera, DepthImage};
use uvbot_perception::Detection;

/// The LiDAR's returns of one scan from a chassis truly at `truth`, put into the
/// world from where the robot believes it is.
pub fn scan_points(
    lidar: &mut crate::Lidar,
    truth: TruePose,
    believed: EstimatedPose,
) -> Vec<Point3<f64>> {
    let scan = lidar.scan(truth.pose());
    let Pose2 {
        x_m: x,
        y_m: y,
        yaw_rad: yaw,
    } = believed.pose();
    let (f, h, max) = (
        lidar.spec.mount_forward_m,
        lidar.spec.mount_height_m,
        lidar.spec.max_range_m,
    );
    let laser = Point3::new(x + f * yaw.cos(), y + f * yaw.sin(), h);
    scan.ranges_m
        .iter()
        .enumerate()
        .filter(|(_, r)| **r < max)
        .map(|(k, r)| {
            let a = yaw + scan.angle_min_rad + k as f64 * scan.angle_step_rad;
            laser + Vector3::new(r * a.cos(), r * a.sin(), 0.0)
        })
        .collect()
}

/// The paper's placement: the laser points that project into the box; their per-axis median,
/// with how many there were. `None` when fewer than 3 fall inside.
pub fn by_lidar(
    det: &Detection,
    points: &[Point3<f64>],
    cam: &Camera,
    world_from_camera: &Isometry3<f64>,
) -> Option<(Vector3<f64>, usize)> {
    let [x0, y0, x1, y1] = det.box_xyxy_px;
    let camera_from_world = world_from_camera.inverse();
    let mut inside: Vec<Vector3<f64>> = points
        .iter()
        .filter_map(|p| {
            let c = camera_from_world * p;
            if c.z <= 0.05 {
                return None;
            }
            let (u, v) = (cam.fx * c.x / c.z + cam.cx, cam.fy * c.y / c.z + cam.cy);
            (u >= x0 && u <= x1 && v >= y0 && v <= y1).then_some(p.coords)
        })
        .collect();
    if inside.len() < 3 {
        return None;
    }
    let n = inside.len();
    let mut median = |a: usize| {
        inside.sort_by(|p, q| p[a].total_cmp(&q[a]));
        inside[n / 2][a]
    };
    Some((Vector3::new(median(0), median(1), median(2)), n))
}

/// Distance in the floor plane from `p` to an object's footprint (its bounds; 0 inside), m.
pub fn footprint_distance(obj: &uvbot_scene::Object, p: &Vector3<f64>) -> f64 {
    let (lo, hi) = obj.bounds();
    let dx = (lo.x - p.x).max(p.x - hi.x).max(0.0);
    let dy = (lo.y - p.y).max(p.y - hi.y).max(0.0);
    dx.hypot(dy)
}

/// Both placements' errors over a survey's true detections.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct PlacementCheck {
    /// True detections.
    pub detections: usize,
    /// Placed by depth.
    pub by_depth: usize,
    /// Placed by the LiDAR (the object reaches its scan plane and the plane is in view).
    pub by_lidar: usize,
    /// Median floor-plane distance from the depth placement to the object's footprint, m.
    pub depth_error_median_m: f64,
    /// Its 95th percentile, m.
    pub depth_error_p95_m: f64,
    /// Median floor-plane distance from the LiDAR placement to the object's footprint, m.
    pub lidar_error_median_m: f64,
    /// Its 95th percentile, m.
    pub lidar_error_p95_m: f64,
    #[serde(skip)]
    depth_errors: Vec<f64>,
    #[serde(skip)]
    lidar_errors: Vec<f64>,
}

/// One frame as placement sees it: its depth (every `stride`-th pixel),
/// the camera and its believed pose, the LiDAR's points at that moment.
pub struct Frame<'a> {
    /// The depth image.
    pub depth: &'a DepthImage,
    /// The camera model.
    pub camera: &'a Camera,
    /// Camera to world, as believed.
    pub pose: &'a Isometry3<f64>,
    /// The LiDAR's points in the world, as believed.
    pub laser: &'a [Point3<f64>],
    /// The pixel stride rendered.
    pub stride: u32,
}

impl PlacementCheck {
    /// Places one true detection of `obj` in `frame` both ways and keeps
    /// the errors.
    pub fn add(&mut self, obj: &uvbot_scene::Object, det: &Detection, frame: &Frame) {
        self.detections += 1;
        let (cam, pose) = (frame.camera, frame.pose);
        if let Some(p) =
            uvbot_perception::instances::place(det, frame.depth, cam, pose, frame.stride)
        {
            self.depth_errors
                .push(footprint_distance(obj, &p.position_m));
        }
        if let Some((p, _)) = by_lidar(det, frame.laser, cam, pose) {
            self.lidar_errors.push(footprint_distance(obj, &p));
        }
    }

    /// The medians and percentiles.
    pub fn finish(mut self) -> Self {
        let q = |v: &mut Vec<f64>, f: f64| {
            v.sort_by(f64::total_cmp);
            v.get(((v.len().max(1) - 1) as f64 * f).round() as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        self.by_depth = self.depth_errors.len();
        self.by_lidar = self.lidar_errors.len();
        self.depth_error_median_m = q(&mut self.depth_errors, 0.5);
        self.depth_error_p95_m = q(&mut self.depth_errors, 0.95);
        self.lidar_error_median_m = q(&mut self.lidar_errors, 0.5);
        self.lidar_error_p95_m = q(&mut self.lidar_errors, 0.95);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_laser_point_ahead_projects_where_the_pinhole_says() {
        let cam = Camera {
            width: 848,
            height: 480,
            fx: 400.0,
            fy: 400.0,
            cx: 423.5,
            cy: 239.5,
            depth_scale: 1.0,
        };
        // camera at 1.3 m looking along +x, level: a point 2 m ahead at 0.25 m is 1.05 m below
        // the axis, v = 239.5 + 400 · 1.05 / 2 = 449.5
        let pose = crate::camera::look_at(Point3::new(0.0, 0.0, 1.3), Vector3::x());
        let pts = vec![
            Point3::new(2.0, 0.0, 0.25),
            Point3::new(2.0, 0.01, 0.25),
            Point3::new(2.0, -0.01, 0.25),
        ];
        let hit = Detection {
            class: "bed".into(),
            score: 0.9,
            box_xyxy_px: [415.0, 445.0, 432.0, 455.0],
            hotspot: true,
        };
        let (p, n) = by_lidar(&hit, &pts, &cam, &pose).expect("inside");
        assert_eq!(n, 3);
        assert!((p - Vector3::new(2.0, 0.0, 0.25)).norm() < 1e-12);
        let miss = Detection {
            box_xyxy_px: [415.0, 400.0, 432.0, 440.0],
            ..hit
        };
        assert!(by_lidar(&miss, &pts, &cam, &pose).is_none());
    }
}
