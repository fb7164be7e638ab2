//! Dead reckoning: the wheels' and the gyro's readings ([`MotionReading`],
//! one per step of at most 2 cm and 1°) fused in the EKF. Each step's
//! mean twist is fused with the variance the odometry's α give it (linear
//! in the increment; figures in [`OdometrySpec`], scaled by
//! [`DeadReckoningSettings::odometry_noise`]) and the gyro's mean rate
//! with its white noise over the samples averaged; then the filter moves
//! on them.

use nalgebra::{Matrix5, Vector5};
use uvbot_core::Pose2;
use uvbot_sense::{GyroSpec, MotionReading, OdometrySpec};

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

impl DeadReckoningSettings {
    /// The odometry's figures with `odometry_noise` applied: its
    /// systematic errors scaled by it, its α by its square.
    pub fn odometry_spec(&self) -> OdometrySpec {
        let k = self.odometry_noise;
        OdometrySpec {
            radius_error: self.odometry.radius_error * k,
            base_error: self.odometry.base_error * k,
            alpha: self.odometry.alpha.map(|a| a * k * k),
            ..self.odometry
        }
    }
}

/// The EKF fed by the wheels and the gyro.
pub struct DeadReckoning {
    /// The filter; its pose is the robot's odometry-frame pose.
    pub ekf: Ekf,
    odom_var: [f64; 4],
    gyro: GyroSpec,
}

impl DeadReckoning {
    /// The chain believing itself at `start`.
    pub fn new(s: &DeadReckoningSettings, start: Pose2) -> DeadReckoning {
        let state = Vector5::new(start.x_m, start.y_m, start.yaw_rad, 0.0, 0.0);
        let cov = Matrix5::from_diagonal(&Vector5::new(1e-6, 1e-6, 1e-6, 1e-2, 1e-2));
        DeadReckoning {
            ekf: Ekf::new(s.ekf, state, cov),
            odom_var: s.odometry_spec().alpha,
            gyro: s.gyro,
        }
    }

    /// Fuses the readings of a motion, step by step.
    pub fn fuse_all(&mut self, readings: &[MotionReading]) {
        for r in readings {
            self.fuse(r);
        }
    }

    /// Fuses one step's readings: the twist is the mean over the step, so
    /// it is fused first and the filter then moves on it.
    pub fn fuse(&mut self, r: &MotionReading) {
        let (inc, dt) = (r.increment, r.dt_s);
        let [a1, a2, a3, a4] = self.odom_var;
        let (t, rot) = (inc.x_m.hypot(inc.y_m), inc.yaw_rad.abs());
        let var_v = ((a3 * t + a4 * rot) / (dt * dt)).max(1e-8);
        let var_w = ((a1 * rot + a2 * t) / (dt * dt)).max(1e-8);
        let g = self.gyro;
        let var_g = g.noise_density * g.noise_density * g.rate_hz / r.gyro_samples as f64;
        self.ekf
            .update_twist(inc.x_m / dt, inc.yaw_rad / dt, [var_v, var_w]);
        self.ekf.update_gyro(r.gyro_rate_rad_s, var_g);
        self.ekf.predict(dt);
    }
}
