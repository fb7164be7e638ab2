//! wip
pub mod format;
pub mod locate;
pub mod mesh;
