//! Driving the base between stops: [`astar`] on the occupancy grid, the
//! order of the stops ([`tour`]), and a Dynamic Window Approach controller
//! ([`dwa`]) simulated at a fixed rate on the true chassis footprint; the
//! [`monitor`] that halts a step the scanners see would hit something.
//!
//! Units: metres, seconds, radians; poses are `(x, y, yaw)` in the map frame.
#![warn(missing_docs)]

pub mod astar;
pub mod dwa;
pub mod monitor;
pub mod tour;

pub use uvbot_core::wrap_angle;
