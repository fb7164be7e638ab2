//! Files of a plan: `plan.json` (summary, stops, segments with poses, dwell
//! times and head speeds), `points.csv` and `cards.csv` (doses in mJ/cm²).
//! Everything written is a function of the scene and settings only — no
//! wall times — so the same seed gives byte-identical files.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;
use uvbot_core::dose_mj_per_cm2;
use uvbot_optimize::DwellStatus;
use uvbot_scene::Scene;

use crate::{pose_summary, segment_speed_m_per_s, Column, Plan};

/// Dosimeter cards saturate at this dose (UV-C 254 TRI cards), mJ/cm².
pub const CARD_SATURATION_MJ_PER_CM2: f64 = 100.0;

/// Per-object figures of a plan.
#[derive(Debug, Clone, Serialize)]
pub struct ObjectSummary {
    /// Object id.
    pub id: String,
    /// Class.
    pub class: String,
    /// Hotspot or not.
    pub hotspot: bool,
    /// Planning target, mJ/cm².
    pub target_mj_per_cm2: f64,
    /// Sampled points kept.
    pub points: usize,
    /// Points dropped as contact faces.
    pub contact_points_dropped: usize,
    /// Points dropped as enclosed: no free point of the room sees them
    /// (internal layers, faces inside other geometry).
    pub enclosed_points_dropped: usize,
    /// Points whose normal faced into the geometry and was turned toward
    /// free space.
    pub normals_flipped: usize,
    /// Faces of its mesh whose winding was repaired at load.
    pub faces_turned: usize,
    /// Points the arm's segments and stops cannot dose (lamp-only stops
    /// take on no others).
    pub unreachable_points: usize,
    /// Points the plan leaves below target because meeting it costs more
    /// than the surface price (soft targets only; 0 otherwise).
    pub short_points: usize,
    /// Smallest planned dose over its reachable points, mJ/cm².
    pub min_dose_mj_per_cm2: f64,
    /// Smallest planned dose over all its points, those no column can
    /// bring to target included (its worst point), mJ/cm².
    pub lowest_dose_mj_per_cm2: f64,
    /// Arm segments planned.
    pub segments: usize,
    /// Segments left out because the head would collide.
    pub segments_head_collision: usize,
    /// Segments left out because no stop reaches them.
    pub segments_out_of_reach: usize,
    /// Stops serving it.
    pub stops: usize,
    /// Arm dwell on it, s.
    pub arm_time_s: f64,
    /// Time at its stops (back lamps on throughout, the arm's sweeps inside), s.
    pub stop_time_s: f64,
}

/// The whole-plan summary.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// LP status.
    pub status: DwellStatus,
    /// Surface points.
    pub points: usize,
    /// Arm segments.
    pub segments: usize,
    /// Stops.
    pub stops: usize,
    /// Of them, stops where only the back lamps work (the arm sweeps
    /// nothing there).
    pub lamp_only_stops: usize,
    /// Of the segments, those at a fallback aim (another standoff, or
    /// leaning off the normal), where the paper's aim is blocked or out of reach.
    pub fallback_segments: usize,
    /// Of the segments, spots: the head held still, facing a point the LP
    /// found dear (`--spots`).
    pub spots: usize,
    /// LP columns.
    pub lp_columns: usize,
    /// Stored dose-matrix entries.
    pub lp_nonzeros: usize,
    /// Rows not met at the lower bounds.
    pub lp_active_rows: usize,
    /// Rows in the last LP.
    pub lp_rows_solved: usize,
    /// Constraint-generation rounds.
    pub lp_rounds: usize,
    /// Relative drop threshold of the matrix.
    pub relative_drop: f64,
    /// Upper bound of the dose any point's planned figure leaves out, mJ/cm²
    /// (the largest of the rows' drop thresholds at assembly × total time).
    pub dropped_dose_bound_mj_per_cm2: f64,
    /// Lamps-on time: the stops' total time (the arm sweeps inside them), s.
    pub total_dwell_s: f64,
    /// Arm dwell, s (inside the stops' time).
    pub arm_dwell_s: f64,
    /// Time the base stands with its back lamps on, s.
    pub stop_time_s: f64,
    /// Verification: smallest dose/target − 1.
    pub verified_min_relative_slack: f64,
    /// Points left below target at the surface price (soft targets; 0 with hard targets).
    pub short_points: usize,
    /// Per object.
    pub objects: Vec<ObjectSummary>,
    /// What was derived from a room mesh, if the room was one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub room_mesh: Option<uvbot_scene::room_mesh::RoomMeshReport>,
}

