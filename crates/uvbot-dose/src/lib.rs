//! The dose model of uvbot.
//!
//! Owns: the UV-C tube as a line source ([`Tube`], exact closed form and the
//! paper's Eq. 3), lamp types and the three-tube head ([`LampSpec`],
//! [`head_tubes`]), moving and standing lamp sets ([`Emitter`]), and the
//! sparse dose matrix with shadows ([`DoseMatrix`]).
//!
//! Does not own: the scene (shadows are asked through
//! [`uvbot_core::LineOfSight`]), the path, or the dwell-time LP.
//!
//! Units: metres, watts, W/m² (irradiance), seconds; dose = irradiance × time in J/m².
//!
//! # Example
//! ```
//! use uvbot_dose::{LampSpec, Tube};
//! use uvbot_core::{Point3, Vector3};
//! let tube = LampSpec::PHILIPS_4W.tube(Point3::origin(), Vector3::x_axis());
//! // 30 cm below the tube's centre, facing it
//! let e = tube.irradiance_exact(&Point3::new(0.0, 0.0, -0.3), &Vector3::z_axis());
//! assert!(e > 0.7 && e < 0.8); // W/m²
//! ```
#![warn(missing_docs)]

mod emitter;
mod matrix;
mod tube;

pub use emitter::{head_tubes, Emitter, LampSpec, PlacedEmitter};
pub use matrix::{AssemblyStats, DoseMatrix, DoseMatrixSettings};
pub use tube::Tube;

/// Errors of the dose model: malformed settings or inputs.
#[derive(Debug, thiserror::Error)]
pub enum DoseError {
    /// A setting is out of its range.
    #[error("dose setting `{field}` must be {expected}, got {value}")]
    Setting {
        /// Name of the setting.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
        /// What was given.
        value: f64,
    },
    /// Point and normal counts differ.
    #[error("{points} points but {normals} normals")]
    Mismatch {
        /// Number of points.
        points: usize,
        /// Number of normals.
        normals: usize,
    },
    /// More emitters than the matrix can index.
    #[error("{0} emitters exceed the dose matrix's column index")]
    TooManyEmitters(usize),
    /// A surface point lies on a tube.
    #[error("a surface point lies on a tube of emitter {emitter}: irradiance is undefined")]
    PointOnTube {
        /// The emitter.
        emitter: usize,
    },
}
