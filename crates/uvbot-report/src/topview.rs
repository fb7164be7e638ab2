//! The top view of one mission: walls, objects (labelled), the driven path,
//! the stops with their headings, the start and the cards (labelled,
//! coloured by dose). Its legend is HTML beside the plot, not on it.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use uvbot_core::dose_mj_per_cm2;
use uvbot_mission::Mission;
use uvbot_scene::{Object, Scene};

use crate::{card_need_mj, dose_colour, err, hex, ReportError, Swatch};

const OBJECT_FILL: RGBColor = RGBColor(215, 215, 215);
const HOTSPOT_FILL: RGBColor = RGBColor(255, 200, 200);
const PATH: RGBColor = RGBColor(0, 114, 178);
const START: RGBColor = RGBColor(204, 0, 204);

/// The legend shared by every top view.
pub(crate) fn legend_items() -> Vec<(Swatch, String)> {
    vec![
        (Swatch::Line(hex(BLACK)), "walls".into()),
        (Swatch::Box(hex(OBJECT_FILL)), "object".into()),
        (Swatch::Box(hex(HOTSPOT_FILL)), "hotspot object".into()),
        (Swatch::Line(hex(PATH)), "driven path".into()),
        (Swatch::Dot(hex(BLACK)), "stop (line: heading)".into()),
        (Swatch::Triangle(hex(START)), "start".into()),
        (
            Swatch::Dot(hex(dose_colour(1.0, 1.0))),
            "card at its threshold".into(),
        ),
        (
            Swatch::Dot(hex(dose_colour(0.5, 1.0))),
            "card at half of it or more".into(),
        ),
        (
            Swatch::Dot(hex(dose_colour(0.0, 1.0))),
            "card below half".into(),
        ),
    ]
}

/// The plot's chart: metres on both axes.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Pixels per metre of the top views.
const SCALE_PX_PER_M: f64 = 120.0;

/// The floor polygon's bounding box `[x0, y0, x1, y1]`, m.
fn floor_bounds(scene: &Scene) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for v in &scene.floor_polygon_m {
        b[0] = b[0].min(v[0]);
        b[1] = b[1].min(v[1]);
        b[2] = b[2].max(v[0]);
        b[3] = b[3].max(v[1]);
    }
    b
}

/// Top view of one mission.
pub(crate) fn top_view(scene: &Scene, m: &Mission) -> Result<String, ReportError> {
    let e = err("top view");
    let [x0, y0, x1, y1] = floor_bounds(scene);
    let w = ((x1 - x0) * SCALE_PX_PER_M) as u32 + 120;
    let h = ((y1 - y0) * SCALE_PX_PER_M) as u32 + 90;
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
        // objects the chassis could meet, i.e. that reach below its top
        let blocking = scene.robot.chassis_size_m.z;
        let shown: Vec<&Object> = scene
            .objects
            .iter()
            .filter(|o| o.bounds().0.z < blocking)
            .collect();
        draw_room(&mut chart, scene, &shown)?;
        draw_tour(&mut chart, m)?;
        // labels last, over the path
        draw_object_labels(&mut chart, &shown)?;
        draw_cards(&mut chart, scene, m)?;
        root.present().map_err(&e)?;
    }
    Ok(svg)
}

/// The walls and the objects `shown` (hotspots in their own fill).
fn draw_room(chart: &mut Chart, scene: &Scene, shown: &[&Object]) -> Result<(), ReportError> {
    let e = err("top view");
    let mut floor: Vec<(f64, f64)> = scene.floor_polygon_m.iter().map(|v| (v[0], v[1])).collect();
    floor.push(floor[0]);
    chart
        .draw_series(std::iter::once(PathElement::new(
            floor,
            BLACK.stroke_width(2),
        )))
        .map_err(&e)?;
    chart
        .draw_series(shown.iter().map(|o| {
            let (lo, hi) = o.bounds();
            let fill = if o.hotspot { HOTSPOT_FILL } else { OBJECT_FILL };
            Rectangle::new([(lo.x, lo.y), (hi.x, hi.y)], fill.filled())
        }))
        .map_err(&e)?;
    Ok(())
}

/// The path driven, the stops with their headings, the start.
fn draw_tour(chart: &mut Chart, m: &Mission) -> Result<(), ReportError> {
    let e = err("top view");
    for leg in &m.legs {
        let pts: Vec<(f64, f64)> = leg.trajectory.iter().map(|p| (p.x_m, p.y_m)).collect();
        chart
            .draw_series(std::iter::once(PathElement::new(pts, PATH.stroke_width(1))))
            .map_err(&e)?;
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
        .map_err(&e)?;
    chart
        .draw_series(std::iter::once(TriangleMarker::new(
            (m.start.x_m, m.start.y_m),
            6,
            START.filled(),
        )))
        .map_err(&e)?;
    Ok(())
}

/// Object ids at their middles; objects whose middles nearly coincide (a
/// table top and its base) share one label, their names stacked.
fn draw_object_labels(chart: &mut Chart, shown: &[&Object]) -> Result<(), ReportError> {
    let e = err("top view");
    let centred = ("sans-serif", 11)
        .into_font()
        .color(&RGBColor(60, 60, 60))
        .pos(Pos::new(HPos::Center, VPos::Center));
    let mut groups: Vec<([f64; 2], Vec<&str>)> = Vec::new();
    for o in shown {
        let (lo, hi) = o.bounds();
        let c = [0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y)];
        match groups
            .iter_mut()
            .find(|(g, _)| (g[0] - c[0]).hypot(g[1] - c[1]) < 0.25)
        {
            Some((_, names)) => names.push(&o.id),
            None => groups.push((c, vec![&o.id])),
        }
    }
    let line_m = 12.0 / SCALE_PX_PER_M;
    chart
        .draw_series(groups.iter().flat_map(|(c, names)| {
            let centred = centred.clone();
            let first = c[1] + 0.5 * line_m * (names.len() - 1) as f64;
            names.iter().enumerate().map(move |(k, name)| {
                Text::new(
                    name.to_string(),
                    (c[0], first - line_m * k as f64),
                    centred.clone(),
                )
            })
        }))
        .map_err(&e)?;
    Ok(())
}

/// The cards, coloured by dose against their threshold, their ids beside.
fn draw_cards(chart: &mut Chart, scene: &Scene, m: &Mission) -> Result<(), ReportError> {
    let e = err("top view");
    chart
        .draw_series(scene.cards.iter().enumerate().map(|(k, c)| {
            let d = dose_mj_per_cm2(m.card_dose_j_per_m2[k]);
            Circle::new(
                (c.position_m.x, c.position_m.y),
                5,
                dose_colour(d, card_need_mj(scene, k)).filled(),
            )
        }))
        .map_err(&e)?;
    let beside = ("sans-serif", 10)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    chart
        .draw_series(scene.cards.iter().map(|c| {
            Text::new(
                c.id.clone(),
                (c.position_m.x + 0.07, c.position_m.y),
                beside.clone(),
            )
        }))
        .map_err(&e)?;
    Ok(())
}
