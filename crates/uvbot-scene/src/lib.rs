//! Scenes for uvbot: the TOML format ([`format`]), its validation into a
//! [`Scene`] with SI units and world-space triangles, mesh loading (OBJ, STL,
//! PLY), the built-in rooms, and line-of-sight queries against a parry3d BVH.
//!
//! Owns: what the room contains and where. Does not own: surface sampling,
//! dose, paths.
//!
//! # Example
//! ```
//! let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
//! assert_eq!(scene.cards.len(), 14);
//! assert_eq!(scene.cards.iter().filter(|c| scene.objects[c.object].hotspot).count(), 8);
//! ```
#![warn(missing_docs)]

mod capsule;
pub mod checks;
pub mod clip;
pub mod cloud;
pub mod format;
pub mod locate;
pub mod mesh;
mod moved;
mod names;
mod parse;
pub mod people;
pub mod ply_out;
pub mod raycast;
pub mod room_mesh;
mod scene;
mod settings;
mod sight;
pub mod suite;
pub mod synth;
pub mod winding;

pub use parse::{load_scene, parse_scene, parse_scene_bytes};
pub use people::Person;
pub use scene::{
    box_triangles, cylinder_triangles, point_in_polygon, triangle_area, Card, Lamp, MeshGeometry,
    Object, Robot, Scene, Shape, Standards, CYLINDER_SIDES,
};
pub use settings::MAX_DOSE_MJ_PER_CM2;

/// Names of the built-in scenes.
pub const BUILTIN_NAMES: &[&str] = &["patient-ward", "clinic-room"];

/// TOML source of a built-in scene (also written under `scenes/` in the repository).
pub fn builtin_source(name: &str) -> Option<&'static str> {
    match name {
        "patient-ward" => Some(include_str!("../../../scenes/patient-ward.toml")),
        "clinic-room" => Some(include_str!("../../../scenes/clinic-room.toml")),
        _ => None,
    }
}

/// A built-in scene by name, parsed and validated; `None` for unknown names.
pub fn builtin(name: &str) -> Option<Result<Scene, SceneError>> {
    builtin_source(name).map(|src| {
        parse_scene(
            src,
            &format!("<built-in {name}>"),
            std::path::Path::new("."),
        )
    })
}

/// Loads a scene given as a built-in name or a path to a TOML file.
pub fn resolve(name_or_path: &str) -> Result<Scene, SceneError> {
    match builtin(name_or_path) {
        Some(r) => r,
        None => {
            let path = std::path::Path::new(name_or_path);
            if !path.exists() {
                return Err(SceneError::Io {
                    file: name_or_path.to_string(),
                    message: format!(
                        "no such file, and not a built-in scene (those are: {})",
                        BUILTIN_NAMES.join(", ")
                    ),
                });
            }
            load_scene(path)
        }
    }
}

/// Errors in reading a scene: each names the file and, where known, the line and field.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file cannot be read.
    #[error("{file}: {message}")]
    Io {
        /// The file.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// TOML syntax, a wrong type, an unknown or missing field.
    #[error("{file}{}: {message}", at(*line, *column))]
    Parse {
        /// The file.
        file: String,
        /// 1-based line.
        line: Option<usize>,
        /// 1-based column.
        column: Option<usize>,
        /// The parser's message (names the field).
        message: String,
    },
    /// A value parsed but is out of range or inconsistent.
    #[error("{file}{}: field `{field}` must be {expected}, got {value}", at(*line, None))]
    Invalid {
        /// The file.
        file: String,
        /// 1-based line of the field (or its nearest parent).
        line: Option<usize>,
        /// Path of the field, e.g. `objects[2].geometry.size_m[1]`.
        field: String,
        /// What was expected.
        expected: String,
        /// What was given.
        value: String,
    },
    /// A mesh file is missing or malformed.
    #[error("{file}{}: field `{field}`: mesh file {mesh_file}: {reason}", at(*line, None))]
    Mesh {
        /// The scene file.
        file: String,
        /// 1-based line of the field.
        line: Option<usize>,
        /// Path of the field.
        field: String,
        /// The mesh file.
        mesh_file: String,
        /// What is wrong with it.
        reason: String,
    },
}

fn at(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

/// An I/O error as a sentence, without the OS error code repeated.
pub fn io_message(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        _ => e.to_string(),
    }
}