/// Builds the summary of a plan.
pub fn summarize(scene: &Scene, plan: &Plan, relative_drop: f64) -> Summary {
    let sol = &plan.solution;
    let mut objects = object_rows(scene, plan);
    count_points(&mut objects, plan);
    count_unswept(&mut objects, plan);
    let (arm, back) = add_times(&mut objects, plan);
    for o in &mut objects {
        if !o.min_dose_mj_per_cm2.is_finite() {
            o.min_dose_mj_per_cm2 = 0.0;
        }
        if !o.lowest_dose_mj_per_cm2.is_finite() {
            o.lowest_dose_mj_per_cm2 = 0.0;
        }
    }
    // every entry left out of a row was under its threshold at assembly
    // (columns dropped since do not lower it)
    let drop_below = plan
        .matrix
        .drop_below_w_per_m2
        .iter()
        .copied()
        .fold(0.0, f64::max);
    Summary {
        scene: scene.name.clone(),
        room_mesh: scene.room_mesh.clone(),
        status: sol.status.clone(),
        points: plan.points.points.len(),
        segments: plan.arm.segments.len(),
        stops: plan.arm.stops.len(),
        lamp_only_stops: plan.arm.stops.iter().filter(|s| s.object.is_none()).count(),
        fallback_segments: {
            let primary = uvbot_arm::sweep::Aim::straight(scene.robot.standoff_m);
            plan.arm
                .segments
                .iter()
                .filter(|s| s.aim != primary && !s.is_spot())
                .count()
        },
        spots: plan.arm.segments.iter().filter(|s| s.is_spot()).count(),
        lp_columns: plan.columns.len(),
        lp_nonzeros: plan.matrix.nnz(),
        lp_active_rows: sol.active_rows,
        lp_rows_solved: sol.rows_in_lp,
        lp_rounds: sol.rounds,
        relative_drop,
        dropped_dose_bound_mj_per_cm2: dose_mj_per_cm2(
            drop_below * sol.dwell_s.iter().sum::<f64>(),
        ),
        total_dwell_s: plan.uv_time_s(),
        arm_dwell_s: arm,
        stop_time_s: back,
        verified_min_relative_slack: sol.verification.min_relative_slack,
        short_points: sol.short_rows.len(),
        objects,
    }
}

/// One row per object, its counts and times still to be added.
fn object_rows(scene: &Scene, plan: &Plan) -> Vec<ObjectSummary> {
    scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| ObjectSummary {
            id: o.id.clone(),
            class: o.class.clone(),
            hotspot: o.hotspot,
            target_mj_per_cm2: dose_mj_per_cm2(if o.hotspot {
                scene.standards.hotspot_target_j_per_m2
            } else {
                scene.standards.other_target_j_per_m2
            }),
            points: 0,
            contact_points_dropped: plan.points.dropped_contact.get(i).copied().unwrap_or(0),
            enclosed_points_dropped: plan.points.dropped_enclosed.get(i).copied().unwrap_or(0),
            normals_flipped: plan.points.normals_flipped.get(i).copied().unwrap_or(0),
            faces_turned: o.faces_turned(),
            unreachable_points: 0,
            short_points: 0,
            min_dose_mj_per_cm2: f64::INFINITY,
            lowest_dose_mj_per_cm2: f64::INFINITY,
            segments: 0,
            segments_head_collision: 0,
            segments_out_of_reach: 0,
            stops: plan
                .arm
                .stops
                .iter()
                .filter(|s| s.object == Some(i))
                .count(),
            arm_time_s: 0.0,
            stop_time_s: 0.0,
        })
        .collect()
}

