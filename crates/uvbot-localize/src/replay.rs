//! AMCL replayed on a real log: the log's corrected poses are the truth;
//! the robot's odometry is made from them (the logs carry none of their
//! own); the EKF fuses it with a simulated gyro; AMCL takes the EKF's pose
//! as its odometry and the log's real scans as its sensor.
//!
//! **Odometry model.** Between two scans the corrected motion is cut into
//! steps of at most 2 cm and 1° (position and heading interpolated
//! linearly), each fed to [`Odometry::step`] (4 096-tick encoders, wheel
//! radius +0.2 % and base +0.5 % believed, the diff noise linear in the
//! increment; figures in [`OdometrySpec`], scaled by
//! [`ReplaySettings::odometry_noise`]) and the gyro sampled at its own
//! rate over the step. The EKF predicts over each step and fuses the
//! odometry's twist and the gyro's mean rate.
//!
//! **Estimate per scan.** AMCL updates when the EKF pose has moved
//! 0.25 m or turned 0.2 rad since its last update (nav2's thresholds);
//! between updates the estimate is the last update's pose carried on by
//! the EKF's motion since, as nav2 publishes it through the odom frame.

use std::time::Instant;

use nalgebra::{Matrix5, Vector5};
use uvbot_core::wrap_angle as wrap;
use uvbot_map::GridMap;
use uvbot_sense::{Gyro, GyroSpec, Odometry, OdometrySpec};

use crate::amcl::{Amcl, AmclSettings, AmclStatus};
use crate::carmen::CarmenLog;
use crate::ekf::{Ekf, EkfSettings};

/// How a log is replayed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplaySettings {
    /// AMCL's parameters: nav2's defaults but for the motion model's
    /// `alpha1`…`alpha4`, 0.005 each. They state the odometry's error, and
    /// nav2's 0.2 describe a worn base between updates 0.25 m apart; here
    /// the scans are up to 1.5 m and 0.9 rad apart (0.2 would mean a 26°
    /// heading σ per metre, and the filter diverges on both logs), and the
    /// odometry has known figures (≈ 1 cm and 0.6° per metre): 0.005 gives
    /// σ 7 cm and 4° per metre. Kept when `odometry_noise` grows: on both
    /// logs a wider motion model loses more (×3 noise: ATE 0.10 / 0.28 m
    /// at 0.005, lost at 0.045).
    pub amcl: AmclSettings,
    /// The odometry's figures.
    pub odometry: OdometrySpec,
    /// Factor on the odometry's noise α and its systematic errors. Default 1.
    pub odometry_noise: f64,
    /// The gyro's figures.
    pub gyro: GyroSpec,
    /// The EKF's process noise. Default: [`EkfSettings`]'s, with `q_v` and
    /// `q_omega` 5 (the reconstructed legs change speed at once; a smaller
    /// figure makes the filter lag behind them and lose centimetres per leg).
    pub ekf: EkfSettings,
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
            amcl: AmclSettings {
                alpha: [0.005; 4],
                ..AmclSettings::default()
            },
            odometry: OdometrySpec::default(),
            odometry_noise: 1.0,
            gyro: GyroSpec::default(),
            // the legs start and stop at once: let the velocities jump
            ekf: EkfSettings {
                q_v: 5.0,
                q_omega: 5.0,
                ..EkfSettings::default()
            },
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
    pub reference: [f64; 3],
    /// AMCL's estimate.
    pub estimate: [f64; 3],
    /// The EKF's (odometry-frame) pose.
    pub odometry: [f64; 3],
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
        (row.estimate[0] - row.reference[0]).hypot(row.estimate[1] - row.reference[1])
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

/// `a ∘ b`: pose `b` given in the frame of `a`.
pub fn compose(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let (s, c) = a[2].sin_cos();
    [
        a[0] + c * b[0] - s * b[1],
        a[1] + s * b[0] + c * b[1],
        wrap(a[2] + b[2]),
    ]
}

/// `a⁻¹ ∘ b`: pose `b` seen from `a`.
pub fn between(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let (s, c) = a[2].sin_cos();
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    [c * dx + s * dy, -s * dx + c * dy, wrap(b[2] - a[2])]
}

/// The odometry, gyro and EKF chain fed by the true motion.
struct DeadReckoning {
    odom: Odometry,
    gyro: Gyro,
    ekf: Ekf,
    odom_var: [f64; 4],
}

