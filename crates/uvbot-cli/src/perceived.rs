//! `uvbot compare --perceive`: the room surveyed in simulation and perceived (the simulated
//! D435 and detector, the same perception as on real data), planned on what was perceived, and
//! that plan's light scored on the truth beside the plan made on the truth.

use std::path::Path;

use anyhow::Result;
use uvbot_core::{dose_mj_per_cm2, format_duration};
use uvbot_mission::survey::{believed_room, driven_survey, lidar_room, SurveyDriven};
use uvbot_mission::{execute, Execution, MissionSettings, Room, Rooms};
use uvbot_perception::perceive::PerceiveSettings;
use uvbot_plan::{card_doses, plan_where, Plan, PlanSettings, Progress};
use uvbot_scene::Scene;
use uvbot_sim::survey::{check, survey_views, SurveySettings};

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
    /// Cards below their threshold: `card id on object id`.
    cards_below: Vec<String>,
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
    let cards = card_doses(truth, &plan.emitters, &ex.dwell_s, &s.dose)?;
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
    let area = uvbot_sim::area_shares(truth, &points.points, &m.mul(&ex.dwell_s));
    let c = uvbot_sim::card_coverage(truth, &cards);
    Ok(OnTruth {
        cards_below: uvbot_sim::cards_below(truth, &cards),
        planned_on,
        hcr: [c.hotspot_cards_ok, c.hotspot_cards],
        ocr: [c.cards_ok, c.cards],
        hotspot_area_at_25: area.hotspot,
        other_area_at_5: area.other,
        uv_time_s: ex.time.arm_sweeping_s + ex.time.lamps_alone_s,
        legs: [ex.legs_reached(), ex.legs.len()],
        drive_time_s: ex.time.driving_s,
        execution_time_s: ex.execution_time_s(),
        hcr_true_pose: ex
            .truth
            .as_ref()
            .map(|t| [t.coverage.hotspot_cards_ok, t.coverage.hotspot_cards]),
    })
}

/// A plan on `scene` with stops admissible on `room`'s map, the arm keeping
/// the room's clearance (as a mission's).
fn plan_on(scene: &Scene, room: &Room, s: &PlanSettings, progress: &dyn Progress) -> Result<Plan> {
    let s = PlanSettings {
        arm_pose_margin_m: room.clearance_m(),
        ..s.clone()
    };
    Ok(plan_where(scene, &s, &|p| room.admissible(p), progress)?)
}

/// Runs the comparison and writes `OUT/perceived/` (perception's files and scene) and
/// `OUT/perception.json`; returns the report's figures.
pub fn run(
    truth: &Scene,
    settings: &MissionSettings,
    out: &Path,
    progress: &dyn Progress,
) -> Result<uvbot_report::perception::PerceptionFigures> {
    let s = &settings.plan;
    let survey_settings = SurveySettings::default();
    let room = Room::new(truth)?;
    // the survey drives on what the robot has before it: its LiDAR map
    let lidar_room = lidar_room(truth, settings, &room)?;
    let survey_rooms = Rooms {
        nav: &lidar_room,
        world: &room,
    };
    let (views, driven) = driven_survey(truth, survey_rooms, &survey_settings, settings, progress);
    progress.stage("surveying in simulation, frames", views.len() as u64);
    let t0 = std::time::Instant::now();
    let sv = survey_views(
        truth,
        &survey_settings,
        &PerceiveSettings::default(),
        &views,
        &|_, _| progress.inc(1),
    )?;
    let p = &sv.perception;
    progress.finish();
    let survey_s = t0.elapsed().as_secs_f64();
    let dir = out.join("perceived");
    uvbot_perception::output::write_all(p, &dir, Path::new("simulated detector"))?;
    let perceived = uvbot_scene::load_scene(&dir.join("scene.toml"))?;
    let truth_points = uvbot_surface::sample_scene(truth);
    let c = check(truth, &truth_points, p, views.len());
    let pl = &sv.placement;
    let floor = uvbot_map::ros::read(&dir.join("map.yaml"))?;
    let believed = believed_room(truth, &perceived, &floor, settings, &room)?;
    let on_perceived = plan_on(&perceived, &believed, s, progress)?;
    let on_truth = plan_on(truth, &room, s, progress)?;
    // both plans carried out in the true room, each driven on the room its
    // robot had
    let mut rows = Vec::new();
    for (plan, nav, on) in [
        (&on_truth, &room, "truth"),
        (&on_perceived, &believed, "perception"),
    ] {
        let rooms = Rooms { nav, world: &room };
        let ex = execute(truth, rooms, plan, &truth_points, settings, progress)?;
        rows.push(score(truth, &truth_points, plan, &ex, s, on)?);
    }
    print_survey(&driven, &c, survey_s, pl);
    print_plans(&rows, &driven);
    let json = serde_json::json!({
        // no wall times in files: the same seed writes the same bytes
        "survey": { "frames": c.frames, "camera": survey_settings.camera, "detector": survey_settings.detector, "driven": driven },
        "check": c,
        "placement": pl,
        "hcr_threshold_mj_per_cm2": dose_mj_per_cm2(truth.standards.hcr_threshold_j_per_m2),
        "on_truth": rows,
        "perceived_scene": dir.join("scene.toml"),
    });
    let path = out.join("perception.json");
    uvbot_core::write_atomic(&path, &serde_json::to_vec_pretty(&json)?)?;
    println!("wrote          {}", path.display());
    // the report's perception section
    Ok(report_figures(&c, pl, &driven, &rows))
}