/// Each object's points, those no column can bring to target and those left
/// short, and its lowest doses.
fn count_points(objects: &mut [ObjectSummary], plan: &Plan) {
    let sol = &plan.solution;
    let mut unreachable = vec![false; plan.points.points.len()];
    for &r in &sol.unreachable_rows {
        unreachable[r] = true;
    }
    for &r in &sol.short_rows {
        objects[plan.points.points[r].object as usize].short_points += 1;
    }
    for (k, p) in plan.points.points.iter().enumerate() {
        let o = &mut objects[p.object as usize];
        o.points += 1;
        o.lowest_dose_mj_per_cm2 = o
            .lowest_dose_mj_per_cm2
            .min(dose_mj_per_cm2(plan.point_dose_j_per_m2[k]) + 0.0);
        if unreachable[k] {
            o.unreachable_points += 1;
        } else {
            o.min_dose_mj_per_cm2 = o
                .min_dose_mj_per_cm2
                .min(dose_mj_per_cm2(plan.point_dose_j_per_m2[k]));
        }
    }
}

/// Each object's segments left out, by why.
fn count_unswept(objects: &mut [ObjectSummary], plan: &Plan) {
    for u in &plan.arm.unswept {
        match u.reason {
            uvbot_arm::UnsweptReason::HeadCollision | uvbot_arm::UnsweptReason::ArmCollision => {
                objects[u.object].segments_head_collision += u.segments
            }
            uvbot_arm::UnsweptReason::OutOfReach
            | uvbot_arm::UnsweptReason::TooHigh
            | uvbot_arm::UnsweptReason::TooLow => {
                objects[u.object].segments_out_of_reach += u.segments
            }
        }
    }
}

/// Each object's sweeping and stop time; returns the totals `(arm, stops)`, s.
fn add_times(objects: &mut [ObjectSummary], plan: &Plan) -> (f64, f64) {
    let sol = &plan.solution;
    let (mut arm, mut back) = (0.0, 0.0);
    for (c, col) in plan.columns.iter().enumerate() {
        let dt = sol.dwell_s[c];
        match *col {
            Column::Segment(k) => {
                let o = &mut objects[plan.arm.segments[k].object];
                o.segments += 1;
                o.arm_time_s += dt;
                arm += dt;
            }
            Column::Stop(k) => {
                if let Some(o) = plan.arm.stops[k].object {
                    objects[o].stop_time_s += dt;
                }
                back += dt;
            }
        }
    }
    (arm, back)
}

#[derive(Serialize)]
struct StopOut {
    /// The object the arm works on from here; null at a stop where only
    /// the back lamps work.
    object: Option<String>,
    x_m: f64,
    y_m: f64,
    yaw_rad: f64,
    stop_time_s: f64,
}

#[derive(Serialize)]
struct SegmentOut {
    object: String,
    stop: usize,
    start_m: [f64; 3],
    end_m: [f64; 3],
    facing: [f64; 3],
    tube_axis: [f64; 3],
    /// Distance from the surface to the head, m.
    standoff_m: f64,
    /// Lean of the facing off the surface normal, rad.
    lean_rad: f64,
    dwell_s: f64,
    min_dwell_s: f64,
    speed_m_per_s: f64,
}

#[derive(Serialize)]
struct PlanFile<'a> {
    summary: &'a Summary,
    stops: Vec<StopOut>,
    segments: Vec<SegmentOut>,
}

