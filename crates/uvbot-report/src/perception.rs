//! The report's perception section (`compare --perceive`): how the simulated survey's perception
//! compares with the truth, and both plans' light on the truth. Plain figures in, HTML out; the
//! report does not depend on the perception crate.

use std::fmt::Write as _;

use crate::escape;

/// One plan's light scored on the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOnTruth {
    /// What it was planned on ("truth", "perception").
    pub planned_on: String,
    /// Hotspot cards at ≥ the HCR threshold, of all hotspot cards.
    pub hcr: [usize; 2],
    /// Cards at ≥ the OCR threshold, of all cards.
    pub ocr: [usize; 2],
    /// Share of the true hotspot area at ≥ the HCR threshold.
    pub hotspot_area: f64,
    /// Share of the other true area at ≥ the OCR threshold.
    pub other_area: f64,
    /// UV time, s.
    pub uv_time_s: f64,
    /// Its tour driven in the true room: legs reached, of all.
    pub legs: [usize; 2],
    /// ET in the true room (UV, driving, arm transit), s.
    pub execution_time_s: f64,
    /// Hotspot cards at ≥ the HCR threshold at the true poses, with
    /// localization simulated.
    pub hcr_true_pose: Option<[usize; 2]>,
}

/// The section's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct PerceptionFigures {
    /// Survey frames.
    pub frames: usize,
    /// Survey places reached, of all.
    pub survey: [usize; 2],
    /// The survey's time on the robot (driving, turning, frames), s.
    pub survey_time_s: f64,
    /// Median and 95th percentile of the cloud-to-true-surface distance, m.
    pub cloud_error_m: [f64; 2],
    /// Share of the true hotspot area reconstructed.
    pub area_reconstructed: f64,
    /// True hotspots no instance stands for.
    pub missed: Vec<String>,
    /// Instances that stand for no true hotspot.
    pub invented: Vec<String>,
    /// True detections; placed by depth; placed by the LiDAR.
    pub placed: [usize; 3],
    /// Depth placement's error to the footprint, median and p95, m.
    pub depth_error_m: [f64; 2],
    /// LiDAR placement's error to the footprint, median and p95, m.
    pub lidar_error_m: [f64; 2],
    /// The plans.
    pub plans: Vec<PlanOnTruth>,
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        escape(&v.join(", "))
    }
}

/// The section, `<section id="perception">…</section>`.
pub fn section(f: &PerceptionFigures) -> String {
    let mut h = String::from(
        "<section id=\"perception\"><h2>Perception in the loop (simulated survey)</h2>\n",
    );
    let _ = writeln!(
        h,
        "<p>The survey: {} of {} places reached by the robot's tour, {} on the robot. {} frames of the simulated D435 \
         (848 × 480, σ = 5 mm·(z/m)²) and the simulated detector, each rendered at the true pose and perceived at the \
         robot's estimate, as real data is. Cloud to true surface: median {:.1} mm, 95th percentile {:.1} mm. True hotspot area reconstructed \
         (a perceived point within 3 cm): {:.1} %. Hotspots missed: {}. Invented: {}.</p>",
        f.survey[0],
        f.survey[1],
        uvbot_core::format_duration(f.survey_time_s),
        f.frames,
        1e3 * f.cloud_error_m[0],
        1e3 * f.cloud_error_m[1],
        100.0 * f.area_reconstructed,
        list(&f.missed),
        list(&f.invented)
    );
    let _ = write!(
        h,
        "<p>Placing the {} true detections (distance to the object's footprint): by the depth image {} placed, median \
         {:.1} cm, p95 {:.1} cm; by the LiDAR's points in the box (the paper's way) {} placed, median {:.1} cm, p95 \
         {:.1} cm.</p>\n<table>\n<tr><th>planned on</th><th>HCR</th><th>OCR</th><th>hotspot area ≥ 25</th>\
         <th>other area ≥ 5</th><th>UV time</th><th>legs reached</th><th>ET</th><th>HCR at the true poses</th></tr>\n",
        f.placed[0],
        f.placed[1],
        100.0 * f.depth_error_m[0],
        100.0 * f.depth_error_m[1],
        f.placed[2],
        100.0 * f.lidar_error_m[0],
        100.0 * f.lidar_error_m[1]
    );
    for p in &f.plans {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}/{}</td><td>{}/{}</td><td>{:.1} %</td><td>{:.1} %</td><td>{}</td><td>{}/{}</td>\
             <td>{}</td><td>{}</td></tr>",
            escape(&p.planned_on),
            p.hcr[0],
            p.hcr[1],
            p.ocr[0],
            p.ocr[1],
            100.0 * p.hotspot_area,
            100.0 * p.other_area,
            uvbot_core::format_duration(p.uv_time_s),
            p.legs[0],
            p.legs[1],
            uvbot_core::format_duration(p.execution_time_s),
            p.hcr_true_pose
                .map_or("—".into(), |[a, b]| format!("{a}/{b}"))
        );
    }
    h.push_str(
        "</table>\n<p>Scored on the truth: its surfaces, cards and shadows. The perceived scene's only targets are its \
         hotspot clouds. Each plan's tour is driven on the true room's map (on the robot's estimate, with \
         localization simulated); stops not reached are not lit. ET is UV time, driving and arm transit.</p>\n</section>\n",
    );
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_goes_before_the_end_and_says_the_figures() {
        let f = PerceptionFigures {
            frames: 32,
            survey: [4, 5],
            survey_time_s: 400.0,
            cloud_error_m: [0.0042, 0.0208],
            area_reconstructed: 0.763,
            missed: vec![],
            invented: vec!["door_handle-3".into()],
            placed: [151, 151, 132],
            depth_error_m: [0.0, 0.082],
            lidar_error_m: [0.0, 0.319],
            plans: vec![PlanOnTruth {
                planned_on: "perception".into(),
                hcr: [8, 8],
                ocr: [14, 14],
                hotspot_area: 0.769,
                other_area: 0.708,
                uv_time_s: 18240.0,
                legs: [17, 18],
                execution_time_s: 19_500.0,
                hcr_true_pose: Some([7, 8]),
            }],
        };
        let html = section(&f);
        assert!(html.ends_with("</section>\n"), "{html}");
        for want in [
            "4 of 5 places",
            "6 min 40 s on the robot",
            "median 4.2 mm",
            "percentile 20.8 mm",
            "76.3 %",
            "Hotspots missed: none",
            "door_handle-3",
            "8/8",
            "14/14",
            "5 h 04 min",
            "17/18",
            "5 h 25 min",
            "7/8",
        ] {
            assert!(html.contains(want), "no {want:?} in {html}");
        }
    }
}
