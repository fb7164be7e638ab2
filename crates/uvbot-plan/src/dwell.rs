//! The LP's columns and its solve: one column per arm segment and per
//! stop, each point's target, and the solve with lamp-only stops pruned
//! ([`crate::lamp_stops`]).

use uvbot_arm::ArmPlan;
use uvbot_dose::{DoseMatrix, Emitter};
use uvbot_optimize::{DwellProblem, DwellSolution};
use uvbot_scene::Scene;
use uvbot_surface::SurfacePoints;

use crate::{
    lamp_stops, solve_grouped, spots, ArmObjects, Column, Dosing, PlanError, PlanSettings,
    Progress, SurfacePrice, SWEEP_COST,
};

/// Each point's dose target, J/m²: its own (tiered), or the hotspot
/// target on every target point (uniform).
pub(crate) fn point_targets(scene: &Scene, points: &SurfacePoints, dosing: Dosing) -> Vec<f64> {
    match dosing {
        Dosing::Tiered { .. } => points.points.iter().map(|p| p.target_j_per_m2).collect(),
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
    /// Whether each row is on a hotspot.
    pub hotspot: &'a [bool],
    /// Each row's share of its object's area, m².
    pub area_m2: &'a [f64],
    /// The points themselves (where spots aim).
    pub points: &'a SurfacePoints,
}

/// What Armbot-H may spend on a hotspot point only the back lamps of stops
/// for other objects (or of lamp-only stops) reach, minutes of lamp time
/// per m² brought to target: its target is soft at this price (or at the
/// plan's own surface price, if lower), so it is dosed where that is cheap
/// and left short, and listed, where it is not. Taking every such point on
/// at any cost (as Armbot-F, whose stops are all its own, does) takes hours
/// for a few per cent of the hotspot area; giving them all up loses points
/// where they are cheap (the figures at several prices: `BENCHMARKS.md`).
pub const BACK_LAMPS_HOTSPOT_PRICE_MIN_PER_M2: f64 = 600.0;

/// Solves the dwell-time LP; then drops the lamp-only stops it gives too
/// little to be worth the drive ([`lamp_stops`]), but none a hotspot point
/// needs ([`lamp_stops::keep_sole_reach`]), and solves it again on the
/// rest. The rows only lamp-only stops (or, for Armbot-H, the back lamps
/// of the other objects' stops) could dose are not taken on, and join the
/// unreachable rows; on hotspots they are taken on at a price
/// ([`BACK_LAMPS_HOTSPOT_PRICE_MIN_PER_M2`]).
pub(crate) fn solve_dwell(
    scene: &Scene,
    settings: &PlanSettings,
    goals: RowGoals,
    matrix: DoseMatrix,
    layout: lamp_stops::Layout,
    arm: ArmPlan,
    progress: &dyn Progress,
) -> Result<Solved, PlanError> {
    // a stop offered to Armbot-H on an object that is not a hotspot
    let offered = |arm: &ArmPlan, k: usize| {
        settings.policy.arm_objects == ArmObjects::Offered
            && arm.stops[k]
                .object
                .is_some_and(|o| !scene.objects[o].hotspot)
    };
    let taken = Taken::of(&matrix, &layout, &arm, &goals, &|k| offered(&arm, k));
    let lp = Lp {
        scene,
        settings,
        progress,
        shortfall_price: &taken.price,
    };
    let solution = lp.solve(&taken.target, &matrix, &layout, &arm, &[])?;
    let mut s = Solved {
        solution,
        matrix,
        layout,
        arm,
        shortfall_price: Vec::new(),
        lp_target_j_per_m2: Vec::new(),
    };
    drop_weak_stops(&lp, (&taken.target, goals.hotspot), &offered, &mut s)?;
    let mut not_taken = taken.not_taken.clone();
    s.lp_target_j_per_m2 = taken.target.clone();
    if settings.policy.spots() {
        let before = with_spots(&lp, &taken.target, goals.points, &mut s)?;
        for &i in &before {
            s.lp_target_j_per_m2[i] = 0.0;
        }
        not_taken.extend(before);
    }
    if !not_taken.is_empty() {
        let rows = &mut s.solution.unreachable_rows;
        rows.extend(not_taken);
        rows.sort_unstable();
        rows.dedup();
    }
    s.shortfall_price = taken.price;
    Ok(s)
}

/// Which rows the LP takes on, and at what: the targets (0 where not
/// taken), the shortfall prices (the plan's, and the priced hotspot
/// rows'), and the rows not taken on.
struct Taken {
    target: Vec<f64>,
    price: Vec<f64>,
    not_taken: Vec<usize>,
}

impl Taken {
    /// The rows not taken on stay unreachable, as without the stops that
    /// alone could reach them ([`not_taken`]); on hotspots they are taken
    /// at a price ([`BACK_LAMPS_HOTSPOT_PRICE_MIN_PER_M2`]).
    fn of(
        matrix: &DoseMatrix,
        layout: &lamp_stops::Layout,
        arm: &ArmPlan,
        goals: &RowGoals,
        offered: &dyn Fn(usize) -> bool,
    ) -> Taken {
        let (priced, not_taken): (Vec<usize>, Vec<usize>) =
            not_taken(matrix, layout, arm, goals, offered)
                .into_iter()
                .partition(|&i| goals.hotspot[i]);
        let mut target = goals.target_j_per_m2.to_vec();
        for &i in &not_taken {
            target[i] = 0.0;
        }
        let mut price = goals.shortfall_price.to_vec();
        if !priced.is_empty() {
            price.resize(target.len(), f64::INFINITY);
            for &i in &priced {
                let own = BACK_LAMPS_HOTSPOT_PRICE_MIN_PER_M2 * 60.0 * goals.area_m2[i]
                    / goals.target_j_per_m2[i];
                price[i] = price[i].min(own);
            }
        }
        Taken {
            target,
            price,
            not_taken,
        }
    }
}

/// The LP of a plan, to be solved over its matrix, columns and arm.
struct Lp<'a> {
    scene: &'a Scene,
    settings: &'a PlanSettings,
    progress: &'a dyn Progress,
    shortfall_price: &'a [f64],
}

