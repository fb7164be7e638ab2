//! `uvbot compare --perceive`: the room surveyed in simulation and perceived (the simulated
//! D435 and detector, the same perception as on real data), planned on what was perceived, and
//! that plan's light scored on the truth beside the plan made on the truth.

use std::path::Path;

use anyhow::Result;
use uvbot_core::{dose_mj_per_cm2, format_duration, EstimatedPose, Pose2, TruePose};
use uvbot_mission::{execute, Execution, MissionSettings, Room, Rooms};
use uvbot_perception::perceive::PerceiveSettings;
use uvbot_plan::{card_doses, plan_where, Plan, PlanSettings, Progress};
use uvbot_scene::Scene;
use uvbot_sim::survey::{check, survey_places, survey_views, SurveySettings, View};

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
        execution_time_s: ex.execution_time_s,
        hcr_true_pose: ex
            .truth
            .as_ref()
            .map(|t| [t.coverage.hotspot_cards_ok, t.coverage.hotspot_cards]),
    })
}

/// The survey as the robot drives it.
#[derive(Debug, Clone, serde::Serialize)]
struct SurveyDriven {
    places: usize,
    /// Lattice places with no spot to turn on within 0.3 m (dropped).
    places_without_spot: usize,
    places_reached: usize,
    /// Places never reached `[x, y]`, with how their leg ended.
    not_reached: Vec<([f64; 2], String)>,
    frames: usize,
    /// At the places reached, the estimate's error: position (mean, largest), m.
    arrival_error_m: [f64; 2],
    /// … heading (mean, largest), degrees.
    arrival_error_deg: [f64; 2],
    driving_s: f64,
    turning_s: f64,
    capture_s: f64,
    total_s: f64,
}

/// Offsets tried, nearest first, to move a survey place to where the chassis can turn on the
/// spot: a 5-cm grid out to 0.3 m, ordered by distance (ties in a fixed order).
fn spin_nudges() -> Vec<[f64; 2]> {
    let mut ij: Vec<(i32, i32)> = (-6..=6)
        .flat_map(|i| (-6..=6).map(move |j| (i, j)))
        .filter(|(i, j)| i * i + j * j <= 36)
        .collect();
    ij.sort_by_key(|&(i, j)| (i * i + j * j, i, j));
    ij.into_iter()
        .map(|(i, j)| [0.05 * f64::from(i), 0.05 * f64::from(j)])
        .collect()
}

/// Time to turn on the spot by `angle` from rest to rest, at most `w` rad/s and `a` rad/s².
fn turn_time_s(angle: f64, w: f64, a: f64) -> f64 {
    if angle * a <= w * w {
        2.0 * (angle / a).sqrt()
    } else {
        angle / w + w / a
    }
}

