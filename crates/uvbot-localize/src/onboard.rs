//! The robot's localization on a mission: its sensors' readings (wheels
//! and gyro each step, a LiDAR scan when it asks for one) fused by dead
//! reckoning in the EKF and by AMCL on its LiDAR map of the room. It sees
//! readings only, never where they were made: what it returns is belief.

use uvbot_core::Pose2;
use uvbot_map::GridMap;
use uvbot_sense::{LidarSpec, MotionReading, Scan};

use crate::amcl::{Amcl, AmclSettings, AmclStatus};
use crate::deadreckoning::{DeadReckoning, DeadReckoningSettings};
use crate::refine::{Fit, ScanMatcher};

/// The stack's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnboardSettings {
    /// The scanner.
    pub lidar: LidarSpec,
    /// Odometry, gyro and EKF.
    pub dead_reckoning: DeadReckoningSettings,
    /// AMCL: [`AmclSettings::tuned`], as on the real logs.
    pub amcl: AmclSettings,
    /// Spread of the initial pose `[σ_x, σ_y, σ_θ]` (the robot leaves its
    /// dock by the door, known to a few centimetres). Default 0.05 m, 0.05 m, 2°.
    pub initial_sigma: [f64; 3],
    /// Cell of the LiDAR map, m. Default 0.05.
    pub map_resolution_m: f64,
}

impl Default for OnboardSettings {
    fn default() -> Self {
        OnboardSettings {
            lidar: LidarSpec::default(),
            dead_reckoning: DeadReckoningSettings::default(),
            amcl: AmclSettings::tuned(),
            initial_sigma: [0.05, 0.05, 2f64.to_radians()],
            map_resolution_m: 0.05,
        }
    }
}

/// The localization stack of one robot.
pub struct Onboard {
    dr: DeadReckoning,
    amcl: Amcl,
    /// (AMCL pose, EKF pose) at the last AMCL update.
    anchor: (Pose2, Pose2),
    /// EKF pose at the last scan handed to AMCL.
    last_scan_odom: Pose2,
    updates: usize,
    /// The map as the scan matcher sees it.
    matcher: ScanMatcher,
    /// The front scanner.
    lidar: LidarSpec,
}

impl Onboard {
    /// The stack with `map` (its belief of the room), on its dock at
    /// `start` (believed within `initial_sigma`), `first_scan` (taken
    /// there) fused; every draw from `seed`.
    pub fn new(
        map: &GridMap,
        start: Pose2,
        first_scan: &Scan,
        s: &OnboardSettings,
        seed: u64,
    ) -> Onboard {
        let mut amcl = Amcl::at_pose(
            s.amcl,
            map,
            s.lidar.mount_forward_m,
            start,
            s.initial_sigma,
            seed ^ 0xa3c1,
        );
        amcl.update(
            start,
            first_scan.angle_min_rad,
            first_scan.angle_step_rad,
            &first_scan.ranges_m,
        );
        let anchor = (amcl.estimate().0, start);
        Onboard {
            dr: DeadReckoning::new(&s.dead_reckoning, start),
            amcl,
            anchor,
            last_scan_odom: start,
            updates: 1,
            matcher: ScanMatcher::new(map),
            lidar: s.lidar,
        }
    }

    /// Fuses the wheels' and the gyro's readings of a motion.
    pub fn fuse_motion(&mut self, readings: &[MotionReading]) {
        self.dr.fuse_all(readings);
    }

    /// Whether the odometry has moved AMCL's update thresholds since the
    /// last scan it was handed (then the robot takes one).
    pub fn wants_scan(&self) -> bool {
        let s = self.amcl.settings;
        let d = self.last_scan_odom.between(&self.dr.ekf.pose());
        d.x_m.hypot(d.y_m) >= s.update_min_d || d.yaw_rad.abs() >= s.update_min_a
    }

    /// Fuses a scan taken now in AMCL.
    pub fn fuse_scan(&mut self, scan: &Scan) {
        let odom = self.dr.ekf.pose();
        if self.amcl.update(
            odom,
            scan.angle_min_rad,
            scan.angle_step_rad,
            &scan.ranges_m,
        ) {
            self.anchor = (self.amcl.estimate().0, odom);
            self.updates += 1;
        }
        self.last_scan_odom = odom;
    }

    /// Fits `scan` (the front scanner's, taken now) to the map from the
    /// estimate ([`ScanMatcher::refine`]) and, when it fits well (inlier
    /// RMS under 2 cm) no farther than 15 cm and 5° away, tracks on from
    /// there (AMCL's particles redrawn around it, σ 2 cm and 1°). Returns
    /// the fit taken.
    pub fn relocalize(&mut self, scan: &Scan) -> Option<Fit> {
        let est = self.estimate();
        let fit = self.matcher.refine(est, &self.lidar, scan)?;
        let d = est.between(&fit.pose);
        let near = d.x_m.hypot(d.y_m) <= 0.15 && d.yaw_rad.abs() <= 5f64.to_radians();
        if fit.rms_m > 0.02 || !near {
            return None;
        }
        let odom = self.dr.ekf.pose();
        self.amcl.shift(fit.pose.compose(&est.inverse()));
        self.anchor = (fit.pose, odom);
        Some(fit)
    }

    /// The pose estimate: AMCL's last pose carried on by the odometry since.
    pub fn estimate(&self) -> Pose2 {
        let (pose, at) = self.anchor;
        pose.compose(&at.between(&self.dr.ekf.pose()))
    }

    /// The odometry's pose (the EKF of wheels and gyro, never corrected by
    /// AMCL): smooth, drifting slowly; what short-lived local readings are
    /// kept in.
    pub fn odometry(&self) -> Pose2 {
        self.dr.ekf.pose()
    }

    /// AMCL's covariance (3 × 3, row-major) and status.
    pub fn confidence(&self) -> ([f64; 9], AmclStatus) {
        let (_, cov, status) = self.amcl.estimate();
        (cov, status)
    }

    /// AMCL updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }
}