/// The surface points as a binary little-endian PLY (Open3D, CloudCompare
/// and MeshLab open it): `x y z nx ny nz` (float, m), `dose_mj_per_cm2`
/// and `target_mj_per_cm2` (float), `status` (uchar: 0 met, 1 short,
/// 2 unreachable), `object` (int, the scene's object index), `hotspot`
/// (uchar) and `red green blue` (uchar: green met, orange short, red
/// unreachable).
pub fn write_points_ply(
    points: &uvbot_surface::SurfacePoints,
    dose_j_per_m2: &[f64],
    unreachable: &[bool],
    comment: &str,
    path: &Path,
) -> std::io::Result<()> {
    use uvbot_scene::ply_out::{write_vertices, Kind, Value};
    let mut columns: Vec<(&str, Kind)> = [
        "x",
        "y",
        "z",
        "nx",
        "ny",
        "nz",
        "dose_mj_per_cm2",
        "target_mj_per_cm2",
    ]
    .map(|n| (n, Kind::Float))
    .to_vec();
    columns.extend([("status", Kind::UChar), ("object", Kind::Int)]);
    columns.extend(["hotspot", "red", "green", "blue"].map(|n| (n, Kind::UChar)));
    let rows = points.points.iter().enumerate().map(|(k, p)| {
        let dose = dose_mj_per_cm2(dose_j_per_m2[k]);
        let target = dose_mj_per_cm2(p.target_j_per_m2);
        let status = point_status(unreachable[k], dose, target);
        let rgb = [[40, 170, 60], [240, 150, 30], [210, 30, 30]][status as usize];
        let mut r: Vec<Value> = [
            p.position_m.x,
            p.position_m.y,
            p.position_m.z,
            p.normal.x,
            p.normal.y,
            p.normal.z,
            dose,
            target,
        ]
        .map(Value::Float)
        .to_vec();
        r.extend([
            Value::UChar(status),
            Value::Int(p.object as i32),
            Value::UChar(u8::from(p.hotspot)),
        ]);
        r.extend(rgb.map(Value::UChar));
        r
    });
    write_vertices(path, comment, &columns, rows)
}

/// A point's status in `points.ply` (0, 1, 2) and `points.csv` (its name):
/// at its target (within 1e-6), short of it, or beyond every column.
const POINT_STATUS: [&str; 3] = ["met", "short", "unreachable"];

fn point_status(unreachable: bool, dose_mj_per_cm2: f64, target_mj_per_cm2: f64) -> u8 {
    if unreachable {
        2
    } else if dose_mj_per_cm2 >= target_mj_per_cm2 * (1.0 - 1e-6) {
        0
    } else {
        1
    }
}

/// Writes `plan.json`, `points.csv`, `points.ply` and `cards.csv` into `dir` (created).
pub fn write_plan(
    scene: &Scene,
    plan: &Plan,
    summary: &Summary,
    dir: &Path,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_plan_json(scene, plan, summary, dir)?;
    let mut unreachable = vec![false; plan.points.points.len()];
    for &r in &plan.solution.unreachable_rows {
        unreachable[r] = true;
    }
    write_points_csv(scene, plan, &unreachable, dir)?;
    write_points_ply(
        &plan.points,
        &plan.point_dose_j_per_m2,
        &unreachable,
        &format!(
            "uvbot plan of {}: planned UV-C dose per surface point",
            scene.name
        ),
        &dir.join("points.ply"),
    )?;
    write_cards_csv(scene, plan, dir)
}