impl Lp<'_> {
    /// Solves for `target` from the first working set `first` (each solve
    /// after the first starts from the rows that bound in the last one:
    /// they bind here too, mostly, and the rest of its working set was
    /// slack).
    fn solve(
        &self,
        target: &[f64],
        matrix: &DoseMatrix,
        l: &lamp_stops::Layout,
        arm: &ArmPlan,
        first: &[usize],
    ) -> Result<DwellSolution, PlanError> {
        let (scene, settings) = (self.scene, self.settings);
        let observe = |e: &uvbot_optimize::LpEvent| {
            if let uvbot_optimize::LpEvent::Iteration { .. } = e {
                self.progress.inc(1);
            }
        };
        let problem = DwellProblem {
            matrix,
            target_j_per_m2: target,
            lower_bound_s: &l.lower_bound_s,
            upper_bound_s: &l.upper_bound_s,
            cost: &l.cost,
            couplings: &l.couplings,
            shortfall_price: self.shortfall_price,
        };
        match settings.policy.dosing {
            Dosing::Tiered { .. } => Ok(uvbot_optimize::solve_from(
                &problem,
                &settings.lp,
                &observe,
                first,
            )?),
            Dosing::Uniform => {
                // one speed per object and aim: the head sweeps the paper's
                // rows at one speed, and each fallback aim's at its own
                let aims = uvbot_arm::sweep::aims(scene.robot.standoff_m);
                let aim_of = |a: &uvbot_arm::sweep::Aim| {
                    aims.iter().position(|b| b == a).unwrap_or(aims.len())
                };
                let per_object = aims.len() + 1;
                let groups: Vec<(usize, f64)> = l
                    .columns
                    .iter()
                    .map(|c| match *c {
                        Column::Segment(k) => {
                            let s = &arm.segments[k];
                            (s.object * per_object + aim_of(&s.aim), s.length_m())
                        }
                        Column::Stop(k) => (scene.objects.len() * per_object + k, 1.0),
                    })
                    .collect();
                solve_grouped(&problem, &groups, &settings.lp, &observe, first)
            }
        }
    }
}

