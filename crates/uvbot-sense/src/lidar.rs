//! A 2D laser scanner like the Hokuyo UTM-30LX-EW of the paper's robot:
//! 270° field in 0.25° steps (1 081 beams), 0.1–30 m, 40 Hz. Its figures
//! and mounting ([`LidarSpec`]) and what it gives ([`Scan`]); the
//! simulator that casts it against the true room is `uvbot_sim::Lidar`.

use serde::Serialize;
use uvbot_core::Pose2;

/// The scanner's figures and its mounting on the chassis; every field has a
/// documented default (UTM-30LX-EW datasheet and issue 12).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LidarSpec {
    /// Field of view, rad. Default 270°.
    pub fov_rad: f64,
    /// Angle between beams, rad. Default 0.25°.
    pub step_rad: f64,
    /// Nearest reading, m. Default 0.1.
    pub min_range_m: f64,
    /// Farthest reading, m. Default 30.
    pub max_range_m: f64,
    /// Scans per second. Default 40.
    pub rate_hz: f64,
    /// Range noise up to `near_limit_m`, m. Default 0.01.
    pub sigma_near_m: f64,
    /// Range noise beyond it, m. Default 0.03.
    pub sigma_far_m: f64,
    /// Where the noise changes, m. Default 10.
    pub near_limit_m: f64,
    /// Chance that a beam returns nothing. Default 0.002.
    pub p_max_reading: f64,
    /// Chance of a spurious uniform reading. Default 0.001.
    pub p_random_reading: f64,
    /// Mounting: ahead of the chassis centre, m. Default 0.35 (the front of
    /// the 0.8 m chassis, 5 cm in).
    pub mount_forward_m: f64,
    /// Mounting: height of the scan plane above the floor, m. Default 0.25
    /// (below the 0.35 m back tubes' centres, above door sills).
    pub mount_height_m: f64,
    /// Mounting: which way the scanner faces, from the chassis' heading,
    /// rad. Default 0 (forwards); [`LidarSpec::rear`] faces backwards.
    pub mount_yaw_rad: f64,
}

impl Default for LidarSpec {
    fn default() -> Self {
        LidarSpec {
            fov_rad: 270f64.to_radians(),
            step_rad: 0.25f64.to_radians(),
            min_range_m: 0.1,
            max_range_m: 30.0,
            rate_hz: 40.0,
            sigma_near_m: 0.01,
            sigma_far_m: 0.03,
            near_limit_m: 10.0,
            p_max_reading: 0.002,
            p_random_reading: 0.001,
            mount_forward_m: 0.35,
            mount_height_m: 0.25,
            mount_yaw_rad: 0.0,
        }
    }
}

impl LidarSpec {
    /// Beams per scan (1 081 by default).
    pub fn beams(&self) -> usize {
        (self.fov_rad / self.step_rad).round() as usize + 1
    }

    /// The scanner's pose for a chassis at `chassis` (`mount_forward_m`
    /// ahead of its centre, turned by `mount_yaw_rad`).
    pub fn sensor_pose(&self, chassis: Pose2) -> Pose2 {
        let (s, c) = chassis.yaw_rad.sin_cos();
        let f = self.mount_forward_m;
        Pose2::new(
            chassis.x_m + c * f,
            chassis.y_m + s * f,
            chassis.yaw_rad + self.mount_yaw_rad,
        )
    }

    /// The second scanner of the same kind at the chassis' rear, 5 cm in
    /// from its edge, facing backwards: with the front one's 270° it sees
    /// all round the robot (its 90° blind sector behind, a doorway a person
    /// walks in by whatever the robot faces). The interlock watches with
    /// both; localization uses the front one alone.
    pub fn rear() -> LidarSpec {
        let front = LidarSpec::default();
        LidarSpec {
            mount_forward_m: -front.mount_forward_m,
            mount_yaw_rad: std::f64::consts::PI,
            ..front
        }
    }
}

/// One scan, in the scanner's frame (beam `k` at `angle_min_rad + k·step`).
/// It carries what the robot perceives only: the true pose it was taken
/// from stays with the simulator (belief and truth apart, DESIGN.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scan {
    /// Angle of the first beam from the scanner's forward axis, rad.
    pub angle_min_rad: f64,
    /// Angle between beams, rad.
    pub angle_step_rad: f64,
    /// Readings, m (`max_range_m` = no return).
    pub ranges_m: Vec<f64>,
}
