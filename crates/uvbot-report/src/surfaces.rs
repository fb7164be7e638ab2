//! The dose on the surfaces: per object, orthographic 3-D views of its
//! sampled surface points coloured by the dose each robot delivers, against
//! the scene's two card thresholds (5 and 25 mJ/cm² by default).
//!
//! Written as plain SVG by hand (a few thousand dots sorted back to front,
//! no axes): plotters' 3-D charts draw every point with its own style
//! attributes and would triple the page's size for no gain.

use std::fmt::Write as _;

use uvbot_core::dose_mj_per_cm2;
use uvbot_mission::{DoseCloud, Mission};
use uvbot_scene::Scene;

use crate::escape;

/// At most this many points of an object are drawn per view (an even
/// stride over its points, so every face keeps its share).
const MAX_POINTS_PER_OBJECT: usize = 900;
/// One panel, px: two per robot side by side fill 1 032 px for three.
const PANEL_W: f64 = 172.0;
const PANEL_H: f64 = 150.0;
/// Title, robot and view lines above the panels, px.
const HEAD_H: f64 = 52.0;
/// Camera elevation above the horizon, rad.
const ELEVATION_RAD: f64 = 0.6;

/// The colours of the dose bands: below the other surfaces' threshold,
/// between it and the hotspots', at the hotspots' or more.
const BAND_COLOURS: [&str; 3] = ["#d62728", "#f2c200", "#2ca02c"];

/// The scene's two card thresholds (`[standards]`: 25 and 5 mJ/cm² by
/// default), which the dose views' colours and shares are drawn against.
#[derive(Debug, Clone, Copy)]
struct Lines {
    /// HCR's threshold, mJ/cm².
    hot_mj: f64,
    /// OCR's threshold, mJ/cm².
    other_mj: f64,
}

impl Lines {
    fn of(scene: &Scene) -> Lines {
        Lines {
            hot_mj: dose_mj_per_cm2(scene.standards.hcr_threshold_j_per_m2),
            other_mj: dose_mj_per_cm2(scene.standards.ocr_threshold_j_per_m2),
        }
    }

    /// The band of a dose, mJ/cm².
    fn band(&self, dose_mj: f64) -> usize {
        if dose_mj >= self.hot_mj {
            2
        } else if dose_mj >= self.other_mj {
            1
        } else {
            0
        }
    }

    /// The bands' legend entries.
    fn legend(&self) -> [String; 3] {
        let (h, o) = (self.hot_mj, self.other_mj);
        [
            format!("below {o} mJ/cm²"),
            format!("{o} to {h} mJ/cm² (enough for other surfaces)"),
            format!("{h} mJ/cm² or more (enough for hotspots)"),
        ]
    }

    /// An object's threshold, mJ/cm².
    fn of_object(&self, hotspot: bool) -> f64 {
        if hotspot {
            self.hot_mj
        } else {
            self.other_mj
        }
    }
}

/// An orthographic camera looking at the room from azimuth `az`.
struct View {
    right: [f64; 3],
    up: [f64; 3],
    toward_viewer: [f64; 3],
}

impl View {
    fn new(az: f64) -> Self {
        let (se, ce) = ELEVATION_RAD.sin_cos();
        let (sa, ca) = az.sin_cos();
        Self {
            right: [-sa, ca, 0.0],
            up: [-se * ca, -se * sa, ce],
            toward_viewer: [ce * ca, ce * sa, se],
        }
    }
    fn project(&self, p: [f64; 3]) -> (f64, f64, f64) {
        let dot = |a: [f64; 3]| a[0] * p[0] + a[1] * p[1] + a[2] * p[2];
        (dot(self.right), dot(self.up), dot(self.toward_viewer))
    }
}

