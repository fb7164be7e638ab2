//! The HTML report of a comparison ([`render`]): one self-contained page
//! (no external assets, SVG inline, drawn with plotters' SVG backend, which
//! needs no fonts) with
//! - the paper's table (HCR, OCR, ET) and the mission's parts;
//! - per robot, a top view of the room: objects, the driven path, the
//!   stops and the cards coloured by dose;
//! - the dose of every card per robot against the 5 and 25 mJ/cm² lines
//!   (cards read at most 100 mJ/cm²);
//! - the UV time per object of the arm robots;
//! - a timeline of each mission (driving and lamps-on time per stop).
//!
//! Deterministic: the same missions give the same bytes.
#![warn(missing_docs)]

mod truth;

use std::fmt::Write as _;

use plotters::prelude::*;
use uvbot_core::{dose_mj_per_cm2, format_duration};
use uvbot_mission::mission::Mission;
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
    let c = &scene.cards[k];
    dose_mj_per_cm2(if scene.objects[c.object].hotspot {
        scene.standards.hcr_threshold_j_per_m2
    } else {
        scene.standards.ocr_threshold_j_per_m2
    })
}

/// Top view of one mission.
fn top_view(scene: &Scene, m: &Mission) -> Result<String, ReportError> {
    let e = err("top view");
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for v in &scene.floor_polygon_m {
        x0 = x0.min(v[0]);
        y0 = y0.min(v[1]);
        x1 = x1.max(v[0]);
        y1 = y1.max(v[1]);
    }
    let scale = 120.0;
    let w = ((x1 - x0) * scale) as u32 + 120;
    let h = ((y1 - y0) * scale) as u32 + 90;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{} — top view", m.robot.name()), ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(x0 - 0.1..x1 + 0.1, y0 - 0.1..y1 + 0.1)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .disable_mesh()
            .draw()
            .map_err(&e)?;
        let mut floor: Vec<(f64, f64)> =
            scene.floor_polygon_m.iter().map(|v| (v[0], v[1])).collect();
        floor.push(floor[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                floor,
                BLACK.stroke_width(2),
            )))
            .map_err(&e)?
            .label("walls")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLACK.stroke_width(2)));
        let blocking = scene.robot.chassis_size_m.z;
        chart
            .draw_series(
                scene
                    .objects
                    .iter()
                    .filter(|o| o.bounds().0.z < blocking)
                    .map(|o| {
                        let (lo, hi) = o.bounds();
                        let colour = if o.hotspot {
                            RGBColor(255, 200, 200)
                        } else {
                            RGBColor(215, 215, 215)
                        };
                        Rectangle::new([(lo.x, lo.y), (hi.x, hi.y)], colour.filled())
                    }),
            )
            .map_err(&e)?
            .label("objects (hotspots pink)")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 5), (x + 15, y + 5)],
                    RGBColor(215, 215, 215).filled(),
                )
            });
        let mut first = true;
        for leg in &m.legs {
            let pts: Vec<(f64, f64)> = leg.trajectory.iter().map(|p| (p[0], p[1])).collect();
            let s = chart
                .draw_series(std::iter::once(PathElement::new(pts, BLUE.stroke_width(1))))
                .map_err(&e)?;
            if first {
                s.label("driven path")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLUE));
                first = false;
            }
        }
        chart
            .draw_series(m.stops.iter().map(|p| {
                let (c, s) = (p.yaw_rad.cos(), p.yaw_rad.sin());
                PathElement::new(
                    vec![(p.x_m, p.y_m), (p.x_m + 0.15 * c, p.y_m + 0.15 * s)],
                    BLACK,
                )
            }))
            .map_err(&e)?;
        chart
            .draw_series(
                m.stops
                    .iter()
                    .map(|p| Circle::new((p.x_m, p.y_m), 3, BLACK.filled())),
            )
            .map_err(&e)?
            .label("stops (heading)")
            .legend(|(x, y)| Circle::new((x + 7, y), 3, BLACK.filled()));
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (m.start.x_m, m.start.y_m),
                6,
                MAGENTA.filled(),
            )))
            .map_err(&e)?
            .label("start")
            .legend(|(x, y)| TriangleMarker::new((x + 7, y), 5, MAGENTA.filled()));
        chart
            .draw_series(scene.cards.iter().enumerate().map(|(k, c)| {
                let d = dose_mj_per_cm2(m.card_dose_j_per_m2[k]);
                Circle::new(
                    (c.position_m.x, c.position_m.y),
                    5,
                    dose_colour(d, card_need_mj(scene, k)).filled(),
                )
            }))
            .map_err(&e)?
            .label("cards: green met, orange ≥ half, red below")
            .legend(|(x, y)| Circle::new((x + 7, y), 4, RGBColor(44, 160, 44).filled()));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(&e)?;
        root.present().map_err(&e)?;
    }
    Ok(svg)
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
                .map_err(&e)?
                .label(m.robot.name())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 15, y + 5)], colour.filled())
                });
        }
        for (v, name, colour) in [
            (
                dose_mj_per_cm2(scene.standards.ocr_threshold_j_per_m2),
                "OCR threshold",
                RGBColor(255, 140, 0),
            ),
            (
                dose_mj_per_cm2(scene.standards.hcr_threshold_j_per_m2),
                "HCR threshold",
                BLACK,
            ),
        ] {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(-0.5, v), (n as f64 - 0.5, v)],
                    colour.stroke_width(2),
                )))
                .map_err(&e)?
                .label(format!("{name} {v:.0} mJ/cm²"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 15, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(&e)?;
        root.present().map_err(&e)?;
    }
    Ok(svg)
}

