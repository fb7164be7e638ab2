//! The room suite: hospital rooms nobody arranged for the planner,
//! generated from a seed. Six kinds ([`Kind`]), each laid out by the rules
//! of how such rooms are furnished (`../shared/ROOMS.md`), with dosimeter
//! cards on the faces a hand touches.
//!
//! A suite of `n` rooms from seed `s` is rooms `0..n`; room `i` is of kind
//! `kinds[i % kinds.len()]` and drawn from its own seed ([`room_seed`]),
//! so any room of a suite is made alone, the same on every machine: what
//! lets `uvbot suite --shard K/N` split a suite across machines.
//!
//! # Example
//! ```
//! use uvbot_scene::suite::{room, Kind};
//! let layout = room(1, 0, &Kind::ALL);
//! assert_eq!(layout.name, "room-000-single-ward");
//! let scene = layout.scene(40.0).unwrap();
//! assert!(scene.cards.len() >= 8);
//! ```

mod furniture;
mod kinds;
mod layout;

pub use layout::{CardSpec, Geometry, Item, Layout, Rect, Wall};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::{Scene, SceneError};

/// A kind of hospital room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// One bed, its head on the back wall.
    SingleWard,
    /// Two beds side by side at the minimum clearances; some L-shaped.
    TwoBedWard,
    /// An ICU bay: the bed in the middle, a ventilator, a wall monitor, a pump.
    IcuBay,
    /// An isolation room: an anteroom cut from a corner, the bed against a wall.
    IsolationRoom,
    /// A clinic / exam room: exam table, desk, stool, device cart.
    ExamRoom,
    /// A single ward with an en-suite bathroom in a corner (an L-shaped floor).
    EnsuiteWard,
}

impl Kind {
    /// Every kind, in the suite's order.
    pub const ALL: [Kind; 6] = [
        Kind::SingleWard,
        Kind::TwoBedWard,
        Kind::IcuBay,
        Kind::IsolationRoom,
        Kind::ExamRoom,
        Kind::EnsuiteWard,
    ];

    /// Its name on the command line and in `suite.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::SingleWard => "single-ward",
            Kind::TwoBedWard => "two-bed-ward",
            Kind::IcuBay => "icu-bay",
            Kind::IsolationRoom => "isolation-room",
            Kind::ExamRoom => "exam-room",
            Kind::EnsuiteWard => "ensuite-ward",
        }
    }

    /// The kind of a name, `None` for one that is none.
    pub fn parse(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Lays out a room of this kind from `seed`.
    pub fn generate(self, seed: u64, name: String) -> Layout {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        match self {
            Kind::SingleWard => kinds::single_ward(&mut rng, name),
            Kind::TwoBedWard => kinds::two_bed_ward(&mut rng, name),
            Kind::IcuBay => kinds::icu_bay(&mut rng, name),
            Kind::IsolationRoom => kinds::isolation_room(&mut rng, name),
            Kind::ExamRoom => kinds::exam_room(&mut rng, name),
            Kind::EnsuiteWard => kinds::ensuite_ward(&mut rng, name),
        }
    }
}

/// The seed of room `index` of the suite drawn from `seed` (SplitMix64 of
/// both: neighbouring rooms share nothing).
pub fn room_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(index as u64)
        .wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The kind of room `index` of a suite over `kinds` (every kind in turn).
pub fn room_kind(index: usize, kinds: &[Kind]) -> Kind {
    kinds[index % kinds.len().max(1)]
}

/// Room `index` of the suite drawn from `seed` over `kinds`, named
/// `room-<index>-<kind>`.
pub fn room(seed: u64, index: usize, kinds: &[Kind]) -> Layout {
    let kind = room_kind(index, if kinds.is_empty() { &Kind::ALL } else { kinds });
    kind.generate(
        room_seed(seed, index),
        format!("room-{index:03}-{}", kind.name()),
    )
}

impl Layout {
    /// The room as a validated scene, sampled at `points_per_m2`.
    pub fn scene(&self, points_per_m2: f64) -> Result<Scene, SceneError> {
        crate::parse_scene(
            &self.toml(points_per_m2),
            &format!("{}.toml", self.name),
            std::path::Path::new("."),
        )
    }
}

#[cfg(test)]
mod tests;
