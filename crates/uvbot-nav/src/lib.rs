//! Driving the base between stops: [`astar`] on the occupancy grid, the
//! order of the stops ([`tour`]), and a Dynamic Window Approach controller
//! ([`dwa`]) simulated at a fixed rate on the true chassis footprint.
//!
//! Units: metres, seconds, radians; poses are `(x, y, yaw)` in the map frame.
#![warn(missing_docs)]

pub mod astar;
pub mod dwa;
pub mod tour;

use serde::Serialize;

/// A base pose on the floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose2 {
    /// m.
    pub x_m: f64,
    /// m.
    pub y_m: f64,
    /// rad.
    pub yaw_rad: f64,
}

impl Pose2 {
    /// A pose.
    pub fn new(x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Pose2 { x_m, y_m, yaw_rad }
    }

    /// Distance between positions, m.
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.x_m - other.x_m).hypot(self.y_m - other.y_m)
    }
}

pub use uvbot_core::wrap_angle;