/// The section: a legend, then one figure per object with points.
pub(crate) fn surface_section(scene: &Scene, missions: &[Mission]) -> String {
    let shown: Vec<&Mission> = missions.iter().filter(|m| m.dose_cloud.is_some()).collect();
    let Some(cloud) = shown.first().and_then(|m| m.dose_cloud.as_ref()) else {
        return String::new();
    };
    let lines = Lines::of(scene);
    let mut html = format!(
        "<section id=\"surfaces\"><h2>The dose on the surfaces</h2>\n<p>Every object's sampled surface, seen from the \
         room's middle and from behind, two views per robot. Each dot is a point facing the viewer, coloured by the dose \
         it gets as planned at the stops the robot reached; a dark ring marks a point no lamp position can bring to \
         its target. The figure after each robot's name is the share of the object's area at its threshold ({} mJ/cm² on \
         hotspots, {} elsewhere).</p>\n",
        lines.hot_mj, lines.other_mj
    );
    html.push_str(&crate::legend(
        &BAND_COLOURS
            .iter()
            .zip(lines.legend())
            .map(|(&c, l)| (crate::Swatch::Dot(c.to_string()), l))
            .chain(std::iter::once((
                crate::Swatch::Ring,
                "cannot be brought to target".to_string(),
            )))
            .collect::<Vec<_>>(),
    ));
    let centre = room_centre(scene);
    for (o, object) in scene.objects.iter().enumerate() {
        let idx = points_of(cloud, o);
        if idx.is_empty() {
            continue;
        }
        let title = format!(
            "{} ({}{})",
            object.id,
            object.class,
            if object.hotspot { ", hotspot" } else { "" }
        );
        let yaw = object.world_from_object.rotation.euler_angles().2;
        let frame = Frame {
            centre,
            yaw,
            hotspot: object.hotspot,
            lines,
        };
        html.push_str(&object_figure(&title, o, cloud, &idx, &shown, &frame));
        html.push('\n');
    }
    html.push_str("</section>\n");
    html
}

/// The points of object `o` drawn: an even stride over them, at most
/// [`MAX_POINTS_PER_OBJECT`].
fn points_of(cloud: &DoseCloud, o: usize) -> Vec<usize> {
    let idx: Vec<usize> = (0..cloud.points.points.len())
        .filter(|&i| cloud.points.points[i].object as usize == o)
        .collect();
    let stride = idx.len().div_ceil(MAX_POINTS_PER_OBJECT).max(1);
    idx.into_iter().step_by(stride).collect()
}

fn room_centre(scene: &Scene) -> [f64; 2] {
    let n = scene.floor_polygon_m.len().max(1) as f64;
    let (sx, sy) = scene
        .floor_polygon_m
        .iter()
        .fold((0.0, 0.0), |(x, y), v| (x + v[0], y + v[1]));
    [sx / n, sy / n]
}

/// Share of object `o`'s area (all its points, not only those drawn) at
/// its threshold, `need_mj` mJ/cm².
fn share_at_threshold(cloud: &DoseCloud, o: usize, need_mj: f64) -> f64 {
    let need = need_mj;
    let (mut ok, mut all) = (0.0, 0.0);
    for (i, p) in cloud.points.points.iter().enumerate() {
        if p.object as usize != o {
            continue;
        }
        let a = p.area_m2;
        all += a;
        if dose_mj_per_cm2(cloud.dose_j_per_m2[i]) >= need {
            ok += a;
        }
    }
    if all > 0.0 {
        ok / all
    } else {
        0.0
    }
}

/// Where an object stands: the room's middle, its own heading, its tier,
/// and the thresholds it is drawn against.
struct Frame {
    centre: [f64; 2],
    yaw: f64,
    hotspot: bool,
    lines: Lines,
}

/// The two views of an object, one scale for all panels, and each view's
/// centre in its own plane.
struct Views {
    views: [View; 2],
    scale: f64,
    origin: [[f64; 2]; 2],
}