/// The survey's and perception's figures, on stdout.
fn print_survey(
    driven: &SurveyDriven,
    c: &uvbot_sim::survey::TruthCheck,
    survey_s: f64,
    pl: &uvbot_sim::survey::placement::PlacementCheck,
) {
    if driven.places_without_spot > 0 {
        println!(
            "survey: {} lattice places dropped, no spot within 0.3 m where the chassis can turn",
            driven.places_without_spot
        );
    }
    println!(
        "survey driven: {} of {} places reached, {} frames; driving {}, turning {}, frames {}: {} on the robot",
        driven.places_reached,
        driven.places,
        driven.frames,
        format_duration(driven.driving_s),
        format_duration(driven.turning_s),
        format_duration(driven.capture_s),
        format_duration(driven.total_s)
    );
    println!(
        "survey localization at the places: position error mean {:.1} cm, largest {:.1} cm; heading mean {:.2}°, largest {:.2}° \
         (frames are perceived at the estimate)",
        100.0 * driven.arrival_error_m[0],
        100.0 * driven.arrival_error_m[1],
        driven.arrival_error_deg[0],
        driven.arrival_error_deg[1]
    );
    for (at, why) in &driven.not_reached {
        println!(
            "survey place ({:.2}, {:.2}) not reached: {why}",
            at[0], at[1]
        );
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
}

/// Both plans' figures on the truth, on stdout.
fn print_plans(rows: &[OnTruth], driven: &SurveyDriven) {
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
    for r in rows {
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
    for r in rows.iter().filter(|r| !r.cards_below.is_empty()) {
        println!(
            "planned on {}: cards below their threshold: {}",
            r.planned_on,
            r.cards_below.join(", ")
        );
    }
    println!(
        "(scored on the truth: its surfaces, cards and shadows; the perceived scene's only targets are its hotspot clouds; \
         each tour driven in the true room, stops not reached not lit; \"HCR true\" at the true poses)"
    );
    if let Some(r) = rows.iter().find(|r| r.planned_on == "perception") {
        println!(
            "perception's ET with its survey: {} (survey {} + disinfection {})",
            format_duration(driven.total_s + r.execution_time_s),
            format_duration(driven.total_s),
            format_duration(r.execution_time_s)
        );
    }
}

/// The report section's figures.
fn report_figures(
    c: &uvbot_sim::survey::TruthCheck,
    pl: &uvbot_sim::survey::placement::PlacementCheck,
    driven: &SurveyDriven,
    rows: &[OnTruth],
) -> uvbot_report::perception::PerceptionFigures {
    uvbot_report::perception::PerceptionFigures {
        frames: c.frames,
        survey: [driven.places_reached, driven.places],
        survey_time_s: driven.total_s,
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
    }
}
