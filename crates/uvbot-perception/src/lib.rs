//! What the robot sees (issue 13). The only crate that links `tract-onnx`, so that its long
//! build stays out of every other crate's.
//!
//! - [`detector`]: the two shipped COCO detectors (YOLOv8, YOLOX) in ONNX, each family's exact
//!   preprocessing ([`preprocess`]) and decoding with class-wise suppression ([`decode`]);
//! - [`classes`]: class names, and the risk table that makes a detector class a hotspot;
//! - [`tum`]: TUM RGB-D folders (camera, associations, poses, depth images);
//! - [`cloud`]: back-projection, voxel downsampling, outlier removal, normals, areas, PLY;
//! - [`instances`]: detections placed in 3-D by depth and merged across frames;
//! - [`perceive`]: the pipeline (detections, instances, the OctoMap-compatible octree of
//!   `uvbot-map`, a cloud per hotspot instance, the floor map and its hotspot layer), and
//!   [`output`], what it writes.
//!
//! Perception in the loop in simulation (the simulated D435 and detector, the survey and its
//! check against the truth) is `uvbot-sim`'s: nothing here reads the truth.

pub mod classes;
pub mod cloud;
pub mod decode;
pub mod detector;
pub mod instances;
pub mod output;
pub mod perceive;
pub mod preprocess;
pub mod tum;

pub use classes::{Risk, RiskTable, COCO80};
pub use detector::{DetectSettings, Detection, Detector, Family};

use std::path::PathBuf;

/// What can go wrong reading perception's inputs.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    /// A file could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A text file had a bad line.
    #[error("{path}:{line}: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What was expected.
        reason: String,
    },
    /// A model file is not a detector this crate can run.
    #[error("{path}: {reason}")]
    Model {
        /// The model file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// An image could not be decoded.
    #[error("{path}: {reason}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// Reads an 8-bit colour image (PNG, JPEG) as RGB.
pub fn read_rgb(path: &std::path::Path) -> Result<image::RgbImage, PerceptionError> {
    let img = image::open(path).map_err(|e| PerceptionError::Image {
        path: path.to_path_buf(),
        reason: format!("not a readable PNG or JPEG image: {e}"),
    })?;
    Ok(img.to_rgb8())
}