/// Lamp-only and offered stops the LP gives too little to be worth the
/// drive are dropped (none a reached hotspot point needs); the offered
/// stops kept take their arm's lower bounds (it sweeps there, at least at
/// the head's speed cap); the rest is solved again, for a few rounds.
fn drop_weak_stops(
    lp: &Lp,
    (target, hotspot): (&[f64], &[bool]),
    offered: &dyn Fn(&ArmPlan, usize) -> bool,
    s: &mut Solved,
) -> Result<(), PlanError> {
    let mut settled = s.layout.lower_bound_s == s.layout.kept_lower_bound_s;
    for _ in 0..lamp_stops::LAMP_STOP_ROUNDS {
        let arm = &s.arm;
        let fallback_only = fallback_only_stops(arm, lp.scene.robot.standoff_m);
        let droppable =
            |k: usize| arm.stops[k].object.is_none() || offered(arm, k) || fallback_only[k];
        // rows the solution leaves below target (unreachable, or short at
        // their price): no stop is kept for them alone
        let unmet: Vec<usize> = (s.solution.unreachable_rows.iter())
            .chain(&s.solution.short_rows)
            .copied()
            .collect();
        let weak =
            lamp_stops::weak_stops(&s.layout, arm.stops.len(), &s.solution.dwell_s, &droppable)
                .and_then(|drop| {
                    let stop_of = |c: Column| match c {
                        Column::Stop(k) => k,
                        Column::Segment(j) => arm.segments[j].stop,
                    };
                    lamp_stops::keep_sole_reach(
                        (&s.layout, &s.matrix, &stop_of),
                        (target, hotspot, &unmet),
                        drop,
                    )
                });
        if weak.is_none() && settled {
            break;
        }
        if let Some(drop) = weak {
            (s.arm, s.layout, s.matrix) =
                lamp_stops::drop_stops(&s.arm, &s.layout, &s.matrix, &drop);
        }
        if !settled {
            s.layout.lower_bound_s = s.layout.kept_lower_bound_s.clone();
            settled = true;
        }
        s.solution = lp.solve(
            target,
            &s.matrix,
            &s.layout,
            &s.arm,
            &s.solution.binding_rows(),
        )?;
    }
    Ok(())
}

/// Spots offered to the LP ([`spots`]); they take on no point the rest
/// cannot dose: returns the rows unreachable before them, which stay so.
fn with_spots(
    lp: &Lp,
    target: &[f64],
    points: &SurfacePoints,
    s: &mut Solved,
) -> Result<Vec<usize>, PlanError> {
    let before = s.solution.unreachable_rows.clone();
    let mut spot_target = target.to_vec();
    for &i in &before {
        spot_target[i] = 0.0;
    }
    let mut kinematics = uvbot_arm::Arm::for_robot(&lp.scene.robot)?;
    kinematics.pose_margin_m = lp.settings.arm_pose_margin_m;
    let plan = spots::SpotPlan {
        scene: lp.scene,
        points,
        dose: &lp.settings.dose,
        kinematics: &kinematics,
        target_j_per_m2: &spot_target,
    };
    spots::offer_spots(
        &plan,
        (&mut s.solution, &mut s.arm, &mut s.layout, &mut s.matrix),
        &|m, l, a, first| lp.solve(&spot_target, m, l, a, first),
    )?;
    Ok(before)
}

/// What [`solve_dwell`] gives: the solution, and the matrix, columns and
/// arm plan without the stops it dropped.
pub(crate) struct Solved {
    pub solution: DwellSolution,
    pub matrix: DoseMatrix,
    pub layout: lamp_stops::Layout,
    pub arm: ArmPlan,
    /// The shortfall price of each row the LP was solved with (the plan's,
    /// and the priced hotspot rows'); empty: every target hard.
    pub shortfall_price: Vec<f64>,
    /// The targets the last LP was solved with (0 on rows not taken on).
    pub lp_target_j_per_m2: Vec<f64>,
}

/// For each stop, whether it has segments and all of them at a fallback
/// aim (the LP may leave it out, as an offered stop).
fn fallback_only_stops(arm: &ArmPlan, standoff_m: f64) -> Vec<bool> {
    let primary = uvbot_arm::sweep::Aim::straight(standoff_m);
    let (mut any, mut paper) = (vec![false; arm.stops.len()], vec![false; arm.stops.len()]);
    for s in &arm.segments {
        any[s.stop] = true;
        paper[s.stop] |= s.aim == primary;
    }
    any.iter().zip(&paper).map(|(&a, &p)| a && !p).collect()
}

