//! Wheel odometry of a differential drive and a yaw-rate gyro, simulated
//! from the true motion.
//!
//! **Odometry.** The true motion between two poses is turned into the two
//! wheels' true rotations (true radius and wheel base), counted in whole
//! encoder ticks, and turned back into motion with the robot's *believed*
//! radius and base (off by `radius_error` and `base_error`, relative):
//! systematic error. On each increment, decomposed into rot1 – trans –
//! rot2 as nav2_amcl's `DifferentialMotionModel` does, noise is drawn with
//! variances α1·|rot| + α2·|trans| for each rotation and
//! α3·|trans| + α4·(|rot1| + |rot2|) for the translation. nav2 squares the
//! increments (its α are for the filter's 0.25 m updates); a simulator
//! sampled every few centimetres must not, or the noise would depend on
//! how often it is sampled: linear in the increment, it is a random walk
//! per metre and per radian.
//!
//! **Gyro.** Yaw rate at `rate_hz` with white noise of density
//! `noise_density` (per-sample σ = density · √rate) and a bias that walks
//! by `bias_walk` (σ of its change = bias_walk · √dt).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use uvbot_core::{wrap_angle as wrap, Pose2};

use crate::normal as gaussian;

/// The differential drive's figures and odometry errors; defaults documented.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OdometrySpec {
    /// True wheel radius, m. Default 0.085.
    pub wheel_radius_m: f64,
    /// True distance between the wheels, m. Default 0.50.
    pub wheel_base_m: f64,
    /// Encoder ticks per wheel turn. Default 4096.
    pub ticks_per_rev: f64,
    /// Believed radius / true − 1. Default 0.002 (0.2 %, tyre wear).
    pub radius_error: f64,
    /// Believed base / true − 1. Default 0.005 (the contact patch).
    pub base_error: f64,
    /// α1 (rad²/rad), α2 (rad²/m), α3 (m²/m), α4 (m²/rad) of the noise, in
    /// nav2's roles. Default [1e-4, 1e-4, 1e-4, 1e-6]: per metre driven
    /// σ 1 cm along and 0.57° of heading.
    pub alpha: [f64; 4],
}

impl Default for OdometrySpec {
    fn default() -> Self {
        OdometrySpec {
            wheel_radius_m: 0.085,
            wheel_base_m: 0.50,
            ticks_per_rev: 4096.0,
            radius_error: 0.002,
            base_error: 0.005,
            alpha: [1e-4, 1e-4, 1e-4, 1e-6],
        }
    }
}

/// Odometry integrating the encoder counts into a pose estimate.
pub struct Odometry {
    /// Its figures.
    pub spec: OdometrySpec,
    /// The odometry pose (starts at the true start).
    pub pose: Pose2,
    wheel_rad: [f64; 2],
    ticks: [f64; 2],
    rng: ChaCha8Rng,
}

impl Odometry {
    /// Odometry from `start`, its noise drawn from `seed`.
    pub fn new(spec: OdometrySpec, start: Pose2, seed: u64) -> Odometry {
        Odometry {
            spec,
            pose: start,
            wheel_rad: [0.0; 2],
            ticks: [0.0; 2],
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The robot moved (truly) from `from` to `to`: count the ticks, update
    /// and return the odometry pose. The motion is taken as one arc.
    pub fn step(&mut self, from: Pose2, to: Pose2) -> Pose2 {
        let s = self.spec;
        let (dx, dy) = (to.x_m - from.x_m, to.y_m - from.y_m);
        let dth = wrap(to.yaw_rad - from.yaw_rad);
        // signed arc length along the mean heading
        let mid = from.yaw_rad + 0.5 * dth;
        let ds = dx * mid.cos() + dy * mid.sin();
        // the wheels' true rotations, then whole ticks
        let half_b = 0.5 * s.wheel_base_m;
        let arcs = [ds - dth * half_b, ds + dth * half_b];
        let mut d = [0.0; 2];
        let believed_r = s.wheel_radius_m * (1.0 + s.radius_error);
        for k in 0..2 {
            self.wheel_rad[k] += arcs[k] / s.wheel_radius_m;
            let ticks = (self.wheel_rad[k] / std::f64::consts::TAU * s.ticks_per_rev).floor();
            let counted = ticks - self.ticks[k];
            self.ticks[k] = ticks;
            d[k] = counted / s.ticks_per_rev * std::f64::consts::TAU * believed_r;
        }
        let trans = 0.5 * (d[0] + d[1]);
        let rot = (d[1] - d[0]) / (s.wheel_base_m * (1.0 + s.base_error));
        // the diff motion noise on rot1, trans, rot2
        let [a1, a2, a3, a4] = s.alpha;
        let (r1, r2) = (0.5 * rot, 0.5 * rot);
        let g = [
            gaussian(&mut self.rng),
            gaussian(&mut self.rng),
            gaussian(&mut self.rng),
        ];
        let (t, q1, q2) = (trans.abs(), r1.abs(), r2.abs());
        let r1n = r1 + g[0] * (a1 * q1 + a2 * t).sqrt();
        let tn = trans + g[1] * (a3 * t + a4 * (q1 + q2)).sqrt();
        let r2n = r2 + g[2] * (a1 * q2 + a2 * t).sqrt();
        let th = self.pose.yaw_rad + r1n;
        self.pose = Pose2::new(
            self.pose.x_m + tn * th.cos(),
            self.pose.y_m + tn * th.sin(),
            wrap(th + r2n),
        );
        self.pose
    }
}

/// The gyro's figures; defaults of a MEMS gyro of the class on mobile bases
/// (e.g. the BMI088's 0.014 °/s/√Hz, bias walk a few °/h).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GyroSpec {
    /// Samples per second. Default 100.
    pub rate_hz: f64,
    /// White-noise density, rad/s/√Hz. Default 2.4e-4.
    pub noise_density: f64,
    /// Bias random walk, rad/s/√s. Default 1e-5.
    pub bias_walk: f64,
    /// Bias at the start, rad/s. Default 0.
    pub initial_bias: f64,
}

impl Default for GyroSpec {
    fn default() -> Self {
        GyroSpec {
            rate_hz: 100.0,
            noise_density: 2.4e-4,
            bias_walk: 1e-5,
            initial_bias: 0.0,
        }
    }
}

/// A yaw-rate gyro.
pub struct Gyro {
    /// Its figures.
    pub spec: GyroSpec,
    /// The bias now, rad/s.
    pub bias: f64,
    rng: ChaCha8Rng,
}

impl Gyro {
    /// A gyro, its noise drawn from `seed`.
    pub fn new(spec: GyroSpec, seed: u64) -> Gyro {
        Gyro {
            spec,
            bias: spec.initial_bias,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One sample for the true yaw rate `omega` (rad/s); the bias walks one
    /// sample period.
    pub fn sample(&mut self, omega: f64) -> f64 {
        let s = self.spec;
        let dt = 1.0 / s.rate_hz;
        self.bias += s.bias_walk * dt.sqrt() * gaussian(&mut self.rng);
        omega + self.bias + s.noise_density * s.rate_hz.sqrt() * gaussian(&mut self.rng)
    }
}
