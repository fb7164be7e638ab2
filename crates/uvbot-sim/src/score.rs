//! One scorer for every mode: a mission's cards and surface judged
//! against the scene's thresholds by the same definitions wherever it is
//! judged — as planned, at the true poses, with the interlock's cuts, and
//! planned on what perception made.
//!
//! **Cards**: HCR counts hotspot cards at or above the HCR threshold, OCR
//! all cards at or above the OCR threshold (the paper's 25 and 5 mJ/cm²
//! unless the scene sets its own). **Area**: of the surface with a target
//! (points with none, such as faces against a wall, are not judged), the
//! hotspot area at or above the HCR threshold, the whole area at or above
//! the OCR threshold, and the non-hotspot area at or above it.

use serde::Serialize;
use uvbot_scene::Scene;
use uvbot_surface::SurfacePoint;

/// Cards at or above their thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CardCoverage {
    /// Hotspot cards ≥ the HCR threshold (25 mJ/cm²).
    pub hotspot_cards_ok: usize,
    /// Hotspot cards.
    pub hotspot_cards: usize,
    /// Cards ≥ the OCR threshold (5 mJ/cm²).
    pub cards_ok: usize,
    /// Cards.
    pub cards: usize,
}

impl CardCoverage {
    /// HCR, %.
    pub fn hcr_percent(&self) -> f64 {
        100.0 * self.hotspot_cards_ok as f64 / self.hotspot_cards.max(1) as f64
    }
    /// OCR, %.
    pub fn ocr_percent(&self) -> f64 {
        100.0 * self.cards_ok as f64 / self.cards.max(1) as f64
    }
}

/// Whether each of the scene's cards is on a hotspot object.
fn card_is_hot(scene: &Scene) -> Vec<bool> {
    scene
        .cards
        .iter()
        .map(|c| scene.objects[c.object].hotspot)
        .collect()
}

/// The cards' coverage for their doses `dose` (J/m², one per card of the scene).
pub fn card_coverage(scene: &Scene, dose: &[f64]) -> CardCoverage {
    let (hot, other) = (
        scene.standards.hcr_threshold_j_per_m2,
        scene.standards.ocr_threshold_j_per_m2,
    );
    let is_hot = card_is_hot(scene);
    CardCoverage {
        hotspot_cards_ok: dose
            .iter()
            .zip(&is_hot)
            .filter(|(d, h)| **h && **d >= hot)
            .count(),
        hotspot_cards: is_hot.iter().filter(|h| **h).count(),
        cards_ok: dose.iter().filter(|d| **d >= other).count(),
        cards: dose.len(),
    }
}

/// The cards below their threshold (the HCR one on hotspots, the OCR one
/// elsewhere), as `card id on object id`.
pub fn cards_below(scene: &Scene, dose: &[f64]) -> Vec<String> {
    scene
        .cards
        .iter()
        .zip(dose)
        .enumerate()
        .filter(|(k, (_, d))| **d < scene.card_threshold_j_per_m2(*k))
        .map(|(_, (c, _))| format!("{} on {}", c.id, scene.objects[c.object].id))
        .collect()
}

/// Shares of the judged surface area at the thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AreaShares {
    /// Hotspot area at or above the HCR threshold.
    pub hotspot: f64,
    /// All area at or above the OCR threshold.
    pub all: f64,
    /// Non-hotspot area at or above the OCR threshold.
    pub other: f64,
}

/// The area shares of `points` at their doses `dose` (J/m², one per
/// point); a share of no area is 1.
pub fn area_shares<'a>(
    scene: &Scene,
    points: impl IntoIterator<Item = &'a SurfacePoint>,
    dose: &[f64],
) -> AreaShares {
    let (hcr, ocr) = (
        scene.standards.hcr_threshold_j_per_m2,
        scene.standards.ocr_threshold_j_per_m2,
    );
    // [hotspot, all, other]: (area, area at its threshold)
    let mut sum = [(0.0, 0.0); 3];
    for (p, &d) in points.into_iter().zip(dose) {
        if p.target_j_per_m2 <= 0.0 {
            continue;
        }
        let mut add = |k: usize, ok: bool| {
            sum[k].0 += p.area_m2;
            if ok {
                sum[k].1 += p.area_m2;
            }
        };
        add(1, d >= ocr);
        if p.hotspot {
            add(0, d >= hcr);
        } else {
            add(2, d >= ocr);
        }
    }
    let share = |(of, ok): (f64, f64)| if of > 0.0 { ok / of } else { 1.0 };
    AreaShares {
        hotspot: share(sum[0]),
        all: share(sum[1]),
        other: share(sum[2]),
    }
}
