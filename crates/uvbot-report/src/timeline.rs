//! The timeline: per robot, its driving legs and the lamps-on time at its stops.

use super::*;

/// Timeline: per robot, driving legs and lamps-on time at the stops.
pub(crate) fn timeline(missions: &[Mission]) -> Result<String, ReportError> {
    let e = err("timeline");
    let end = missions
        .iter()
        .map(|m| m.execution_time_s() / 60.0)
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
        let names: Vec<String> = missions
            .iter()
            .map(|m| m.robot.name().to_string())
            .collect();
        chart
            .configure_mesh()
            .x_desc("time (min)")
            .y_labels(missions.len())
            .y_label_formatter(&|y| index_label(&names, *y))
            .disable_y_mesh()
            .draw()
            .map_err(&e)?;
        for (r, m) in missions.iter().enumerate() {
            let y = r as f64;
            let mut t = 0.0;
            let mut bars = Vec::new();
            for (k, leg) in m.legs.iter().enumerate() {
                bars.push((t, t + leg.time_s / 60.0, DRIVE));
                t += leg.time_s / 60.0;
                if let Some(u) = m.stop_uv_s.get(k) {
                    bars.push((t, t + u / 60.0, LAMPS));
                    t += u / 60.0;
                }
            }
            if m.arm_transit_s() > 0.0 {
                bars.push((t, t + m.arm_transit_s() / 60.0, TRANSIT));
            }
            chart
                .draw_series(
                    bars.into_iter()
                        .map(|(a, b, c)| Rectangle::new([(a, y - 0.3), (b, y + 0.3)], c.filled())),
                )
                .map_err(&e)?;
        }
        root.present().map_err(&e)?;
    }
    let items = vec![
        (Swatch::Box(hex(DRIVE)), "driving".to_string()),
        (Swatch::Box(hex(LAMPS)), "lamps on at a stop".to_string()),
        (
            Swatch::Box(hex(TRANSIT)),
            "arm transit (total, at the end)".to_string(),
        ),
    ];
    Ok(format!("{svg}\n{}", legend(&items)))
}
