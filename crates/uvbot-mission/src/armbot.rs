//! Armbot-H and Armbot-F: plan, drive the tour (on the estimate, the true
//! robot beside it), evaluate at the planned and at the true poses.

use super::*;

pub(super) fn run_armbot(
    scene: &Scene,
    room: &Room,
    robot: RobotKind,
    settings: &MissionSettings,
    shared: Option<&uvbot_plan::Assembly>,
    progress: &dyn Progress,
) -> Result<Mission, MissionError> {
    let (plan, plan_settings) = plan_for(scene, room, robot, settings, shared, progress)?;
    let kinematics = uvbot_arm::Arm::for_robot(&scene.robot)?;
    let c = carry_out(
        scene,
        Rooms::same(room),
        &plan,
        &kinematics,
        settings,
        progress,
    );
    let any_missed = c.driven.missed.iter().any(|m| *m);
    let (point_dose, card_dose) = delivered(scene, &plan, &c.dwell, any_missed, &plan_settings)?;
    let judged = Judged {
        card_dose: &card_dose,
        points: &plan.points,
        planned_dose: Some(&point_dose),
        dose: &plan_settings.dose,
    };
    let (truth, safety) = match at_the_true_pose(scene, &plan, &c, &kinematics, &judged, settings)?
    {
        Some((truth, safety)) => (Some(truth), safety),
        None => (None, None),
    };
    let time = c.time(&plan, safety.as_ref());
    let order = &c.driven.order;
    let missed = &c.driven.missed;
    Ok(Mission {
        energy: arm_energy(scene, &plan, time.arm_sweeping_s, time.uv_s()),
        robot,
        start: room.start,
        stops: order.iter().map(|&k| c.stops[k]).collect(),
        stop_uv_s: order.iter().map(|&k| c.at_stop[k]).collect(),
        tour_exact: c.driven.exact,
        missed_stops: order.iter().filter(|&&k| missed[k]).count(),
        object_time_s: object_time(scene, &plan, &c.dwell),
        card_dose_j_per_m2: card_dose.clone(),
        coverage: coverage(scene, &plan.points, &point_dose, &card_dose),
        objects: object_verdicts(scene, &plan.points, &point_dose),
        status: MissionStatus::Planned(plan.solution.status.clone()),
        unreachable_points: plan.solution.unreachable_rows.len(),
        unswept: unswept(scene, &plan),
        unreachable_by_object: count_by_object(
            scene,
            &plan.points,
            &plan.solution.unreachable_rows,
        ),
        short_by_object: count_by_object(scene, &plan.points, &plan.solution.short_rows),
        inaccessible_hotspots: inaccessible(scene, room, &kinematics),
        points: plan.points.points.len(),
        card_notes: card_notes(
            scene,
            &card_dose,
            Some(&plan),
            missed.iter().filter(|m| **m).count(),
        ),
        truth,
        safety,
        time,
        legs: c.driven.legs,
        dose_cloud: Some(dose_cloud(&plan, point_dose)),
    })
}

/// The robot's plan with its own policy: from the shared assembly when
/// there is one.
fn plan_for(
    scene: &Scene,
    room: &Room,
    robot: RobotKind,
    settings: &MissionSettings,
    shared: Option<&uvbot_plan::Assembly>,
    progress: &dyn Progress,
) -> Result<(uvbot_plan::Plan, PlanSettings), MissionError> {
    let Some(plan_settings) = settings.plan_in(robot, room) else {
        return Err(MissionError::NotAnArmRobot(robot));
    };
    let plan = match shared {
        Some(a) => uvbot_plan::plan_assembled(scene, &plan_settings, a.clone(), progress)?,
        None => uvbot_plan::plan_where(scene, &plan_settings, &|p| room.admissible(p), progress)?,
    };
    Ok((plan, plan_settings))
}

/// The doses on the points and cards as carried out: the plan's own, or,
/// with stops missed, those of the dwell left.
fn delivered(
    scene: &Scene,
    plan: &uvbot_plan::Plan,
    dwell: &[f64],
    any_missed: bool,
    plan_settings: &PlanSettings,
) -> Result<(Vec<f64>, Vec<f64>), MissionError> {
    Ok(if any_missed {
        (
            plan.matrix.mul(dwell),
            uvbot_plan::card_doses(scene, &plan.emitters, dwell, &plan_settings.dose)?,
        )
    } else {
        (
            plan.point_dose_j_per_m2.clone(),
            plan.card_dose_j_per_m2.clone(),
        )
    })
}

/// The arm's sweeping time per object (objects with any), s.
fn object_time(scene: &Scene, plan: &uvbot_plan::Plan, dwell: &[f64]) -> Vec<(String, f64)> {
    let mut per_object = vec![0.0; scene.objects.len()];
    for (c, col) in plan.columns.iter().enumerate() {
        if let uvbot_plan::Column::Segment(k) = col {
            per_object[plan.arm.segments[*k].object] += dwell[c];
        }
    }
    scene
        .objects
        .iter()
        .zip(&per_object)
        .filter(|(_, t)| **t > 0.0)
        .map(|(o, t)| (o.id.clone(), *t))
        .collect()
}

