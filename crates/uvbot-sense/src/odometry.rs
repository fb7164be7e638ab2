//! Wheel odometry of a differential drive and a yaw-rate gyro: their
//! figures ([`OdometrySpec`], [`GyroSpec`]) and what they give each step
//! ([`MotionReading`]). The simulators that make the readings from the
//! true motion are `uvbot_sim::Odometry` and `uvbot_sim::Gyro`; their
//! models:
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

use serde::Serialize;

use uvbot_core::Pose2;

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

/// What the wheels and the gyro report over one step of motion (at most
/// 2 cm or 1°): the odometry's increment in the frame of its pose before
/// the step, and the gyro's samples over the step, averaged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionReading {
    /// The odometry's pose change over the step, in its own frame.
    pub increment: Pose2,
    /// The step's duration, s.
    pub dt_s: f64,
    /// Mean of the gyro's samples over the step, rad/s.
    pub gyro_rate_rad_s: f64,
    /// How many samples were averaged.
    pub gyro_samples: usize,
}