/// The views of the points `idx` of `first`: the first looks from the
/// room's middle at the object, snapped to the nearest diagonal of the
/// object's own frame (two opposite views then show every side face of a
/// box between them), the second from behind; scaled to fit the larger
/// extent of the two.
fn views_of(first: &DoseCloud, idx: &[usize], frame: &Frame) -> Views {
    let centre = frame.centre;
    let pos = |i: usize| {
        let p = first.points.points[i].position_m;
        [p.x, p.y, p.z]
    };
    let mean = idx.iter().fold([0.0; 3], |a, &i| {
        let p = pos(i);
        [a[0] + p[0], a[1] + p[1], a[2] + p[2]]
    });
    let n = idx.len() as f64;
    let mid = [mean[0] / n, mean[1] / n, mean[2] / n];
    let (dx, dy) = (centre[0] - mid[0], centre[1] - mid[1]);
    let toward_middle = if dx.hypot(dy) > 0.3 {
        dy.atan2(dx)
    } else {
        -0.75 * std::f64::consts::PI
    };
    let quarter = std::f64::consts::FRAC_PI_2;
    let rel = toward_middle - frame.yaw - 0.5 * quarter;
    let az = frame.yaw + 0.5 * quarter + (rel / quarter).round() * quarter;
    let views = [View::new(az), View::new(az + std::f64::consts::PI)];
    let mut scale = f64::INFINITY;
    let mut origin = [[0.0; 2]; 2];
    for (v, view) in views.iter().enumerate() {
        let (mut u0, mut u1, mut w0, mut w1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &i in idx {
            let (u, w, _) = view.project(pos(i));
            u0 = u0.min(u);
            u1 = u1.max(u);
            w0 = w0.min(w);
            w1 = w1.max(w);
        }
        let s =
            ((PANEL_W - 20.0) / (u1 - u0).max(1e-3)).min((PANEL_H - 34.0) / (w1 - w0).max(1e-3));
        scale = scale.min(s);
        origin[v] = [0.5 * (u0 + u1), 0.5 * (w0 + w1)];
    }
    Views {
        views,
        scale,
        origin,
    }
}

/// One object (`o`): a pair of panels (the two views) per robot. The views
/// are framed on `first`'s points `idx`; each robot's own cloud is drawn.
fn object_figure(
    title: &str,
    o: usize,
    first: &DoseCloud,
    idx: &[usize],
    missions: &[&Mission],
    frame: &Frame,
) -> String {
    let views = views_of(first, idx, frame);
    let width = 2.0 * PANEL_W * missions.len() as f64;
    let height = HEAD_H + PANEL_H;
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" \
         viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"sans-serif\" font-size=\"12\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\
         <text x=\"4\" y=\"15\" font-size=\"14\" font-weight=\"bold\">{}</text>",
        escape(title),
    );
    let hotspot = frame.hotspot;
    for (r, m) in missions.iter().enumerate() {
        let Some(cloud) = m.dose_cloud.as_ref() else {
            continue;
        };
        let left = 2.0 * PANEL_W * r as f64;
        let _ = write!(
            svg,
            "<text x=\"{:.0}\" y=\"32\" text-anchor=\"middle\">{} · {:.0} % at {}</text>",
            left + PANEL_W,
            escape(m.robot.name()),
            100.0 * share_at_threshold(cloud, o, frame.lines.of_object(hotspot)),
            frame.lines.of_object(hotspot),
        );
        let colours = Colouring {
            cloud,
            lines: frame.lines,
        };
        let idx = points_of(cloud, o);
        for v in 0..2 {
            let left = left + PANEL_W * v as f64;
            svg.push_str(&panel(&colours, &idx, &views, v, left));
        }
    }
    svg.push_str("</svg>");
    svg
}

