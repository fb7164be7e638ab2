//! The planner: a [`Scene`] becomes surface points, sweep
//! segments and base stops, a dose matrix, and a verified dwell-time plan
//! ([`plan`]); [`output`] writes it as JSON and CSV.
//!
//! Owns: the assembly of the LP's columns (one per arm segment, one per
//! stop's back lamps — a joint optimisation), their lower bounds, and the
//! evaluation of delivered doses on points and cards. Does not own: the
//! physics ([`uvbot_dose`]), the solver ([`uvbot_optimize`]), driving,
//! simulating or scoring a robot (`uvbot-mission`): the planner never looks
//! at anything but the scene it is given.
//!
//! Units: SI inside; mJ/cm² only in [`output`].
#![warn(missing_docs)]

mod dwell;
mod grouped;
mod lamp_stops;
pub mod output;
mod spots;

pub use grouped::solve_grouped;
pub use lamp_stops::{LampStops, LAMP_STOP_GRID_M, LAMP_STOP_WORTH_S};
pub use spots::{Spots, SPOTS_PER_ROUND, SPOT_ROUNDS, SPOT_ROWS, SPOT_STANDOFFS_M};

use std::time::Instant;

use serde::Serialize;
use uvbot_arm::ArmPlan;
use uvbot_core::{Isometry3, Point3, Vector3};
use uvbot_dose::{head_tubes, AssemblyStats, DoseMatrix, DoseMatrixSettings, Emitter, LampSpec};
use uvbot_optimize::{DwellProblem, DwellSolution, LpSettings};
use uvbot_scene::{Robot, Scene};
use uvbot_surface::SurfacePoints;

/// Progress reporting of long stages; the CLI draws bars, tests use `()`.
pub trait Progress: Sync {
    /// A stage with `total` steps begins.
    fn stage(&self, _name: &str, _total: u64) {}
    /// `n` more steps are done.
    fn inc(&self, _n: u64) {}
    /// The stage is over.
    fn finish(&self) {}
}

impl Progress for () {}

/// Which objects the arm sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum ArmObjects {
    /// Every target object (default).
    #[default]
    All,
    /// Hotspot objects only; the rest is left to the back lamps and the
    /// arm's incidental light.
    Hotspots,
    /// Hotspot objects swept; the other target objects' stops and sweeps
    /// are offered to the LP at no lower bound, and a stop is kept only
    /// where the LP gives it at least [`LAMP_STOP_WORTH_S`] (its arm then
    /// sweeps every segment there, at least at the head's speed cap), as
    /// lamp-only stops are (Armbot-H: the arm passes over other surfaces
    /// where that is cheaper than the back lamps).
    Offered,
}

/// How dose targets and dwell times are set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Dosing {
    /// Hotspot points to the hotspot target, the rest to the other target;
    /// one dwell time per segment (default, Armbot-H).
    Tiered {
        /// Whether the LP is also offered spots: the head held still from a
        /// stop of the plan, facing the points its duals find dearest
        /// (column generation). Default off.
        spots: Spots,
    },
    /// Every point to the hotspot target, the head at one constant speed
    /// per object (Armbot-F: thorough, even disinfection, no tiers).
    Uniform,
}

impl Default for Dosing {
    fn default() -> Self {
        Dosing::Tiered { spots: Spots::Off }
    }
}

/// What a robot does with its arm and lamps: which objects its arm sweeps,
/// how it doses them, and whether its LP is offered lamp-only stops. One
/// value per robot, read by the planner alone (the paper's robots:
/// [`Policy::armbot_h`], [`Policy::armbot_f`]; the default is `plan`'s: every
/// object swept, tiered targets, lamp-only stops offered).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Policy {
    /// Which objects the arm sweeps.
    pub arm_objects: ArmObjects,
    /// Tiered (with or without spots) or uniform dosing.
    pub dosing: Dosing,
    /// Whether the LP is also offered stops where only the back lamps work.
    pub lamp_stops: LampStops,
}

impl Policy {
    /// Armbot-H: the arm sweeps the hotspots, the other objects' stops are
    /// offered to the LP, targets are tiered.
    pub fn armbot_h(lamp_stops: LampStops, spots: Spots) -> Policy {
        Policy {
            arm_objects: ArmObjects::Offered,
            dosing: Dosing::Tiered { spots },
            lamp_stops,
        }
    }

