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

mod armbot;
mod belief;
mod cards;
mod drive;
mod execute;
mod interlock;
mod room;
mod tower;
mod truth;

use armbot::run_armbot;
use belief::TrueRobot;
use cards::{card_notes, coverage, object_verdicts};
use drive::drive_tour;
use room::inaccessible;
use tower::run_tower;

pub use belief::LocalizationStats;
pub use drive::LEG_ATTEMPTS;
pub use execute::{drive_through, execute, Arrival, Execution, Tour};
pub use interlock::{InterlockSettings, PersonSafety, Safety, EXPOSURE_LIMIT_J_PER_M2};
pub use room::{Access, Room, Rooms};
pub use tower::{tower_tubes, MAX_TOWER_STOPS};
pub use truth::{AreaAtTruth, CardCoverage, TruthOutcome, AREA_SAMPLE, MARGIN_DRAWS, MAX_MARGIN};

/// Errors of a mission.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The plan could not be made.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The room could not be rasterized.
    #[error(transparent)]
    Map(#[from] uvbot_map::MapError),
    /// An arm robot's mission was asked of a robot without an arm.
    #[error("{} has no arm: it does not plan", .0.name())]
    NotAnArmRobot(RobotKind),
    /// The scene's start pose puts the chassis into an obstacle.
    #[error("scene `{scene}`: the start pose ({x_m:.2} m, {y_m:.2} m, {yaw_deg:.0}°) puts the {length_m} × {width_m} m chassis into an object or a wall; move [room].start_pose")]
    StartOccupied {
        /// Scene name.
        scene: String,
        /// Chassis length, m.
        length_m: f64,
        /// Chassis width, m.
        width_m: f64,
        /// m.
        x_m: f64,
        /// m.
        y_m: f64,
        /// deg.
        yaw_deg: f64,
    },
    /// No free spot for the robot to start from.
    #[error("scene `{scene}`: the {length_m} × {width_m} m chassis (robot.chassis_size_m) cannot turn anywhere on the free floor: turning needs {turn_radius_m:.2} m of clearance around its centre, the most open spot of the map has {widest_m:.2} m; check the chassis size, the room's floor_polygon_m and the objects, or the map's resolution")]
    NoStart {
        /// Scene name.
        scene: String,
        /// Chassis length, m.
        length_m: f64,
        /// Chassis width, m.
        width_m: f64,
        /// Clearance the chassis needs to turn on the spot, m.
        turn_radius_m: f64,
        /// Largest clearance on the map, m.
        widest_m: f64,
    },
    /// A map given for the scene does not cover its floor.
    #[error("the map does not cover scene `{scene}`: its floor corner [{}, {}] lies outside the map's extent x {:.2} to {:.2} m, y {:.2} to {:.2} m; give the map recorded in this room (same frame as the scene)", corner[0], corner[1], extent[0], extent[2], extent[1], extent[3])]
    MapDoesNotCover {
        /// Scene name.
        scene: String,
        /// The first floor corner outside the map, m.
        corner: [f64; 2],
        /// The map's extent `[x0, y0, x1, y1]`, m.
        extent: [f64; 4],
    },
}

impl From<uvbot_arm::ArmError> for MissionError {
    fn from(e: uvbot_arm::ArmError) -> Self {
        MissionError::Plan(e.into())
    }
}

impl From<uvbot_dose::DoseError> for MissionError {
    fn from(e: uvbot_dose::DoseError) -> Self {
        MissionError::Plan(e.into())
    }
}

impl From<uvbot_optimize::OptimizeError> for MissionError {
    fn from(e: uvbot_optimize::OptimizeError) -> Self {
        MissionError::Plan(e.into())
    }
}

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
        }
    }
}

