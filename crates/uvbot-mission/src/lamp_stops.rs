//! Stops where only the back lamps work (issue 11): candidates on a coarse
//! lattice of the free floor are offered to the LP beside the arm's stops;
//! those it gives less than [`LAMP_STOP_WORTH_S`] are dropped (driving
//! there and parking would cost more than they save) and the LP solved
//! again on the rest, until every lamp stop left is worth its drive.
//!
//! They shorten the work on what the arm's stops can dose; they do not
//! take on points only they can reach ([`beyond_arm_stops`]): those stay
//! unreachable, as they are without them.

use uvbot_arm::{ArmPlan, BasePose, Stop};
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
    admissible: &dyn Fn(&BasePose) -> bool,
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
                    parts: k.parts.iter().map(|&(j, w)| (new_column[j], w)).collect(),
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
