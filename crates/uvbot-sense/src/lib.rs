//! The robot's sensors as its stack knows them: their figures and mounting
//! and the readings they give — the LiDAR's [`Scan`], the wheels' and the
//! gyro's [`MotionReading`]. Both sides meet here: `uvbot-sim` makes the
//! readings from the true world; the stack (`uvbot-localize`) reads them
//! and never sees where they came from.
//!
//! Owns: the Hokuyo UTM-30LX-EW's beams and mounting ([`LidarSpec`]),
//! the differential drive's encoders ([`OdometrySpec`]), the gyro
//! ([`GyroSpec`]), the seeded normal draws every sensor model and filter
//! uses. Does not own: simulation, the map, localization, detection.
//!
//! Units: m, rad, s.
#![warn(missing_docs)]

pub mod lidar;
pub mod odometry;

pub use lidar::{LidarSpec, Scan};
pub use odometry::{GyroSpec, MotionReading, OdometrySpec};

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
