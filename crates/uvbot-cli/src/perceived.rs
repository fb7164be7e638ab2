//! `uvbot compare --perceive`: the room surveyed in simulation and perceived (the simulated
//! D435 and detector, the same perception as on real data), planned on what was perceived, and
//! that plan's light scored on the truth beside the plan made on the truth.

use std::path::Path;

use anyhow::Result;
use uvbot_core::{dose_mj_per_cm2, format_duration};
use uvbot_mission::mission::{execute, Execution, MissionSettings, Room};
use uvbot_mission::{card_doses, plan_where, Plan, PlanSettings, Progress};
use uvbot_perception::perceive::PerceiveSettings;
use uvbot_perception::sim::{check, survey, survey_poses, SurveySettings};
use uvbot_scene::Scene;

/// A plan's light on the truth.
#[derive(Debug, Clone, serde::Serialize)]
struct OnTruth {
    planned_on: &'static str,
    hcr: [usize; 2],
    ocr: [usize; 2],
    hotspot_area_at_25: f64,
    other_area_at_5: f64,
    uv_time_s: f64,
    /// The tour driven in the true room: legs reached, of all.
    legs: [usize; 2],
    drive_time_s: f64,
    execution_time_s: f64,
    /// Hotspot cards at the HCR threshold at the true poses (localization on).
    hcr_true_pose: Option<[usize; 2]>,
}

/// The plan's light on the truth, as carried out (`ex`: stops not reached are not lit).
fn score(
    truth: &Scene,
    points: &uvbot_surface::SurfacePoints,
    plan: &Plan,
    ex: &Execution,
    s: &PlanSettings,
    planned_on: &'static str,
) -> Result<OnTruth> {
    let (hcr_t, ocr_t) = (
        truth.standards.hcr_threshold_j_per_m2,
        truth.standards.ocr_threshold_j_per_m2,
    );
    let cards = card_doses(truth, &plan.emitters, &ex.dwell_s, &s.dose)?;
    let hot: Vec<f64> = truth
        .cards
        .iter()
        .zip(&cards)
        .filter(|(c, _)| truth.objects[c.object].hotspot)
        .map(|(_, d)| *d)
        .collect();
    let settings = uvbot_dose::DoseMatrixSettings {
        relative_drop: 0.0,
        ..s.dose.clone()
    };
    let (m, _) = uvbot_dose::DoseMatrix::assemble(
        &points.positions(),
        &points.normals(),
        &plan.emitters,
        truth,
        &settings,
        &|_| {},
    )?;
    let dose = m.mul(&ex.dwell_s);
    let share = |hotspot: bool, thr: f64| {
        let (mut a, mut ok) = (0.0, 0.0);
        for (p, d) in points.points.iter().zip(&dose) {
            if p.hotspot == hotspot {
                a += p.area_m2;
                if *d >= thr {
                    ok += p.area_m2;
                }
            }
        }
        if a > 0.0 {
            ok / a
        } else {
            1.0
        }
    };
    Ok(OnTruth {
        planned_on,
        hcr: [hot.iter().filter(|d| **d >= hcr_t).count(), hot.len()],
        ocr: [cards.iter().filter(|d| **d >= ocr_t).count(), cards.len()],
        hotspot_area_at_25: share(true, hcr_t),
        other_area_at_5: share(false, ocr_t),
        uv_time_s: ex.time.arm_sweeping_s + ex.time.lamps_alone_s,
        legs: [ex.legs_reached(), ex.legs.len()],
        drive_time_s: ex.time.driving_s,
        execution_time_s: ex.execution_time_s,
        hcr_true_pose: ex
            .truth
            .as_ref()
            .map(|t| [t.coverage.hotspot_cards_ok, t.coverage.hotspot_cards]),
    })
}

/// A plan on `scene`'s own map (belief: for the perceived scene, the map perception made).
fn plan_on(scene: &Scene, s: &PlanSettings, progress: &dyn Progress) -> Result<Plan> {
    let room = Room::new(scene)?;
    Ok(plan_where(scene, s, &|p| room.admissible(p), progress)?)
}