    /// Armbot-F: the arm sweeps every object to the hotspot target at one
    /// speed per object.
    pub fn armbot_f(lamp_stops: LampStops) -> Policy {
        Policy {
            arm_objects: ArmObjects::All,
            dosing: Dosing::Uniform,
            lamp_stops,
        }
    }

    /// Whether the LP is offered spots.
    pub fn spots(&self) -> bool {
        self.dosing
            == Dosing::Tiered {
                spots: Spots::Offered,
            }
    }
}

/// Settings of a plan: how it is computed, whatever the robot's
/// [`Policy`].
#[derive(Debug, Clone, Default)]
pub struct PlanSettings {
    /// Dose-matrix assembly.
    pub dose: DoseMatrixSettings,
    /// The LP.
    pub lp: LpSettings,
    /// What the robot does with its arm and lamps.
    pub policy: Policy,
    /// Soft targets at this price; `None` (default): every point that can
    /// be dosed meets its target, at whatever cost (the paper's LP).
    pub surface_price: Option<SurfacePrice>,
    /// Sweep only at the paper's aim (30 cm, straight over the surface):
    /// no fallback standoffs or leans (default false).
    pub paper_aim_only: bool,
    /// The arm's links keep this much more clearance from the room, for a
    /// base that truly stands this far from its planned pose, m (default 0;
    /// a mission driven on localization sets its clearance,
    /// [`uvbot_arm::Arm::pose_margin_m`]).
    pub arm_pose_margin_m: f64,
}

/// What a plan may spend to bring one m² of surface to its target, s of
/// the LP's objective (the robot's time with the lamps on) per m². Where a
/// point's target costs more, the LP leaves it short (partly dosed, or not
/// at all), and the plan says so ([`uvbot_optimize::DwellSolution::short_rows`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SurfacePrice {
    /// On hotspot surfaces, s/m² (`∞`: hard targets there).
    pub hotspot_s_per_m2: f64,
    /// On the other target surfaces, s/m² (`∞`: hard targets there).
    pub other_s_per_m2: f64,
}

/// What an LP column is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Column {
    /// Arm segment (index into `arm.segments`).
    Segment(usize),
    /// The whole time at a stop (index into `arm.stops`): the base stands,
    /// the back lamps burn throughout, the arm's sweeps there fit inside it
    /// (a coupling of the LP).
    Stop(usize),
}

/// Wall times of the stages, s (printed, never written to files).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Timings {
    /// Surface sampling.
    pub sampling_s: f64,
    /// Sweeps and stops.
    pub sweeps_s: f64,
    /// Dose-matrix assembly.
    pub matrix_s: f64,
    /// LP solve and verification.
    pub lp_s: f64,
}

/// A verified plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Sampled points.
    pub points: SurfacePoints,
    /// Stops and segments.
    pub arm: ArmPlan,
    /// One emitter per column.
    pub emitters: Vec<Emitter>,
    /// What each column is.
    pub columns: Vec<Column>,
    /// Lower bound of each column, s.
    pub lower_bound_s: Vec<f64>,
    /// Upper bound of each column, s.
    pub upper_bound_s: Vec<f64>,
    /// Dose target of each point (row), J/m².
    pub target_j_per_m2: Vec<f64>,
    /// The targets the LP was solved with, J/m²: `target_j_per_m2`, but 0
    /// on the rows it did not take on (they are among the unreachable rows).
    pub lp_target_j_per_m2: Vec<f64>,
    /// Shortfall price of each row, s per J/m² (empty: hard targets).
    pub shortfall_price: Vec<f64>,
    /// Objective weight of each column (empty: all 1).
    pub cost: Vec<f64>,
    /// Stop columns covering their segments.
    pub couplings: Vec<uvbot_optimize::Coupling>,
    /// The dose matrix.
    pub matrix: DoseMatrix,
    /// Its assembly counters.
    pub matrix_stats: AssemblyStats,
    /// The LP's verified solution.
    pub solution: DwellSolution,
    /// Planned dose of each point (sparse matrix × dwell; never above the true dose), J/m².
    pub point_dose_j_per_m2: Vec<f64>,
    /// Dose of each card (full matrix, no entries dropped), J/m².
    pub card_dose_j_per_m2: Vec<f64>,
    /// Stage times.
    pub timings: Timings,
}

