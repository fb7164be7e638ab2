//! The simulated world, and everything that reads it: the truth lives
//! here and nowhere in the robot's stack. The stack (localization,
//! perception, planning, navigation, the arm) is handed what the
//! simulated sensors make — scans, motion readings, depth frames,
//! detections — and never the world they were made from.
//!
//! Owns: the true robot ([`TrueRobot`]: its pose, its contacts with the
//! true room, how far the stack's estimate is from it); the room's cross-section at the scanner's height ([`Section`])
//! and the LiDAR cast against it ([`Lidar`], people as their [`legs`]);
//! the LiDAR map mapping with known poses gives ([`lidar_map`]); the
//! encoders and the gyro on the true motion ([`MotionSensors`]); the D435
//! depth camera ([`camera`]) and the simulated detector, the perception
//! survey and its check against the truth ([`survey`]); AMCL replayed on
//! a real laser log with odometry made from its corrected poses
//! ([`replay`]); people in the room, as the LiDAR sees them and as the UV
//! reaches them ([`people`]); and the one scorer of cards and surface area
//! every mode is judged by ([`score`]). Every random process takes a seed.
//!
//! Units: m, rad, s.
#![warn(missing_docs)]

pub mod body;
pub mod camera;
pub mod lidar;
pub mod mapping;
pub mod motion;
pub mod odometry;
pub mod people;
pub mod replay;
pub mod robot;
pub mod score;
pub mod section;
pub mod survey;

pub use body::{Body, Touch};
pub use lidar::{legs, Lidar};
pub use mapping::lidar_map;
pub use motion::MotionSensors;
pub use odometry::{Gyro, Odometry};
pub use people::{present_at, ParkedScanner, Present};
pub use replay::{replay, Replay, ReplayRow, ReplaySettings};
pub use robot::{SensorSpecs, TrackingErrors, TrueRobot};
pub use score::{area_shares, card_coverage, cards_below, AreaShares, CardCoverage};
pub use section::Section;
