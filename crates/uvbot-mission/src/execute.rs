//! A plan carried out in the true room. The plan may have been made on what
//! the robot perceived (belief: `compare --perceive` plans on the perceived
//! scene); the tour is driven on the room the robot believes, the true robot
//! moves in the true one, the lamps are lit where it got to, and everything
//! is scored on the truth.

use super::armbot::{at_the_true_pose, carry_out, Judged};
use super::*;
use uvbot_sim::card_coverage;

/// A plan driven and lit in the true room.
#[derive(Debug, Clone, Serialize)]
pub struct Execution {
    /// The legs, start → stops → start.
    pub legs: Vec<LegSummary>,
    /// The plan's stops.
    pub stops: usize,
    /// Stops never reached: nothing is lit there.
    pub missed_stops: usize,
    /// Each column's dwell as carried out (0 at stops missed), s.
    #[serde(skip)]
    pub dwell_s: Vec<f64>,
    /// Where ET goes.
    pub time: TimeBreakdown,
    /// The true room's cards at the planned poses (stops reached only).
    pub cards: CardCoverage,
    /// With localization simulated: the cards and area at the true poses.
    pub truth: Option<TruthOutcome>,
}

impl Execution {
    /// ET, s.
    pub fn execution_time_s(&self) -> f64 {
        self.time.execution_time_s()
    }

    /// Legs that ended at their goal.
    pub fn legs_reached(&self) -> usize {
        self.legs
            .iter()
            .filter(|l| l.status == LegStatus::Reached)
            .count()
    }
}

/// Carries `plan` out in the true room (`truth`, its sampled `points`):
/// the robot drives on `rooms.nav` (what it has: the map it localizes on
/// and what it perceived), the true robot moves in `rooms.world` and the
/// lamps are lit where it got to; everything is scored on the truth. The
/// same driving, lighting and evaluation as a mission of `plan`'s robot,
/// with the plan taken as given.
pub fn execute(
    truth: &Scene,
    rooms: Rooms,
    plan: &uvbot_plan::Plan,
    points: &uvbot_surface::SurfacePoints,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Result<Execution, MissionError> {
    let kinematics = uvbot_arm::Arm::for_robot(&truth.robot)?;
    let c = carry_out(truth, rooms, plan, &kinematics, settings, progress);
    let card_dose = uvbot_plan::card_doses(truth, &plan.emitters, &c.dwell, &settings.plan.dose)?;
    let judged = Judged {
        card_dose: &card_dose,
        points,
        planned_dose: None,
        dose: &settings.plan.dose,
    };
    let (outcome, safety) = match at_the_true_pose(truth, plan, &c, &kinematics, &judged, settings)?
    {
        Some((o, s)) => (Some(o), s),
        None => (None, None),
    };
    let time = c.time(plan, safety.as_ref());
    Ok(Execution {
        stops: c.stops.len(),
        missed_stops: c.driven.missed.iter().filter(|m| **m).count(),
        legs: c.driven.legs,
        dwell_s: c.dwell,
        time,
        cards: card_coverage(truth, &card_dose),
        truth: outcome,
    })
}

/// Where the robot came to rest at a place it reached: truly,
/// and by its estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Arrival {
    /// The true pose.
    pub truth: TruePose,
    /// The robot's estimate (the true pose with localization off).
    pub estimate: EstimatedPose,
}

/// A tour through given places, driven in the true room from its start and
/// back.
#[derive(Debug, Clone, Serialize)]
pub struct Tour {
    /// Visiting order (indices into the places).
    pub order: Vec<usize>,
    /// The legs, start → places → start.
    pub legs: Vec<LegSummary>,
    /// Driving time, s.
    pub drive_s: f64,
    /// Per place: where the robot came to rest, or `None` when it never got
    /// there.
    #[serde(skip)]
    pub arrivals: Vec<Option<Arrival>>,
}

/// Drives through `places` in the true room (e.g. a survey's), the same way
/// a mission drives its stops: ordered by the tour solver, driven on
/// `rooms.nav` (on the estimate with localization on) while the true robot
/// moves in `rooms.world`.
pub fn drive_through(
    truth: &Scene,
    rooms: Rooms,
    places: &[Pose2],
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Tour {
    let mut true_robot = SimulatedRobot::on_mission(truth, rooms.world, settings);
    let driven = drive_tour(rooms.nav, places, settings, true_robot.as_mut(), progress);
    let mut arrivals: Vec<Option<Arrival>> = driven
        .parked
        .iter()
        .map(|p| {
            p.map(|q| Arrival {
                truth: q.truth,
                estimate: q.estimate,
            })
        })
        .collect();
    if true_robot.is_none() {
        // belief is truth: where each leg ended
        for l in &driven.legs {
            if l.to > 0 && l.status == LegStatus::Reached {
                let end = TruePose::new(l.end);
                arrivals[l.to - 1] = Some(Arrival {
                    truth: end,
                    estimate: end.as_perfect_estimate(),
                });
            }
        }
    }
    Tour {
        order: driven.order,
        legs: driven.legs,
        drive_s: driven.drive_s,
        arrivals,
    }
}