/// Errors of the pipeline.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The dose model rejected its input.
    #[error(transparent)]
    Dose(#[from] uvbot_dose::DoseError),
    /// The LP rejected its input, or a solution failed verification.
    #[error(transparent)]
    Optimize(#[from] uvbot_optimize::OptimizeError),
    /// The arm's chain or reachability map could not be set up.
    #[error(transparent)]
    Arm(#[from] uvbot_arm::ArmError),
}

fn lamp(l: uvbot_scene::Lamp) -> LampSpec {
    LampSpec {
        length_m: l.length_m,
        uvc_flux_w: l.uvc_flux_w,
    }
}

/// The back tubes in the chassis frame: vertical, spread evenly across the
/// rear edge, as the robot's data places them (`back_lamp_rear_inset_m`,
/// `back_lamp_side_inset_m`, `back_lamp_height_m`).
pub fn back_tubes(robot: &Robot) -> Vec<uvbot_dose::Tube> {
    let lamp = lamp(robot.back_lamp);
    let n = robot.back_lamp_count;
    let x = -0.5 * robot.chassis_size_m.x + robot.back_lamp_rear_inset_m;
    let half_w = 0.5 * robot.chassis_size_m.y - robot.back_lamp_side_inset_m;
    (0..n)
        .map(|k| {
            let y = if n == 1 {
                0.0
            } else {
                -half_w + 2.0 * half_w * k as f64 / (n - 1) as f64
            };
            lamp.tube(
                Point3::new(x, y, robot.back_lamp_height_m),
                Vector3::z_axis(),
            )
        })
        .collect()
}

/// Plans the scene: every target object is swept by the arm (hotspots to
/// their 22 mJ/cm² target, others to 5), the back lamps burn at every stop,
/// and one LP sets all dwell times.
pub fn plan(
    scene: &Scene,
    settings: &PlanSettings,
    progress: &dyn Progress,
) -> Result<Plan, PlanError> {
    plan_where(scene, settings, &|_| true, progress)
}

/// [`plan`] with base stops restricted to the poses `admissible` accepts.
pub fn plan_where(
    scene: &Scene,
    settings: &PlanSettings,
    admissible: &dyn Fn(&uvbot_core::Pose2) -> bool,
    progress: &dyn Progress,
) -> Result<Plan, PlanError> {
    plan_with_sweeps(scene, settings, admissible, None, progress)
}

/// The objects the arm sweeps under `settings`, in scene order.
pub fn arm_targets(scene: &Scene, settings: &PlanSettings) -> Vec<usize> {
    (0..scene.objects.len())
        .filter(|&i| scene.objects[i].target)
        .filter(|&i| {
            settings.policy.arm_objects != ArmObjects::Hotspots || scene.objects[i].hotspot
        })
        .collect()
}

/// [`plan_where`], with the arm's sweeps taken from `sweeps` when given: a
/// plan of [`uvbot_arm::plan_sweeps_where`] for (at least) the objects
/// [`arm_targets`] names, with the same `admissible` (as `compare` shares
/// Armbot-F's sweeps with Armbot-H).
pub fn plan_with_sweeps(
    scene: &Scene,
    settings: &PlanSettings,
    admissible: &dyn Fn(&uvbot_core::Pose2) -> bool,
    sweeps: Option<&uvbot_arm::ArmPlan>,
    progress: &dyn Progress,
) -> Result<Plan, PlanError> {
    let assembly = assemble(scene, settings, admissible, sweeps, progress)?;
    plan_assembled(scene, settings, assembly, progress)
}

/// A plan before its LP: the surface points, the arm's stops and
/// segments with the lamp-only candidates after them, and the dose
/// matrix of every column. It depends on the settings only through the
/// objects the arm sweeps ([`arm_targets`]) and the dose settings, so
/// plans that share those share it (`compare`'s Armbot-F and Armbot-H).
#[derive(Debug, Clone)]
pub struct Assembly {
    points: SurfacePoints,
    arm: ArmPlan,
    objects: Vec<usize>,
    matrix: DoseMatrix,
    matrix_stats: AssemblyStats,
    timings: Timings,
}

/// The first half of [`plan_with_sweeps`]: points, sweeps, stops and the
/// dose matrix.
pub fn assemble(
    scene: &Scene,
    settings: &PlanSettings,
    admissible: &dyn Fn(&uvbot_core::Pose2) -> bool,
    sweeps: Option<&uvbot_arm::ArmPlan>,
    progress: &dyn Progress,
) -> Result<Assembly, PlanError> {
    let robot = &scene.robot;
    let mut timings = Timings::default();

    let t = Instant::now();
    progress.stage("sampling surfaces", scene.objects.len() as u64);
    let points = uvbot_surface::sample_scene(scene);
    progress.finish();
    timings.sampling_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let targets = arm_targets(scene, settings);
    progress.stage("planning sweeps and stops", targets.len() as u64);
    let mut arm = match sweeps {
        Some(s) => s.restricted_to(&targets),
        None => {
            let mut kinematics = uvbot_arm::Arm::for_robot(robot)?;
            kinematics.fallback_aims = !settings.paper_aim_only;
            kinematics.pose_margin_m = settings.arm_pose_margin_m;
            uvbot_arm::plan_sweeps_where(scene, &kinematics, &targets, admissible)
        }
    };
    progress.finish();
    timings.sweeps_s = t.elapsed().as_secs_f64();

    let head = head_tubes(lamp(robot.head_lamp), robot.head_spacing_m);
    let back = back_tubes(robot);
    let mut lamp_only = 0;
    if !back.is_empty() && settings.policy.lamp_stops == LampStops::Offered {
        let extra = lamp_stops::candidates(scene, &arm, admissible);
        lamp_only = extra.len();
        arm.stops.extend(extra);
    }
    // the emitters do not depend on which stops are offered
    let layout = dwell::columns_of(scene, &arm, &head, &back, false);

    let t = Instant::now();
    progress.stage("assembling the dose matrix", points.points.len() as u64);
    // the lamp-only stops' columns come last; each row's entries are kept
    // against its largest among the others, so that dropping lamp-only
    // stops leaves every entry left out under the drop threshold of the
    // plan's own matrix, with no re-assembly
    let (matrix, matrix_stats) = DoseMatrix::assemble_kept_against(
        &points.positions(),
        &points.normals(),
        &layout.emitters,
        layout.columns.len() - lamp_only,
        scene,
        &settings.dose,
        &|n| progress.inc(n),
    )?;
    progress.finish();
    timings.matrix_s = t.elapsed().as_secs_f64();
    Ok(Assembly {
        points,
        arm,
        objects: targets,
        matrix,
        matrix_stats,
        timings,
    })
}

/// The second half of [`plan_with_sweeps`]: the LP's columns under
/// `settings`, its solve, and the plan. `assembly` must have been made for
/// the same objects ([`arm_targets`]) and dose settings.
pub fn plan_assembled(
    scene: &Scene,
    settings: &PlanSettings,
    assembly: Assembly,
    progress: &dyn Progress,
) -> Result<Plan, PlanError> {
    let Assembly {
        points,
        arm,
        objects,
        matrix,
        matrix_stats,
        mut timings,
    } = assembly;
    debug_assert_eq!(objects, arm_targets(scene, settings));
    let layout = layout_of(scene, settings, &arm);
    let t = Instant::now();
    // an unknown number of steps: one per interior-point iteration
    progress.stage("dwell-time LP iterations", 0);
    let target_j_per_m2 = dwell::point_targets(scene, &points, settings.policy.dosing);
    let shortfall_price =
        dwell::shortfall_prices(&points, &target_j_per_m2, settings.surface_price);
    let dwell::Solved {
        solution,
        matrix,
        layout,
        arm,
        shortfall_price,
        lp_target_j_per_m2,
    } = dwell::solve_dwell(
        scene,
        settings,
        dwell::RowGoals {
            target_j_per_m2: &target_j_per_m2,
            shortfall_price: &shortfall_price,
            hotspot: &points.points.iter().map(|p| p.hotspot).collect::<Vec<_>>(),
            area_m2: &points.points.iter().map(|p| p.area_m2).collect::<Vec<_>>(),
            points: &points,
        },
        matrix,
        layout,
        arm,
        progress,
    )?;
    progress.finish();
    timings.lp_s = t.elapsed().as_secs_f64();

    let point_dose_j_per_m2 = matrix.mul(&solution.dwell_s);
    let card_dose_j_per_m2 =
        card_doses(scene, &layout.emitters, &solution.dwell_s, &settings.dose)?;

    let lamp_stops::Layout {
        columns,
        emitters,
        lower_bound_s,
        upper_bound_s,
        cost,
        couplings,
        kept_lower_bound_s: _,
    } = layout;
    Ok(Plan {
        points,
        arm,
        emitters,
        columns,
        lower_bound_s,
        upper_bound_s,
        target_j_per_m2,
        lp_target_j_per_m2,
        shortfall_price,
        cost,
        couplings,
        matrix,
        matrix_stats,
        solution,
        point_dose_j_per_m2,
        card_dose_j_per_m2,
        timings,
    })
}

/// The LP's columns for `arm`'s sweeps and stops: the head's tubes on
/// the segments, the back lamps at the stops (offered stops as the policy
/// says).
fn layout_of(scene: &Scene, settings: &PlanSettings, arm: &ArmPlan) -> lamp_stops::Layout {
    let robot = &scene.robot;
    let head = head_tubes(lamp(robot.head_lamp), robot.head_spacing_m);
    let back = back_tubes(robot);
    dwell::columns_of(
        scene,
        arm,
        &head,
        &back,
        settings.policy.arm_objects == ArmObjects::Offered,
    )
}

impl Plan {
    /// The plan's LP, e.g. to re-solve it with other settings or export it.
    pub fn dwell_problem(&self) -> DwellProblem<'_> {
        DwellProblem {
            matrix: &self.matrix,
            target_j_per_m2: &self.lp_target_j_per_m2,
            lower_bound_s: &self.lower_bound_s,
            upper_bound_s: &self.upper_bound_s,
            cost: &self.cost,
            couplings: &self.couplings,
            shortfall_price: &self.shortfall_price,
        }
    }

    /// Time with the lamps on: the stops' total time where stops are
    /// columns (the arm sweeps inside them), else the sum of all dwell.
    pub fn uv_time_s(&self) -> f64 {
        let stops: Vec<f64> = self
            .columns
            .iter()
            .zip(&self.solution.dwell_s)
            .filter(|(c, _)| matches!(c, Column::Stop(_)))
            .map(|(_, t)| *t)
            .collect();
        if stops.is_empty() {
            self.solution.dwell_s.iter().sum()
        } else {
            stops.iter().sum()
        }
    }
}

/// Objective weight of an arm segment's dwell when stops carry the time: a
/// nudge toward the fastest sweep that fits, not a cost of its own.
pub const SWEEP_COST: f64 = 1e-3;

/// Dose of every card under the given dwell times, with shadows and no
/// entry dropped.
pub fn card_doses(
    scene: &Scene,
    emitters: &[Emitter],
    dwell_s: &[f64],
    dose: &DoseMatrixSettings,
) -> Result<Vec<f64>, PlanError> {
    let settings = DoseMatrixSettings {
        relative_drop: 0.0,
        ..dose.clone()
    };
    let positions: Vec<Point3> = scene.cards.iter().map(|c| c.reading_point_m).collect();
    let normals: Vec<_> = scene.cards.iter().map(|c| c.normal).collect();
    let (m, _) = DoseMatrix::assemble(&positions, &normals, emitters, scene, &settings, &|_| {})?;
    Ok(m.mul(dwell_s))
}

/// Head speed of each arm segment, m/s.
pub fn segment_speed_m_per_s(plan: &Plan, column: usize) -> Option<f64> {
    match plan.columns[column] {
        Column::Segment(k) => Some(plan.arm.segments[k].length_m() / plan.solution.dwell_s[column]),
        Column::Stop(_) => None,
    }
}

/// Position and facing of a pose, for files.
pub fn pose_summary(p: &Isometry3) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let t = p.translation.vector;
    let facing = p.rotation * Vector3::z();
    let axis = p.rotation * Vector3::x();
    (
        [t.x, t.y, t.z],
        [facing.x, facing.y, facing.z],
        [axis.x, axis.y, axis.z],
    )
}
