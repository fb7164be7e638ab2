//! The HTML report of a comparison ([`render`]): one self-contained page
//! (no external assets, SVG inline, drawn with plotters' SVG backend, which
//! needs no fonts) with
//! - the paper's table (HCR, OCR, ET) and the mission's parts;
//! - per robot, a top view of the room: objects and cards labelled, the
//!   driven path, the stops and the cards coloured by dose;
//! - per object, 3-D views of its surface points coloured by the dose each
//!   robot delivers;
//! - the dose of every card per robot against the 5 and 25 mJ/cm² lines
//!   (cards read at most 100 mJ/cm²);
//! - the UV time per object of the arm robots;
//! - a timeline of each mission (driving and lamps-on time per stop).
//!
//! Legends are HTML beside the plots, never over them.
//!
//! Deterministic: the same missions give the same bytes.
#![warn(missing_docs)]

pub mod perception;
mod preparation;
mod surfaces;
mod timeline;
mod topview;
mod truth;

use std::fmt::Write as _;

use plotters::prelude::*;
use uvbot_core::{dose_mj_per_cm2, format_duration};
use uvbot_mission::{Mission, MissionStatus};
use uvbot_scene::Scene;

/// Cards saturate here, mJ/cm².
pub const CARD_SATURATION_MJ_PER_CM2: f64 = 100.0;

/// A plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing the {what} plot: {message}")]
pub struct ReportError {
    /// Which plot.
    pub what: &'static str,
    /// The backend's message.
    pub message: String,
}

fn err<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> ReportError {
    move |e| ReportError {
        what,
        message: format!("{e:?}"),
    }
}

const ROBOT_COLOURS: [RGBColor; 3] = [
    RGBColor(120, 120, 120),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
];

/// The label at an integer tick of a category axis, none between.
fn index_label(labels: &[String], x: f64) -> String {
    let k = x.round();
    if (x - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < labels.len() {
        labels[k as usize].clone()
    } else {
        String::new()
    }
}

/// The dose plan's status in words (the solver's own word stays in the JSON).
fn plain_status(status: &MissionStatus) -> String {
    use uvbot_optimize::DwellStatus;
    match status {
        MissionStatus::Planned(DwellStatus::Optimal) => {
            "the shortest that doses every reachable point to its target".into()
        }
        MissionStatus::Fixed => "fixed path and time (no optimization)".into(),
        MissionStatus::Planned(DwellStatus::Infeasible) => {
            "no dwell times meet every target".into()
        }
        MissionStatus::Planned(DwellStatus::SolverFailed(why)) => {
            format!("the optimizer failed ({why})")
        }
    }
}

/// `#rrggbb` of a colour.
fn hex(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// What a legend entry looks like.
enum Swatch {
    /// A filled dot of this colour.
    Dot(String),
    /// A ring (a point that cannot be brought to target).
    Ring,
    /// A filled square.
    Box(String),
    /// A line.
    Line(String),
    /// A filled triangle.
    Triangle(String),
}

/// A legend as one HTML line of swatches and words, outside any plot.
fn legend(items: &[(Swatch, String)]) -> String {
    let mut html = String::from("<p class=\"legend\">");
    for (swatch, label) in items {
        let shape = match swatch {
            Swatch::Dot(c) => format!("<circle cx=\"7\" cy=\"7\" r=\"5\" fill=\"{c}\"/>"),
            Swatch::Ring => {
                "<circle cx=\"7\" cy=\"7\" r=\"5\" fill=\"#ddd\" stroke=\"#222\" stroke-width=\"1.5\"/>".into()
            }
            Swatch::Box(c) => format!("<rect x=\"1\" y=\"2\" width=\"12\" height=\"10\" fill=\"{c}\"/>"),
            Swatch::Line(c) => {
                format!("<path d=\"M0 7h14\" stroke=\"{c}\" stroke-width=\"3\"/>")
            }
            Swatch::Triangle(c) => format!("<path d=\"M7 1L13 13H1Z\" fill=\"{c}\"/>"),
        };
        let _ = write!(
            html,
            "<span><svg width=\"14\" height=\"14\" viewBox=\"0 0 14 14\">{shape}</svg> {}</span>",
            escape(label)
        );
    }
    html.push_str("</p>\n");
    html
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The colour of a card's dose against its threshold.
fn dose_colour(dose_mj: f64, need_mj: f64) -> RGBColor {
    if dose_mj >= need_mj {
        RGBColor(44, 160, 44)
    } else if dose_mj >= 0.5 * need_mj {
        RGBColor(255, 160, 0)
    } else {
        RGBColor(214, 39, 40)
    }
}

fn card_need_mj(scene: &Scene, k: usize) -> f64 {
    dose_mj_per_cm2(scene.card_threshold_j_per_m2(k))
}

/// Card doses of every robot.
fn card_bars(scene: &Scene, missions: &[Mission]) -> Result<String, ReportError> {
    let e = err("card dose");
    let n = scene.cards.len();
    let w = (60 + 40 * n as u32).max(500);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, 320)).into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Dose per card (cards read at most 100 mJ/cm²)",
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..CARD_SATURATION_MJ_PER_CM2 * 1.05)
            .map_err(&e)?;
        let labels: Vec<String> = scene
            .cards
            .iter()
            .map(|c| {
                format!(
                    "{}{}",
                    c.id,
                    if scene.objects[c.object].hotspot {
                        "*"
                    } else {
                        ""
                    }
                )
            })
            .collect();
        chart
            .configure_mesh()
            .x_desc("card (* on a hotspot)")
            .y_desc("dose (mJ/cm²)")
            .x_labels(n)
            .x_label_formatter(&|x| index_label(&labels, *x))
            .disable_x_mesh()
            .draw()
            .map_err(&e)?;
        let width = 0.8 / missions.len().max(1) as f64;
        for (r, m) in missions.iter().enumerate() {
            let colour = ROBOT_COLOURS[r % ROBOT_COLOURS.len()];
            let off = -0.4 + width * r as f64;
            chart
                .draw_series(m.card_dose_j_per_m2.iter().enumerate().map(|(k, d)| {
                    let v = dose_mj_per_cm2(*d).clamp(0.0, CARD_SATURATION_MJ_PER_CM2);
                    let x = k as f64 + off;
                    Rectangle::new([(x, 0.0), (x + width, v)], colour.filled())
                }))
                .map_err(&e)?;
        }
        for (v, colour) in threshold_lines(scene) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(-0.5, v), (n as f64 - 0.5, v)],
                    colour.stroke_width(2),
                )))
                .map_err(&e)?;
        }
        root.present().map_err(&e)?;
    }
    let mut items = robot_items(missions);
    for ((v, colour), name) in threshold_lines(scene).into_iter().zip(["OCR", "HCR"]) {
        items.push((
            Swatch::Line(hex(colour)),
            format!("{name} threshold {v:.0} mJ/cm²"),
        ));
    }
    Ok(format!("{svg}\n{}", legend(&items)))
}

