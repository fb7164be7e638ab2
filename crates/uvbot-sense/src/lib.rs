//! The robot's sensors, simulated from the true state (issue 12, first
//! slice: the LiDAR, wheel odometry and the gyro). Every random process takes a seed: the same seed and
//! poses give the same scans, byte for byte.
//!
//! Owns: the room's cross-section at the scanner's height ([`Section`]),
//! exact ray casts against it, the Hokuyo UTM-30LX-EW's beams and noise
//! ([`LidarSpec`], [`Lidar`]); encoder odometry with the nav2 diff noise
//! ([`Odometry`]) and a yaw-rate gyro ([`Gyro`]). Does not own: the map,
//! localization.
//!
//! Units: m, rad, s.
#![warn(missing_docs)]

pub mod lidar;
pub mod odometry;
pub mod section;

pub use lidar::{Lidar, LidarSpec, Scan};
pub use odometry::{Gyro, GyroSpec, Odometry, OdometrySpec};
pub use section::Section;
