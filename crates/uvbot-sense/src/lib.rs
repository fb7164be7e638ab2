//! The robot's sensors, simulated from the true state (issue 12, first
//! slice: the LiDAR, wheel odometry and the gyro). Every random process takes a seed: the same seed and
//! poses give the same scans, byte for byte.
//!
//! Owns: the room's cross-section at the scanner's height ([`Section`]),
//! exact ray casts against it, the Hokuyo UTM-30LX-EW's beams and noise
//! ([`LidarSpec`], [`Lidar`]); encoder odometry with the nav2 diff noise
//! ([`Odometry`]) and a yaw-rate gyro ([`Gyro`]); people seen by the
//! scanner as their legs ([`legs`]). Does not own: the map, localization,
//! detection.
//!
//! Units: m, rad, s.
#![warn(missing_docs)]

pub mod camera;
pub mod lidar;
pub mod odometry;
pub mod section;

pub use lidar::{legs, Lidar, LidarSpec, Scan};
pub use odometry::{Gyro, GyroSpec, Odometry, OdometrySpec};
pub use section::Section;

use rand::Rng;

/// Two independent standard normal draws: both of a Box–Muller pair, from
/// two uniform draws of `rng` (the seeded noise of every sensor here).
pub fn normal_pair<R: Rng>(rng: &mut R) -> (f64, f64) {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

/// One standard normal draw (the first of [`normal_pair`]'s: every call
/// takes two uniform draws, so streams stay aligned).
pub fn normal<R: Rng>(rng: &mut R) -> f64 {
    normal_pair(rng).0
}