/// The OCR and HCR lines, mJ/cm², and their colours.
fn threshold_lines(scene: &Scene) -> [(f64, RGBColor); 2] {
    [
        (
            dose_mj_per_cm2(scene.standards.ocr_threshold_j_per_m2),
            RGBColor(230, 159, 0),
        ),
        (
            dose_mj_per_cm2(scene.standards.hcr_threshold_j_per_m2),
            BLACK,
        ),
    ]
}

/// One swatch per robot, in its bar colour.
fn robot_items(missions: &[Mission]) -> Vec<(Swatch, String)> {
    missions
        .iter()
        .enumerate()
        .map(|(r, m)| {
            (
                Swatch::Box(hex(ROBOT_COLOURS[r % ROBOT_COLOURS.len()])),
                m.robot.name().to_string(),
            )
        })
        .collect()
}

/// Arm UV time per object of the arm robots: horizontal bars, one row per
/// object, so that long names never overlap.
fn object_bars(missions: &[Mission]) -> Result<String, ReportError> {
    let e = err("per-object time");
    let mut names: Vec<String> = Vec::new();
    for m in missions {
        for (o, _) in &m.object_time_s {
            if !names.contains(o) {
                names.push(o.clone());
            }
        }
    }
    let n = names.len().max(1);
    let top = missions
        .iter()
        .flat_map(|m| m.object_time_s.iter().map(|(_, t)| t / 60.0))
        .fold(1.0f64, f64::max);
    let top_down: Vec<String> = names.iter().rev().cloned().collect();
    let label_px = 12 + 7 * names.iter().map(|s| s.chars().count()).max().unwrap_or(4) as u32;
    let mut svg = String::new();
    let arm: Vec<(usize, &Mission)> = missions
        .iter()
        .enumerate()
        .filter(|(_, m)| !m.object_time_s.is_empty())
        .collect();
    {
        let root = SVGBackend::with_string(
            &mut svg,
            (760, 70 + 14 * (arm.len().max(1) * n) as u32 + 6 * n as u32),
        )
        .into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Arm UV time per object", ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(label_px)
            .build_cartesian_2d(0.0..top * 1.1, -0.5..n as f64 - 0.5)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc("time (min)")
            .y_labels(n)
            .y_label_formatter(&|y| index_label(&top_down, *y))
            .disable_y_mesh()
            .draw()
            .map_err(&e)?;
        let width = 0.8 / arm.len().max(1) as f64;
        for (r, (k, m)) in arm.iter().enumerate() {
            let colour = ROBOT_COLOURS[k % ROBOT_COLOURS.len()];
            let off = -0.4 + width * r as f64;
            chart
                .draw_series(m.object_time_s.iter().map(|(o, t)| {
                    // the first object on top
                    let k = names.iter().position(|x| x == o).unwrap_or(0);
                    let y = (n - 1 - k) as f64;
                    Rectangle::new(
                        [(0.0, y + off), (t / 60.0, y + off + width)],
                        colour.filled(),
                    )
                }))
                .map_err(&e)?;
        }
        root.present().map_err(&e)?;
    }
    let items: Vec<(Swatch, String)> = robot_items(missions)
        .into_iter()
        .enumerate()
        .filter(|(k, _)| arm.iter().any(|(j, _)| j == k))
        .map(|(_, item)| item)
        .collect();
    Ok(format!("{svg}\n{}", legend(&items)))
}