/// One driven leg, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct LegSummary {
    /// Tour node it starts from (0 the start pose).
    pub from: usize,
    /// Tour node it ends at.
    pub to: usize,
    /// The pose it drives to, `[x, y, yaw]`.
    pub goal: [f64; 3],
    /// Outcome (of the last attempt).
    pub status: LegStatus,
    /// Times it was driven ([`LEG_ATTEMPTS`] at most).
    pub attempts: usize,
    /// Whether, having failed, the robot drove back along its track to
    /// where the leg began (its time is in `time_s`).
    pub retraced: bool,
    /// Simulated time, all attempts, s.
    pub time_s: f64,
    /// A* path length (of the last attempt), m.
    pub path_length_m: f64,
    /// Final position error, m.
    pub final_error_m: f64,
    /// Final heading error, rad.
    pub final_error_rad: f64,
    /// The driven poses (backing out of the last stop, the attempts, any
    /// retrace), every [`MissionSettings::trajectory_every`]-th control
    /// step, starting where the last leg ended. With localization these
    /// are belief: the poses the controller drove its estimate along.
    pub trajectory: Vec<[f64; 3]>,
    /// Where the robot came to rest, `[x, y, yaw]`.
    pub end: [f64; 3],
}

/// Coverage on cards and surface points.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Coverage {
    /// Hotspot cards at or above the evaluation dose (25 mJ/cm²).
    pub hotspot_cards_ok: usize,
    /// Hotspot cards.
    pub hotspot_cards: usize,
    /// Cards at or above the other target (5 mJ/cm²).
    pub cards_ok: usize,
    /// Cards.
    pub cards: usize,
    /// Hotspot surface area at or above 25 mJ/cm², share.
    pub hotspot_area_share: f64,
    /// Target surface area at or above 5 mJ/cm², share.
    pub area_share: f64,
}

impl Coverage {
    /// HCR, %.
    pub fn hcr_percent(&self) -> f64 {
        100.0 * self.hotspot_cards_ok as f64 / self.hotspot_cards.max(1) as f64
    }
    /// OCR, %.
    pub fn ocr_percent(&self) -> f64 {
        100.0 * self.cards_ok as f64 / self.cards.max(1) as f64
    }
}

/// One object's surface after a mission: how much reached its target.
#[derive(Debug, Clone, Serialize)]
pub struct ObjectVerdict {
    /// The object.
    pub object: String,
    /// Whether it is a hotspot.
    pub hotspot: bool,
    /// Its sampled points.
    pub points: usize,
    /// Points below their target.
    pub points_short: usize,
    /// Share of its area at or above its target (22 mJ/cm² on hotspots,
    /// else 5).
    pub share_at_target: f64,
}

impl ObjectVerdict {
    /// `dosed to target`, `partly dosed` or `not dosed`.
    pub fn verdict(&self) -> &'static str {
        if self.points_short == 0 {
            "dosed to target"
        } else if self.share_at_target > 0.0 {
            "partly dosed"
        } else {
            "not dosed"
        }
    }
}

/// One robot's mission.
#[derive(Debug, Clone, Serialize)]
pub struct Mission {
    /// Which robot.
    pub robot: RobotKind,
    /// The start pose (by the door).
    pub start: Pose2,
    /// Stops in visiting order.
    pub stops: Vec<Pose2>,
    /// Lamps-on time at each stop, in visiting order, s.
    pub stop_uv_s: Vec<f64>,
    /// Whether the order is provably optimal.
    pub tour_exact: bool,
    /// Stops the robot never reached within tolerance (after its retries):
    /// nothing is disinfected there.
    pub missed_stops: usize,
    /// The legs, start → stops → start.
    pub legs: Vec<LegSummary>,
    /// Lamps on, s.
    pub uv_time_s: f64,
    /// Driving, s.
    pub drive_time_s: f64,
    /// Arm moves between segments, s.
    pub arm_transit_s: f64,
    /// ET, s.
    pub execution_time_s: f64,
    /// Where ET goes: arm sweeping, lamps alone, driving, arm transit,
    /// interlock pauses.
    pub time: TimeBreakdown,
    /// Each lamp group's light emitted, against what the targets need.
    pub energy: Energy,
    /// UV time per object (arm segments), s.
    pub object_time_s: Vec<(String, f64)>,
    /// Dose of each card, J/m².
    pub card_dose_j_per_m2: Vec<f64>,
    /// Coverage.
    pub coverage: Coverage,
    /// Per target object, its share at target.
    pub objects: Vec<ObjectVerdict>,
    /// How its UV times were set: its plan's LP, or fixed (the Towerbot).
    pub status: MissionStatus,
    /// Points the arm's segments and stops cannot dose to target.
    pub unreachable_points: usize,
    /// Points the arm's segments and stops cannot dose to target, per object id (objects with any).
    pub unreachable_by_object: Vec<(String, usize)>,
    /// Points the plan leaves short at the surface price (soft targets), per
    /// object id (objects with any).
    pub short_by_object: Vec<(String, usize)>,
    /// What the arm's sweep leaves out, per object: `(object id, reason,
    /// segments)`.
    pub unswept: Vec<(String, String, usize)>,
    /// Hotspot objects the base cannot get to, with why.
    pub inaccessible_hotspots: Vec<(String, Access)>,
    /// Sampled points.
    pub points: usize,
    /// Each card below its threshold (25 mJ/cm² on hotspots, else 5), and why.
    pub card_notes: Vec<CardNote>,
    /// With localization simulated: its errors, the cards at the true
    /// poses, the dose margin and its cost.
    pub truth: Option<TruthOutcome>,
    /// With localization simulated and people in the scene: the interlock's
    /// account (one entry per person). Its pauses are in ET.
    pub safety: Option<Safety>,
    /// The surface points and the dose each got (as planned, at the stops
    /// reached), for the dose cloud; not in the JSON.
    #[serde(skip)]
    pub dose_cloud: Option<DoseCloud>,
}

