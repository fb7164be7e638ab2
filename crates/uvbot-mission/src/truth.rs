//! Belief and truth on a mission. The DWA, the parking and the arm act on
//! the robot's estimate; the simulator moves the true robot; every dose is
//! evaluated where the lamps truly were.
//!
//! (The closed loop that produces the true poses is in [`super::belief`].)
//!
//! **Dose at the true pose.** The arm runs its planned joint motion
//! relative to the base, so a stop's lamps truly are where the plan put
//! them moved by `T(true) · T(planned)⁻¹`.
//!
//! **Counter-measure: a dose margin chosen from belief.** At every stop the
//! robot knows AMCL's covariance (not its true error). Before the truth is
//! looked at, 16 sets of pose errors are drawn from those covariances, the
//! cards' doses computed for each, and every dwell is stretched by the
//! margin `m` that brings the worst card of any draw to its threshold
//! (cards the plan itself leaves short are not counted: no margin mends
//! them). Doses are linear in the dwell times; the margin costs `m` × the
//! UV time.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uvbot_core::Isometry3;

use super::belief::LocalizationStats;
use super::*;

/// Draws of pose errors for the margin.
pub const MARGIN_DRAWS: usize = 16;
/// The largest margin applied (dwell × 2).
pub const MAX_MARGIN: f64 = 1.0;

/// What localization did to a mission.
#[derive(Debug, Clone, Serialize)]
pub struct TruthOutcome {
    /// Along the mission.
    pub localization: LocalizationStats,
    /// Position error at each stop reached (true against planned), m.
    pub stop_error_m: Vec<f64>,
    /// Cards at the true poses, the plan's dwell times.
    pub coverage: CardCoverage,
    /// Card doses at the true poses, J/m².
    pub card_dose_j_per_m2: Vec<f64>,
    /// The dose margin chosen from belief (dwell × (1 + margin)).
    pub margin: f64,
    /// Whether the margin was capped at [`MAX_MARGIN`].
    pub margin_capped: bool,
    /// Cards at the true poses with the margin.
    pub coverage_with_margin: CardCoverage,
    /// Extra UV time of the margin, s.
    pub margin_cost_s: f64,
    /// The surface's area shares, planned and true.
    pub area: AreaAtTruth,
    /// The arm's links at the true poses against the true room (none
    /// checked for a robot without an arm).
    pub arm: crate::ArmAtTruth,
}

impl TruthOutcome {
    /// Control steps at which the true chassis, and arm configurations at
    /// which the true arm, met the true room.
    pub fn contacts(&self) -> usize {
        self.localization.contacts + self.arm.contacts
    }

    /// The worst true parking error over the stops reached, m.
    pub fn worst_stop_error_m(&self) -> f64 {
        self.stop_error_m.iter().fold(0.0, |a: f64, &b| a.max(b))
    }
}

fn iso(p: Pose2) -> Isometry3 {
    Isometry3::new(
        Vector3::new(p.x_m, p.y_m, 0.0),
        Vector3::new(0.0, 0.0, p.yaw_rad),
    )
}

/// The emitters moved, column by column, by their stop's correction
/// `T(true) · T(planned)⁻¹` (`None`: the stop was not reached; left as is,
/// its dwell is 0).
pub(super) fn moved_emitters(
    emitters: &[Emitter],
    column_stop: &[usize],
    planned: &[Pose2],
    actual: &[Option<Pose2>],
) -> Vec<Emitter> {
    let fix: Vec<Isometry3> = planned
        .iter()
        .zip(actual)
        .map(|(p, a)| match a {
            Some(a) => iso(*a) * iso(*p).inverse(),
            None => Isometry3::identity(),
        })
        .collect();
    emitters
        .iter()
        .zip(column_stop)
        .map(|(e, &k)| Emitter {
            tubes_in_body: e.tubes_in_body.clone(),
            world_from_body_start: fix[k] * e.world_from_body_start,
            world_from_body_end: fix[k] * e.world_from_body_end,
        })
        .collect()
}

