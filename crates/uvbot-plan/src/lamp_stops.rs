//! Stops where only the back lamps work (issue 11): candidates on a coarse
//! lattice of the free floor are offered to the LP beside the arm's stops;
//! those it gives less than [`LAMP_STOP_WORTH_S`] are dropped (driving
//! there and parking would cost more than they save) and the LP solved
//! again on the rest, until every lamp stop left is worth its drive.
//!
//! They shorten the work on what the arm's stops can dose; they do not
//! take on points only they can reach ([`beyond_arm_stops`]): those stay
//! unreachable, as they are without them.

use uvbot_arm::{ArmPlan, Stop};
use uvbot_core::Pose2;
use uvbot_dose::{DoseMatrix, Emitter};
use uvbot_optimize::Coupling;
use uvbot_scene::Scene;

use crate::Column;

/// Spacing of the candidates' lattice, m.
pub const LAMP_STOP_GRID_M: f64 = 0.5;
/// Headings per candidate position.
pub const LAMP_STOP_HEADINGS: usize = 4;
/// Least lamp time a lamp-only stop must be given to be kept, s: about
/// what parking at it and the detour to it cost (the base parks in
/// 10–20 s; a detour of a few metres at 0.3 m/s takes as long again).
pub const LAMP_STOP_WORTH_S: f64 = 60.0;
/// How often the LP is solved again after weak stops were dropped.
pub const LAMP_STOP_ROUNDS: usize = 4;
/// Candidates nearer than this to an arm stop are left out: the arm
/// stop's own back lamps stand there already, m.
const APART_M: f64 = 0.3;

/// Whether the LP is offered lamp-only stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum LampStops {
    /// Candidates on a lattice, kept where the LP finds them worth it (default).
    #[default]
    Offered,
    /// Only the arm's stops.
    Off,
}

/// Lamp-only stop candidates: the coarse lattice's poses the base can
/// stand on and get to, away from the arm's stops.
pub(crate) fn candidates(
    scene: &Scene,
    arm: &ArmPlan,
    admissible: &dyn Fn(&Pose2) -> bool,
) -> Vec<Stop> {
    uvbot_arm::lattice_stops(scene, LAMP_STOP_GRID_M, LAMP_STOP_HEADINGS, admissible)
        .into_iter()
        .filter(|p| {
            arm.stops
                .iter()
                .all(|s| (s.pose.x_m - p.x_m).hypot(s.pose.y_m - p.y_m) >= APART_M)
        })
        .map(|pose| Stop { object: None, pose })
        .collect()
}

/// The LP's columns and what goes with each.
#[derive(Debug, Clone, Default)]
pub(crate) struct Layout {
    pub columns: Vec<Column>,
    pub emitters: Vec<Emitter>,
    pub lower_bound_s: Vec<f64>,
    pub upper_bound_s: Vec<f64>,
    pub cost: Vec<f64>,
    pub couplings: Vec<Coupling>,
    /// The lower bound each column takes once its stop is kept: the head's
    /// speed cap on an offered stop's segments, which start at 0 (equal to
    /// `lower_bound_s` elsewhere).
    pub kept_lower_bound_s: Vec<f64>,
}

/// The stops to drop: those `droppable` (lamp-only stops, offered stops)
/// that the LP gives less than [`LAMP_STOP_WORTH_S`]; `None` if every one
/// is worth it.
pub(crate) fn weak_stops(
    layout: &Layout,
    stops: usize,
    dwell_s: &[f64],
    droppable: &dyn Fn(usize) -> bool,
) -> Option<Vec<bool>> {
    let mut drop = vec![false; stops];
    for (c, col) in layout.columns.iter().enumerate() {
        if let Column::Stop(k) = *col {
            drop[k] = droppable(k) && dwell_s[c] < LAMP_STOP_WORTH_S;
        }
    }
    drop.contains(&true).then_some(drop)
}

