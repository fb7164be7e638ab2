//! AMCL replayed on a real log: the log's corrected poses are the truth;
//! the robot's odometry is made from them (the logs carry none of their
//! own); the EKF fuses it with a simulated gyro; AMCL takes the EKF's pose
//! as its odometry and the log's real scans as its sensor.
//!
//! **Odometry model.** Between two scans the corrected motion is driven
//! the way a differential drive can (turn, straight, turn) by
//! [`MotionSensors::advance`]: simulated encoders and gyro, fused in the
//! stack's EKF ([`DeadReckoning`]).
//!
//! **Estimate per scan.** AMCL updates when the EKF pose has moved
//! 0.25 m or turned 0.2 rad since its last update (nav2's thresholds);
//! between updates the estimate is the last update's pose carried on by
//! the EKF's motion since, as nav2 publishes it through the odom frame.

use std::time::Instant;

use uvbot_core::Pose2;
use uvbot_map::GridMap;

use uvbot_localize::{Amcl, AmclSettings, AmclStatus, CarmenLog};
use uvbot_localize::{DeadReckoning, DeadReckoningSettings};

use crate::MotionSensors;

/// How a log is replayed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplaySettings {
    /// AMCL's parameters: [`AmclSettings::tuned`].
    pub amcl: AmclSettings,
    /// Odometry, gyro and EKF ([`DeadReckoningSettings`]' defaults: the
    /// EKF's `q_v` and `q_omega` 5, as the reconstructed legs change speed at
    /// once and a smaller figure makes the filter lag behind them).
    pub dead_reckoning: DeadReckoningSettings,
    /// Start from a uniform spread over the free space, not the log's first pose.
    pub global: bool,
    /// Tracking's initial spread `[σ_x, σ_y, σ_θ]` around the first pose:
    /// nav2's `initial_cov` defaults, 0.5 m, 0.5 m, 15°.
    pub initial_sigma: [f64; 3],
    /// Below this position error the filter counts as converged, m. Default 0.3.
    pub converged_m: f64,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for ReplaySettings {
    fn default() -> Self {
        ReplaySettings {
            amcl: AmclSettings::tuned(),
            dead_reckoning: DeadReckoningSettings::default(),
            global: false,
            initial_sigma: [0.5, 0.5, 15f64.to_radians()],
            converged_m: 0.3,
            seed: 1,
        }
    }
}

/// One scan's poses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayRow {
    /// Seconds from the first scan.
    pub t_s: f64,
    /// The log's corrected chassis pose.
    pub reference: Pose2,
    /// AMCL's estimate.
    pub estimate: Pose2,
    /// The EKF's (odometry-frame) pose.
    pub odometry: Pose2,
    /// The filter's status after this scan.
    pub status: AmclStatus,
}

/// A replay's trajectory and figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// One row per scan.
    pub rows: Vec<ReplayRow>,
    /// Wall time of each AMCL update that ran, ms.
    pub update_ms: Vec<f64>,
    /// The first row from which the position error stays below
    /// `converged_m`; `None` when it never does.
    pub converged_row: Option<usize>,
}

impl Replay {
    /// Position error of a row, m.
    pub fn error_m(row: &ReplayRow) -> f64 {
        row.estimate.distance(&row.reference)
    }

    /// Absolute trajectory error (RMSE, max) over the rows from `from`, m.
    pub fn ate_m(&self, from: usize) -> (f64, f64) {
        let e: Vec<f64> = self.rows[from.min(self.rows.len())..]
            .iter()
            .map(Replay::error_m)
            .collect();
        let n = e.len().max(1) as f64;
        let rmse = (e.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        (rmse, e.iter().fold(0.0, |a: f64, &b| a.max(b)))
    }

    /// Median of the update times, ms (0 when none ran).
    pub fn update_ms_median(&self) -> f64 {
        let mut v = self.update_ms.clone();
        v.sort_by(f64::total_cmp);
        match v.len() {
            0 => 0.0,
            n if n % 2 == 1 => v[n / 2],
            n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        }
    }
}

/// Replays AMCL over a log against a map.
pub fn replay(log: &CarmenLog, map: &GridMap, s: &ReplaySettings) -> Replay {
    let amcl_settings = s.amcl;
    let first = log.chassis_pose(&log.scans[0]);
    let mut amcl = if s.global {
        Amcl::global(amcl_settings, map, log.laser_forward_m, s.seed)
    } else {
        Amcl::at_pose(
            amcl_settings,
            map,
            log.laser_forward_m,
            first,
            s.initial_sigma,
            s.seed,
        )
    };
    let dr_settings = &s.dead_reckoning;
    let mut dr = DeadReckoning::new(dr_settings, first);
    let mut sensors =
        MotionSensors::new(dr_settings.odometry_spec(), dr_settings.gyro, first, s.seed);
    let (mut rows, mut update_ms) = (Vec::new(), Vec::new());
    let mut anchor: Option<(Pose2, Pose2)> = None; // (AMCL pose, EKF pose) at the last update
    let mut prev: Option<(Pose2, f64)> = None;
    for scan in &log.scans {
        let truth = log.chassis_pose(scan);
        if let Some((p, t)) = prev {
            dr.fuse_all(&sensors.advance(p, truth, scan.t_s - t));
        }
        prev = Some((truth, scan.t_s));
        let odom = dr.ekf.pose();
        let (a0, da) = scan.angles();
        let clock = Instant::now();
        if amcl.update(odom, a0, da, &scan.ranges) {
            update_ms.push(clock.elapsed().as_secs_f64() * 1e3);
            anchor = Some((amcl.estimate().0, odom));
        }
        let estimate = match anchor {
            Some((pose, at)) => pose.compose(&at.between(&odom)),
            None => odom,
        };
        rows.push(ReplayRow {
            t_s: scan.t_s,
            reference: truth,
            estimate,
            odometry: odom,
            status: amcl.estimate().2,
        });
    }
    let bad = rows
        .iter()
        .rposition(|r| Replay::error_m(r) >= s.converged_m);
    let converged_row = match bad {
        None => Some(0),
        Some(k) if k + 1 < rows.len() => Some(k + 1),
        Some(_) => None,
    };
    Replay {
        rows,
        update_ms,
        converged_row,
    }
}
