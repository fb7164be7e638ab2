//! `uvbot compare`: the paper's three robots on one room, in the layout of
//! its Tables I and II, plus the mission's parts and compare.json.

use std::path::Path;

use anyhow::{Context, Result};
use uvbot_core::format_duration;
use uvbot_mission::{self as mission, Mission, MissionSettings, Preparation, RobotKind, Room};
use uvbot_nav::dwa::LegStatus;
use uvbot_plan::Progress;

/// Runs the three robots, prints the tables and writes the files.
pub fn run(
    scene: &uvbot_scene::Scene,
    map: Option<&Path>,
    settings: &MissionSettings,
    preparation: Option<&Preparation>,
    out: &Path,
    progress: &dyn Progress,
) -> Result<Vec<Mission>> {
    let (room, missions) = simulate(scene, map, settings, preparation, out, progress)?;
    println!(
        "== {} — start ({:.2}, {:.2}) ==",
        scene.name, room.start.x_m, room.start.y_m
    );
    crate::plan_out::print_clipped(scene);
    print_table(&missions);
    print_light(&missions);
    print_access(scene, &room)?;
    print_versus(&missions);
    print_notes(&missions);
    print_truth(&missions);
    print_safety(&missions);
    Ok(missions)
}

/// Runs the three robots and writes the map, the dose clouds and
/// `compare.json` (with the room's `preparation` list, when found) into
/// `out`; prints nothing.
pub fn simulate(
    scene: &uvbot_scene::Scene,
    map: Option<&Path>,
    settings: &MissionSettings,
    preparation: Option<&Preparation>,
    out: &Path,
    progress: &dyn Progress,
) -> Result<(Room, Vec<Mission>)> {
    let room = match map {
        None => Room::new(scene)?,
        Some(yaml) => Room::with_map(scene, uvbot_map::ros::read(yaml)?)
            .with_context(|| format!("driving on the map {}", yaml.display()))?,
    };
    uvbot_map::ros::write(&room.map, out, "map")?;
    let missions = mission::run_all(scene, &room, settings, progress)?;
    write_files(scene, &missions, preparation, out)?;
    Ok((room, missions))
}

/// The paper's table: HCR, OCR, ET and its parts, stops, areas, legs.
fn print_table(missions: &[Mission]) {
    println!(
        "{:<10} {:>7} {:>7} {:>11}   {:>11} {:>11} {:>11} {:>11} {:>11} {:>6} {:>9} {:>9}  legs",
        "robot",
        "HCR",
        "OCR",
        "ET",
        "UV",
        "arm sweeps",
        "lamps alone",
        "drive",
        "arm",
        "stops",
        "hot area",
        "all area"
    );
    for m in missions {
        let c = &m.coverage;
        let reached = m.legs_reached();
        let failed: Vec<String> = m
            .legs
            .iter()
            .filter(|l| l.status != LegStatus::Reached)
            .map(|l| format!("{}→{} {:?} after {}", l.from, l.to, l.status, l.attempts))
            .collect();
        println!(
            "{:<10} {:>6.1}% {:>6.1}% {:>11}   {:>11} {:>11} {:>11} {:>11} {:>11} {:>6} {:>8.1}% {:>8.1}%  {}/{} reached{}",
            m.robot.name(),
            c.hcr_percent(),
            c.ocr_percent(),
            format_duration(m.execution_time_s()),
            format_duration(m.uv_time_s()),
            format_duration(m.time.arm_sweeping_s),
            format_duration(m.time.lamps_alone_s),
            format_duration(m.drive_time_s()),
            format_duration(m.arm_transit_s()),
            m.stops.len(),
            100.0 * c.hotspot_area_share,
            100.0 * c.area_share,
            reached,
            m.legs.len(),
            if failed.is_empty() {
                String::new()
            } else {
                format!(" ({}; {} stops missed, not dosed)", failed.join(", "), m.missed_stops)
            }
        );
    }
}

/// Each robot's light against what its targets need.
fn print_light(missions: &[Mission]) {
    println!(
        "light used: each lamp group's UV-C energy against what the targets need (Σ area × target)"
    );
    for m in missions {
        let e = &m.energy;
        let groups: Vec<String> = e.groups.iter().map(|g| g.describe()).collect();
        println!(
            "  {:<10} {}; targets need {:.1} kJ: {:.2} % of the light",
            m.robot.name(),
            groups.join(", "),
            e.needed_j / 1e3,
            100.0 * e.efficiency()
        );
    }
}

