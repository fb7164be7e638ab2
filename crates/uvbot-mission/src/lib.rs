//! A whole disinfection mission of one robot in one room: the map, the
//! stops, their order, the driving (simulated), the UV time, and the
//! evaluation on the dosimeter cards and on every surface point.
//!
//! The three robots of the paper ([`RobotKind`]) run on the same scene,
//! dose model and cards:
//! - **Armbot-H**: the arm sweeps hotspot objects (22 mJ/cm²); the rest is
//!   dosed to 5 mJ/cm² by the back lamps and the arm's incidental light, all
//!   dwell times in one LP.
//! - **Armbot-F**: the arm sweeps every object at the hotspot standard, one
//!   constant head speed per object.
//! - **Towerbot**: no arm; four 15 W tubes on a tower, a fixed loop of stops
//!   through the room's free space, a fixed time at each.
//!
//! Execution time ET = UV time + driving time (simulated DWA legs) + arm
//! transit between segments at the head-speed limit.
#![warn(missing_docs)]

use serde::Serialize;
use uvbot_core::{EstimatedPose, Point3, Pose2, TruePose, Vector3};
use uvbot_dose::{DoseMatrix, DoseMatrixSettings, Emitter, LampSpec, Tube};
use uvbot_map::{DistanceField, Footprint, GridMap, RasterSettings};
use uvbot_nav::astar::{cost_field, NavGrid};
use uvbot_nav::dwa::{drive, DwaSettings, LegStatus};
use uvbot_nav::tour::{self, TourSettings};
use uvbot_scene::Scene;

use uvbot_plan::{ArmObjects, LampStops, PlanError, PlanSettings, Policy, Progress, Spots};

mod arm_truth;
mod armbot;
mod belief;
mod cards;
mod drive;
mod error;
mod execute;
mod interlock;
pub mod oracle;
mod outcome;
pub mod prepare;
mod record;
mod room;
pub mod survey;
mod tower;
mod truth;

use armbot::run_armbot;
use belief::SimulatedRobot;
use cards::{card_notes, coverage, object_verdicts};
use drive::drive_tour;
use outcome::{energy_needed_j, lamp_group};
use room::inaccessible;
use tower::run_tower;

pub use arm_truth::ArmAtTruth;
pub use belief::LocalizationStats;
pub use drive::LEG_ATTEMPTS;
pub use error::MissionError;
pub use execute::{drive_through, execute, Arrival, Execution, Tour};
pub use interlock::{InterlockSettings, PersonSafety, Safety, EXPOSURE_LIMIT_J_PER_M2};
pub use outcome::{
    CardNote, CardWhy, Coverage, DoseCloud, Energy, LampGroup, LegSummary, Mission, MissionStatus,
    ObjectVerdict, TimeBreakdown,
};
pub use prepare::{Move, Preparation};
pub use record::MissionRecord;
pub use room::{Access, Room, Rooms};
pub use tower::{tower_tubes, MAX_TOWER_STOPS};
pub use truth::{AreaAtTruth, TruthOutcome, AREA_SAMPLE, MARGIN_DRAWS, MAX_MARGIN};
pub use uvbot_sim::CardCoverage;

/// The robots compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RobotKind {
    /// The paper's system: hotspot-aware arm dosing, one joint LP.
    ArmbotH,
    /// Uniform arm dosing of every object, no tiers.
    ArmbotF,
    /// A lamp tower on a fixed path with fixed times.
    Towerbot,
}

impl RobotKind {
    /// The three, in the paper's table order.
    pub const ALL: [RobotKind; 3] = [RobotKind::Towerbot, RobotKind::ArmbotF, RobotKind::ArmbotH];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            RobotKind::ArmbotH => "Armbot-H",
            RobotKind::ArmbotF => "Armbot-F",
            RobotKind::Towerbot => "Towerbot",
        }
    }
}

/// The tower of the Towerbot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TowerSettings {
    /// Tubes on the tower. Default 4 (the paper).
    pub tubes: usize,
    /// Each tube: default Philips 15 W (4.0 W UV-C over 0.437 m).
    pub lamp: LampSpec,
    /// Height of the tubes' centres, m. Default 1.0.
    pub tube_centre_height_m: f64,
    /// Radius of the ring of tubes around the tower axis, m. Default 0.1.
    pub ring_radius_m: f64,
    /// Time at each stop, s. Default 900 (the operators' fixed time).
    pub stop_time_s: f64,
    /// Free floor per stop, m² (the number of stops). Default 5.
    pub floor_per_stop_m2: f64,
}

impl Default for TowerSettings {
    fn default() -> Self {
        TowerSettings {
            tubes: 4,
            lamp: LampSpec::PHILIPS_15W,
            tube_centre_height_m: 1.0,
            ring_radius_m: 0.1,
            stop_time_s: 900.0,
            floor_per_stop_m2: 5.0,
        }
    }
}

