//! Spots (issue 11): the head held still, from a stop already in the plan,
//! facing a point the LP finds dear. The LP's duals price every row: a
//! spot whose light on the rows that bind is worth more than the stop time
//! it takes (Σ dual × irradiance > 1 s per s) lowers the optimum, so such
//! columns are generated, checked (the head clear, the joints carrying it
//! from the stop's last segment, the links clear), and offered; the LP is
//! solved again, and again, as column generation does.
//!
//! Spots shorten the work on what the sweeps reach; they take on no point
//! the sweeps and stops cannot dose (those stay unreachable, as without
//! them), so the plan covers the same surface, faster.

use rayon::prelude::*;
use uvbot_arm::{Arm, ArmPlan, Segment, SegmentKind};
use uvbot_core::{any_orthogonal, Point3, Vector3};
use uvbot_dose::{DoseMatrix, DoseMatrixSettings, Emitter};
use uvbot_optimize::DwellSolution;
use uvbot_scene::Scene;
use uvbot_surface::SurfacePoints;

use crate::{lamp_stops::Layout, Column, PlanError, SWEEP_COST};

/// Whether the LP is offered spots.
///
/// Off by default. They shorten a plan at the same targets and coverage of
/// the points planned, but the plans are tight: the slack that kept every
/// hotspot card above the 25 mJ/cm² it is scored at, when it is planned at
/// 22, is what spots take away, and some cards read under 25. Planning the
/// hotspots at 25 with spots (`[dose] hotspot_target_mj_per_cm2 = 25`)
/// keeps them there. Figures: `BENCHMARKS.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum Spots {
    /// Spots aimed at the dearest points, kept where the LP uses them.
    Offered,
    /// The sweeps and stops only (default).
    #[default]
    Off,
}

/// The spot columns (segments standing still, [`SegmentKind::Spot`]) the LP
/// gives less than the shortest dwell: they are dropped before the last
/// solve, which holds the rest at least that long.
fn idle_spots(arm: &ArmPlan, layout: &Layout, dwell_s: &[f64]) -> Vec<bool> {
    let mut idle = vec![false; arm.segments.len()];
    for (c, col) in layout.columns.iter().enumerate() {
        if let Column::Segment(j) = *col {
            idle[j] = arm.segments[j].is_spot() && dwell_s[c] < layout.kept_lower_bound_s[c];
        }
    }
    idle
}

/// Rounds of spot generation after the plan's own LP.
pub const SPOT_ROUNDS: usize = 3;
/// The dearest rows (largest dual × target) spots are aimed at each round.
pub const SPOT_ROWS: usize = 40;
/// Most spots offered to the LP each round (the best priced).
pub const SPOTS_PER_ROUND: usize = 100;
/// Head distances from the point aimed at, m.
pub const SPOT_STANDOFFS_M: [f64; 4] = [0.12, 0.15, 0.20, 0.30];
/// Tilts of the head's direction off the point's normal, degrees, with
/// how many azimuths each.
const SPOT_TILTS: [(f64, usize); 3] = [(0.0, 1), (30.0, 8), (60.0, 8)];

/// A spot to be: the head's pose, the stop it is worked from, the point aimed at.
#[derive(Debug, Clone)]
struct Candidate {
    world_from_head: uvbot_core::Isometry3,
    /// The stops that reach it by the map, nearest first (at most three).
    stops: Vec<usize>,
    row: usize,
    standoff_m: f64,
    tilt_rad: f64,
}

/// The plan's columns, arm and matrix, and what spot rounds need of it.
pub(crate) struct SpotPlan<'a> {
    pub scene: &'a Scene,
    pub points: &'a SurfacePoints,
    pub dose: &'a DoseMatrixSettings,
    pub kinematics: &'a Arm,
    /// The LP's targets (0 where a row is not taken on).
    pub target_j_per_m2: &'a [f64],
}

/// Solves an LP over a plan's matrix, columns and arm, from a first
/// working set of rows.
pub(crate) type Solve<'a> =
    dyn Fn(&DoseMatrix, &Layout, &ArmPlan, &[usize]) -> Result<DwellSolution, PlanError> + 'a;

/// Up to [`SPOT_ROUNDS`] rounds of spots, each solved; then the spots the
/// LP leaves idle go, the rest are held at least their shortest dwell
/// (Δt), and the LP is solved once more.
pub(crate) fn offer_spots(
    s: &SpotPlan,
    (solution, arm, layout, matrix): (
        &mut DwellSolution,
        &mut ArmPlan,
        &mut Layout,
        &mut DoseMatrix,
    ),
    solve: &Solve,
) -> Result<(), PlanError> {
    let mut added = false;
    for _ in 0..SPOT_ROUNDS {
        if add_spots(s, solution, arm, layout, matrix)? == 0 {
            break;
        }
        added = true;
        *solution = solve(matrix, layout, arm, &solution.binding_rows())?;
    }
    if added {
        let idle = idle_spots(arm, layout, &solution.dwell_s);
        (*arm, *layout, *matrix) = crate::lamp_stops::drop_segments(arm, layout, matrix, &idle);
        layout.lower_bound_s = layout.kept_lower_bound_s.clone();
        *solution = solve(matrix, layout, arm, &solution.binding_rows())?;
    }
    Ok(())
}

