//! Dead reckoning fed by the true motion: wheel odometry and the gyro,
//! simulated, fused in the EKF.
//!
//! A motion is cut into steps of at most 2 cm and 1° (position and heading
//! interpolated linearly), each fed to [`Odometry::step`] (4 096-tick
//! encoders, wheel radius +0.2 % and base +0.5 % believed, the diff noise
//! linear in the increment; figures in [`OdometrySpec`], scaled by
//! [`DeadReckoningSettings::odometry_noise`]) and the gyro sampled at its
//! own rate over the step. The EKF fuses each step's mean twist and gyro
//! rate, then moves on them.

use nalgebra::{Matrix5, Vector5};
use uvbot_core::{wrap_angle as wrap, Pose2};
use uvbot_sense::{Gyro, GyroSpec, Odometry, OdometrySpec};

use crate::ekf::{Ekf, EkfSettings};

/// The sensors' figures and the EKF's process noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadReckoningSettings {
    /// The odometry's figures.
    pub odometry: OdometrySpec,
    /// Factor on the odometry's noise α (as its square) and its systematic errors.
    pub odometry_noise: f64,
    /// The gyro's figures.
    pub gyro: GyroSpec,
    /// The EKF's process noise.
    pub ekf: EkfSettings,
}

impl Default for DeadReckoningSettings {
    fn default() -> Self {
        DeadReckoningSettings {
            odometry: OdometrySpec::default(),
            odometry_noise: 1.0,
            gyro: GyroSpec::default(),
            // the legs start and stop at once: let the velocities jump
            ekf: EkfSettings {
                q_v: 5.0,
                q_omega: 5.0,
                ..EkfSettings::default()
            },
        }
    }
}

/// The odometry, gyro and EKF chain fed by the true motion.
pub struct DeadReckoning {
    odom: Odometry,
    gyro: Gyro,
    /// The filter; its pose is the robot's odometry-frame pose.
    pub ekf: Ekf,
    odom_var: [f64; 4],
}

impl DeadReckoning {
    /// The chain at `start`, its noise drawn from `seed`.
    pub fn new(s: &DeadReckoningSettings, start: Pose2, seed: u64) -> DeadReckoning {
        let k = s.odometry_noise;
        let spec = OdometrySpec {
            radius_error: s.odometry.radius_error * k,
            base_error: s.odometry.base_error * k,
            alpha: s.odometry.alpha.map(|a| a * k * k),
            ..s.odometry
        };
        let state = Vector5::new(start.x_m, start.y_m, start.yaw_rad, 0.0, 0.0);
        let cov = Matrix5::from_diagonal(&Vector5::new(1e-6, 1e-6, 1e-6, 1e-2, 1e-2));
        DeadReckoning {
            odom: Odometry::new(spec, start, seed ^ 0x0d0d),
            gyro: Gyro::new(s.gyro, seed ^ 0x6e0),
            ekf: Ekf::new(s.ekf, state, cov),
            odom_var: spec.alpha,
        }
    }

    /// The robot truly moved from `a` to `b` in `dt_s`, the way a
    /// differential drive can: turn towards `b` (or away from it, to back
    /// up, whichever turn is smaller), drive straight, turn to `b`'s heading.
    pub fn advance(&mut self, a: Pose2, b: Pose2, dt_s: f64) {
        let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
        let trans = dx.hypot(dy);
        let (mut r1, mut dir) = (0.0, 1.0);
        if trans > 1e-3 {
            r1 = wrap(dy.atan2(dx) - a.yaw_rad);
            if r1.abs() > std::f64::consts::FRAC_PI_2 {
                r1 = wrap(r1 + std::f64::consts::PI);
                dir = -1.0;
            }
        }
        let r2 = wrap(b.yaw_rad - a.yaw_rad - r1);
        // time shared by the legs at 0.5 m/s and 0.8 rad/s
        let cost = trans / 0.5 + (r1.abs() + r2.abs()) / 0.8;
        let per = if cost > 0.0 { dt_s / cost } else { 0.0 };
        let mid = Pose2::new(a.x_m, a.y_m, wrap(a.yaw_rad + r1));
        let end = Pose2::new(b.x_m, b.y_m, wrap(mid.yaw_rad + r2));
        self.leg(a, mid, r1.abs() / 0.8 * per);
        self.leg(mid, end_of_drive(mid, trans * dir), trans / 0.5 * per);
        self.leg(end_of_drive(mid, trans * dir), end, r2.abs() / 0.8 * per);
    }

    /// One straight or turning leg, cut into steps of 2 cm or 1°.
    pub fn leg(&mut self, a: Pose2, b: Pose2, dt_s: f64) {
        let dth = wrap(b.yaw_rad - a.yaw_rad);
        let d = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
        if d < 1e-9 && dth.abs() < 1e-9 {
            return;
        }
        let n = ((d / 0.02).max(dth.abs() / 1f64.to_radians()).ceil() as usize).max(1);
        let dt = (dt_s / n as f64).max(1e-3);
        let at = |k: usize| {
            let f = k as f64 / n as f64;
            Pose2::new(
                a.x_m + f * (b.x_m - a.x_m),
                a.y_m + f * (b.y_m - a.y_m),
                wrap(a.yaw_rad + f * dth),
            )
        };
        let samples = ((dt * self.gyro.spec.rate_hz).round() as usize).max(1);
        for k in 0..n {
            let (p, q) = (at(k), at(k + 1));
            let before = self.odom.pose;
            let after = self.odom.step(p, q);
            let inc = before.between(&after);
            let omega = wrap(q.yaw_rad - p.yaw_rad) / dt;
            let rate = (0..samples).map(|_| self.gyro.sample(omega)).sum::<f64>() / samples as f64;
            let [a1, a2, a3, a4] = self.odom_var;
            let (t, r) = (inc.x_m.hypot(inc.y_m), inc.yaw_rad.abs());
            let var_v = ((a3 * t + a4 * r) / (dt * dt)).max(1e-8);
            let var_w = ((a1 * r + a2 * t) / (dt * dt)).max(1e-8);
            let g = self.gyro.spec;
            let var_g = g.noise_density * g.noise_density * g.rate_hz / samples as f64;
            // the twist is the mean over the step: fuse it, then move on it
            self.ekf
                .update_twist(inc.x_m / dt, inc.yaw_rad / dt, [var_v, var_w]);
            self.ekf.update_gyro(rate, var_g);
            self.ekf.predict(dt);
        }
    }
}

/// The pose `s` metres ahead of `p` along its heading.
fn end_of_drive(p: Pose2, s: f64) -> Pose2 {
    Pose2::new(
        p.x_m + s * p.yaw_rad.cos(),
        p.y_m + s * p.yaw_rad.sin(),
        p.yaw_rad,
    )
}
