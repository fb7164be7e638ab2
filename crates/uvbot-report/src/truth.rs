//! The report's sections on belief against truth (localization along each
//! mission, cards and area at the true poses, the dose margin) and on the
//! people in the room (the interlock's timeline, their exposure).

use std::fmt::Write as _;

use uvbot_core::format_duration;
use uvbot_mission::mission::Mission;

use crate::escape;

/// The localization table, or nothing when belief was truth.
pub(crate) fn truth_section(missions: &[Mission]) -> String {
    if missions.iter().all(|m| m.truth.is_none()) {
        return String::new();
    }
    let mut html = String::from(
        "<section id=\"truth\"><h2>At the true pose</h2>\n<p>Each robot drove on its own estimate (LiDAR, odometry, gyro, \
         EKF and AMCL, simulated from the true motion); the doses below are where its lamps truly were. The margin is \
         chosen from AMCL's own covariance at the stops, before the truth is looked at.</p>\n<table>\n<tr><th>robot</th>\
         <th>error mean</th><th>error p95</th><th>worst stop</th><th>HCR true</th><th>OCR true</th><th>hotspot area ≥ 25, \
         planned → true</th><th>chassis contacts (steps)</th><th>margin</th><th>HCR / OCR with it</th><th>its ET cost</th></tr>\n",
    );
    for m in missions {
        let Some(t) = &m.truth else { continue };
        let l = &t.localization;
        let worst = t.stop_error_m.iter().fold(0.0f64, |a, &b| a.max(b));
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{:.1} cm</td><td>{:.1} cm</td><td>{:.1} cm</td><td>{:.1} %</td><td>{:.1} %</td>\
             <td>{:.1} % → {:.1} %</td><td>{}</td><td>{:.1} %{}</td><td>{:.1} % / {:.1} %</td><td>+{}</td></tr>",
            m.robot.name(),
            100.0 * l.error_mean_m,
            100.0 * l.error_p95_m,
            100.0 * worst,
            t.coverage.hcr_percent(),
            t.coverage.ocr_percent(),
            100.0 * t.area.hotspot_share_planned,
            100.0 * t.area.hotspot_share_true,
            l.contacts,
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
         against the ACGIH / ICNIRP limit of 6 mJ/cm² per 8 h at 254 nm.</p>\n<table>\n<tr><th>robot</th><th>person</th>\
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
             alarm(s); had the interrupted stops not been made up: HCR {:.1} %, OCR {:.1} %</td></tr>",
            m.robot.name(),
            s.pauses.len(),
            format_duration(s.paused_s),
            s.false_alarms,
            s.hcr_without_makeup_percent,
            s.ocr_without_makeup_percent,
        );
    }
    html.push_str("</table></section>\n");
    html
}
