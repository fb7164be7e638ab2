//! What the head-pose oracle (`uvbot_mission::oracle`) says of a suite
//! room, beside `suite.csv`'s rows: the hotspot surface, the cards
//! Armbot-H leaves short at the true poses and how many of those no head
//! pose sees (explained), the share of the hotspot surface some head pose
//! sees, and the share its plan leaves short of 25 mJ/cm² though a head
//! pose sees it (what a better plan could still dose; the rest of what is
//! short no head pose sees, and the back lamps do not bring to 25).
//! `DIR/<room>/access.csv`, one row.

use std::path::Path;

use anyhow::{Context, Result};
use uvbot_mission::oracle::HeadPoseOracle;
use uvbot_mission::{Mission, Room};
use uvbot_scene::Scene;

/// The columns of `access.csv`, in order.
pub const HEADER: &str =
    "room,kind,hot_surface_m2,short_cards,explained_cards,hot_area_seen,hot_area_short_seen";

/// Every how many hotspot points the seen share is judged on (a point
/// the oracle finds no head pose for takes it a full search).
pub const SEEN_STRIDE: usize = 4;

/// One room's access figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Access {
    /// Room name.
    pub room: String,
    /// Its kind.
    pub kind: String,
    /// Hotspot surface sampled, m².
    pub hot_surface_m2: f64,
    /// Cards Armbot-H leaves below their threshold at the true poses.
    pub short_cards: usize,
    /// Of those, the ones no head pose sees.
    pub explained_cards: usize,
    /// Hotspot area some head pose sees, %.
    pub hot_area_seen: f64,
    /// Hotspot area Armbot-H's plan leaves below 25 mJ/cm² (as delivered)
    /// that some head pose sees, %.
    pub hot_area_short_seen: f64,
}

/// The oracle's figures on Armbot-H's mission `h` in `scene`.
pub fn measure(scene: &Scene, room: &Room, h: &Mission, name: &str, kind: &str) -> Result<Access> {
    let oracle = HeadPoseOracle::new(scene, room, uvbot_arm::CHASSIS_MARGIN_M)?;
    let dose = h
        .truth
        .as_ref()
        .map_or(&h.card_dose_j_per_m2, |t| &t.card_dose_j_per_m2);
    let short: Vec<usize> = (0..scene.cards.len())
        .filter(|&k| dose[k] < scene.card_threshold_j_per_m2(k))
        .collect();
    let explained = short
        .iter()
        .filter(|&&k| {
            let c = &scene.cards[k];
            oracle.sees(&c.reading_point_m, &c.normal).is_none()
        })
        .count();
    let (points, planned): (&[_], &[f64]) = h
        .dose_cloud
        .as_ref()
        .map_or((&[], &[]), |c| (&c.points.points, &c.dose_j_per_m2));
    let judged = oracle.seen_hotspots(points, SEEN_STRIDE);
    let share = |keep: &dyn Fn(usize, bool) -> bool| {
        let all: f64 = judged.iter().map(|&(k, _)| points[k].area_m2).sum();
        let some: f64 = judged
            .iter()
            .filter(|&&(k, seen)| keep(k, seen))
            .map(|&(k, _)| points[k].area_m2)
            .sum();
        if all > 0.0 {
            100.0 * some / all
        } else {
            0.0
        }
    };
    let threshold = scene.standards.hcr_threshold_j_per_m2;
    Ok(Access {
        room: name.to_string(),
        kind: kind.to_string(),
        hot_surface_m2: points.iter().filter(|p| p.hotspot).map(|p| p.area_m2).sum(),
        short_cards: short.len(),
        explained_cards: explained,
        hot_area_seen: share(&|_, seen| seen),
        hot_area_short_seen: share(&|k, seen| seen && planned[k] < threshold),
    })
}

impl Access {
    fn csv(&self) -> String {
        format!(
            "{},{},{:.4},{},{},{:.2},{:.2}",
            self.room,
            self.kind,
            self.hot_surface_m2,
            self.short_cards,
            self.explained_cards,
            self.hot_area_seen,
            self.hot_area_short_seen
        )
    }

    fn parse(line: &str, file: &Path, n: usize) -> Result<Access> {
        let v = super::table::fields(line, HEADER, file, n)?;
        let cols: Vec<&str> = HEADER.split(',').collect();
        let bad = |k: usize| {
            format!(
                "{}:{n}: field `{}`: bad value `{}`",
                file.display(),
                cols[k],
                v[k]
            )
        };
        Ok(Access {
            room: v[0].to_string(),
            kind: v[1].to_string(),
            hot_surface_m2: v[2].parse().with_context(|| bad(2))?,
            short_cards: v[3].parse().with_context(|| bad(3))?,
            explained_cards: v[4].parse().with_context(|| bad(4))?,
            hot_area_seen: v[5].parse().with_context(|| bad(5))?,
            hot_area_short_seen: v[6].parse().with_context(|| bad(6))?,
        })
    }
}

/// Writes a room's figures into its folder.
pub fn write_room(a: &Access, dir: &Path) -> Result<()> {
    let path = dir.join("access.csv");
    uvbot_core::write_atomic(&path, format!("{HEADER}\n{}\n", a.csv()).as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// Every room folder's figures under `dir` (folders without any, e.g. of
/// a room with no mission, left out), rooms in name order.
pub fn gather(dir: &Path) -> Result<Vec<Access>> {
    super::table::room_lines(dir, "access.csv", HEADER)?
        .iter()
        .map(|(file, n, line)| Access::parse(line, file, *n))
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_row_reads_back_as_written() {
        let a = Access {
            room: "room-002-icu-bay".into(),
            kind: "icu-bay".into(),
            hot_surface_m2: 8.5,
            short_cards: 3,
            explained_cards: 1,
            hot_area_seen: 77.25,
            hot_area_short_seen: 2.5,
        };
        assert_eq!(Access::parse(&a.csv(), Path::new("a.csv"), 2).unwrap(), a);
        let e = Access::parse("a,b", Path::new("a.csv"), 4).unwrap_err();
        assert!(e.to_string().contains("a.csv:4"), "{e}");
        let e = Access::parse(&a.csv().replace(",3,", ",x,"), Path::new("a.csv"), 2).unwrap_err();
        assert!(format!("{e:#}").contains("`short_cards`"), "{e:#}");
    }
}
