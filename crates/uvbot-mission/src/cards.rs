//! What the cards and the surface say: the notes of the cards below their
//! threshold, with why, and the coverage of cards and surface points.

use super::*;

/// The notes of the cards below threshold. `plan` is `None` for a robot
/// that runs no plan; `missed` is how many of its stops were not reached.
pub(super) fn card_notes(
    scene: &Scene,
    cards: &[f64],
    plan: Option<&uvbot_plan::Plan>,
    missed: usize,
) -> Vec<CardNote> {
    let mut out = Vec::new();
    for (k, (card, &d)) in scene.cards.iter().zip(cards).enumerate() {
        let obj = &scene.objects[card.object];
        let thr = scene.card_threshold_j_per_m2(k);
        if d >= thr {
            continue;
        }
        let why = match plan {
            None => CardWhy::FixedTime,
            Some(plan) if missed > 0 && plan.card_dose_j_per_m2[k] >= thr => {
                CardWhy::StopsMissed { missed }
            }
            Some(plan) => {
                let nearest = plan
                    .points
                    .points
                    .iter()
                    .enumerate()
                    // on the card's object, on the card's side of it
                    .filter(|(_, p)| {
                        p.object as usize == card.object && p.normal.dot(&card.normal) > 0.7
                    })
                    .map(|(k, p)| (k, (p.position_m - card.position_m).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                match nearest {
                    Some((k, _)) if plan.solution.short_rows.binary_search(&k).is_ok() => {
                        CardWhy::LeftShort
                    }
                    Some((k, _)) if plan.solution.unreachable_rows.binary_search(&k).is_ok() => {
                        let unswept: Vec<String> = plan
                            .arm
                            .unswept
                            .iter()
                            .filter(|u| u.object == card.object)
                            .map(|u| format!("{} {}", u.segments, u.reason.describe()))
                            .collect();
                        CardWhy::NotReached {
                            unswept: if unswept.is_empty() {
                                "not swept by the arm".into()
                            } else {
                                unswept.join(", ")
                            },
                        }
                    }
                    Some((k, dist)) => {
                        let target = plan.target_j_per_m2[k];
                        if d >= target * (1.0 - 1e-6) {
                            CardWhy::PlannedBelowThreshold {
                                target_mj_per_cm2: uvbot_core::dose_mj_per_cm2(target),
                            }
                        } else {
                            CardWhy::BetweenSamples {
                                nearest_point_m: dist,
                            }
                        }
                    }
                    None => CardWhy::NotReached {
                        unswept: "no sampled surface".into(),
                    },
                }
            }
        };
        out.push(CardNote {
            card: card.id.clone(),
            object: obj.id.clone(),
            dose_mj_per_cm2: uvbot_core::dose_mj_per_cm2(d),
            threshold_mj_per_cm2: uvbot_core::dose_mj_per_cm2(thr),
            why,
        });
    }
    out
}

impl std::fmt::Display for CardWhy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CardWhy::FixedTime => write!(f, "fixed path and time, shadowed or too far"),
            CardWhy::StopsMissed { missed } => write!(
                f,
                "planned above it, but {missed} stops the robot could not drive to were not dosed"
            ),
            CardWhy::LeftShort => write!(
                f,
                "the surface under it is left short: meeting it costs more than the surface price"
            ),
            CardWhy::NotReached { unswept } => {
                write!(f, "the surface under it cannot reach its target even with every column at its dwell cap (the object's sweep leaves out: {unswept})")
            }
            CardWhy::PlannedBelowThreshold { target_mj_per_cm2 } => write!(
                f,
                "dosed to its {target_mj_per_cm2:.0} mJ/cm² planning target, below the card threshold"
            ),
            CardWhy::BetweenSamples { nearest_point_m } => write!(
                f,
                "between sampled points (nearest {:.1} cm away)",
                100.0 * nearest_point_m
            ),
        }
    }
}

pub(super) fn coverage(
    scene: &Scene,
    points: &uvbot_surface::SurfacePoints,
    point_dose: &[f64],
    cards: &[f64],
) -> Coverage {
    let c = uvbot_sim::card_coverage(scene, cards);
    let area = uvbot_sim::area_shares(scene, &points.points, point_dose);
    Coverage {
        hotspot_cards_ok: c.hotspot_cards_ok,
        hotspot_cards: c.hotspot_cards,
        cards_ok: c.cards_ok,
        cards: c.cards,
        hotspot_area_share: area.hotspot,
        area_share: area.all,
    }
}

/// Each target object's share of surface at its target, by area.
pub(super) fn object_verdicts(
    scene: &Scene,
    points: &uvbot_surface::SurfacePoints,
    point_dose: &[f64],
) -> Vec<ObjectVerdict> {
    let mut area = vec![(0.0, 0.0, 0usize, 0usize); scene.objects.len()];
    for (p, &d) in points.points.iter().zip(point_dose) {
        if p.target_j_per_m2 <= 0.0 {
            continue;
        }
        let a = &mut area[p.object as usize];
        a.0 += p.area_m2;
        a.2 += 1;
        if d >= p.target_j_per_m2 * (1.0 - 1e-6) {
            a.1 += p.area_m2;
        } else {
            a.3 += 1;
        }
    }
    scene
        .objects
        .iter()
        .zip(area)
        .filter(|(_, a)| a.2 > 0)
        .map(|(o, (total, met, points, short))| ObjectVerdict {
            object: o.id.clone(),
            hotspot: o.hotspot,
            points,
            points_short: short,
            share_at_target: met / total,
        })
        .collect()
}