/// A mission's plan and how it was driven, for [`evaluate`].
pub(super) struct Evaluation<'a> {
    /// One per column.
    pub(super) emitters: &'a [Emitter],
    /// The stop of each column.
    pub(super) column_stop: &'a [usize],
    /// The planned stop poses.
    pub(super) planned: &'a [Pose2],
    /// Where the robot truly parked at each stop, and AMCL's covariance there.
    pub(super) parked: &'a [Option<super::drive::Parked>],
    /// The dwell of each column (0 at stops not reached), s.
    pub(super) dwell: &'a [f64],
    /// The mission's UV time, s.
    pub(super) uv_s: f64,
    /// The cards' doses as planned (at the planned poses), J/m².
    pub(super) planned_cards: &'a [f64],
    /// Whether to choose a margin (not for a fixed-time robot).
    pub(super) with_margin: bool,
    /// The sampled surface.
    pub(super) points: &'a uvbot_surface::SurfacePoints,
    /// The dose of each of `points` at the planned poses, when the plan has
    /// it (its own matrix); else it is computed.
    pub(super) planned_dose: Option<&'a [f64]>,
}

/// Most surface points on which the area shares at the true poses are
/// measured (an even subsample).
pub const AREA_SAMPLE: usize = 3000;

/// Hotspot area ≥ 25 and target area ≥ 5 mJ/cm², planned and true, on an
/// even subsample of the surface (both with every dose entry kept).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct AreaAtTruth {
    /// Points in the subsample.
    pub points: usize,
    /// Hotspot area share ≥ 25 mJ/cm² at the planned poses.
    pub hotspot_share_planned: f64,
    /// … at the true poses.
    pub hotspot_share_true: f64,
    /// Target area share ≥ 5 mJ/cm² at the planned poses.
    pub share_planned: f64,
    /// … at the true poses.
    pub share_true: f64,
}

fn area_at_truth(
    scene: &Scene,
    ev: &Evaluation,
    true_emitters: &[Emitter],
    dose: &DoseMatrixSettings,
) -> Result<AreaAtTruth, MissionError> {
    let all = &ev.points.points;
    let stride = all.len().div_ceil(AREA_SAMPLE).max(1);
    let picked: Vec<usize> = (0..all.len())
        .step_by(stride)
        .filter(|&k| all[k].target_j_per_m2 > 0.0)
        .collect();
    let pick: Vec<&uvbot_surface::SurfacePoint> = picked.iter().map(|&k| &all[k]).collect();
    let pos: Vec<Point3> = pick.iter().map(|p| p.position_m).collect();
    let nor: Vec<_> = pick.iter().map(|p| p.normal).collect();
    let full = dose.clone();
    // the plan's dose rule (its drop threshold) at both poses
    let dose_at = |emitters: &[Emitter]| -> Result<Vec<f64>, MissionError> {
        let (m, _) = DoseMatrix::assemble(&pos, &nor, emitters, scene, &full, &|_| {})?;
        Ok(m.mul(ev.dwell))
    };
    let shares = |d: Vec<f64>| -> (f64, f64) {
        let a = uvbot_sim::area_shares(scene, pick.iter().copied(), &d);
        (a.hotspot, a.all)
    };
    let planned = match ev.planned_dose {
        Some(d) => picked.iter().map(|&k| d[k]).collect(),
        None => dose_at(ev.emitters)?,
    };
    let (hp, ap) = shares(planned);
    let (ht, at) = shares(dose_at(true_emitters)?);
    Ok(AreaAtTruth {
        points: pick.len(),
        hotspot_share_planned: hp,
        hotspot_share_true: ht,
        share_planned: ap,
        share_true: at,
    })
}

/// Evaluates a mission at the true stop poses and picks the margin.
pub(super) fn evaluate(
    scene: &Scene,
    ev: &Evaluation,
    dose: &DoseMatrixSettings,
    stats: LocalizationStats,
    seed: u64,
) -> Result<TruthOutcome, MissionError> {
    let Evaluation {
        emitters,
        column_stop,
        planned,
        parked,
        dwell,
        uv_s,
        planned_cards: _,
        with_margin,
        points: _,
        planned_dose: _,
    } = *ev;
    let actual: Vec<Option<Pose2>> = parked.iter().map(|p| p.map(|q| q.truth.pose())).collect();
    let actual = actual.as_slice();
    let believed_cov: Vec<([f64; 3], f64)> = parked
        .iter()
        .map(|p| p.map_or(([0.0; 3], 0.0), |q| q.cov))
        .collect();
    let true_emitters = moved_emitters(emitters, column_stop, planned, actual);
    let true_cards = uvbot_plan::card_doses(scene, &true_emitters, dwell, dose)?;
    let area = area_at_truth(scene, ev, &true_emitters, dose)?;
    let margin = if with_margin {
        belief_margin(scene, ev, &believed_cov, dose, seed)?
    } else {
        0.0
    };
    let capped = margin > MAX_MARGIN;
    let margin = margin.min(MAX_MARGIN);
    let with: Vec<f64> = true_cards.iter().map(|d| d * (1.0 + margin)).collect();
    let stop_error_m = planned
        .iter()
        .zip(actual)
        .filter_map(|(p, a)| a.map(|a| (a.x_m - p.x_m).hypot(a.y_m - p.y_m)))
        .collect();
    Ok(TruthOutcome {
        localization: stats,
        stop_error_m,
        coverage: uvbot_sim::card_coverage(scene, &true_cards),
        card_dose_j_per_m2: true_cards,
        margin,
        margin_capped: capped,
        coverage_with_margin: uvbot_sim::card_coverage(scene, &with),
        margin_cost_s: margin * uv_s,
        area,
        arm: crate::ArmAtTruth::default(),
    })
}

