//! The robot's localization on a mission: its sensors simulated from the
//! true motion (the simulator's input, never read back), dead reckoning in
//! the EKF, and AMCL on a LiDAR map of the room. What it returns is belief.
//!
//! **The LiDAR map** is the room's cross-section at the scanner's height
//! rasterized at 5 cm (what mapping the room with known poses gives; the
//! planning map, which blocks everything below the chassis top, is not
//! what the scanner sees).

use uvbot_core::Pose2;
use uvbot_map::{GridMap, LogOddsGrid, LogOddsSettings, Occupancy};
use uvbot_scene::Scene;
use uvbot_sense::{Lidar, LidarSpec, Section};

use crate::amcl::{Amcl, AmclSettings, AmclStatus};
use crate::deadreckoning::{DeadReckoning, DeadReckoningSettings};

/// The stack's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnboardSettings {
    /// The scanner.
    pub lidar: LidarSpec,
    /// Odometry, gyro and EKF.
    pub dead_reckoning: DeadReckoningSettings,
    /// AMCL: nav2's defaults but α 0.005 (as for the real logs; the odometry's
    /// figures are known).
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
            amcl: AmclSettings {
                alpha: [0.005; 4],
                ..AmclSettings::default()
            },
            initial_sigma: [0.05, 0.05, 2f64.to_radians()],
            map_resolution_m: 0.05,
        }
    }
}

/// The room's cross-section as an occupancy grid: cells the walls, box and
/// mesh outlines and cylinder circles pass through are occupied, the rest
/// free.
pub fn lidar_map(section: &Section, resolution_m: f64) -> GridMap {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut grow = |p: [f64; 2], r: f64| {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k] - r);
            hi[k] = hi[k].max(p[k] + r);
        }
    };
    for s in &section.segments {
        grow(s[0], 0.0);
        grow(s[1], 0.0);
    }
    for (c, r) in &section.circles {
        grow(*c, *r);
    }
    let margin = 4.0 * resolution_m;
    let grid = LogOddsGrid::covering(
        lo.map(|v| v - margin),
        hi.map(|v| v + margin),
        resolution_m,
        LogOddsSettings::default(),
    );
    let mut map = GridMap::new(
        resolution_m,
        grid.origin_m,
        grid.width,
        grid.height,
        Occupancy::Free,
    );
    let mut mark =
        |a: [f64; 2], b: [f64; 2]| grid.walk(a, b, |k| map.cells[k] = Occupancy::Occupied);
    for s in &section.segments {
        mark(s[0], s[1]);
    }
    for (c, r) in &section.circles {
        let n = ((std::f64::consts::TAU * r / (0.5 * resolution_m)).ceil() as usize).max(8);
        let at = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        };
        for k in 0..n {
            mark(at(k), at(k + 1));
        }
    }
    map
}

/// The localization stack of one robot.
pub struct Onboard {
    lidar: Lidar,
    dr: DeadReckoning,
    amcl: Amcl,
    /// (AMCL pose, EKF pose) at the last AMCL update.
    anchor: (Pose2, Pose2),
    /// EKF pose at the last scan handed to AMCL.
    last_scan_odom: Pose2,
    updates: usize,
}

impl Onboard {
    /// The stack in `scene` (the true world its sensors see) with `map`
    /// (its belief of the room), starting on its dock at `start` (truly
    /// there, and believing so within `initial_sigma`), a first scan fused
    /// there; every draw from `seed`.
    pub fn new(
        scene: &Scene,
        map: &GridMap,
        start: Pose2,
        s: &OnboardSettings,
        seed: u64,
    ) -> Onboard {
        let mut lidar = Lidar::new(scene, s.lidar, seed ^ 0x11da);
        let mut amcl = Amcl::at_pose(
            s.amcl,
            map,
            s.lidar.mount_forward_m,
            start,
            s.initial_sigma,
            seed ^ 0xa3c1,
        );
        let scan = lidar.scan(start);
        amcl.update(
            start,
            scan.angle_min_rad,
            scan.angle_step_rad,
            &scan.ranges_m,
        );
        let anchor = (amcl.estimate().0, start);
        Onboard {
            lidar,
            dr: DeadReckoning::new(&s.dead_reckoning, start, seed),
            amcl,
            anchor,
            last_scan_odom: start,
            updates: 1,
        }
    }

    /// The robot truly moved from `from` to `to` in `dt_s`: the sensors
    /// sense it, the filters run (a scan is cast and fused once the
    /// odometry has moved AMCL's update thresholds); returns the estimate.
    pub fn step(&mut self, from: Pose2, to: Pose2, dt_s: f64) -> Pose2 {
        self.dr.leg(from, to, dt_s);
        let odom = self.dr.ekf.pose();
        let s = self.amcl.settings;
        let d = self.last_scan_odom.between(&odom);
        if d.x_m.hypot(d.y_m) >= s.update_min_d || d.yaw_rad.abs() >= s.update_min_a {
            let scan = self.lidar.scan(to);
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
        self.estimate()
    }

    /// The pose estimate: AMCL's last pose carried on by the odometry since.
    pub fn estimate(&self) -> Pose2 {
        let (pose, at) = self.anchor;
        pose.compose(&at.between(&self.dr.ekf.pose()))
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