/// Runs the comparison and writes `OUT/perceived/` (perception's files and scene) and
/// `OUT/perception.json`.
pub fn run(
    truth: &Scene,
    settings: &MissionSettings,
    out: &Path,
    progress: &dyn Progress,
) -> Result<()> {
    let s = &settings.plan;
    let survey_settings = SurveySettings::default();
    let poses = survey_poses(truth, &survey_settings);
    progress.stage("surveying in simulation, frames", poses.len() as u64);
    let t0 = std::time::Instant::now();
    let sv = survey(
        truth,
        &survey_settings,
        &PerceiveSettings::default(),
        &|_, _| progress.inc(1),
    )?;
    let p = &sv.perception;
    progress.finish();
    let survey_s = t0.elapsed().as_secs_f64();
    let dir = out.join("perceived");
    uvbot_perception::output::write_all(p, &dir, Path::new("simulated detector"))?;
    let perceived = uvbot_scene::load_scene(&dir.join("scene.toml"))?;
    let truth_points = uvbot_surface::sample_scene(truth);
    let c = check(truth, &truth_points, p, poses.len());
    let pl = &sv.placement;
    let on_perceived = plan_on(&perceived, s, progress)?;
    let on_truth = plan_on(truth, s, progress)?;
    // both plans carried out in the true room
    let room = Room::new(truth)?;
    let mut rows = Vec::new();
    for (plan, on) in [(&on_truth, "truth"), (&on_perceived, "perception")] {
        let ex = execute(truth, &room, plan, &truth_points, settings, progress)?;
        rows.push(score(truth, &truth_points, plan, &ex, s, on)?);
    }
    println!(
        "perception (simulated survey: {} frames of the D435 model, {:.0} s): cloud error median {:.1} mm, p95 {:.1} mm; \
         hotspot area reconstructed {:.1} %; missed: {}; invented: {}",
        c.frames,
        survey_s,
        1e3 * c.cloud_error_median_m,
        1e3 * c.cloud_error_p95_m,
        100.0 * c.hotspot_area_reconstructed,
        if c.missed.is_empty() { "none".into() } else { c.missed.join(", ") },
        if c.invented.is_empty() { "none".into() } else { c.invented.join(", ") },
    );
    println!(
        "placing {} true detections: by depth {} (to the object's footprint: median {:.1} cm, p95 {:.1} cm); \
         by the LiDAR's points in the box (the paper's way) {} (median {:.1} cm, p95 {:.1} cm)",
        pl.detections,
        pl.by_depth,
        100.0 * pl.depth_error_median_m,
        100.0 * pl.depth_error_p95_m,
        pl.by_lidar,
        100.0 * pl.lidar_error_median_m,
        100.0 * pl.lidar_error_p95_m
    );
    println!(
        "{:<12} {:>7} {:>7} {:>14} {:>12} {:>12} {:>12} {:>12} {:>7} {:>9}",
        "planned on",
        "HCR",
        "OCR",
        "hot area ≥25",
        "other ≥5",
        "UV time",
        "drive",
        "ET",
        "legs",
        "HCR true"
    );
    for r in &rows {
        println!(
            "{:<12} {:>7} {:>7} {:>13.1} % {:>10.1} % {:>12} {:>12} {:>12} {:>7} {:>9}",
            r.planned_on,
            format!("{}/{}", r.hcr[0], r.hcr[1]),
            format!("{}/{}", r.ocr[0], r.ocr[1]),
            100.0 * r.hotspot_area_at_25,
            100.0 * r.other_area_at_5,
            format_duration(r.uv_time_s),
            format_duration(r.drive_time_s),
            format_duration(r.execution_time_s),
            format!("{}/{}", r.legs[0], r.legs[1]),
            r.hcr_true_pose
                .map_or("—".into(), |[a, b]| format!("{a}/{b}"))
        );
    }
    println!(
        "(scored on the truth: its surfaces, cards and shadows; the perceived scene's only targets are its hotspot clouds; \
         each tour driven in the true room, stops not reached not lit; \"HCR true\" at the true poses)"
    );
    let json = serde_json::json!({
        // no wall times in files: the same seed writes the same bytes
        "survey": { "frames": c.frames, "camera": survey_settings.camera, "detector": survey_settings.detector },
        "check": c,
        "placement": pl,
        "hcr_threshold_mj_per_cm2": dose_mj_per_cm2(truth.standards.hcr_threshold_j_per_m2),
        "on_truth": rows,
        "perceived_scene": dir.join("scene.toml"),
    });
    // the report `compare` wrote gains the perception section
    let figures = uvbot_report::perception::PerceptionFigures {
        frames: c.frames,
        cloud_error_m: [c.cloud_error_median_m, c.cloud_error_p95_m],
        area_reconstructed: c.hotspot_area_reconstructed,
        missed: c.missed.clone(),
        invented: c.invented.clone(),
        placed: [pl.detections, pl.by_depth, pl.by_lidar],
        depth_error_m: [pl.depth_error_median_m, pl.depth_error_p95_m],
        lidar_error_m: [pl.lidar_error_median_m, pl.lidar_error_p95_m],
        plans: rows
            .iter()
            .map(|r| uvbot_report::perception::PlanOnTruth {
                planned_on: r.planned_on.to_string(),
                hcr: r.hcr,
                ocr: r.ocr,
                hotspot_area: r.hotspot_area_at_25,
                other_area: r.other_area_at_5,
                uv_time_s: r.uv_time_s,
                legs: r.legs,
                execution_time_s: r.execution_time_s,
                hcr_true_pose: r.hcr_true_pose,
            })
            .collect(),
    };
    let report = out.join("report.html");
    if let Ok(html) = std::fs::read_to_string(&report) {
        uvbot_core::write_atomic(
            &report,
            uvbot_report::perception::insert(&html, &figures).as_bytes(),
        )?;
    }
    let path = out.join("perception.json");
    uvbot_core::write_atomic(&path, &serde_json::to_vec_pretty(&json)?)?;
    println!("wrote          {}", path.display());
    Ok(())
}