/// Timeline colours (Okabe–Ito, told apart with colour-blindness too).
const DRIVE: RGBColor = RGBColor(0, 114, 178);
const LAMPS: RGBColor = RGBColor(230, 159, 0);
const TRANSIT: RGBColor = RGBColor(0, 158, 115);

/// The optional sections of a page.
#[derive(Debug, Clone, Copy, Default)]
pub struct Sections<'a> {
    /// `compare --perceive`'s section, last.
    pub perception: Option<&'a perception::PerceptionFigures>,
    /// The room-preparation list, after the verdict.
    pub preparation: Option<&'a uvbot_mission::Preparation>,
    /// Whether its moves were made (`--prepare`).
    pub prepared: bool,
}

/// The whole page; with `perception`, its section last (`compare --perceive`).
pub fn render(
    scene: &Scene,
    missions: &[Mission],
    sections: &Sections,
) -> Result<String, ReportError> {
    let mut html = String::new();
    let title = format!("uvbot — {}", escape(&scene.name));
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em;max-width:1100px}}table{{border-collapse:collapse}}\
         table{{font-size:14px}}td,th{{border:1px solid #999;padding:3px 7px;text-align:right;white-space:nowrap}}th{{background:#eee}}#objects-verdict td{{white-space:normal}}td.words{{text-align:left;white-space:normal}}\
         section{{margin:2em 0}}.legend span{{margin-right:1.2em;white-space:nowrap}}.legend svg{{vertical-align:middle}}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    );
    html.push_str(&truth::verdict_section(scene, missions));
    if let Some(p) = sections.preparation {
        html.push_str(&preparation::section(p, sections.prepared));
    }
    coverage_table(&mut html, missions);
    light_table(&mut html, scene, missions);
    tour_table(&mut html, missions);
    html.push_str("</table></section>\n");
    html.push_str(&truth::truth_section(missions));
    html.push_str(&truth::safety_section(missions));
    html.push_str("<section id=\"maps\"><h2>Top views</h2>\n");
    html.push_str(&legend(&topview::legend_items()));
    for m in missions {
        html.push_str(&topview::top_view(scene, m)?);
        html.push('\n');
    }
    html.push_str("</section>\n");
    html.push_str(&surfaces::surface_section(scene, missions));
    html.push_str("<section id=\"cards\"><h2>Cards</h2>\n");
    html.push_str(&card_bars(scene, missions)?);
    card_notes_table(&mut html, missions);
    unswept_table(&mut html, missions);
    html.push_str("</table>\n");
    short_table(&mut html, missions);
    html.push_str("</section>\n<section id=\"objects\"><h2>Per-object time</h2>\n");
    html.push_str(&object_bars(missions)?);
    html.push_str("\n</section>\n<section id=\"timeline\"><h2>Timeline</h2>\n");
    html.push_str(&timeline::timeline(missions)?);
    html.push_str("\n</section>\n");
    if let Some(f) = sections.perception {
        html.push_str(&perception::section(f));
    }
    html.push_str("</body>\n</html>\n");
    Ok(html)
}

/// The table of HCR, OCR, areas and ET's parts, per robot.
fn coverage_table(html: &mut String, missions: &[Mission]) {
    html.push_str(
        "<section id=\"table\"><h2>Coverage and execution time</h2>\n<table>\n<tr><th>robot</th><th>HCR</th><th>OCR</th>\
         <th>hotspot area ≥ 25</th><th>area ≥ 5</th><th>ET</th><th>UV</th><th>arm sweeps</th><th>lamps alone</th><th>driving</th><th>arm transit</th></tr>\n",
    );
    for m in missions {
        let c = &m.coverage;
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{:.1} % ({}/{})</td><td>{:.1} % ({}/{})</td><td>{:.1} %</td><td>{:.1} %</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            m.robot.name(),
            c.hcr_percent(),
            c.hotspot_cards_ok,
            c.hotspot_cards,
            c.ocr_percent(),
            c.cards_ok,
            c.cards,
            100.0 * c.hotspot_area_share,
            100.0 * c.area_share,
            format_duration(m.execution_time_s()),
            format_duration(m.uv_time_s()),
            format_duration(m.time.arm_sweeping_s),
            format_duration(m.time.lamps_alone_s),
            format_duration(m.drive_time_s()),
            format_duration(m.arm_transit_s()),
        );
    }
}

