//! The wheels and the gyro on the true motion: a motion is cut into steps
//! of at most 2 cm and 1° (position and heading interpolated linearly),
//! each counted by the encoders ([`Odometry::step`]) and the gyro sampled
//! at its own rate over the step; each step gives one [`MotionReading`],
//! what the stack's dead reckoning fuses.

use uvbot_core::{wrap_angle as wrap, Pose2};
use uvbot_sense::{GyroSpec, MotionReading, OdometrySpec};

use crate::odometry::{Gyro, Odometry};

/// The robot's encoders and gyro, riding on its true motion.
pub struct MotionSensors {
    odom: Odometry,
    gyro: Gyro,
}

impl MotionSensors {
    /// The sensors of a robot truly at `start`, their noise drawn from
    /// `seed` (each its own stream).
    pub fn new(odometry: OdometrySpec, gyro: GyroSpec, start: Pose2, seed: u64) -> MotionSensors {
        MotionSensors {
            odom: Odometry::new(odometry, start, seed ^ 0x0d0d),
            gyro: Gyro::new(gyro, seed ^ 0x6e0),
        }
    }

    /// The robot truly moved from `a` to `b` in `dt_s`, the way a
    /// differential drive can: turn towards `b` (or away from it, to back
    /// up, whichever turn is smaller), drive straight, turn to `b`'s heading.
    pub fn advance(&mut self, a: Pose2, b: Pose2, dt_s: f64) -> Vec<MotionReading> {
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
        let mut out = self.leg(a, mid, r1.abs() / 0.8 * per);
        out.extend(self.leg(mid, end_of_drive(mid, trans * dir), trans / 0.5 * per));
        out.extend(self.leg(end_of_drive(mid, trans * dir), end, r2.abs() / 0.8 * per));
        out
    }

    /// One straight or turning leg, cut into steps of 2 cm or 1°.
    pub fn leg(&mut self, a: Pose2, b: Pose2, dt_s: f64) -> Vec<MotionReading> {
        let dth = wrap(b.yaw_rad - a.yaw_rad);
        let d = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
        if d < 1e-9 && dth.abs() < 1e-9 {
            return Vec::new();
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
        (0..n)
            .map(|k| {
                let (p, q) = (at(k), at(k + 1));
                let before = self.odom.pose;
                let after = self.odom.step(p, q);
                let omega = wrap(q.yaw_rad - p.yaw_rad) / dt;
                let rate =
                    (0..samples).map(|_| self.gyro.sample(omega)).sum::<f64>() / samples as f64;
                MotionReading {
                    increment: before.between(&after),
                    dt_s: dt,
                    gyro_rate_rad_s: rate,
                    gyro_samples: samples,
                }
            })
            .collect()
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