/// `plan.json`: the summary, each stop with its lamps-only time, each
/// segment with its poses and dwell.
fn write_plan_json(
    scene: &Scene,
    plan: &Plan,
    summary: &Summary,
    dir: &Path,
) -> std::io::Result<()> {
    let sol = &plan.solution;
    let mut stop_dwell = vec![0.0; plan.arm.stops.len()];
    let mut segments = Vec::new();
    for (c, col) in plan.columns.iter().enumerate() {
        match *col {
            Column::Stop(k) => stop_dwell[k] = sol.dwell_s[c],
            Column::Segment(k) => {
                let s = &plan.arm.segments[k];
                let (start, facing, axis) = pose_summary(&s.start);
                let (end, _, _) = pose_summary(&s.end);
                segments.push(SegmentOut {
                    object: scene.objects[s.object].id.clone(),
                    stop: s.stop,
                    start_m: start,
                    end_m: end,
                    facing,
                    tube_axis: axis,
                    standoff_m: s.aim.standoff_m,
                    lean_rad: s.aim.lean_u_rad.tan().hypot(s.aim.lean_v_rad.tan()).atan(),
                    dwell_s: sol.dwell_s[c],
                    min_dwell_s: plan.lower_bound_s[c],
                    speed_m_per_s: segment_speed_m_per_s(plan, c).unwrap_or(0.0),
                });
            }
        }
    }
    let stops = plan
        .arm
        .stops
        .iter()
        .enumerate()
        .map(|(k, s)| StopOut {
            object: s.object.map(|o| scene.objects[o].id.clone()),
            x_m: s.pose.x_m,
            y_m: s.pose.y_m,
            yaw_rad: s.pose.yaw_rad,
            stop_time_s: stop_dwell[k],
        })
        .collect();
    let file = PlanFile {
        summary,
        stops,
        segments,
    };
    let json = serde_json::to_string_pretty(&file).map_err(std::io::Error::other)?;
    uvbot_core::write_atomic(&dir.join("plan.json"), (json + "\n").as_bytes())
}

/// `points.csv`: every surface point with its normal, area, object,
/// target, planned dose and status.
fn write_points_csv(
    scene: &Scene,
    plan: &Plan,
    unreachable: &[bool],
    dir: &Path,
) -> std::io::Result<()> {
    let mut csv = String::from("x_m,y_m,z_m,nx,ny,nz,area_m2,object,hotspot,target_mj_per_cm2,planned_dose_mj_per_cm2,status\n");
    for (k, p) in plan.points.points.iter().enumerate() {
        // + 0.0: no negative zero in the files
        let dose = dose_mj_per_cm2(plan.point_dose_j_per_m2[k]) + 0.0;
        let target = dose_mj_per_cm2(p.target_j_per_m2);
        let status = POINT_STATUS[point_status(unreachable[k], dose, target) as usize];
        let _ = writeln!(
            csv,
            "{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.6e},{},{},{},{:.4},{}",
            p.position_m.x,
            p.position_m.y,
            p.position_m.z,
            p.normal.x,
            p.normal.y,
            p.normal.z,
            p.area_m2,
            scene.objects[p.object as usize].id,
            p.hotspot,
            target,
            dose,
            status
        );
    }
    uvbot_core::write_atomic(&dir.join("points.csv"), csv.as_bytes())?;
    Ok(())
}

/// `cards.csv`: each card's dose and reading against HCR's and OCR's thresholds.
fn write_cards_csv(scene: &Scene, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    let hcr = dose_mj_per_cm2(scene.standards.hcr_threshold_j_per_m2);
    let ocr = dose_mj_per_cm2(scene.standards.ocr_threshold_j_per_m2);
    let mut csv = format!("card,object,hotspot,dose_mj_per_cm2,card_reading_mj_per_cm2,passes_hcr_{hcr}_mj,passes_ocr_{ocr}_mj\n");
    for (k, c) in scene.cards.iter().enumerate() {
        let dose = dose_mj_per_cm2(plan.card_dose_j_per_m2[k]);
        let obj = &scene.objects[c.object];
        let _ = writeln!(
            csv,
            "{},{},{},{:.4},{:.1},{},{}",
            c.id,
            obj.id,
            obj.hotspot,
            dose,
            dose.min(CARD_SATURATION_MJ_PER_CM2),
            if obj.hotspot {
                (dose >= hcr).to_string()
            } else {
                "n/a".into()
            },
            dose >= ocr
        );
    }
    uvbot_core::write_atomic(&dir.join("cards.csv"), csv.as_bytes())?;
    Ok(())
}