/// The head's and back lamps' light against what the targets need.
fn arm_energy(scene: &Scene, plan: &uvbot_plan::Plan, sweeping_s: f64, uv_s: f64) -> Energy {
    let r = &scene.robot;
    let head = uvbot_dose::LampSpec {
        length_m: r.head_lamp.length_m,
        uvc_flux_w: r.head_lamp.uvc_flux_w,
    };
    let head_tubes = uvbot_dose::head_tubes(head, r.head_spacing_m).len();
    Energy {
        groups: vec![
            lamp_group("head", head_tubes, r.head_lamp.uvc_flux_w, sweeping_s),
            lamp_group("back", r.back_lamp_count, r.back_lamp.uvc_flux_w, uv_s),
        ],
        needed_j: energy_needed_j(&plan.points),
    }
}

/// What the arm's sweep leaves out: `(object id, reason, segments)`.
fn unswept(scene: &Scene, plan: &uvbot_plan::Plan) -> Vec<(String, String, usize)> {
    plan.arm
        .unswept
        .iter()
        .map(|u| {
            (
                scene.objects[u.object].id.clone(),
                u.reason.describe().to_string(),
                u.segments,
            )
        })
        .collect()
}

/// Every surface point and its dose, for the dose cloud.
fn dose_cloud(plan: &uvbot_plan::Plan, dose_j_per_m2: Vec<f64>) -> DoseCloud {
    let mut unreachable = vec![false; plan.points.points.len()];
    for &r in &plan.solution.unreachable_rows {
        unreachable[r] = true;
    }
    DoseCloud {
        unreachable,
        points: plan.points.clone(),
        dose_j_per_m2,
    }
}

/// A plan's stops driven to (on the estimate, the true robot beside it,
/// when localization is on), with each column's dwell as carried out.
pub(super) struct Carried {
    /// The planned stop poses.
    pub(super) stops: Vec<Pose2>,
    /// The true robot, when localization is simulated.
    pub(super) true_robot: Option<SimulatedRobot>,
    /// The tour as driven.
    pub(super) driven: super::drive::Driven,
    /// Each column's dwell, 0 at stops not reached, s.
    pub(super) dwell: Vec<f64>,
    /// Lamps-on time per stop, s.
    pub(super) at_stop: Vec<f64>,
    /// Arm transit per stop, s.
    pub(super) transit_at: Vec<f64>,
}

impl Carried {
    /// The mission's time, by part: the arm sweeps inside the stops'
    /// lamps-on time, the back lamps burn alone for the rest of it.
    pub(super) fn time(&self, plan: &uvbot_plan::Plan, safety: Option<&Safety>) -> TimeBreakdown {
        let uv: f64 = self.at_stop.iter().sum();
        let sweeping = sweeping_s(plan, &self.dwell);
        TimeBreakdown {
            arm_sweeping_s: sweeping,
            lamps_alone_s: (uv - sweeping).max(0.0),
            driving_s: self.driven.drive_s,
            arm_transit_s: self.transit_at.iter().sum(),
            paused_s: safety.map_or(0.0, |s| s.paused_s),
            skipped_s: safety.map_or(0.0, |s| s.skipped_s),
        }
    }
}