/// `drop` without the stops that alone (among those it drops) bring a
/// hotspot point to its target: dropping a weak stop saves a little time,
/// and must not leave a hotspot point that was reached unreached (the
/// uniform robot's stops beside the bed reach what the hotspot robot's
/// would give up). `None` if nothing is left to drop.
/// `stop_of` gives the stop of a column (a segment's is its arm's).
pub(crate) fn keep_sole_reach(
    (layout, matrix, stop_of): (&Layout, &DoseMatrix, &dyn Fn(Column) -> usize),
    (target_j_per_m2, hotspot, unmet): (&[f64], &[bool], &[usize]),
    mut drop: Vec<bool>,
) -> Option<Vec<bool>> {
    let mut reached = vec![true; matrix.rows];
    for &i in unmet {
        reached[i] = false;
    }
    let lost: Vec<usize> = beyond_columns(matrix, layout, target_j_per_m2, &|c| drop[stop_of(c)])
        .into_iter()
        .filter(|&i| hotspot[i] && reached[i])
        .collect();
    let mut keep = vec![false; drop.len()];
    for &i in &lost {
        for (c, _) in matrix.row(i) {
            keep[stop_of(layout.columns[c])] = true;
        }
    }
    for (d, k) in drop.iter_mut().zip(&keep) {
        *d &= !k;
    }
    drop.contains(&true).then_some(drop)
}

/// The plan without the stops marked in `drop`, their segments and their
/// columns: the arm plan, the layout and the matrix, renumbered.
pub(crate) fn drop_stops(
    arm: &ArmPlan,
    layout: &Layout,
    matrix: &DoseMatrix,
    drop: &[bool],
) -> (ArmPlan, Layout, DoseMatrix) {
    let mut new_stop = vec![usize::MAX; arm.stops.len()];
    let mut out = ArmPlan {
        unswept: arm.unswept.clone(),
        ..ArmPlan::default()
    };
    for (k, s) in arm.stops.iter().enumerate() {
        if !drop[k] {
            new_stop[k] = out.stops.len();
            out.stops.push(*s);
        }
    }
    let mut new_segment = vec![usize::MAX; arm.segments.len()];
    for (j, s) in arm.segments.iter().enumerate() {
        if !drop[s.stop] {
            new_segment[j] = out.segments.len();
            out.segments.push(uvbot_arm::Segment {
                stop: new_stop[s.stop],
                ..s.clone()
            });
        }
    }
    let keep: Vec<usize> = (0..layout.columns.len())
        .filter(|&c| match layout.columns[c] {
            Column::Stop(k) => !drop[k],
            Column::Segment(j) => !drop[arm.segments[j].stop],
        })
        .collect();
    let layout = layout.select(&keep, &new_stop, &new_segment);
    (out, layout, matrix.select_columns(&keep))
}

/// The plan without the segments marked in `drop` and their columns: the
/// arm plan, the layout and the matrix, renumbered.
pub(crate) fn drop_segments(
    arm: &ArmPlan,
    layout: &Layout,
    matrix: &DoseMatrix,
    drop: &[bool],
) -> (ArmPlan, Layout, DoseMatrix) {
    let mut new_segment = vec![usize::MAX; arm.segments.len()];
    let mut out = ArmPlan {
        stops: arm.stops.clone(),
        unswept: arm.unswept.clone(),
        ..ArmPlan::default()
    };
    for (j, s) in arm.segments.iter().enumerate() {
        if !drop[j] {
            new_segment[j] = out.segments.len();
            out.segments.push(s.clone());
        }
    }
    let keep: Vec<usize> = (0..layout.columns.len())
        .filter(|&c| !matches!(layout.columns[c], Column::Segment(j) if drop[j]))
        .collect();
    let same_stops: Vec<usize> = (0..arm.stops.len()).collect();
    let mut layout = layout.select(&keep, &same_stops, &new_segment);
    // a stop lasts at least its parts (as it was built), and at most its
    // cap beyond what is left of them
    for k in &layout.couplings {
        let sum = |v: &[f64]| k.parts.iter().map(|&(j, w)| w * v[j]).sum::<f64>();
        layout.lower_bound_s[k.total] = sum(&layout.lower_bound_s);
        layout.kept_lower_bound_s[k.total] = sum(&layout.kept_lower_bound_s);
        if let Some(cap) = k.cap_s {
            let parts: f64 = k
                .parts
                .iter()
                .map(|&(j, w)| w * layout.upper_bound_s[j])
                .sum();
            let ub = &mut layout.upper_bound_s[k.total];
            *ub = ub.min(parts + cap);
        }
    }
    (out, layout, matrix.select_columns(&keep))
}