/// Settings of a mission.
#[derive(Debug, Clone)]
pub struct MissionSettings {
    /// How plans are made (dose matrix, LP, prices, aims). The missions'
    /// robots plan with their own policies (`armbot_h`, `armbot_f`); this
    /// one's is for plans of no robot of the paper's (`compare --perceive`).
    pub plan: PlanSettings,
    /// What Armbot-H does with its arm and lamps. Default
    /// [`Policy::armbot_h`], lamp-only stops offered, no spots.
    pub armbot_h: Policy,
    /// What Armbot-F does. Default [`Policy::armbot_f`], lamp-only stops
    /// offered.
    pub armbot_f: Policy,
    /// The controller.
    pub dwa: DwaSettings,
    /// The tour solver.
    pub tour: TourSettings,
    /// The Towerbot.
    pub tower: TowerSettings,
    /// Every how many control steps a leg's trajectory records a pose.
    /// Default 5 (every 0.5 s at the default 10 Hz); 1 records every step.
    pub trajectory_every: usize,
    /// The robot's localization: with it (the default) the controller acts
    /// on its estimate and doses are also evaluated at the true poses; with
    /// `None` belief is truth.
    pub localization: Option<uvbot_localize::OnboardSettings>,
    /// Seed of the sensors' and filters' draws. Default 1.
    pub localization_seed: u64,
    /// The UV interlock (acts with localization on and people in the scene).
    pub interlock: InterlockSettings,
    /// The collision monitor on the scanners (the front one and the
    /// interlock's `rear_lidar`), with localization on. Default on;
    /// `None`: the robot trusts its estimate alone.
    pub monitor: Option<uvbot_nav::monitor::MonitorSettings>,
}

impl Default for MissionSettings {
    fn default() -> Self {
        MissionSettings {
            plan: PlanSettings::default(),
            armbot_h: Policy::armbot_h(LampStops::Offered, Spots::Off),
            armbot_f: Policy::armbot_f(LampStops::Offered),
            dwa: DwaSettings::default(),
            tour: TourSettings::default(),
            tower: TowerSettings::default(),
            trajectory_every: 5,
            localization: Some(uvbot_localize::OnboardSettings::default()),
            localization_seed: 1,
            interlock: InterlockSettings::default(),
            monitor: Some(uvbot_nav::monitor::MonitorSettings::default()),
        }
    }
}

impl MissionSettings {
    /// The plan settings of an arm robot in `room`: [`MissionSettings::plan`]
    /// with its policy, the arm keeping the room's clearance
    /// ([`Room::clearance_m`]: the base stands where localization puts it,
    /// within about that of the plan); `None` for the Towerbot, which does
    /// not plan.
    pub fn plan_in(&self, robot: RobotKind, room: &Room) -> Option<PlanSettings> {
        let policy = match robot {
            RobotKind::ArmbotH => self.armbot_h,
            RobotKind::ArmbotF => self.armbot_f,
            RobotKind::Towerbot => return None,
        };
        Some(PlanSettings {
            policy,
            arm_pose_margin_m: room.clearance_m(),
            ..self.plan.clone()
        })
    }
}

/// Runs one robot's mission.
pub fn run(
    scene: &Scene,
    room: &Room,
    robot: RobotKind,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Result<Mission, MissionError> {
    match robot {
        RobotKind::Towerbot => run_tower(scene, room, settings, progress),
        RobotKind::ArmbotH | RobotKind::ArmbotF => {
            run_armbot(scene, room, robot, settings, None, progress)
        }
    }
}

/// The missions of all three robots ([`RobotKind::ALL`]), each as [`run`]
/// gives it; the arm's sweeps of every target object, the stops and the
/// dose matrix are made once and shared by both arm robots (Armbot-H is
/// offered every object's stops: its columns are Armbot-F's).
pub fn run_all(
    scene: &Scene,
    room: &Room,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Result<Vec<Mission>, MissionError> {
    // the sweeps of every target object, with Armbot-F's lamp-only stops;
    // Armbot-H's stops are these (ArmObjects::Offered)
    let all = PlanSettings {
        policy: Policy {
            arm_objects: ArmObjects::All,
            ..settings.armbot_f
        },
        arm_pose_margin_m: room.clearance_m(),
        ..settings.plan.clone()
    };
    let targets = uvbot_plan::arm_targets(scene, &all);
    progress.stage(
        "planning sweeps and stops (both arm robots)",
        targets.len() as u64,
    );
    let mut kinematics = uvbot_arm::Arm::for_robot(&scene.robot)?;
    kinematics.fallback_aims = !settings.plan.paper_aim_only;
    kinematics.pose_margin_m = room.clearance_m();
    let sweeps =
        uvbot_arm::plan_sweeps_where(scene, &kinematics, &targets, &|p| room.admissible(p));
    progress.finish();
    let assembly = uvbot_plan::assemble(
        scene,
        &all,
        &|p| room.admissible(p),
        Some(&sweeps),
        progress,
    )?;
    // an assembly holds its lamp-only stops: shared only when both robots
    // are offered the same
    let shared =
        (settings.armbot_h.lamp_stops == settings.armbot_f.lamp_stops).then_some(&assembly);
    // the three missions are independent (each its own seeded sensors and
    // filters): they run side by side, each stage of theirs unseen, one
    // step of this stage each as it ends; the order is RobotKind::ALL's
    progress.stage(
        "the robots' missions (plan, drive, evaluate; side by side)",
        RobotKind::ALL.len() as u64,
    );
    use rayon::prelude::*;
    let missions = RobotKind::ALL
        .par_iter()
        .map(|&robot| {
            let m = match robot {
                RobotKind::Towerbot => run_tower(scene, room, settings, &()),
                RobotKind::ArmbotH | RobotKind::ArmbotF => {
                    run_armbot(scene, room, robot, settings, shared, &())
                }
            };
            progress.inc(1);
            m
        })
        .collect();
    progress.finish();
    missions
}