/// Drives a plan's tour in `room` and lights what was reached.
pub(super) fn carry_out(
    scene: &Scene,
    rooms: Rooms,
    plan: &uvbot_plan::Plan,
    kinematics: &uvbot_arm::Arm,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Carried {
    let stops: Vec<Pose2> = plan.arm.stops.iter().map(|s| s.pose).collect();
    let mut true_robot = SimulatedRobot::on_mission(scene, rooms.world, settings);
    let driven = drive_tour(rooms.nav, &stops, settings, true_robot.as_mut(), progress);
    // a stop the robot never reached disinfects nothing: its columns
    // are off in what is evaluated
    let column_stop = column_stops(plan);
    let dwell: Vec<f64> = plan
        .solution
        .dwell_s
        .iter()
        .zip(&column_stop)
        .map(|(&d, &k)| if driven.missed[k] { 0.0 } else { d })
        .collect();
    let at_stop = lamps_on_per_stop(plan, &dwell);
    let transit_at = transit_per_stop(scene, plan, kinematics, &driven.missed);
    Carried {
        stops,
        true_robot,
        driven,
        dwell,
        at_stop,
        transit_at,
    }
}

/// The stop of each column.
pub(super) fn column_stops(plan: &uvbot_plan::Plan) -> Vec<usize> {
    plan.columns
        .iter()
        .map(|c| match *c {
            uvbot_plan::Column::Stop(k) => k,
            uvbot_plan::Column::Segment(j) => plan.arm.segments[j].stop,
        })
        .collect()
}

/// The arm sweeps inside the stops' time; the rest of it the back lamps
/// burn alone.
pub(super) fn sweeping_s(plan: &uvbot_plan::Plan, dwell: &[f64]) -> f64 {
    plan.columns
        .iter()
        .zip(dwell)
        .filter(|(c, _)| matches!(c, uvbot_plan::Column::Segment(_)))
        .map(|(_, d)| d)
        .sum()
}

/// Lamps-on time per stop: the stop column where there is one (the arm
/// sweeps inside it), else the arm's dwell there.
fn lamps_on_per_stop(plan: &uvbot_plan::Plan, dwell: &[f64]) -> Vec<f64> {
    let mut at_stop = vec![0.0; plan.arm.stops.len()];
    let has_stops = plan
        .columns
        .iter()
        .any(|c| matches!(c, uvbot_plan::Column::Stop(_)));
    for (c, col) in plan.columns.iter().enumerate() {
        match *col {
            uvbot_plan::Column::Stop(k) => at_stop[k] = dwell[c],
            uvbot_plan::Column::Segment(j) if !has_stops => {
                at_stop[plan.arm.segments[j].stop] += dwell[c]
            }
            uvbot_plan::Column::Segment(_) => {}
        }
    }
    at_stop
}

/// Arm transit per stop: between consecutive segments at the same stop, in
/// joint space with every joint at most at its speed limit (and the head no
/// faster than its cap); none at stops not reached.
fn transit_per_stop(
    scene: &Scene,
    plan: &uvbot_plan::Plan,
    kinematics: &uvbot_arm::Arm,
    missed: &[bool],
) -> Vec<f64> {
    let v = scene.robot.max_head_speed_m_per_s;
    let mut transit_at = vec![0.0; plan.arm.stops.len()];
    for w in plan.arm.segments.windows(2) {
        if w[0].stop == w[1].stop && !missed[w[0].stop] {
            let gap = (w[1].start.translation.vector - w[0].end.translation.vector).norm();
            transit_at[w[0].stop] += (gap / v).max(kinematics.path_transit_s(
                &w[0].joints.q_end(),
                &w[1].joints.approach,
                &w[1].joints.q_start(),
            ));
        }
    }
    transit_at
}

/// What a mission is judged on at the true poses.
pub(super) struct Judged<'a> {
    /// The cards' doses at the planned poses, J/m².
    pub(super) card_dose: &'a [f64],
    /// The sampled surface.
    pub(super) points: &'a uvbot_surface::SurfacePoints,
    /// Its dose at the planned poses, when known, J/m².
    pub(super) planned_dose: Option<&'a [f64]>,
    /// The dose model.
    pub(super) dose: &'a DoseMatrixSettings,
}

/// The mission carried out as `c` at the true poses (cards, area, margin,
/// on `scene` and the surface of `j`) and, with people in the scene, the
/// interlock's account; `None` when the true robot is not simulated.
pub(super) fn at_the_true_pose(
    scene: &Scene,
    plan: &uvbot_plan::Plan,
    c: &Carried,
    kinematics: &uvbot_arm::Arm,
    j: &Judged,
    settings: &MissionSettings,
) -> Result<Option<(TruthOutcome, Option<Safety>)>, MissionError> {
    let Some(t) = &c.true_robot else {
        return Ok(None);
    };
    let (stops, driven, dwell) = (&c.stops, &c.driven, &c.dwell);
    let column_stop = column_stops(plan);
    let uv: f64 = c.at_stop.iter().sum();
    let mut truth = truth::evaluate(
        scene,
        &truth::Evaluation {
            emitters: &plan.emitters,
            column_stop: &column_stop,
            planned: stops,
            parked: &driven.parked,
            dwell,
            uv_s: uv,
            planned_cards: j.card_dose,
            with_margin: true,
            points: j.points,
            planned_dose: j.planned_dose,
        },
        j.dose,
        t.summary(),
        settings.localization_seed,
    )?;
    let actual: Vec<Option<Pose2>> = driven
        .parked
        .iter()
        .map(|p| p.map(|q| q.truth.pose()))
        .collect();
    truth.arm = crate::arm_truth::arm_at_truth(scene, plan, kinematics, &actual);
    if scene.people.is_empty() {
        return Ok(Some((truth, None)));
    }
    let true_emitters = truth::moved_emitters(&plan.emitters, &column_stop, stops, &actual);
    let lamps = interlock::arm_lamps(
        &plan.columns,
        &column_stop,
        &true_emitters,
        dwell,
        &c.at_stop,
        &c.transit_at,
    );
    let safety = interlock::run_interlock(
        scene,
        &t.map,
        t.lidar,
        &interlock::Timeline {
            legs: &driven.legs,
            lamps: &lamps,
            parked: &driven.parked,
            true_emitters: &true_emitters,
            dwell,
        },
        j.dose,
        &settings.interlock,
        settings.localization_seed,
    )?;
    Ok(Some((truth, Some(safety))))
}

/// How many of `rows` fall on each object, by object id (objects with any).
fn count_by_object(
    scene: &Scene,
    points: &uvbot_surface::SurfacePoints,
    rows: &[usize],
) -> Vec<(String, usize)> {
    let mut n = vec![0usize; scene.objects.len()];
    for &r in rows {
        n[points.points[r].object as usize] += 1;
    }
    scene
        .objects
        .iter()
        .zip(n)
        .filter(|(_, k)| *k > 0)
        .map(|(o, k)| (o.id.clone(), k))
        .collect()
}
