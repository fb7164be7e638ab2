//! The planning pipeline: a [`Scene`] becomes surface points, sweep
//! segments and base stops, a dose matrix, and a verified dwell-time plan
//! ([`plan`]); [`output`] writes it as JSON and CSV.
//!
//! Owns: the assembly of the LP's columns (one per arm segment, one per
//! stop's back lamps — a joint optimisation), their lower bounds, and the
//! evaluation of delivered doses on points and cards. Does not own: the
//! physics ([`uvbot_dose`]), the solver ([`uvbot_optimize`]).
//!
//! Units: SI inside; mJ/cm² only in [`output`].
#![warn(missing_docs)]

pub mod output;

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

/// Settings of a plan.
#[derive(Debug, Clone, Default)]
pub struct PlanSettings {
    /// Dose-matrix assembly.
    pub dose: DoseMatrixSettings,
    /// The LP.
    pub lp: LpSettings,
}

/// What an LP column is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Column {
    /// Arm segment (index into `arm.segments`).
    Segment(usize),
    /// The back lamps at a stop (index into `arm.stops`), the base standing.
    BackLamps(usize),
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
pub enum MissionError {
    /// The dose model rejected its input.
    #[error(transparent)]
    Dose(#[from] uvbot_dose::DoseError),
    /// The LP rejected its input, or a solution failed verification.
    #[error(transparent)]
    Optimize(#[from] uvbot_optimize::OptimizeError),
}

fn lamp(l: uvbot_scene::Lamp) -> LampSpec {
    LampSpec {
        length_m: l.length_m,
        uvc_flux_w: l.uvc_flux_w,
    }
}

/// The back tubes in the chassis frame: vertical, spread across the rear edge.
pub fn back_tubes(robot: &Robot) -> Vec<uvbot_dose::Tube> {
    let lamp = lamp(robot.back_lamp);
    let n = robot.back_lamp_count;
    let x = -0.5 * robot.chassis_size_m.x + 0.03;
    let half_w = 0.5 * robot.chassis_size_m.y - 0.05;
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
) -> Result<Plan, MissionError> {
    let robot = &scene.robot;
    let mut timings = Timings::default();

    let t = Instant::now();
    progress.stage("sampling surfaces", scene.objects.len() as u64);
    let points = uvbot_surface::sample_scene(scene);
    progress.finish();
    timings.sampling_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let targets: Vec<usize> = (0..scene.objects.len())
        .filter(|&i| scene.objects[i].target)
        .collect();
    progress.stage("planning sweeps and stops", targets.len() as u64);
    let arm = uvbot_arm::plan_sweeps(scene, &targets);
    progress.finish();
    timings.sweeps_s = t.elapsed().as_secs_f64();

    let head = head_tubes(lamp(robot.head_lamp), robot.head_spacing_m);
    let back = back_tubes(robot);
    let mut emitters = Vec::new();
    let mut columns = Vec::new();
    let mut lower_bound_s = Vec::new();
    let mut upper_bound_s = Vec::new();
    for (k, s) in arm.segments.iter().enumerate() {
        emitters.push(Emitter {
            tubes_in_body: head.clone(),
            world_from_body_start: s.start,
            world_from_body_end: s.end,
        });
        columns.push(Column::Segment(k));
        // the head-speed cap is a lower bound on the dwell, not a clamp afterwards
        let lb = scene
            .standards
            .min_segment_dwell_s
            .max(s.length_m() / robot.max_head_speed_m_per_s);
        lower_bound_s.push(lb);
        upper_bound_s.push(scene.standards.max_segment_dwell_s.max(lb));
    }
    if !back.is_empty() {
        for (k, s) in arm.stops.iter().enumerate() {
            emitters.push(Emitter::standing(back.clone(), s.pose.world_from_chassis()));
            columns.push(Column::BackLamps(k));
            lower_bound_s.push(0.0);
            upper_bound_s.push(scene.standards.max_stop_dwell_s);
        }
    }

    let t = Instant::now();
    progress.stage("assembling the dose matrix", points.points.len() as u64);
    let (matrix, matrix_stats) = DoseMatrix::assemble(
        &points.positions(),
        &points.normals(),
        &emitters,
        scene,
        &settings.dose,
        &|n| progress.inc(n),
    )?;
    progress.finish();
    timings.matrix_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    progress.stage("solving the dwell-time LP", 1);
    let target_j_per_m2: Vec<f64> = points.points.iter().map(|p| p.target_j_per_m2).collect();
    let problem = DwellProblem {
        matrix: &matrix,
        target_j_per_m2: &target_j_per_m2,
        lower_bound_s: &lower_bound_s,
        upper_bound_s: &upper_bound_s,
    };
    let solution = uvbot_optimize::solve(&problem, &settings.lp)?;
    progress.finish();
    timings.lp_s = t.elapsed().as_secs_f64();

    let point_dose_j_per_m2 = matrix.mul(&solution.dwell_s);
    let card_dose_j_per_m2 = card_doses(scene, &emitters, &solution.dwell_s, &settings.dose)?;

    Ok(Plan {
        points,
        arm,
        emitters,
        columns,
        lower_bound_s,
        upper_bound_s,
        target_j_per_m2,
        matrix,
        matrix_stats,
        solution,
        point_dose_j_per_m2,
        card_dose_j_per_m2,
        timings,
    })
}

impl Plan {
    /// The plan's LP, e.g. to re-solve it with other settings or export it.
    pub fn dwell_problem(&self) -> DwellProblem<'_> {
        DwellProblem {
            matrix: &self.matrix,
            target_j_per_m2: &self.target_j_per_m2,
            lower_bound_s: &self.lower_bound_s,
            upper_bound_s: &self.upper_bound_s,
        }
    }
}

/// Dose of every card under the given dwell times, with shadows and no
/// entry dropped.
pub fn card_doses(
    scene: &Scene,
    emitters: &[Emitter],
    dwell_s: &[f64],
    dose: &DoseMatrixSettings,
) -> Result<Vec<f64>, MissionError> {
    let settings = DoseMatrixSettings {
        relative_drop: 0.0,
        ..dose.clone()
    };
    let positions: Vec<Point3> = scene.cards.iter().map(|c| c.position_m).collect();
    let normals: Vec<_> = scene.cards.iter().map(|c| c.normal).collect();
    let (m, _) = DoseMatrix::assemble(&positions, &normals, emitters, scene, &settings, &|_| {})?;
    Ok(m.mul(dwell_s))
}

/// Head speed of each arm segment, m/s.
pub fn segment_speed_m_per_s(plan: &Plan, column: usize) -> Option<f64> {
    match plan.columns[column] {
        Column::Segment(k) => Some(plan.arm.segments[k].length_m() / plan.solution.dwell_s[column]),
        Column::BackLamps(_) => None,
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