/// Arm UV time per object of the arm robots.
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
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, ((80 + 55 * n as u32).max(500), 340))
            .into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Arm UV time per object", ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(60)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..top * 1.1)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc("object")
            .y_desc("time (min)")
            .x_labels(n)
            .x_label_formatter(&|x| index_label(&names, *x))
            .disable_x_mesh()
            .draw()
            .map_err(&e)?;
        let arm: Vec<&Mission> = missions
            .iter()
            .filter(|m| !m.object_time_s.is_empty())
            .collect();
        let width = 0.8 / arm.len().max(1) as f64;
        for (r, m) in arm.iter().enumerate() {
            let colour = ROBOT_COLOURS[(missions.len() - arm.len() + r) % ROBOT_COLOURS.len()];
            let off = -0.4 + width * r as f64;
            chart
                .draw_series(m.object_time_s.iter().map(|(o, t)| {
                    let k = names.iter().position(|x| x == o).unwrap_or(0) as f64;
                    Rectangle::new(
                        [(k + off, 0.0), (k + off + width, t / 60.0)],
                        colour.filled(),
                    )
                }))
                .map_err(&e)?
                .label(m.robot.name())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 15, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(&e)?;
        root.present().map_err(&e)?;
    }
    Ok(svg)
}

/// Timeline: per robot, driving legs and lamps-on time at the stops.
fn timeline(missions: &[Mission]) -> Result<String, ReportError> {
    let e = err("timeline");
    let end = missions
        .iter()
        .map(|m| m.execution_time_s / 60.0)
        .fold(1.0f64, f64::max);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 80 + 50 * missions.len() as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Mission timeline", ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..end * 1.02, -0.5..missions.len() as f64 - 0.5)
            .map_err(&e)?;
        let names: Vec<&str> = missions.iter().map(|m| m.robot.name()).collect();
        chart
            .configure_mesh()
            .x_desc("time (min)")
            .y_labels(missions.len())
            .y_label_formatter(&|y| {
                let k = y.round();
                if (y - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
                    names[k as usize].to_string()
                } else {
                    String::new()
                }
            })
            .disable_y_mesh()
            .draw()
            .map_err(&e)?;
        let drive = RGBColor(120, 120, 220);
        let uv = RGBColor(150, 60, 200);
        let transit = RGBColor(250, 190, 60);
        for (r, m) in missions.iter().enumerate() {
            let y = r as f64;
            let mut t = 0.0;
            let mut bars = Vec::new();
            for (k, leg) in m.legs.iter().enumerate() {
                bars.push((t, t + leg.time_s / 60.0, drive));
                t += leg.time_s / 60.0;
                if let Some(u) = m.stop_uv_s.get(k) {
                    bars.push((t, t + u / 60.0, uv));
                    t += u / 60.0;
                }
            }
            if m.arm_transit_s > 0.0 {
                bars.push((t, t + m.arm_transit_s / 60.0, transit));
            }
            chart
                .draw_series(
                    bars.into_iter()
                        .map(|(a, b, c)| Rectangle::new([(a, y - 0.3), (b, y + 0.3)], c.filled())),
                )
                .map_err(&e)?;
        }
        for (colour, name) in [
            (drive, "driving"),
            (uv, "lamps on at a stop"),
            (transit, "arm transit (total)"),
        ] {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, -10.0), (0.0, -10.0)],
                    colour.filled(),
                )))
                .map_err(&e)?
                .label(name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 15, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(&e)?;
        root.present().map_err(&e)?;
    }
    Ok(svg)
}