/// View `v` of a robot's cloud in the panel at `left`: its caption and
/// frame, the dots, a scale bar (the longest round length within 40 % of
/// the panel).
fn panel(colours: &Colouring, idx: &[usize], views: &Views, v: usize, left: f64) -> String {
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<text x=\"{:.0}\" y=\"46\" text-anchor=\"middle\" font-size=\"10\" fill=\"#555\">{}</text>\
         <rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#ccc\"/>",
        left + 0.5 * PANEL_W,
        ["from the room's middle", "from behind"][v],
        left + 2.0,
        HEAD_H + 2.0,
        PANEL_W - 4.0,
        PANEL_H - 4.0
    );
    let (cx, cy) = (left + 0.5 * PANEL_W, HEAD_H + 0.5 * PANEL_H - 6.0);
    let scale = views.scale;
    svg.push_str(&dots(
        colours,
        idx,
        &views.views[v],
        v == 0,
        scale,
        views.origin[v],
        (cx, cy),
    ));
    let bar_m = [2.0, 1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01]
        .into_iter()
        .find(|l| l * scale <= 0.4 * PANEL_W)
        .unwrap_or(0.01);
    let bar = bar_m * scale;
    let (bx, by) = (left + 10.0, HEAD_H + PANEL_H - 12.0);
    let label = if bar_m >= 1.0 {
        format!("{bar_m:.0} m")
    } else {
        format!("{:.0} cm", 100.0 * bar_m)
    };
    let _ = write!(
        svg,
        "<path d=\"M{bx:.1} {by:.1}h{bar:.1}\" stroke=\"black\" stroke-width=\"2\"/>\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\">{label}</text>",
        bx + bar + 4.0,
        by + 4.0
    );
    svg
}

/// A robot's dose cloud and the thresholds its colours are drawn against.
struct Colouring<'a> {
    cloud: &'a DoseCloud,
    lines: Lines,
}

/// The points facing the viewer, back to front, grouped by colour where
/// consecutive. A point seen edge-on belongs to the `first` of the two
/// opposite views: between them every point whose normal does not point
/// down is drawn once at least.
fn dots(
    colours: &Colouring,
    idx: &[usize],
    view: &View,
    first: bool,
    scale: f64,
    origin: [f64; 2],
    centre: (f64, f64),
) -> String {
    let cloud = colours.cloud;
    let mut drawn: Vec<(f64, f64, f64, usize, bool)> = Vec::new();
    for &i in idx {
        let p = &cloud.points.points[i];
        let n = p.normal;
        let facing =
            n.x * view.toward_viewer[0] + n.y * view.toward_viewer[1] + n.z * view.toward_viewer[2];
        let shown = if first {
            facing >= -1e-9
        } else {
            facing > 1e-9
        };
        if !shown {
            continue;
        }
        let (u, w, depth) = view.project([p.position_m.x, p.position_m.y, p.position_m.z]);
        let x = centre.0 + scale * (u - origin[0]);
        let y = centre.1 - scale * (w - origin[1]);
        let b = colours.lines.band(dose_mj_per_cm2(cloud.dose_j_per_m2[i]));
        drawn.push((depth, x, y, b, cloud.unreachable[i]));
    }
    drawn.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut svg = String::new();
    let mut open: Option<(usize, bool)> = None;
    for &(_, x, y, b, ring) in &drawn {
        if open != Some((b, ring)) {
            if open.is_some() {
                svg.push_str("</g>");
            }
            let stroke = if ring {
                " stroke=\"#222\" stroke-width=\"1.2\""
            } else {
                ""
            };
            let _ = write!(svg, "<g fill=\"{}\"{stroke}>", BAND_COLOURS[b]);
            open = Some((b, ring));
        }
        let _ = write!(svg, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"2.6\"/>");
    }
    if open.is_some() {
        svg.push_str("</g>");
    }
    svg
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The colours and words follow the scene's own thresholds, not 25 / 5.
    #[test]
    fn the_dose_bands_are_the_scenes_thresholds() {
        let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
        let lines = Lines::of(&scene);
        assert_eq!((lines.hot_mj, lines.other_mj), (25.0, 5.0));
        scene.standards.hcr_threshold_j_per_m2 = 300.0;
        scene.standards.ocr_threshold_j_per_m2 = 80.0;
        let lines = Lines::of(&scene);
        for (dose, band) in [(7.9, 0), (8.0, 1), (26.0, 1), (29.99, 1), (30.0, 2)] {
            assert_eq!(lines.band(dose), band, "{dose} mJ/cm²");
        }
        assert_eq!(
            lines.legend()[1],
            "8 to 30 mJ/cm² (enough for other surfaces)"
        );
        assert_eq!((lines.of_object(true), lines.of_object(false)), (30.0, 8.0));
    }
}