impl DeadReckoning {
    fn new(s: &ReplaySettings, start: [f64; 3]) -> DeadReckoning {
        let k = s.odometry_noise;
        let spec = OdometrySpec {
            radius_error: s.odometry.radius_error * k,
            base_error: s.odometry.base_error * k,
            alpha: s.odometry.alpha.map(|a| a * k * k),
            ..s.odometry
        };
        let state = Vector5::new(start[0], start[1], start[2], 0.0, 0.0);
        let cov = Matrix5::from_diagonal(&Vector5::new(1e-6, 1e-6, 1e-6, 1e-2, 1e-2));
        DeadReckoning {
            odom: Odometry::new(spec, start, s.seed ^ 0x0d0d),
            gyro: Gyro::new(s.gyro, s.seed ^ 0x6e0),
            ekf: Ekf::new(s.ekf, state, cov),
            odom_var: spec.alpha,
        }
    }

    /// The robot truly moved from `a` to `b` in `dt_s`, the way a
    /// differential drive can: turn towards `b` (or away from it, to back
    /// up, whichever turn is smaller), drive straight, turn to `b`'s heading.
    fn advance(&mut self, a: [f64; 3], b: [f64; 3], dt_s: f64) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let trans = dx.hypot(dy);
        let (mut r1, mut dir) = (0.0, 1.0);
        if trans > 1e-3 {
            r1 = wrap(dy.atan2(dx) - a[2]);
            if r1.abs() > std::f64::consts::FRAC_PI_2 {
                r1 = wrap(r1 + std::f64::consts::PI);
                dir = -1.0;
            }
        }
        let r2 = wrap(b[2] - a[2] - r1);
        // time shared by the legs at 0.5 m/s and 0.8 rad/s
        let cost = trans / 0.5 + (r1.abs() + r2.abs()) / 0.8;
        let per = if cost > 0.0 { dt_s / cost } else { 0.0 };
        let mid = [a[0], a[1], wrap(a[2] + r1)];
        let end = [b[0], b[1], wrap(mid[2] + r2)];
        self.leg(a, mid, r1.abs() / 0.8 * per);
        self.leg(mid, end_of_drive(mid, trans * dir), trans / 0.5 * per);
        self.leg(end_of_drive(mid, trans * dir), end, r2.abs() / 0.8 * per);
    }

    /// One straight or turning leg, cut into steps of 2 cm or 1°.
    fn leg(&mut self, a: [f64; 3], b: [f64; 3], dt_s: f64) {
        let dth = wrap(b[2] - a[2]);
        let d = (b[0] - a[0]).hypot(b[1] - a[1]);
        if d < 1e-9 && dth.abs() < 1e-9 {
            return;
        }
        let n = ((d / 0.02).max(dth.abs() / 1f64.to_radians()).ceil() as usize).max(1);
        let dt = (dt_s / n as f64).max(1e-3);
        let at = |k: usize| {
            let f = k as f64 / n as f64;
            [
                a[0] + f * (b[0] - a[0]),
                a[1] + f * (b[1] - a[1]),
                wrap(a[2] + f * dth),
            ]
        };
        let samples = ((dt * self.gyro.spec.rate_hz).round() as usize).max(1);
        for k in 0..n {
            let (p, q) = (at(k), at(k + 1));
            let before = self.odom.pose;
            let after = self.odom.step(p, q);
            let inc = between(before, after);
            let omega = wrap(q[2] - p[2]) / dt;
            let rate = (0..samples).map(|_| self.gyro.sample(omega)).sum::<f64>() / samples as f64;
            let [a1, a2, a3, a4] = self.odom_var;
            let (t, r) = (inc[0].hypot(inc[1]), inc[2].abs());
            let var_v = ((a3 * t + a4 * r) / (dt * dt)).max(1e-8);
            let var_w = ((a1 * r + a2 * t) / (dt * dt)).max(1e-8);
            let g = self.gyro.spec;
            let var_g = g.noise_density * g.noise_density * g.rate_hz / samples as f64;
            // the twist is the mean over the step: fuse it, then move on it
            self.ekf
                .update_twist(inc[0] / dt, inc[2] / dt, [var_v, var_w]);
            self.ekf.update_gyro(rate, var_g);
            self.ekf.predict(dt);
        }
    }
}

/// The pose `s` metres ahead of `p` along its heading.
fn end_of_drive(p: [f64; 3], s: f64) -> [f64; 3] {
    [p[0] + s * p[2].cos(), p[1] + s * p[2].sin(), p[2]]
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
    let mut dr = DeadReckoning::new(s, first);
    let (mut rows, mut update_ms) = (Vec::new(), Vec::new());
    let mut anchor: Option<([f64; 3], [f64; 3])> = None; // (AMCL pose, EKF pose) at the last update
    let mut prev: Option<([f64; 3], f64)> = None;
    for scan in &log.scans {
        let truth = log.chassis_pose(scan);
        if let Some((p, t)) = prev {
            dr.advance(p, truth, scan.t_s - t);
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
            Some((pose, at)) => compose(pose, between(at, odom)),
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
