//! Localization (issue 12). This slice: the EKF of [`ekf`], fusing the
//! odometry's twist and the gyro's yaw rate into a pose with covariance, in
//! the style of ROS's robot_localization (a 2-D constant-velocity model).
//! [`amcl`]: nav2_amcl's particle filter on the grid map (diff motion
//! model, likelihood field on the exact distance field, KLD-sampling,
//! low-variance resampling, α_slow/α_fast recovery). [`carmen`] reads real
//! laser logs and [`mapping`] maps them with their known poses;
//! [`refine`] fits one scan to the map where a few centimetres matter;
//! [`onboard`] is a robot's whole stack on readings (the replay of a log
//! and the simulated readings are `uvbot-sim`'s).
//!
//! Units: m, rad, s.
#![warn(missing_docs)]

pub mod amcl;
pub mod carmen;
pub mod deadreckoning;
pub mod ekf;
pub mod mapping;
pub mod onboard;
pub mod people;
pub mod refine;

pub use amcl::{Amcl, AmclSettings, AmclStatus};
pub use carmen::{read_log, CarmenLog, LogError, LogScan};
pub use deadreckoning::{DeadReckoning, DeadReckoningSettings};
pub use ekf::{Ekf, EkfSettings};
pub use mapping::{build_map, check_map, MappingSettings};
pub use onboard::{Onboard, OnboardSettings};
pub use people::{DetectorSettings, PersonDetector};
pub use refine::{Fit, ScanMatcher};
