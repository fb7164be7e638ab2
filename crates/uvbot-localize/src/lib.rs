//! Localization (issue 12). This slice: the EKF of [`ekf`], fusing the
//! odometry's twist and the gyro's yaw rate into a pose with covariance, in
//! the style of ROS's robot_localization (a 2-D constant-velocity model).
//! AMCL on the ROS map comes next and takes the EKF's odometry as its
//! motion input.
//!
//! Units: m, rad, s.
#![warn(missing_docs)]

pub mod ekf;

pub use ekf::{Ekf, EkfSettings};