/// The survey's lattice places (`survey_places`), visited by the robot's tour in the true room;
/// at each place reached it turns on the spot through the headings, one frame at each. The
/// views: where each frame was truly taken, and where the robot believed it was.
fn driven_survey(
    truth: &Scene,
    room: &Room,
    ss: &SurveySettings,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> (Vec<View>, SurveyDriven) {
    let h = ss.headings.max(1);
    // the robot turns on the spot at each place: a lattice place where it
    // cannot is moved to the nearest spot within 0.3 m where it can
    let lattice = survey_places(truth, ss);
    let nudges = spin_nudges();
    let places: Vec<uvbot_core::Pose2> = lattice
        .chunks(h)
        .filter_map(|c| {
            let (x, y) = (c[0].x_m, c[0].y_m);
            nudges
                .iter()
                .map(|d| (x + d[0], y + d[1]))
                .find(|&(x, y)| room.spin_spot(x, y))
                .map(|(x, y)| uvbot_core::Pose2::new(x, y, c[0].yaw_rad))
        })
        .collect();
    let no_spot = lattice.len() / h - places.len();
    let tour = uvbot_mission::drive_through(truth, room, &places, settings, progress);
    let step = std::f64::consts::TAU / h as f64;
    let mut views = Vec::new();
    for &k in &tour.order {
        if let Some(a) = tour.arrivals[k] {
            for j in 0..h {
                let turn = |p: Pose2| Pose2::new(p.x_m, p.y_m, p.yaw_rad + j as f64 * step);
                views.push(View {
                    truth: TruePose::new(turn(a.truth.pose())),
                    believed: EstimatedPose::new(turn(a.estimate.pose())),
                });
            }
        }
    }
    let reached = views.len() / h;
    let (mut pos, mut yaw) = (Vec::new(), Vec::new());
    for a in tour.arrivals.iter().flatten() {
        let (truth, estimate) = (a.truth.pose(), a.estimate.pose());
        pos.push(truth.distance(&estimate));
        let d = (truth.yaw_rad - estimate.yaw_rad).rem_euclid(std::f64::consts::TAU);
        yaw.push(d.min(std::f64::consts::TAU - d).to_degrees());
    }
    let mean_max = |v: &[f64]| {
        [
            v.iter().sum::<f64>() / v.len().max(1) as f64,
            v.iter().fold(0.0f64, |a, b| a.max(*b)),
        ]
    };
    let not_reached = tour
        .legs
        .iter()
        .filter(|l| l.to > 0 && tour.arrivals[l.to - 1].is_none())
        .map(|l| ([l.goal.x_m, l.goal.y_m], format!("{:?}", l.status)))
        .collect();
    let dwa = &settings.dwa;
    let turning_s = (reached * (h - 1)) as f64
        * turn_time_s(step, dwa.max_turn_rad_per_s, dwa.max_turn_accel_rad_per_s2);
    let capture_s = views.len() as f64 * ss.capture_s;
    let d = SurveyDriven {
        places: places.len(),
        places_without_spot: no_spot,
        places_reached: reached,
        not_reached,
        frames: views.len(),
        arrival_error_m: mean_max(&pos),
        arrival_error_deg: mean_max(&yaw),
        driving_s: tour.drive_s,
        turning_s,
        capture_s,
        total_s: tour.drive_s + turning_s + capture_s,
    };
    (views, d)
}

/// The room the robot believes after its survey: the LiDAR map it
/// localizes on with the obstacles of the floor map perception made laid
/// over it, and its dock where it truly
/// started (it starts every run there, the survey's too), the floor under
/// it free. The truth gives the LiDAR map as a mapping run would have.
fn believed_room(
    truth: &Scene,
    perceived: &Scene,
    dir: &Path,
    settings: &MissionSettings,
    world: &Room,
) -> Result<Room> {
    let onboard = settings.localization.unwrap_or_default();
    let section = uvbot_sim::Section::of(truth, onboard.lidar.mount_height_m);
    let lidar = uvbot_sim::lidar_map(&section, onboard.map_resolution_m);
    let floor = uvbot_map::ros::read(&dir.join("map.yaml"))?;
    // a layered map, as a navigation stack's costmap: the LiDAR map it
    // localizes on, on the planning grid of a given room (2.5 cm), with the
    // obstacles perception found laid over it; where the camera did not
    // look, the LiDAR map says
    let fine = uvbot_map::RasterSettings::for_scene(truth).resolution_m;
    let ((a0, a1), (b0, b1)) = (lidar.extent_m(), floor.extent_m());
    let lo = [a0[0].min(b0[0]), a0[1].min(b0[1])];
    let hi = [a1[0].max(b1[0]), a1[1].max(b1[1])];
    let mut map = lidar.resampled(fine, lo, hi).with_obstacles_of(&floor);
    let dock = world.start;
    world
        .footprint
        .clear_under(&mut map, dock.x_m, dock.y_m, dock.yaw_rad);
    Ok(Room::with_map_at(perceived, map, dock)?)
}

/// A plan on `scene` with stops admissible on `room`'s map.
fn plan_on(scene: &Scene, room: &Room, s: &PlanSettings, progress: &dyn Progress) -> Result<Plan> {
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
    let room = Room::new(truth)?;
    let (views, driven) = driven_survey(truth, &room, &survey_settings, settings, progress);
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
    let believed = believed_room(truth, &perceived, &dir, settings, &room)?;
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
    // the report `compare` wrote gains the perception section
    let figures = report_figures(&c, pl, &driven, &rows);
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