/// The hotspots the base cannot get to on this map.
fn print_access(scene: &uvbot_scene::Scene, room: &Room) -> Result<()> {
    for (id, access) in room.hotspot_access(scene, &uvbot_arm::Arm::for_robot(&scene.robot)?) {
        if access != mission::Access::Reachable {
            println!("hotspot `{id}`: {access:?} — the base cannot get to it on this map");
        }
    }
    Ok(())
}

/// Armbot-H's ET against Armbot-F's.
fn print_versus(missions: &[Mission]) {
    let et = |k: RobotKind| {
        missions
            .iter()
            .find(|m| m.robot == k)
            .map(|m| m.execution_time_s())
    };
    if let (Some(h), Some(f)) = (et(RobotKind::ArmbotH), et(RobotKind::ArmbotF)) {
        if f > 0.0 {
            println!("Armbot-H vs Armbot-F: ET {:+.1} %", 100.0 * (h / f - 1.0));
        }
    }
}

/// Each card below its threshold, the points no stop can dose, those left
/// short.
fn print_notes(missions: &[Mission]) {
    for m in missions {
        for n in &m.card_notes {
            println!(
                "{:<10} card {} on {}: {:.1} < {:.0} mJ/cm² — {}",
                m.robot.name(),
                n.card,
                n.object,
                n.dose_mj_per_cm2.max(0.0) + 0.0,
                n.threshold_mj_per_cm2,
                n.why
            );
        }
        if m.unreachable_points > 0 {
            println!(
                "{:<10} {} of {} points no arm stop can dose to target ({}): {}",
                m.robot.name(),
                m.unreachable_points,
                m.points,
                m.status.name(),
                m.unreachable_by_object
                    .iter()
                    .map(|(o, k)| format!("{o} {k}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        if !m.short_by_object.is_empty() {
            println!(
                "{:<10} {} of {} points left short at the surface price (meeting them costs more): {}",
                m.robot.name(),
                m.short_by_object.iter().map(|(_, k)| k).sum::<usize>(),
                m.points,
                m.short_by_object
                    .iter()
                    .map(|(o, k)| format!("{o} {k}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
}

/// A mission as `compare.json` writes it: its record and the room's
/// preparation list (the same in each robot's, so that the file stays one
/// list of missions).
#[derive(serde::Serialize)]
struct Written<'a> {
    #[serde(flatten)]
    mission: &'a Mission,
    room_preparation: Option<&'a Preparation>,
}

/// Each robot's dose cloud and `compare.json`.
fn write_files(
    scene: &uvbot_scene::Scene,
    missions: &[Mission],
    preparation: Option<&Preparation>,
    out: &Path,
) -> Result<()> {
    for m in missions {
        if let Some(c) = &m.dose_cloud {
            let name = m.robot.name().to_lowercase();
            let path = out.join(format!("points-{name}.ply"));
            uvbot_plan::output::write_points_ply(
                &c.points,
                &c.dose_j_per_m2,
                &c.unreachable,
                &format!(
                    "uvbot compare of {}: {} dose per surface point",
                    scene.name,
                    m.robot.name()
                ),
                &path,
            )
            .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let path = out.join("compare.json");
    let written: Vec<Written> = missions
        .iter()
        .map(|mission| Written {
            mission,
            room_preparation: preparation,
        })
        .collect();
    let text = serde_json::to_string_pretty(&written)?;
    uvbot_core::write_atomic(&path, text.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// `report.html`, once every part of the run is in (`sections`: those of
/// `--perceive` and the room preparation).
pub fn write_report(
    scene: &uvbot_scene::Scene,
    missions: &[Mission],
    sections: &uvbot_report::Sections,
    out: &Path,
) -> Result<()> {
    let html = uvbot_report::render(scene, missions, sections)?;
    let path = out.join("report.html");
    uvbot_core::write_atomic(&path, html.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "wrote {}/{{report.html, compare.json, points-<robot>.ply, map.yaml, map.pgm}}",
        out.display()
    );
    Ok(())
}

/// The table of belief against truth: localization error, cards at the
/// true poses, and the dose margin's effect and cost.
fn print_truth(missions: &[Mission]) {
    if missions.iter().all(|m| m.truth.is_none()) {
        return;
    }
    println!("-- at the true pose (the robot drove on its AMCL estimate) --");
    println!(
        "{:<10} {:>9} {:>9} {:>9} {:>7} {:>7} {:>15} {:>7} {:>5}   {:>7} {:>7} {:>7} {:>12}",
        "robot",
        "err mean",
        "err p95",
        "stop max",
        "HCR",
        "OCR",
        "hot area plan→",
        "contact",
        "arm",
        "margin",
        "HCR",
        "OCR",
        "ET cost"
    );
    for m in missions {
        let Some(t) = &m.truth else { continue };
        let l = &t.localization;
        let stop_max = t.worst_stop_error_m();
        let margin = if m.robot == RobotKind::Towerbot {
            format!("{:>7} {:>7} {:>7} {:>9}", "—", "", "", "")
        } else {
            format!(
                "{:>6.1}%{} {:>6.1}% {:>6.1}% {:>12}",
                100.0 * t.margin,
                if t.margin_capped { "!" } else { " " },
                t.coverage_with_margin.hcr_percent(),
                t.coverage_with_margin.ocr_percent(),
                format!("+{}", format_duration(t.margin_cost_s))
            )
        };
        println!(
            "{:<10} {:>7.1}cm {:>7.1}cm {:>7.1}cm {:>6.1}% {:>6.1}% {:>6.1}% → {:>5.1}% {:>7} {:>5}   {margin}",
            m.robot.name(),
            100.0 * l.error_mean_m,
            100.0 * l.error_p95_m,
            100.0 * stop_max,
            t.coverage.hcr_percent(),
            t.coverage.ocr_percent(),
            100.0 * t.area.hotspot_share_planned,
            100.0 * t.area.hotspot_share_true,
            l.contacts,
            t.arm.contacts,
        );
    }
    for m in missions {
        let Some(t) = &m.truth else { continue };
        if !t.localization.touched.is_empty() {
            println!(
                "{:<10} the true chassis touched: {}",
                m.robot.name(),
                t.localization.touched.join(", ")
            );
        }
        if !t.arm.touched.is_empty() {
            println!(
                "{:<10} the true arm touched: {} ({} of {} arm configurations)",
                m.robot.name(),
                t.arm.touched.join(", "),
                t.arm.contacts,
                t.arm.checks
            );
        }
    }
}

/// A run in which anyone took more UV than the exposure limit failed its
/// safety check, whatever else it did: an error naming each robot and
/// person (after every file and the report are written).
pub fn check_exposure(missions: &[Mission]) -> Result<()> {
    let over: Vec<String> = missions
        .iter()
        .filter_map(|m| m.safety.as_ref().map(|s| (m.robot, s)))
        .flat_map(|(robot, s)| {
            s.people
                .iter()
                .filter(|p| p.exposure_mj_per_cm2 > p.limit_mj_per_cm2)
                .map(move |p| {
                    format!(
                        "{} exposed {} to {:.1} mJ/cm² (limit {:.0} per 8 h)",
                        robot.name(),
                        p.person,
                        p.exposure_mj_per_cm2,
                        p.limit_mj_per_cm2
                    )
                })
        })
        .collect();
    if over.is_empty() {
        return Ok(());
    }
    anyhow::bail!(
        "the UV exposure limit was exceeded: {}; the run fails its safety check (its files and report are written)",
        over.join("; ")
    )
}

/// The interlock's timeline per robot and person: entered, detected, lamps
/// off, resumed, exposure against the 6 mJ/cm² limit.
fn print_safety(missions: &[Mission]) {
    let any = missions.iter().any(|m| m.safety.is_some());
    if !any {
        return;
    }
    println!("-- UV interlock (people found in the robot's own scans) --");
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |t| format!("{t:.1}"));
    for m in missions {
        let Some(s) = &m.safety else { continue };
        for p in &s.people {
            println!(
                "{:<10} {}: entered {:.1} s, detected {} s, lamps off {} s, resumed {} s; exposure {:.3} mJ/cm² (eyes {:.3}, skin {:.3}; limit {:.0} per 8 h){}",
                m.robot.name(),
                p.person,
                p.entered_s,
                opt(p.detected_s),
                opt(p.lamps_off_s),
                opt(p.resumed_s),
                p.exposure_mj_per_cm2,
                p.eye_exposure_mj_per_cm2,
                p.skin_exposure_mj_per_cm2,
                p.limit_mj_per_cm2,
                if p.exposure_mj_per_cm2 > p.limit_mj_per_cm2 { " OVER THE LIMIT" } else { "" }
            );
        }
        println!(
            "{:<10} lamps off {} time(s), {} added to ET; {} false alarm(s); without the make-up HCR {:.1} %, OCR {:.1} %{}",
            m.robot.name(),
            s.pauses.len(),
            format_duration(s.paused_s),
            s.false_alarms,
            s.hcr_without_makeup_percent,
            s.ocr_without_makeup_percent,
            if s.stops_given_up > 0 {
                format!(
                    "; {} stop(s) given up (the room never cleared): the round ended there, {} later stop(s) not lit ({} not spent)",
                    s.stops_given_up,
                    s.stops_skipped,
                    format_duration(s.skipped_s)
                )
            } else {
                String::new()
            }
        );
    }
}
