//! Localization (issue 12). This slice: the EKF of [`ekf`], fusing the
//! odometry's twist and the gyro's yaw rate into a pose with covariance, in
//! the style of ROS's robot_localization (a 2-D constant-velocity model).
//! [`amcl`]: nav2_amcl's particle filter on the grid map (diff motion
//! model, likelihood field on the exact distance field, KLD-sampling,
//! low-variance resampling, α_slow/α_fast recovery).
//!
//! Units: m, rad, s.
#![warn(missing_docs)]

pub mod amcl;
pub mod ekf;

pub use amcl::{Amcl, AmclSettings, AmclStatus};
pub use ekf::{Ekf, EkfSettings};