/// How a mission's UV times were set.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionStatus {
    /// By its plan's LP, which ended so.
    Planned(uvbot_optimize::DwellStatus),
    /// A fixed time at each stop of a fixed path (the Towerbot).
    Fixed,
}

impl MissionStatus {
    /// The name files and reports give it: the LP's status (`Optimal`,
    /// `Infeasible`, `SolverFailed(…)`) or `fixed`.
    pub fn name(&self) -> String {
        match self {
            MissionStatus::Planned(s) => format!("{s:?}"),
            MissionStatus::Fixed => "fixed".into(),
        }
    }
}

impl Serialize for MissionStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

/// Where a mission's ET goes, s; the parts sum to ET.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct TimeBreakdown {
    /// The arm sweeping its segments, head lamps on (the back lamps burn too).
    pub arm_sweeping_s: f64,
    /// Lamps on at a stop with the arm not sweeping: the back lamps (or the
    /// Towerbot's tower) alone.
    pub lamps_alone_s: f64,
    /// Driving between stops.
    pub driving_s: f64,
    /// The arm moving between segments, lamps off.
    pub arm_transit_s: f64,
    /// Lamps off for people in the room (the interlock).
    pub paused_s: f64,
}

/// The UV-C energy each lamp group emits on a mission, against the energy
/// its targets need: Σ over surface points of area × target (hotspots
/// 22 mJ/cm², others 5). `needed / emitted` is how well the light is used.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Energy {
    /// `(group, tubes, W per tube, hours on, J emitted)`: `head`, `back`,
    /// `tower`.
    pub groups: Vec<LampGroup>,
    /// Σ area × target over the sampled points, J.
    pub needed_j: f64,
}

/// One lamp group's light.
#[derive(Debug, Clone, Serialize)]
pub struct LampGroup {
    /// `head`, `back` or `tower`.
    pub group: String,
    /// Tubes in it.
    pub tubes: usize,
    /// UV-C flux of one tube, W.
    pub flux_per_tube_w: f64,
    /// Time on, s.
    pub on_s: f64,
    /// Energy emitted, J.
    pub emitted_j: f64,
}

impl LampGroup {
    /// `head 3 × 0.9 W for 1 h 23 min: 13 kJ`.
    pub fn describe(&self) -> String {
        format!(
            "{} {} × {:.1} W for {}: {:.0} kJ",
            self.group,
            self.tubes,
            self.flux_per_tube_w,
            uvbot_core::format_duration(self.on_s),
            self.emitted_j / 1e3
        )
    }
}