/// The rows the LP does not take on, increasing. Lamp-only stops take on
/// no point the arm's stops cannot dose (a rail dosed from across the room
/// by the back lamps alone takes hours). Offered stops take on the hotspot
/// points their arm's sweeps reach, and nothing else the hotspots' own
/// stops cannot dose: a point only their back lamps reach, from across the
/// room, would take hours too.
fn not_taken(
    matrix: &DoseMatrix,
    layout: &lamp_stops::Layout,
    arm: &ArmPlan,
    goals: &RowGoals,
    offered: &dyn Fn(usize) -> bool,
) -> Vec<usize> {
    let target = goals.target_j_per_m2;
    let back_lamps_only = |k: usize| arm.stops[k].object.is_none() || offered(k);
    let lamp_only = |c: Column| matches!(c, Column::Stop(k) if arm.stops[k].object.is_none());
    let mut rows = lamp_stops::beyond_columns(matrix, layout, target, &lamp_only);
    if !(0..arm.stops.len()).any(offered) {
        return rows;
    }
    let back_lamps = |c: Column| matches!(c, Column::Stop(k) if back_lamps_only(k));
    let not_hotspot_work = |c: Column| match c {
        Column::Stop(k) => back_lamps_only(k),
        Column::Segment(j) => offered(arm.segments[j].stop),
    };
    let others = lamp_stops::beyond_columns(matrix, layout, target, &not_hotspot_work);
    let hot = lamp_stops::beyond_columns(matrix, layout, target, &back_lamps);
    rows.extend(others.into_iter().filter(|&i| !goals.hotspot[i]));
    rows.extend(hot.into_iter().filter(|&i| goals.hotspot[i]));
    rows.sort_unstable();
    rows.dedup();
    rows
}

/// The LP's columns: one per arm segment (the head's tubes moving along
/// it), then, with back lamps, one per stop (its whole time: the lamps
/// burn throughout, the arm's sweeps there fit inside it, and at most
/// `max_stop_dwell_s` more of the lamps alone). With `offered`, the
/// segments on objects that are not hotspots start at no lower bound
/// (the LP may leave their stops out), and take their own once their stop
/// is kept (`kept_lower_bound_s`).
pub(crate) fn columns_of(
    scene: &Scene,
    arm: &ArmPlan,
    head: &[uvbot_dose::Tube],
    back: &[uvbot_dose::Tube],
    offered: bool,
) -> lamp_stops::Layout {
    let robot = &scene.robot;
    let mut l = lamp_stops::Layout::default();
    // with no back lamps there are no stop columns to keep or drop
    let offered = offered && !back.is_empty();
    let primary = uvbot_arm::sweep::Aim::straight(robot.standoff_m);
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
        let optional = offered && !scene.objects[s.object].hotspot;
        // a fallback aim's pass starts at no lower bound, so that a stop
        // with nothing else may be left out; once its stop is kept the arm
        // sweeps it (the joints' motion runs through every segment there)
        let fallback = !back.is_empty() && s.aim != primary;
        l.lower_bound_s
            .push(if optional || fallback { 0.0 } else { lb });
        l.kept_lower_bound_s.push(lb);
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
        let kept_lb: f64 = parts.iter().map(|&(j, _)| l.kept_lower_bound_s[j]).sum();
        let ub: f64 = parts.iter().map(|&(j, _)| l.upper_bound_s[j]).sum();
        l.couplings.push(uvbot_optimize::Coupling {
            total: l.columns.len(),
            parts,
            cap_s: Some(scene.standards.max_stop_dwell_s),
        });
        l.emitters
            .push(Emitter::standing(back.to_vec(), s.pose.to_isometry()));
        l.columns.push(Column::Stop(k));
        l.cost.push(1.0);
        l.lower_bound_s.push(lb);
        l.kept_lower_bound_s.push(kept_lb);
        l.upper_bound_s.push(ub + scene.standards.max_stop_dwell_s);
    }
    l
}
