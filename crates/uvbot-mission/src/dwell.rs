//! The LP's columns and its solve: one column per arm segment and per
//! stop, each point's target, and the solve with lamp-only stops pruned
//! ([`crate::lamp_stops`]).

use uvbot_arm::ArmPlan;
use uvbot_dose::{DoseMatrix, Emitter};
use uvbot_optimize::{DwellProblem, DwellSolution};
use uvbot_scene::Scene;
use uvbot_surface::SurfacePoints;

use crate::{
    lamp_stops, solve_grouped, Column, Dosing, MissionError, PlanSettings, Progress, SurfacePrice,
    SWEEP_COST,
};

/// Each point's dose target, J/m²: its own (tiered), or the hotspot
/// target on every target point (uniform).
pub(crate) fn point_targets(scene: &Scene, points: &SurfacePoints, dosing: Dosing) -> Vec<f64> {
    match dosing {
        Dosing::Tiered => points.points.iter().map(|p| p.target_j_per_m2).collect(),
        Dosing::Uniform => points
            .points
            .iter()
            .map(|p| {
                if p.target_j_per_m2 > 0.0 {
                    scene.standards.hotspot_target_j_per_m2
                } else {
                    0.0
                }
            })
            .collect(),
    }
}

/// The shortfall price of each row under `price` (s per J/m²: the
/// tier's price per m² times the point's area over its target), or none
/// (every target hard).
pub(crate) fn shortfall_prices(
    points: &SurfacePoints,
    target_j_per_m2: &[f64],
    price: Option<SurfacePrice>,
) -> Vec<f64> {
    let Some(price) = price else {
        return Vec::new();
    };
    points
        .points
        .iter()
        .zip(target_j_per_m2)
        .map(|(p, &t)| {
            let per_m2 = if p.hotspot {
                price.hotspot_s_per_m2
            } else {
                price.other_s_per_m2
            };
            if t > 0.0 && per_m2.is_finite() {
                per_m2 * p.area_m2 / t
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

/// What the LP asks of each row: its target and the price of its
/// shortfall ([`shortfall_prices`]).
pub(crate) struct RowGoals<'a> {
    /// J/m².
    pub target_j_per_m2: &'a [f64],
    /// s per J/m² (empty: hard targets).
    pub shortfall_price: &'a [f64],
}

/// Solves the dwell-time LP; then drops the lamp-only stops it gives too
/// little to be worth the drive ([`lamp_stops`]) and solves it again on the
/// rest. The rows only lamp-only stops could dose are not taken on: they
/// join the unreachable rows.
pub(crate) fn solve_dwell(
    scene: &Scene,
    settings: &PlanSettings,
    goals: RowGoals,
    mut matrix: DoseMatrix,
    mut layout: lamp_stops::Layout,
    mut arm: ArmPlan,
    progress: &dyn Progress,
) -> Result<(DwellSolution, DoseMatrix, lamp_stops::Layout, ArmPlan), MissionError> {
    let observe = |e: &uvbot_optimize::LpEvent| {
        if let uvbot_optimize::LpEvent::Iteration { .. } = e {
            progress.inc(1);
        }
    };
    // lamp-only stops shorten the work on what the arm's stops can dose;
    // they do not take on points only they reach (a rail dosed from
    // across the room by the back lamps alone takes hours): those stay
    // unreachable, as without them
    let RowGoals {
        target_j_per_m2,
        shortfall_price,
    } = goals;
    let not_taken = lamp_stops::beyond_arm_stops(&matrix, &layout, &arm, target_j_per_m2);
    let mut lp_target = target_j_per_m2.to_vec();
    for &i in &not_taken {
        lp_target[i] = 0.0;
    }
    let solve = |matrix: &DoseMatrix, l: &lamp_stops::Layout, arm: &ArmPlan| {
        let problem = DwellProblem {
            matrix,
            target_j_per_m2: &lp_target,
            lower_bound_s: &l.lower_bound_s,
            upper_bound_s: &l.upper_bound_s,
            cost: &l.cost,
            couplings: &l.couplings,
            shortfall_price,
        };
        match settings.dosing {
            Dosing::Tiered => Ok(uvbot_optimize::solve_observed(
                &problem,
                &settings.lp,
                &observe,
            )?),
            Dosing::Uniform => {
                let groups: Vec<(usize, f64)> = l
                    .columns
                    .iter()
                    .map(|c| match *c {
                        Column::Segment(k) => (arm.segments[k].object, arm.segments[k].length_m()),
                        Column::Stop(k) => (scene.objects.len() + k, 1.0),
                    })
                    .collect();
                solve_grouped(&problem, &groups, &settings.lp, &observe)
            }
        }
    };
    let mut solution = solve(&matrix, &layout, &arm)?;
    // lamp-only stops the LP gives too little to be worth the drive are
    // dropped, and the rest solved again
    for _ in 0..lamp_stops::LAMP_STOP_ROUNDS {
        let Some((keep, stops)) = lamp_stops::drop_weak(&arm, &layout, &solution.dwell_s) else {
            break;
        };
        matrix = matrix.select_columns(&keep);
        layout = layout.select(&keep, &stops);
        arm.stops = stops.iter().map(|&k| arm.stops[k]).collect();
        solution = solve(&matrix, &layout, &arm)?;
    }
    if !not_taken.is_empty() {
        solution.unreachable_rows.extend(not_taken);
        solution.unreachable_rows.sort_unstable();
        solution.unreachable_rows.dedup();
    }
    Ok((solution, matrix, layout, arm))
}

/// The LP's columns: one per arm segment (the head's tubes moving along
/// it), then, with back lamps, one per stop (its whole time: the lamps
/// burn throughout, the arm's sweeps there fit inside it, and at most
/// `max_stop_dwell_s` more of the lamps alone).
pub(crate) fn columns_of(
    scene: &Scene,
    arm: &ArmPlan,
    head: &[uvbot_dose::Tube],
    back: &[uvbot_dose::Tube],
) -> lamp_stops::Layout {
    let robot = &scene.robot;
    let mut l = lamp_stops::Layout::default();
    for (k, s) in arm.segments.iter().enumerate() {
        l.emitters.push(Emitter {
            tubes_in_body: head.to_vec(),
            world_from_body_start: s.start,
            world_from_body_end: s.end,
        });
        l.columns.push(Column::Segment(k));
        // the head-speed cap and the joint speed limits are lower bounds on
        // the dwell, not clamps afterwards
        let lb = scene
            .standards
            .min_segment_dwell_s
            .max(s.length_m() / robot.max_head_speed_m_per_s)
            .max(s.joints.min_dwell_s);
        l.lower_bound_s.push(lb);
        l.upper_bound_s
            .push(scene.standards.max_segment_dwell_s.max(lb));
    }
    if back.is_empty() {
        return l;
    }
    l.cost = vec![SWEEP_COST; l.columns.len()];
    for (k, s) in arm.stops.iter().enumerate() {
        let parts: Vec<(usize, f64)> = arm
            .segments
            .iter()
            .enumerate()
            .filter(|(_, seg)| seg.stop == k)
            .map(|(j, _)| (j, 1.0))
            .collect();
        let lb: f64 = parts.iter().map(|&(j, _)| l.lower_bound_s[j]).sum();
        let ub: f64 = parts.iter().map(|&(j, _)| l.upper_bound_s[j]).sum();
        l.couplings.push(uvbot_optimize::Coupling {
            total: l.columns.len(),
            parts,
            cap_s: Some(scene.standards.max_stop_dwell_s),
        });
        l.emitters.push(Emitter::standing(
            back.to_vec(),
            s.pose.world_from_chassis(),
        ));
        l.columns.push(Column::Stop(k));
        l.cost.push(1.0);
        l.lower_bound_s.push(lb);
        l.upper_bound_s.push(ub + scene.standards.max_stop_dwell_s);
    }
    l
}