/// One round: spots aimed at the dearest rows of `solution`, priced by its
/// duals, checked and added to the arm plan, the columns and the matrix.
/// Returns how many were added.
pub(crate) fn add_spots(
    s: &SpotPlan,
    solution: &DwellSolution,
    arm: &mut ArmPlan,
    layout: &mut Layout,
    matrix: &mut DoseMatrix,
) -> Result<usize, uvbot_dose::DoseError> {
    let y = &solution.row_dual_s_per_j_m2;
    let mut dear: Vec<usize> = (0..y.len()).filter(|&i| y[i] > 0.0).collect();
    let binding = dear.clone();
    dear.sort_by(|&a, &b| (y[b] * s.target_j_per_m2[b]).total_cmp(&(y[a] * s.target_j_per_m2[a])));
    dear.truncate(SPOT_ROWS);
    let candidates = candidates(s, arm, &dear);
    if candidates.is_empty() {
        return Ok(0);
    }
    let head = head_tubes(layout);
    let emitters: Vec<Emitter> = candidates
        .iter()
        .map(|c| Emitter::standing(head.clone(), c.world_from_head))
        .collect();
    // the price of each: its light on the binding rows at their duals
    let value = price(s, &binding, y, &emitters)?;
    let mut order: Vec<usize> = (0..candidates.len()).filter(|&c| value[c] > 1.0).collect();
    order.sort_by(|&a, &b| value[b].total_cmp(&value[a]).then(a.cmp(&b)));
    let spots = carried(s, arm, &candidates, &order);
    if spots.is_empty() {
        return Ok(0);
    }
    insert(s, arm, layout, matrix, spots, &head)
}

/// The head's tubes (any segment column's emitter carries them).
fn head_tubes(layout: &Layout) -> Vec<uvbot_dose::Tube> {
    layout
        .columns
        .iter()
        .zip(&layout.emitters)
        .find(|(c, _)| matches!(c, Column::Segment(_)))
        .map(|(_, e)| e.tubes_in_body.clone())
        .unwrap_or_default()
}

/// Head poses facing each dear row's point from its standoffs and tilts,
/// clear of everything, that an arm stop of the plan reaches (by the
/// reachability map; the joints are checked later).
fn candidates(s: &SpotPlan, arm: &ArmPlan, rows: &[usize]) -> Vec<Candidate> {
    let robot = &s.scene.robot;
    let mut with_segments = vec![false; arm.stops.len()];
    for seg in &arm.segments {
        with_segments[seg.stop] = true;
    }
    let stops: Vec<(usize, uvbot_core::Isometry3)> = (0..arm.stops.len())
        .filter(|&k| with_segments[k])
        .map(|k| {
            (
                k,
                s.kinematics.world_from_base(&arm.stops[k].pose).inverse(),
            )
        })
        .collect();
    let reach = s.kinematics.horizontal_reach_m();
    rows.par_iter()
        .flat_map_iter(|&i| {
            let p = &s.points.points[i];
            let n = p.normal.into_inner();
            let t1 = any_orthogonal(&n).normalize();
            let t2 = n.cross(&t1);
            let mut out = Vec::new();
            for d in SPOT_STANDOFFS_M {
                for (tilt_deg, azimuths) in SPOT_TILTS {
                    let tilt = tilt_deg.to_radians();
                    for a in 0..azimuths {
                        let az = std::f64::consts::TAU * a as f64 / azimuths as f64;
                        let m: Vector3 =
                            n * tilt.cos() + (t1 * az.cos() + t2 * az.sin()) * tilt.sin();
                        let h = p.position_m + m * d;
                        if !s.scene.is_clear_of_everything(&h, robot.clearance_m) {
                            continue;
                        }
                        for v in [t1, t2] {
                            let pose = uvbot_arm::sweep::head_pose(h, &m, &v);
                            let mut near: Vec<(f64, usize)> = stops
                                .iter()
                                .filter_map(|(k, base_from_world)| {
                                    let b = arm.stops[*k].pose;
                                    let r = (h.xy() - Point3::new(b.x_m, b.y_m, 0.0).xy()).norm();
                                    (r < reach
                                        && uvbot_arm::stops::head_clear_of_chassis(robot, &b, &h)
                                        && s.kinematics.map_reaches(base_from_world, &pose))
                                    .then_some((r, *k))
                                })
                                .collect();
                            if near.is_empty() {
                                continue;
                            }
                            near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                            out.push(Candidate {
                                world_from_head: pose,
                                stops: near.iter().take(3).map(|&(_, k)| k).collect(),
                                row: i,
                                standoff_m: d,
                                tilt_rad: tilt,
                            });
                        }
                    }
                }
            }
            out
        })
        .collect()
}