impl Layout {
    /// The layout of the columns `keep` (increasing), with stops and
    /// segments renumbered by `new_stop` and `new_segment`.
    fn select(&self, keep: &[usize], new_stop: &[usize], new_segment: &[usize]) -> Layout {
        let mut new_column = vec![usize::MAX; self.columns.len()];
        for (n, &c) in keep.iter().enumerate() {
            new_column[c] = n;
        }
        let pick = |v: &[f64]| keep.iter().map(|&c| v[c]).collect::<Vec<_>>();
        Layout {
            columns: keep
                .iter()
                .map(|&c| match self.columns[c] {
                    Column::Stop(k) => Column::Stop(new_stop[k]),
                    Column::Segment(j) => Column::Segment(new_segment[j]),
                })
                .collect(),
            emitters: keep.iter().map(|&c| self.emitters[c].clone()).collect(),
            lower_bound_s: pick(&self.lower_bound_s),
            kept_lower_bound_s: pick(&self.kept_lower_bound_s),
            upper_bound_s: pick(&self.upper_bound_s),
            cost: if self.cost.is_empty() {
                Vec::new()
            } else {
                pick(&self.cost)
            },
            couplings: self
                .couplings
                .iter()
                .filter(|k| new_column[k.total] != usize::MAX)
                .map(|k| Coupling {
                    total: new_column[k.total],
                    // a dropped part leaves the coupling (a dropped stop takes its own along)
                    parts: k
                        .parts
                        .iter()
                        .filter(|&&(j, _)| new_column[j] != usize::MAX)
                        .map(|&(j, w)| (new_column[j], w))
                        .collect(),
                    cap_s: k.cap_s,
                })
                .collect(),
        }
    }
}