/// The whole page.
pub fn render(scene: &Scene, missions: &[Mission]) -> Result<String, ReportError> {
    let mut html = String::new();
    let title = format!("uvbot — {}", escape(&scene.name));
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em;max-width:1100px}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #999;padding:4px 10px;text-align:right;white-space:nowrap}}th{{background:#eee}}#objects-verdict td{{white-space:normal}}\
         section{{margin:2em 0}}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    );
    html.push_str(&truth::verdict_section(scene, missions));
    let _ = write!(
        html,
        "<section id=\"table\"><h2>Coverage and execution time</h2>\n<table>\n<tr><th>robot</th><th>HCR</th><th>OCR</th><th>ET</th>\
         <th>UV</th><th>driving</th><th>arm transit</th><th>stops</th><th>stops missed</th><th>legs reached</th><th>hotspot area ≥ 25</th><th>area ≥ 5</th><th>LP status</th></tr>\n"
    );
    for m in missions {
        let c = &m.coverage;
        let reached = m.legs_reached();
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{:.1} % ({}/{})</td><td>{:.1} % ({}/{})</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}/{}</td><td>{:.1} %</td><td>{:.1} %</td><td>{}</td></tr>",
            m.robot.name(),
            c.hcr_percent(),
            c.hotspot_cards_ok,
            c.hotspot_cards,
            c.ocr_percent(),
            c.cards_ok,
            c.cards,
            format_duration(m.execution_time_s),
            format_duration(m.uv_time_s),
            format_duration(m.drive_time_s),
            format_duration(m.arm_transit_s),
            m.stops.len(),
            m.missed_stops,
            reached,
            m.legs.len(),
            100.0 * c.hotspot_area_share,
            100.0 * c.area_share,
            escape(&m.status),
        );
    }
    html.push_str("</table></section>\n");
    html.push_str(&truth::truth_section(missions));
    html.push_str(&truth::safety_section(missions));
    html.push_str("<section id=\"maps\"><h2>Top views</h2>\n");
    for m in missions {
        html.push_str(&top_view(scene, m)?);
        html.push('\n');
    }
    html.push_str("</section>\n<section id=\"cards\"><h2>Cards</h2>\n");
    html.push_str(&card_bars(scene, missions)?);
    html.push_str("\n<h3>Cards below threshold, and why</h3>\n<table id=\"card-notes\">\n<tr><th>robot</th><th>card</th><th>object</th><th>dose, mJ/cm²</th><th>threshold, mJ/cm²</th><th>why</th></tr>\n");
    for m in missions {
        for n in &m.card_notes {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.0}</td><td style=\"text-align:left\">{}</td></tr>",
                m.robot.name(),
                escape(&n.card),
                escape(&n.object),
                n.dose_mj_per_cm2.max(0.0) + 0.0,
                n.threshold_mj_per_cm2,
                escape(&n.why.to_string()),
            );
        }
    }
    html.push_str("</table>\n<h3>What the arm cannot sweep, and why</h3>\n<table id=\"unswept\">\n<tr><th>robot</th><th>object</th><th>segments left out, by reason</th><th>surface points no column can dose</th></tr>\n");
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
                "<tr><td>{}</td><td>{}</td><td style=\"text-align:left\">{}</td><td>{}</td></tr>",
                m.robot.name(),
                escape(object),
                escape(&reasons.join(", ")),
                points,
            );
        }
    }
    html.push_str("</table>\n</section>\n<section id=\"objects\"><h2>Per-object time</h2>\n");
    html.push_str(&object_bars(missions)?);
    html.push_str("\n</section>\n<section id=\"timeline\"><h2>Timeline</h2>\n");
    html.push_str(&timeline(missions)?);
    html.push_str("\n</section>\n</body>\n</html>\n");
    Ok(html)
}