impl Energy {
    /// Energy emitted by every group, J.
    pub fn emitted_j(&self) -> f64 {
        self.groups.iter().map(|g| g.emitted_j).sum()
    }
    /// `needed / emitted`: the share of the light the targets need.
    pub fn efficiency(&self) -> f64 {
        let e = self.emitted_j();
        if e > 0.0 {
            self.needed_j / e
        } else {
            0.0
        }
    }
}

/// A lamp group on for `on_s`.
pub(crate) fn lamp_group(group: &str, tubes: usize, flux_w: f64, on_s: f64) -> LampGroup {
    LampGroup {
        group: group.into(),
        tubes,
        flux_per_tube_w: flux_w,
        on_s,
        emitted_j: tubes as f64 * flux_w * on_s,
    }
}

/// Σ area × target of the points, J.
pub(crate) fn energy_needed_j(points: &uvbot_surface::SurfacePoints) -> f64 {
    points
        .points
        .iter()
        .map(|p| p.area_m2 * p.target_j_per_m2)
        .sum()
}

/// Every surface point of a mission and its dose.
#[derive(Debug, Clone)]
pub struct DoseCloud {
    /// The points.
    pub points: uvbot_surface::SurfacePoints,
    /// Dose of each, J/m².
    pub dose_j_per_m2: Vec<f64>,
    /// Points no column can bring to target.
    pub unreachable: Vec<bool>,
}

/// A card below its threshold.
#[derive(Debug, Clone, Serialize)]
pub struct CardNote {
    /// Card id.
    pub card: String,
    /// Object id.
    pub object: String,
    /// Its dose, mJ/cm².
    pub dose_mj_per_cm2: f64,
    /// Its threshold, mJ/cm².
    pub threshold_mj_per_cm2: f64,
    /// Why.
    pub why: CardWhy,
}

/// Why a card is below its threshold.
#[derive(Debug, Clone, Serialize)]
pub enum CardWhy {
    /// The robot runs a fixed path and time, not a plan (Towerbot).
    FixedTime,
    /// The plan doses it, but the robot did not get to some of its stops
    /// (driving failed after its retries), so it was not.
    StopsMissed {
        /// Stops missed in the mission.
        missed: usize,
    },
    /// The surface under the card is left short on purpose: with soft
    /// targets, meeting it costs more than the surface price.
    LeftShort,
    /// The surface under the card is one the arm's stops cannot dose to its target:
    /// the arm's sweep of the object leaves it out (the object's unswept
    /// segments by reason, e.g. `12 too low`) and the lamps elsewhere do
    /// not make up for it.
    NotReached {
        /// The object's unswept segments, by reason.
        unswept: String,
    },
    /// Dosed to its planning target, which is below the card threshold
    /// (hotspots are planned to 22 mJ/cm² and judged at 25, as in the paper).
    PlannedBelowThreshold {
        /// The planning target, mJ/cm².
        target_mj_per_cm2: f64,
    },
    /// Below its planning target: the card lies between sampled points
    /// (the nearest one is this far away).
    BetweenSamples {
        /// m.
        nearest_point_m: f64,
    },
}

impl MissionSettings {
    /// The plan settings of an arm robot: [`MissionSettings::plan`] with
    /// its policy; `None` for the Towerbot, which does not plan.
    pub fn plan_of(&self, robot: RobotKind) -> Option<PlanSettings> {
        let policy = match robot {
            RobotKind::ArmbotH => self.armbot_h,
            RobotKind::ArmbotF => self.armbot_f,
            RobotKind::Towerbot => return None,
        };
        Some(PlanSettings {
            policy,
            ..self.plan.clone()
        })
    }
}

impl Mission {
    /// Legs that ended at their goal.
    pub fn legs_reached(&self) -> usize {
        self.legs
            .iter()
            .filter(|l| l.status == LegStatus::Reached)
            .count()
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
        ..settings.plan.clone()
    };
    let targets = uvbot_plan::arm_targets(scene, &all);
    progress.stage(
        "planning sweeps and stops (both arm robots)",
        targets.len() as u64,
    );
    let mut kinematics = uvbot_arm::Arm::for_robot(&scene.robot)?;
    kinematics.fallback_aims = !settings.plan.paper_aim_only;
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