/// The rows with a target that the columns not `left_out` cannot bring
/// to it even at their upper bounds, increasing (none if no column is
/// left out).
pub(crate) fn beyond_columns(
    matrix: &DoseMatrix,
    layout: &Layout,
    target_j_per_m2: &[f64],
    left_out: &dyn Fn(Column) -> bool,
) -> Vec<usize> {
    let mut any = false;
    let ub: Vec<f64> = (0..layout.columns.len())
        .map(|c| {
            if left_out(layout.columns[c]) {
                any = true;
                0.0
            } else {
                layout.upper_bound_s[c]
            }
        })
        .collect();
    if !any {
        return Vec::new();
    }
    let at_ub = matrix.mul(&ub);
    (0..matrix.rows)
        .filter(|&i| target_j_per_m2[i] > 0.0 && at_ub[i] < target_j_per_m2[i] * (1.0 - 1e-9))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{beyond_columns, keep_sole_reach, Layout};
    use crate::Column;
    use rand::{Rng, SeedableRng};
    use uvbot_dose::DoseMatrix;

    /// Whether row `i` reaches `target` with the columns `on` at their upper bounds.
    fn reaches(a: &[Vec<f64>], ub: &[f64], on: &dyn Fn(usize) -> bool, i: usize, t: f64) -> bool {
        let dose: f64 = (0..ub.len())
            .filter(|&c| on(c))
            .map(|c| a[i][c] * ub[c])
            .sum();
        dose >= t * (1.0 - 1e-9)
    }

    #[test]
    fn dropping_weak_stops_never_loses_a_reached_hotspot_point() {
        // 300 random instances (stops with 0-3 segments each, sparse rows,
        // random drops): after keep_sole_reach, every hotspot row that was
        // reached with all columns is still reached without the dropped
        // stops (by brute force), only drops are undone, and each stop
        // kept back lights a row that would have been lost
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut undone = 0;
        for case in 0..300 {
            let stops = rng.random_range(2..8);
            let mut layout = Layout::default();
            let mut stop_of_column = Vec::new();
            let mut segment = 0;
            for k in 0..stops {
                for _ in 0..rng.random_range(0..4) {
                    layout.columns.push(Column::Segment(segment));
                    segment += 1;
                    stop_of_column.push(k);
                }
                layout.columns.push(Column::Stop(k));
                stop_of_column.push(k);
            }
            let cols = layout.columns.len();
            layout.upper_bound_s = (0..cols).map(|_| rng.random_range(1.0..30.0)).collect();
            let rows = rng.random_range(5..40);
            let a: Vec<Vec<f64>> = (0..rows)
                .map(|_| {
                    (0..cols)
                        .map(|_| {
                            if rng.random_bool(0.2) {
                                rng.random_range(0.0..2.0)
                            } else {
                                0.0
                            }
                        })
                        .collect()
                })
                .collect();
            let target: Vec<f64> = (0..rows).map(|_| rng.random_range(0.0..20.0)).collect();
            let hotspot: Vec<bool> = (0..rows).map(|_| rng.random_bool(0.5)).collect();
            let ub = layout.upper_bound_s.clone();
            let all = |_: usize| true;
            let unreachable: Vec<usize> = (0..rows)
                .filter(|&i| target[i] > 0.0 && !reaches(&a, &ub, &all, i, target[i]))
                .collect();
            let drop: Vec<bool> = (0..stops).map(|_| rng.random_bool(0.4)).collect();
            let matrix = DoseMatrix::from_dense(&a);
            let stop_of = |c: Column| match c {
                Column::Stop(k) => k,
                Column::Segment(j) => {
                    let c = layout
                        .columns
                        .iter()
                        .position(|&x| x == Column::Segment(j))
                        .unwrap();
                    stop_of_column[c]
                }
            };
            let kept = keep_sole_reach(
                (&layout, &matrix, &stop_of),
                (&target, &hotspot, &unreachable),
                drop.clone(),
            )
            .unwrap_or(vec![false; stops]);
            let on = |c: usize| !kept[stop_of_column[c]];
            for i in 0..rows {
                if hotspot[i] && target[i] > 0.0 && !unreachable.contains(&i) {
                    assert!(
                        reaches(&a, &ub, &on, i, target[i]),
                        "case {case}: row {i} lost"
                    );
                }
            }
            for k in 0..stops {
                assert!(!kept[k] || drop[k], "case {case}: stop {k} dropped anew");
                if drop[k] && !kept[k] {
                    undone += 1;
                    // kept back: without it (and the other drops) some reached
                    // hotspot row it lights is lost
                    let without = |c: usize| !drop[stop_of_column[c]];
                    let lost = (0..rows).any(|i| {
                        hotspot[i]
                            && !unreachable.contains(&i)
                            && target[i] > 0.0
                            && !reaches(&a, &ub, &without, i, target[i])
                            && (0..cols).any(|c| stop_of_column[c] == k && a[i][c] > 0.0)
                    });
                    assert!(lost, "case {case}: stop {k} kept for nothing");
                }
            }
            // the helper agrees with the brute force on what is beyond
            let left_out = |c: Column| drop[stop_of(c)];
            let beyond = beyond_columns(&matrix, &layout, &target, &left_out);
            let brute: Vec<usize> = (0..rows)
                .filter(|&i| {
                    target[i] > 0.0
                        && drop.contains(&true)
                        && !reaches(&a, &ub, &|c| !drop[stop_of_column[c]], i, target[i])
                })
                .collect();
            assert_eq!(beyond, brute, "case {case}");
        }
        assert!(undone > 50, "{undone} drops undone");
    }
}