/// The dose margin from belief only: stop poses drawn [`MARGIN_DRAWS`]
/// times from AMCL's covariances `believed_cov` around the planned ones;
/// the largest factor (less 1) by which a card the plan met fell short of
/// its threshold in a draw.
fn belief_margin(
    scene: &Scene,
    ev: &Evaluation,
    believed_cov: &[([f64; 3], f64)],
    dose: &DoseMatrixSettings,
    seed: u64,
) -> Result<f64, MissionError> {
    let thr: Vec<f64> = (0..scene.cards.len())
        .map(|k| scene.card_threshold_j_per_m2(k))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x3a91);
    let mut margin: f64 = 0.0;
    for _ in 0..MARGIN_DRAWS {
        let drawn: Vec<Option<Pose2>> = ev
            .planned
            .iter()
            .zip(ev.parked.iter().zip(believed_cov))
            .map(|(p, (a, (c, var_th)))| {
                a.map(|_| {
                    // a 2-D normal by the Cholesky factor of the covariance
                    let l11 = c[0].max(0.0).sqrt();
                    let l21 = if l11 > 0.0 { c[1] / l11 } else { 0.0 };
                    let l22 = (c[2] - l21 * l21).max(0.0).sqrt();
                    let (g0, g1) = uvbot_sense::normal_pair(&mut rng);
                    let g2 = uvbot_sense::normal(&mut rng);
                    Pose2::new(
                        p.x_m + l11 * g0,
                        p.y_m + l21 * g0 + l22 * g1,
                        p.yaw_rad + var_th.max(0.0).sqrt() * g2,
                    )
                })
            })
            .collect();
        let e = moved_emitters(ev.emitters, ev.column_stop, ev.planned, &drawn);
        let cards = uvbot_plan::card_doses(scene, &e, ev.dwell, dose)?;
        for k in 0..cards.len() {
            if ev.planned_cards[k] >= thr[k] && cards[k] < thr[k] {
                margin = margin.max(thr[k] / cards[k].max(1e-12) - 1.0);
            }
        }
    }
    Ok(margin)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::Rng;

    #[test]
    fn moved_emitters_are_the_emitters_built_at_the_true_pose() {
        let t = TowerSettings::default();
        let tubes = tower_tubes(&t);
        let at = |p: Pose2| Emitter::standing(tubes.clone(), p.to_isometry());
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..100 {
            let poses: Vec<Pose2> = (0..3)
                .map(|_| {
                    Pose2::new(
                        rng.random_range(0.0..5.0),
                        rng.random_range(0.0..5.0),
                        rng.random_range(-3.0..3.0),
                    )
                })
                .collect();
            let truth: Vec<Option<Pose2>> = poses
                .iter()
                .map(|p| {
                    Some(Pose2::new(
                        p.x_m + rng.random_range(-0.2..0.2),
                        p.y_m + rng.random_range(-0.2..0.2),
                        p.yaw_rad + rng.random_range(-0.3..0.3),
                    ))
                })
                .collect();
            let emitters: Vec<Emitter> = poses.iter().map(|p| at(*p)).collect();
            let moved = moved_emitters(&emitters, &[0, 1, 2], &poses, &truth);
            for (m, t) in moved.iter().zip(&truth) {
                let want = at(t.unwrap());
                for (a, b) in [
                    (m.world_from_body_start, want.world_from_body_start),
                    (m.world_from_body_end, want.world_from_body_end),
                ] {
                    let d = a.inverse() * b;
                    assert!(d.translation.vector.norm() < 1e-12 && d.rotation.angle() < 1e-12);
                }
            }
            // a stop not reached is left where it was planned
            let kept = moved_emitters(&emitters, &[0, 1, 2], &poses, &[None, None, None]);
            assert_eq!(
                kept[1].world_from_body_start,
                emitters[1].world_from_body_start
            );
        }
    }

    #[test]
    fn the_margin_brings_cards_under_fresh_pose_errors_to_their_thresholds() {
        let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
        let t = TowerSettings::default();
        let tubes = tower_tubes(&t);
        let planned = [
            Pose2::new(1.5, 2.0, 0.0),
            Pose2::new(2.5, 3.5, 1.0),
            Pose2::new(1.2, 1.0, -2.0),
        ];
        let emitters: Vec<Emitter> = planned
            .iter()
            .map(|p| {
                let b = Pose2 {
                    x_m: p.x_m,
                    y_m: p.y_m,
                    yaw_rad: p.yaw_rad,
                };
                Emitter::standing(tubes.clone(), b.to_isometry())
            })
            .collect();
        let dwell = [1200.0, 1200.0, 1200.0];
        let dose = DoseMatrixSettings::default();
        let planned_cards = uvbot_plan::card_doses(&scene, &emitters, &dwell, &dose).unwrap();
        let points = uvbot_surface::sample_scene(&scene);
        let cov = ([0.15f64.powi(2), 0.0, 0.15f64.powi(2)], 0.05f64.powi(2));
        let parked: Vec<Option<super::super::drive::Parked>> = planned
            .iter()
            .map(|p| {
                let at = TruePose::new(*p);
                Some(super::super::drive::Parked {
                    truth: at,
                    estimate: at.as_perfect_estimate(),
                    cov,
                })
            })
            .collect();
        let stats = LocalizationStats {
            error_mean_m: 0.0,
            error_p95_m: 0.0,
            error_max_m: 0.0,
            heading_error_p95_rad: 0.0,
            control_steps: 0,
            lost_steps: 0,
            contacts: 0,
            touched: Vec::new(),
            monitor_halts: 0,
            amcl_updates: 0,
        };
        let ev = Evaluation {
            emitters: &emitters,
            column_stop: &[0, 1, 2],
            planned: &planned,
            parked: &parked,
            dwell: &dwell,
            uv_s: 3600.0,
            planned_cards: &planned_cards,
            with_margin: true,
            points: &points,
            planned_dose: None,
        };
        let out = evaluate(&scene, &ev, &dose, stats, 7).unwrap();
        // parked exactly as planned: the true cards are the planned ones
        for (a, b) in out.card_dose_j_per_m2.iter().zip(&planned_cards) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0));
        }
        assert!(
            out.margin > 0.0 && out.margin <= MAX_MARGIN,
            "{}",
            out.margin
        );
        assert!((out.margin_cost_s - out.margin * 3600.0).abs() < 1e-9);
        // fresh draws (another seed) of the same errors: with the margin, the
        // cards the plan met mostly stay met; without, fewer do
        let thr = |k: usize| scene.card_threshold_j_per_m2(k);
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let (mut met, mut met_without, mut total) = (0, 0, 0);
        for _ in 0..16 {
            let drawn: Vec<Option<Pose2>> = planned
                .iter()
                .map(|p| {
                    let (g0, g1) = uvbot_sense::normal_pair(&mut rng);
                    let g2 = uvbot_sense::normal(&mut rng);
                    Some(Pose2::new(
                        p.x_m + 0.15 * g0,
                        p.y_m + 0.15 * g1,
                        p.yaw_rad + 0.05 * g2,
                    ))
                })
                .collect();
            let moved = moved_emitters(&emitters, &[0, 1, 2], &planned, &drawn);
            let cards = uvbot_plan::card_doses(&scene, &moved, &dwell, &dose).unwrap();
            for (k, d) in cards.iter().enumerate() {
                if planned_cards[k] >= thr(k) {
                    total += 1;
                    met += usize::from(d * (1.0 + out.margin) >= thr(k));
                    met_without += usize::from(*d >= thr(k));
                }
            }
        }
        assert!(total > 0);
        assert!(
            met as f64 >= 0.9 * total as f64,
            "{met} of {total} with the margin"
        );
        assert!(met > met_without, "{met} with, {met_without} without");
    }
}