/// Σ dual × irradiance of each emitter over the binding rows, s per s.
fn price(
    s: &SpotPlan,
    binding: &[usize],
    y: &[f64],
    emitters: &[Emitter],
) -> Result<Vec<f64>, uvbot_dose::DoseError> {
    let positions: Vec<Point3> = binding
        .iter()
        .map(|&i| s.points.points[i].position_m)
        .collect();
    let normals: Vec<_> = binding.iter().map(|&i| s.points.points[i].normal).collect();
    let mut value = vec![0.0; emitters.len()];
    let (sub, _) = DoseMatrix::assemble(&positions, &normals, emitters, s.scene, s.dose, &|_| {})?;
    for (r, &i) in binding.iter().enumerate() {
        for (j, a) in sub.row(r) {
            value[j] += y[i] * a;
        }
    }
    Ok(value)
}

/// The candidates in `order` whose joints carry them (each from the last
/// segment or spot at its stop, the links clear), at most
/// [`SPOTS_PER_ROUND`], as segments standing still.
fn carried(s: &SpotPlan, arm: &ArmPlan, cands: &[Candidate], order: &[usize]) -> Vec<Segment> {
    let mut last: Vec<Option<[f64; 6]>> = vec![None; arm.stops.len()];
    for seg in &arm.segments {
        last[seg.stop] = Some(seg.joints.q_end());
    }
    let mut out = Vec::new();
    for &c in order {
        if out.len() >= SPOTS_PER_ROUND {
            break;
        }
        let cand = &cands[c];
        let h = &cand.world_from_head;
        let Some((stop, joints)) = cand.stops.iter().find_map(|&k| {
            let base = arm.stops[k].pose;
            let world_from_base = s.kinematics.world_from_base(&base);
            let clear = |q: &[f64; 6]| s.kinematics.is_clear(s.scene, &world_from_base, &base, q);
            s.kinematics
                .follow(&world_from_base.inverse(), h, h, last[k].as_ref(), &clear)
                .ok()
                .map(|j| (k, j))
        }) else {
            continue;
        };
        last[stop] = Some(joints.q_end());
        out.push(Segment {
            object: s.points.points[cand.row].object as usize,
            stop,
            kind: SegmentKind::Spot,
            start: *h,
            end: *h,
            aim: uvbot_arm::sweep::Aim {
                standoff_m: cand.standoff_m,
                lean_u_rad: cand.tilt_rad,
                lean_v_rad: 0.0,
            },
            joints,
        });
    }
    out
}

/// Puts `spots` into the plan: each after its stop's last segment (the arm
/// goes on from there), a column each (at no lower bound: the LP may leave
/// it out; its stop's time covers it), and its matrix column.
fn insert(
    s: &SpotPlan,
    arm: &mut ArmPlan,
    layout: &mut Layout,
    matrix: &mut DoseMatrix,
    spots: Vec<Segment>,
    head: &[uvbot_dose::Tube],
) -> Result<usize, uvbot_dose::DoseError> {
    let added = spots.len();
    // the segments again, each stop's spots after its own
    let mut by_stop: Vec<Vec<Segment>> = vec![Vec::new(); arm.stops.len()];
    for sp in spots {
        by_stop[sp.stop].push(sp);
    }
    let old = std::mem::take(&mut arm.segments);
    let mut remap = vec![usize::MAX; old.len()];
    let mut spot_index = Vec::new();
    let mut segments = old.into_iter().enumerate().peekable();
    while let Some((j, seg)) = segments.next() {
        let stop = seg.stop;
        remap[j] = arm.segments.len();
        arm.segments.push(seg);
        if segments.peek().is_none_or(|(_, next)| next.stop != stop) {
            for sp in by_stop[stop].drain(..) {
                spot_index.push(arm.segments.len());
                arm.segments.push(sp);
            }
        }
    }
    for c in layout.columns.iter_mut() {
        if let Column::Segment(j) = c {
            *j = remap[*j];
        }
    }
    let standards = &s.scene.standards;
    let first_new = layout.columns.len();
    for &j in &spot_index {
        let seg = &arm.segments[j];
        let column = layout.columns.len();
        layout.columns.push(Column::Segment(j));
        layout
            .emitters
            .push(Emitter::standing(head.to_vec(), seg.start));
        layout.lower_bound_s.push(0.0);
        let kept_lb = standards.min_segment_dwell_s.max(seg.joints.min_dwell_s);
        layout.kept_lower_bound_s.push(kept_lb);
        let ub = standards.max_segment_dwell_s;
        layout.upper_bound_s.push(ub);
        if !layout.cost.is_empty() {
            layout.cost.push(SWEEP_COST);
        }
        if let Some(stop_column) = layout
            .columns
            .iter()
            .position(|c| *c == Column::Stop(seg.stop))
        {
            if let Some(k) = layout.couplings.iter_mut().find(|k| k.total == stop_column) {
                k.parts.push((column, 1.0));
            }
            layout.upper_bound_s[stop_column] += ub;
            layout.kept_lower_bound_s[stop_column] += kept_lb;
        }
    }
    *matrix = matrix.with_columns(
        &s.points.positions(),
        &s.points.normals(),
        &layout.emitters[first_new..],
        s.scene,
        s.dose,
    )?;
    Ok(added)
}
