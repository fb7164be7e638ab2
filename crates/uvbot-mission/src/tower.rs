//! The Towerbot: its tubes, its fixed loop of stops, its mission.

use super::drive::Driven;
use super::*;

/// The tower's tubes in the chassis frame.
pub fn tower_tubes(t: &TowerSettings) -> Vec<Tube> {
    (0..t.tubes)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / t.tubes.max(1) as f64;
            t.lamp.tube(
                Point3::new(
                    t.ring_radius_m * a.cos(),
                    t.ring_radius_m * a.sin(),
                    t.tube_centre_height_m,
                ),
                Vector3::z_axis(),
            )
        })
        .collect()
}

/// The tower's stops: spread over the free floor by farthest-point sampling
/// from the start, among poses where the chassis can turn keeping the
/// room's clearance.
fn tower_stops(scene: &Scene, room: &Room, t: &TowerSettings) -> Vec<Pose2> {
    let g = room.grid();
    let mut cand: Vec<[f64; 2]> = Vec::new();
    let mut free = 0usize;
    for j in 0..room.map.height {
        for i in 0..room.map.width {
            let [x, y] = room.map.center(i, j);
            if !room.map.is_free(i, j) || !scene.floor_contains(x, y) {
                continue;
            }
            free += 1;
            if g.traversable(i, j)
                && room.field.at(i, j)
                    >= room.footprint.circumscribed_radius_m() + 2.0 * room.map.resolution_m
                && room.turnable(&Pose2::new(x, y, 0.0))
            {
                cand.push(room.map.center(i, j));
            }
        }
    }
    let area = free as f64 * room.map.resolution_m.powi(2);
    let k = ((area / t.floor_per_stop_m2).round() as usize).clamp(1, MAX_TOWER_STOPS);
    let reachable: Vec<[f64; 2]> = cand
        .into_iter()
        .step_by(3)
        .filter(|c| {
            room.map
                .cell_of(c[0], c[1])
                .is_some_and(|(i, j)| room.connected[j * room.map.width + i])
        })
        .collect();
    let mut chosen: Vec<[f64; 2]> = Vec::new();
    let mut d: Vec<f64> = reachable
        .iter()
        .map(|c| (c[0] - room.start.x_m).hypot(c[1] - room.start.y_m))
        .collect();
    for _ in 0..k {
        let Some((best, _)) = d.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else {
            break;
        };
        let c = reachable[best];
        chosen.push(c);
        for (q, dq) in reachable.iter().zip(d.iter_mut()) {
            *dq = dq.min((q[0] - c[0]).hypot(q[1] - c[1]));
        }
    }
    chosen
        .into_iter()
        .map(|c| Pose2::new(c[0], c[1], room.start.yaw_rad))
        .collect()
}

/// Most stops of the Towerbot's loop (its fixed path; the paper's has 3–4).
pub const MAX_TOWER_STOPS: usize = 64;

pub(super) fn run_tower(
    scene: &Scene,
    room: &Room,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Result<Mission, MissionError> {
    let t = &settings.tower;
    let stops = tower_stops(scene, room, t);
    let mut true_robot = SimulatedRobot::on_mission(scene, room, settings);
    let driven = drive_tour(room, &stops, settings, true_robot.as_mut(), progress);
    let (order, exact, drive_s) = (driven.order.clone(), driven.exact, driven.drive_s);
    let visited: Vec<Pose2> = order.iter().map(|&k| stops[k]).collect();
    let (emitters, dwell) = lit_loop(&visited, &order, &driven.missed, t);
    let (points, point_dose, cards) = tower_doses(scene, &emitters, &dwell, settings, progress)?;
    let cov = coverage(scene, &points, &point_dose, &cards);
    let uv = dwell.iter().sum::<f64>();
    let run = TowerRun {
        emitters: &emitters,
        order: &order,
        stops: &stops,
        dwell: &dwell,
        driven: &driven,
    };
    let (truth, safety) = match &true_robot {
        Some(tr) => at_truth(scene, &run, tr, &points, &cards, settings)?,
        None => (None, None),
    };
    let paused = safety.as_ref().map_or(0.0, |s| s.paused_s);
    let time = TimeBreakdown {
        arm_sweeping_s: 0.0,
        lamps_alone_s: uv,
        driving_s: drive_s,
        arm_transit_s: 0.0,
        paused_s: paused,
        skipped_s: safety.as_ref().map_or(0.0, |s| s.skipped_s),
    };
    Ok(Mission {
        energy: Energy {
            groups: vec![lamp_group("tower", t.tubes, t.lamp.uvc_flux_w, uv)],
            needed_j: energy_needed_j(&points),
        },
        robot: RobotKind::Towerbot,
        start: room.start,
        stop_uv_s: dwell.clone(),
        stops: visited,
        tour_exact: exact,
        missed_stops: driven.missed.iter().filter(|m| **m).count(),
        legs: driven.legs,
        time,
        object_time_s: Vec::new(),
        card_dose_j_per_m2: cards.clone(),
        coverage: cov,
        objects: object_verdicts(scene, &points, &point_dose),
        status: MissionStatus::Fixed,
        unreachable_points: 0,
        unreachable_by_object: Vec::new(),
        short_by_object: Vec::new(),
        unswept: Vec::new(),
        inaccessible_hotspots: inaccessible(scene, room, &uvbot_arm::Arm::for_robot(&scene.robot)?),
        points: points.points.len(),
        card_notes: card_notes(scene, &cards, None, 0),
        truth,
        safety,
        dose_cloud: Some(DoseCloud {
            unreachable: vec![false; points.points.len()],
            points,
            dose_j_per_m2: point_dose,
        }),
    })
}

/// The tower at each visited stop, and its time there: the fixed stop
/// time, none where the stop was never reached.
fn lit_loop(
    visited: &[Pose2],
    order: &[usize],
    missed: &[bool],
    t: &TowerSettings,
) -> (Vec<Emitter>, Vec<f64>) {
    let tubes = tower_tubes(t);
    let emitters = visited
        .iter()
        .map(|p| Emitter::standing(tubes.clone(), p.to_isometry()))
        .collect();
    let dwell = order
        .iter()
        .map(|&k| if missed[k] { 0.0 } else { t.stop_time_s })
        .collect();
    (emitters, dwell)
}

/// The loop at the true poses and, with people in the scene, the
/// interlock's account.
fn at_truth(
    scene: &Scene,
    run: &TowerRun,
    tr: &SimulatedRobot,
    points: &uvbot_surface::SurfacePoints,
    cards: &[f64],
    settings: &MissionSettings,
) -> Result<(Option<TruthOutcome>, Option<Safety>), MissionError> {
    Ok((
        Some(tower_truth(scene, run, tr, points, cards, settings)?),
        tower_safety(scene, run, tr, settings)?,
    ))
}

/// The Towerbot's loop as driven: one column per visited stop, in visiting
/// order.
struct TowerRun<'a> {
    /// The tower at each visited stop.
    emitters: &'a [Emitter],
    /// The stop of each column.
    order: &'a [usize],
    /// The loop's stops, as planned.
    stops: &'a [Pose2],
    /// Each column's time, s (0 where the stop was missed).
    dwell: &'a [f64],
    /// The tour.
    driven: &'a Driven,
}