/// Each robot's light against what the surfaces need.
fn light_table(html: &mut String, scene: &Scene, missions: &[Mission]) {
    let _ = write!(
        html,
        "</table>\n<h3>Light used</h3>\n<p>Each lamp group's UV-C energy against what the surfaces need: the sum over \
         every surface point of its area times its target ({} mJ/cm² on hotspots, {} elsewhere).</p>\n<table id=\"energy\">\n\
         <tr><th>robot</th><th>lamps</th><th>emitted</th><th>targets need</th><th>share of the light</th></tr>\n",
        dose_mj_per_cm2(scene.standards.hotspot_target_j_per_m2),
        dose_mj_per_cm2(scene.standards.other_target_j_per_m2),
    );
    for m in missions {
        let e = &m.energy;
        let groups: Vec<String> = e.groups.iter().map(|g| g.describe()).collect();
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td class=\"words\">{}</td><td>{:.0} kJ</td><td>{:.1} kJ</td><td>{:.2} %</td></tr>",
            m.robot.name(),
            escape(&groups.join("; ")),
            e.emitted_j() / 1e3,
            e.needed_j / 1e3,
            100.0 * e.efficiency()
        );
    }
}

/// Each robot's stops, legs and dose plan.
fn tour_table(html: &mut String, missions: &[Mission]) {
    html.push_str(
        "</table>\n<h3>The tour</h3>\n<table id=\"tour\">\n<tr><th>robot</th><th>stops</th><th>stops missed</th>\
         <th>legs reached</th><th>dose plan</th></tr>\n",
    );
    for m in missions {
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}/{}</td><td class=\"words\">{}</td></tr>",
            m.robot.name(),
            m.stops.len(),
            m.missed_stops,
            m.legs_reached(),
            m.legs.len(),
            escape(&plain_status(&m.status)),
        );
    }
}

/// The cards below threshold, and why.
fn card_notes_table(html: &mut String, missions: &[Mission]) {
    html.push_str("\n<h3>Cards below threshold, and why</h3>\n<table id=\"card-notes\">\n<tr><th>robot</th><th>card</th><th>object</th><th>dose, mJ/cm²</th><th>threshold, mJ/cm²</th><th>why</th></tr>\n");
    for m in missions {
        for n in &m.card_notes {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.0}</td><td class=\"words\">{}</td></tr>",
                m.robot.name(),
                escape(&n.card),
                escape(&n.object),
                n.dose_mj_per_cm2.max(0.0) + 0.0,
                n.threshold_mj_per_cm2,
                escape(&n.why.to_string()),
            );
        }
    }
}

/// What each robot's arm cannot sweep, by object and reason.
fn unswept_table(html: &mut String, missions: &[Mission]) {
    html.push_str("</table>\n<h3>What the arm cannot sweep, and why</h3>\n<table id=\"unswept\">\n<tr><th>robot</th><th>object</th><th>segments left out, by reason</th><th>surface points no arm stop can dose</th></tr>\n");
    for m in missions {
        // one row per object: its reasons together, its points once
        let mut objects: Vec<&str> = Vec::new();
        for (object, _, _) in &m.unswept {
            if !objects.contains(&object.as_str()) {
                objects.push(object);
            }
        }
        for object in objects {
            let reasons: Vec<String> = m
                .unswept
                .iter()
                .filter(|(o, _, _)| o == object)
                .map(|(_, why, n)| format!("{n} {why}"))
                .collect();
            let points = m
                .unreachable_by_object
                .iter()
                .find(|(o, _)| o == object)
                .map_or(0, |(_, n)| *n);
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td class=\"words\">{}</td><td>{}</td></tr>",
                m.robot.name(),
                escape(object),
                escape(&reasons.join(", ")),
                points,
            );
        }
    }
}

/// The points left short at the surface price, when any are.
fn short_table(html: &mut String, missions: &[Mission]) {
    if missions.iter().any(|m| !m.short_by_object.is_empty()) {
        html.push_str("<h3>What is left short at the surface price</h3>\n<p>Soft targets: these points stay below target because meeting them would cost more lamp time than the price set for the plan.</p>\n<table id=\"short\">\n<tr><th>robot</th><th>object</th><th>surface points left short</th></tr>\n");
        for m in missions {
            for (object, n) in &m.short_by_object {
                let _ = writeln!(
                    html,
                    "<tr><td>{}</td><td>{}</td><td>{n}</td></tr>",
                    m.robot.name(),
                    escape(object),
                );
            }
        }
        html.push_str("</table>\n");
    }
}
