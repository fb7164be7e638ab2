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
}

/// The columns to keep and the stops to keep, once the lamp-only stops
/// given less than [`LAMP_STOP_WORTH_S`] are dropped; `None` if every one
/// is worth it.
pub(crate) fn drop_weak(
    arm: &ArmPlan,
    layout: &Layout,
    dwell_s: &[f64],
) -> Option<(Vec<usize>, Vec<usize>)> {
    let weak = |c: usize| match layout.columns[c] {
        Column::Stop(k) => arm.stops[k].object.is_none() && dwell_s[c] < LAMP_STOP_WORTH_S,
        Column::Segment(_) => false,
    };
    let columns: Vec<usize> = (0..layout.columns.len()).filter(|&c| !weak(c)).collect();
    if columns.len() == layout.columns.len() {
        return None;
    }
    let mut stops: Vec<usize> = (0..arm.stops.len())
        .filter(|&k| arm.stops[k].object.is_some())
        .collect();
    stops.extend(columns.iter().filter_map(|&c| match layout.columns[c] {
        Column::Stop(k) if arm.stops[k].object.is_none() => Some(k),
        _ => None,
    }));
    Some((columns, stops))
}

impl Layout {
    /// The layout of the columns `keep` (increasing), with stops renumbered
    /// to their places in `stops` (the kept stops' old indices, in order).
    pub(crate) fn select(&self, keep: &[usize], stops: &[usize]) -> Layout {
        let mut new_column = vec![usize::MAX; self.columns.len()];
        for (n, &c) in keep.iter().enumerate() {
            new_column[c] = n;
        }
        let mut new_stop = std::collections::HashMap::new();
        for (n, &k) in stops.iter().enumerate() {
            new_stop.insert(k, n);
        }
        let pick = |v: &[f64]| keep.iter().map(|&c| v[c]).collect::<Vec<_>>();
        Layout {
            columns: keep
                .iter()
                .map(|&c| match self.columns[c] {
                    Column::Stop(k) => Column::Stop(new_stop[&k]),
                    seg => seg,
                })
                .collect(),
            emitters: keep.iter().map(|&c| self.emitters[c].clone()).collect(),
            lower_bound_s: pick(&self.lower_bound_s),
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

/// The rows with a target that the arm's stops and segments cannot bring
/// to it even at their upper bounds (with the lamp-only stops' columns
/// left out), increasing.
pub(crate) fn beyond_arm_stops(
    matrix: &DoseMatrix,
    layout: &Layout,
    arm: &ArmPlan,
    target_j_per_m2: &[f64],
) -> Vec<usize> {
    let mut lamp_only = false;
    let ub: Vec<f64> = (0..layout.columns.len())
        .map(|c| match layout.columns[c] {
            Column::Stop(k) if arm.stops[k].object.is_none() => {
                lamp_only = true;
                0.0
            }
            _ => layout.upper_bound_s[c],
        })
        .collect();
    if !lamp_only {
        return Vec::new();
    }
    let at_ub = matrix.mul(&ub);
    (0..matrix.rows)
        .filter(|&i| target_j_per_m2[i] > 0.0 && at_ub[i] < target_j_per_m2[i] * (1.0 - 1e-9))
        .collect()
}