/// The surface points, their doses and the cards' under the tower's fixed
/// times (every entry kept: no LP reads this matrix).
fn tower_doses(
    scene: &Scene,
    emitters: &[Emitter],
    dwell: &[f64],
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Result<(uvbot_surface::SurfacePoints, Vec<f64>, Vec<f64>), MissionError> {
    progress.stage("sampling surfaces", 1);
    let points = uvbot_surface::sample_scene(scene);
    progress.finish();
    progress.stage("tower doses", points.points.len() as u64);
    let dose = DoseMatrixSettings {
        relative_drop: 0.0,
        ..settings.plan.dose.clone()
    };
    let (m, _) = DoseMatrix::assemble(
        &points.positions(),
        &points.normals(),
        emitters,
        scene,
        &dose,
        &|n| progress.inc(n),
    )?;
    progress.finish();
    let point_dose = m.mul(dwell);
    let cards = uvbot_plan::card_doses(scene, emitters, dwell, &settings.plan.dose)?;
    Ok((points, point_dose, cards))
}

/// The cards and area where the tower truly stood.
fn tower_truth(
    scene: &Scene,
    run: &TowerRun,
    tr: &SimulatedRobot,
    points: &uvbot_surface::SurfacePoints,
    cards: &[f64],
    settings: &MissionSettings,
) -> Result<TruthOutcome, MissionError> {
    super::truth::evaluate(
        scene,
        &super::truth::Evaluation {
            emitters: run.emitters,
            column_stop: run.order,
            planned: run.stops,
            parked: &run.driven.parked,
            dwell: run.dwell,
            uv_s: run.dwell.iter().sum::<f64>(),
            planned_cards: cards,
            with_margin: false,
            points,
            planned_dose: None,
        },
        &settings.plan.dose,
        tr.summary(),
        settings.localization_seed,
    )
}

/// The interlock's account when people walk in (none in an empty scene).
fn tower_safety(
    scene: &Scene,
    run: &TowerRun,
    tr: &SimulatedRobot,
    settings: &MissionSettings,
) -> Result<Option<Safety>, MissionError> {
    if scene.people.is_empty() {
        return Ok(None);
    }
    let actual: Vec<Option<Pose2>> = run
        .driven
        .parked
        .iter()
        .map(|p| p.map(|q| q.truth.pose()))
        .collect();
    let true_emitters = super::truth::moved_emitters(run.emitters, run.order, run.stops, &actual);
    let mut lamps: Vec<super::interlock::StopLamps> = run
        .stops
        .iter()
        .map(|_| super::interlock::StopLamps {
            back: None,
            arm: Vec::new(),
            uv_s: 0.0,
            after_s: 0.0,
        })
        .collect();
    for (c, &k) in run.order.iter().enumerate() {
        lamps[k].back = Some((c, true_emitters[c].clone()));
        lamps[k].uv_s = run.dwell[c];
    }
    Ok(Some(super::interlock::run_interlock(
        scene,
        &tr.map,
        tr.lidar,
        &super::interlock::Timeline {
            legs: &run.driven.legs,
            lamps: &lamps,
            parked: &run.driven.parked,
            true_emitters: &true_emitters,
            dwell: run.dwell,
        },
        &settings.plan.dose,
        &settings.interlock,
        settings.localization_seed,
    )?))
}
