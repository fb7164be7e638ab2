//! The report's sections on belief against truth (localization along each
//! mission, cards and area at the true poses, the dose margin) and on the
//! people in the room (the interlock's timeline, their exposure).

use std::fmt::Write as _;

use uvbot_core::{dose_mj_per_cm2, format_duration};
use uvbot_mission::Mission;

use crate::escape;

/// The localization table, or nothing when belief was truth.
pub(crate) fn truth_section(missions: &[Mission]) -> String {
    if missions.iter().all(|m| m.truth.is_none()) {
        return String::new();
    }
    let mut html = String::from(
        "<section id=\"truth\"><h2>At the true pose</h2>\n<p>Each robot drove on its own estimate (LiDAR, odometry, gyro, \
         EKF and AMCL, simulated from the true motion); the doses below are where its lamps truly were. The margin is \
         chosen from AMCL's own covariance at the stops, before the truth is looked at; contacts: control steps at which \
         the true chassis, and arm configurations at which the true arm, met the true room's furniture or walls.</p>\n<table>\n<tr><th>robot</th>\
         <th>error mean</th><th>error p95</th><th>worst stop</th><th>HCR true</th><th>OCR true</th><th>hot area ≥ 25, \
         plan → true</th><th>contacts</th><th>margin</th><th>HCR / OCR</th><th>ET cost</th></tr>\n",
    );
    for m in missions {
        let Some(t) = &m.truth else { continue };
        let l = &t.localization;
        let worst = t.worst_stop_error_m();
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{:.1} cm</td><td>{:.1} cm</td><td>{:.1} cm</td><td>{:.1} %</td><td>{:.1} %</td>\
             <td>{:.1} % → {:.1} %</td><td>{} chassis, {} arm</td><td>{:.1} %{}</td><td>{:.1} % / {:.1} %</td><td>+{}</td></tr>",
            m.robot.name(),
            100.0 * l.error_mean_m,
            100.0 * l.error_p95_m,
            100.0 * worst,
            t.coverage.hcr_percent(),
            t.coverage.ocr_percent(),
            100.0 * t.area.hotspot_share_planned,
            100.0 * t.area.hotspot_share_true,
            l.contacts,
            t.arm.contacts,
            100.0 * t.margin,
            if t.margin_capped { " (capped)" } else { "" },
            t.coverage_with_margin.hcr_percent(),
            t.coverage_with_margin.ocr_percent(),
            format_duration(t.margin_cost_s),
        );
    }
    html.push_str("</table></section>\n");
    html
}

/// The interlock's timeline per robot and person, or nothing without people.
pub(crate) fn safety_section(missions: &[Mission]) -> String {
    if missions.iter().all(|m| m.safety.is_none()) {
        return String::new();
    }
    let t = |v: Option<f64>| v.map_or("—".to_string(), |s| format!("{s:.1} s"));
    let mut html = String::from(
        "<section id=\"safety\"><h2>People and the UV interlock</h2>\n<p>People are found in the robot's own scans; \
         every lamp goes off at that control tick and comes back once the room has looked clear for 30 s; the stop then \
         goes on where it stopped (the plan's dose, made up). Exposure: each tube face-on at the eyes and at 1.1 m, \
         against the ACGIH / ICNIRP limit of 6 mJ/cm² per 8 h at 254 nm. Someone in the room before the round whose legs \
         furniture hides from both scanners (0.2 m above the floor; a person behind a bed) is never seen: the room must be \
         checked empty before the lamps first go on.</p>\n<table>\n<tr><th>robot</th><th>person</th>\
         <th>entered</th><th>detected</th><th>lamps off</th><th>lamps on again</th><th>left</th><th>exposure, mJ/cm²</th>\
         <th>verdict</th></tr>\n",
    );
    for m in missions {
        let Some(s) = &m.safety else { continue };
        for p in &s.people {
            let verdict = if p.exposure_mj_per_cm2 > p.limit_mj_per_cm2 {
                "<b>over the limit</b>"
            } else {
                "within the limit"
            };
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{:.1} s</td><td>{}</td><td>{}</td><td>{}</td><td>{:.1} s</td>\
                 <td>{:.3} (eyes {:.3}, skin {:.3})</td><td>{verdict}</td></tr>",
                m.robot.name(),
                escape(&p.person),
                p.entered_s,
                t(p.detected_s),
                t(p.lamps_off_s),
                t(p.resumed_s),
                p.left_s,
                p.exposure_mj_per_cm2,
                p.eye_exposure_mj_per_cm2,
                p.skin_exposure_mj_per_cm2,
            );
        }
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td colspan=\"8\" style=\"text-align:left\">lamps off {} time(s), {} added to ET; {} false \
             alarm(s); had the interrupted stops not been made up: HCR {:.1} %, OCR {:.1} %{}</td></tr>",
            m.robot.name(),
            s.pauses.len(),
            format_duration(s.paused_s),
            s.false_alarms,
            s.hcr_without_makeup_percent,
            s.ocr_without_makeup_percent,
            if s.stops_given_up > 0 {
                format!(
                    "; the room never cleared at a stop: the round ended there, {} later stop(s) not lit",
                    s.stops_skipped
                )
            } else {
                String::new()
            },
        );
    }
    html.push_str("</table></section>\n");
    html
}

/// The civil date of a Unix time, `YYYY-MM-DD` (UTC; Howard Hinnant's
/// days-to-civil, written here: a few lines, no date crate needed).
pub(crate) fn date_of(unix_s: i64) -> String {
    let z = unix_s.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The first screen: what was run, when, the verdict per robot and per
/// object, and what the figures mean.
pub(crate) fn verdict_section(scene: &uvbot_scene::Scene, missions: &[Mission]) -> String {
    let when = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|v| v.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs() as i64)
        });
    let mut html = format!(
        "<section id=\"verdict\"><h2>Verdict</h2>\n<p>Room <b>{}</b> (from {}), sampling seed {}, {} surface points per m²; \
         uvbot {}; {}.</p>\n<ul>\n",
        escape(&scene.name),
        escape(&scene.source),
        scene.seed,
        scene.points_per_m2,
        env!("CARGO_PKG_VERSION"),
        date_of(when)
    );
    let st = &scene.standards;
    let [hcr, ocr] = [st.hcr_threshold_j_per_m2, st.ocr_threshold_j_per_m2].map(dose_mj_per_cm2);
    for m in missions {
        robot_line(&mut html, m, hcr, ocr);
    }
    let _ = write!(
        html,
        "</ul>\n<p><b>HCR</b>: the share of dosimeter cards on high-touch (hotspot) objects that read at least {hcr} mJ/cm². \
         <b>OCR</b>: the share of all cards at least {ocr} mJ/cm². <b>ET</b>: the execution time, lamps-on time plus driving \
         plus the arm's moves between sweeps. Hotspots are planned to {} mJ/cm², all other surfaces to {}.</p>\n",
        dose_mj_per_cm2(st.hotspot_target_j_per_m2),
        dose_mj_per_cm2(st.other_target_j_per_m2),
    );
    objects_table(&mut html, missions);
    html
}

/// One robot's line of the verdict: its cards against the thresholds
/// (`hcr`, `ocr`, mJ/cm²), its hotspot area, its time.
fn robot_line(html: &mut String, m: &Mission, hcr: f64, ocr: f64) {
    let c = &m.coverage;
    let ok = c.hotspot_cards_ok == c.hotspot_cards && c.cards_ok == c.cards;
    let _ = writeln!(
        html,
        "<li><b>{}</b>: {} — every hotspot card ≥ {hcr} mJ/cm²: {}/{}, every card ≥ {ocr}: {}/{}; {:.0} % of the hotspot \
         surface ≥ {hcr}. Takes {} (UV {}, driving {}, arm moves {}).</li>",
        m.robot.name(),
        if ok { "meets the standard on every card" } else { "<b>does not</b> meet the standard on every card" },
        c.hotspot_cards_ok,
        c.hotspot_cards,
        c.cards_ok,
        c.cards,
        100.0 * c.hotspot_area_share,
        format_duration(m.execution_time_s()),
        format_duration(m.uv_time_s()),
        format_duration(m.drive_time_s()),
        format_duration(m.arm_transit_s()),
    );
}

/// Per object: each robot's share of its surface at its planning target.
fn objects_table(html: &mut String, missions: &[Mission]) {
    html.push_str(
        "<p>Per object: the share of its surface at its planning target, by area, and the sampled points below it.</p>\n\
         <table id=\"objects-verdict\">\n<tr><th>object</th><th>hotspot</th>",
    );
    for m in missions {
        let _ = write!(html, "<th>{}</th>", m.robot.name());
    }
    html.push_str("</tr>\n");
    let names: Vec<&str> = missions
        .first()
        .map(|m| m.objects.iter().map(|o| o.object.as_str()).collect())
        .unwrap_or_default();
    for name in names {
        let hot = missions[0]
            .objects
            .iter()
            .find(|o| o.object == name)
            .is_some_and(|o| o.hotspot);
        let _ = write!(
            html,
            "<tr><td style=\"text-align:left\">{}</td><td>{}</td>",
            escape(name),
            if hot { "yes" } else { "" }
        );
        for m in missions {
            match m.objects.iter().find(|o| o.object == name) {
                Some(o) => {
                    let _ = write!(
                        html,
                        "<td>{} · {:.0} %{}</td>",
                        o.verdict(),
                        100.0 * o.share_at_target,
                        if o.points_short > 0 {
                            format!(" · {}/{} points short", o.points_short, o.points)
                        } else {
                            String::new()
                        }
                    );
                }
                None => html.push_str("<td>—</td>"),
            }
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table></section>\n");
}

#[cfg(test)]
mod tests {
    #[test]
    fn dates_of_known_unix_times() {
        for (t, d) in [
            (0, "1970-01-01"),
            (951_782_400, "2000-02-29"),
            (1_700_000_000, "2023-11-14"),
            (1_796_428_800, "2026-12-05"),
            (-86_400, "1969-12-31"),
        ] {
            assert_eq!(super::date_of(t), d, "{t}");
        }
    }
}
