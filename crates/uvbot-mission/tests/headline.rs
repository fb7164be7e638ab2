//! Regression pins: the headline figures of the README and the notes on
//! both built-in rooms at the default density, as measured, so that a change
//! in the mission results fails here and is looked at. They are not
//! independent checks (the oracles in `oracle.rs`, `head_poses.rs` and the
//! crates' tests are): each value is what the code gave when it was last
//! moved, and the comment beside it says when it moved and why. HCR, OCR,
//! the share of hotspot surface at 25 mJ/cm², ET, and Armbot-H's saving.
#![allow(clippy::unwrap_used)]

use uvbot_mission::{run, MissionSettings, RobotKind, Room};

/// One robot's pinned figures.
struct Pin {
    robot: RobotKind,
    hcr_pct: f64,
    ocr_pct: f64,
    /// Hotspot area ≥ 25 mJ/cm², % (± 1.5 points).
    hot_area_pct: f64,
    /// ET, s (± 4 %).
    et_s: f64,
}

fn check(room_name: &str, pins: &[Pin], min_saving_pct: f64) {
    let scene = uvbot_scene::builtin(room_name).unwrap().unwrap();
    let room = Room::new(&scene).unwrap();
    let settings = MissionSettings::default();
    let mut et = std::collections::HashMap::new();
    // every robot's figures checked before any miss is reported
    let mut misses = Vec::new();
    for e in pins {
        let m = run(&scene, &room, e.robot, &settings, &()).unwrap();
        let c = &m.coverage;
        eprintln!(
            "{room_name} {:?}: HCR {:.1} OCR {:.1} hot area {:.1} % ET {:.0} s",
            e.robot,
            c.hcr_percent(),
            c.ocr_percent(),
            100.0 * c.hotspot_area_share,
            m.execution_time_s()
        );
        let (hot, et_s) = (100.0 * c.hotspot_area_share, m.execution_time_s());
        let mut off = |ok: bool, what: String| {
            if !ok {
                misses.push(format!("{room_name} {:?} {what}", e.robot));
            }
        };
        off(
            (c.hcr_percent() - e.hcr_pct).abs() < 0.05,
            format!("HCR {:.1} %, pinned {} %", c.hcr_percent(), e.hcr_pct),
        );
        off(
            (c.ocr_percent() - e.ocr_pct).abs() < 0.05,
            format!("OCR {:.1} %, pinned {} %", c.ocr_percent(), e.ocr_pct),
        );
        off(
            (hot - e.hot_area_pct).abs() <= 1.5,
            format!("hot area {hot:.1} %, pinned {} % ± 1.5", e.hot_area_pct),
        );
        off(
            (et_s / e.et_s - 1.0).abs() <= 0.04,
            format!("ET {et_s:.0} s, pinned {} s ± 4 %", e.et_s),
        );
        et.insert(format!("{:?}", e.robot), m.execution_time_s());
    }
    assert!(misses.is_empty(), "off their pins:\n{}", misses.join("\n"));
    let saving = 100.0 * (1.0 - et["ArmbotH"] / et["ArmbotF"]);
    assert!(
        saving >= min_saving_pct,
        "{room_name}: Armbot-H saves {saving:.1} % < {min_saving_pct} %"
    );
}

#[test]
fn clinic_room_regression_pins() {
    check(
        "clinic-room",
        &[
            // 5 of 8 hotspot cards, 13 of 14 cards: the fixed tower's shadows
            // (11 of 14 before its stops kept the localization clearance:
            // they moved off the walls)
            Pin {
                robot: RobotKind::Towerbot,
                hcr_pct: 62.5,
                ocr_pct: 92.9,
                hot_area_pct: 39.0,
                et_s: 1830.0,
            },
            Pin {
                robot: RobotKind::ArmbotF,
                hcr_pct: 100.0,
                ocr_pct: 100.0,
                // 83.0 % before the fallback aims (issue 11), 87.9 % before
                // the closed-form IK, 87.4 % before the diagonal, 40 cm and
                // 60° leans (issue 27), 88.9 % before the localization
                // clearance (stops turned on keeping 5 cm, passages 5 cm
                // wider than the chassis each side)
                hot_area_pct: 88.2,
                // 23 225 s before issue 14's exact turning and capsules;
                // 25 045 s before the fallback aims: its one speed per
                // object and aim slows for the hardest points they reach;
                // 30 355 s before the closed-form IK (every branch found,
                // the reach map with them), 32 569 s before the diagonal,
                // 40 cm and 60° leans, 31 588 s before the localization
                // clearance, 30 980 s before the arm kept it too (its links
                // clear of the room at the true pose)
                et_s: 30743.0,
            },
            Pin {
                robot: RobotKind::ArmbotH,
                hcr_pct: 100.0,
                ocr_pct: 100.0,
                // 79.2 % before the fallback aims (issue 11), 82.9 % before
                // the closed-form IK, 82.7 % before the hotspot points only
                // back lamps reach were taken on at a price, 83.1 % before
                // the diagonal, 40 cm and 60° leans, 85.4 % before the
                // localization clearance
                hot_area_pct: 84.2,
                // 13 145 s before the other objects' stops were offered
                // (issue 11), 12 005 s before the fallback aims, 11 927 s
                // before the closed-form IK, 11 180 s before the priced
                // hotspot points (the sink's low front face), 11 967 s
                // before the diagonal, 40 cm and 60° leans, 11 857 s before
                // the localization clearance, 12 009 s before the arm kept
                // it too (26 arm configurations met the cabinet and a wall
                // at the true pose)
                et_s: 12650.0,
            },
        ],
        // 47.5 % before the other objects' stops were offered, 52.1 % after,
        // 60.7 % with the fallback aims, 65.7 % with the closed-form IK,
        // 63.3 % with the priced hotspot points
        55.0,
    );
}

#[test]
fn patient_ward_regression_pins() {
    check(
        "patient-ward",
        &[
            // 4 of 11 hotspot cards, 13 of 20 cards
            Pin {
                robot: RobotKind::Towerbot,
                hcr_pct: 36.4,
                ocr_pct: 65.0,
                // 39.4 % before its stops kept the localization clearance
                hot_area_pct: 37.3,
                et_s: 2754.0,
            },
            Pin {
                robot: RobotKind::ArmbotF,
                hcr_pct: 100.0,
                ocr_pct: 100.0,
                // 91.2 % before the fallback aims (issue 11), 93.8 % before
                // the diagonal, 40 cm and 60° leans, 94.4 % before the
                // localization clearance: the left aisle (1.0 m, the chair
                // at its foot) is a turn on the spot with no room to spare,
                // so its stops are not admissible; its rail's face is dosed
                // from the aisle's mouth and the foot
                hot_area_pct: 91.3,
                // issue 14: 37 581 s → 41 075 s when turning on the spot
                // was judged exactly (stops beside the door and in the
                // bed's corridor moved out), → 28 939 s when the links
                // were checked as exact capsules (more segments reached,
                // from more stops, whose back lamps stand closer); issue
                // 11: 28 313 s with lamp-only stops, 23 989 s with the
                // fallback aims (more surface reached, at one speed per aim),
                // 24 697 s with the closed-form IK, 22 684 s with the
                // diagonal, 40 cm and 60° leans (issue 27), 34 144 s with
                // the localization clearance (the left aisle's face from
                // afar), 39 525 s with the arm keeping it too (its links
                // clear of the room at the true pose: 81 arm configurations
                // met it before)
                et_s: 39525.0,
            },
            Pin {
                robot: RobotKind::ArmbotH,
                hcr_pct: 100.0,
                ocr_pct: 100.0,
                // 81.7 % before the other objects' stops were offered: the
                // bed's stops reach the rails
                // → 92.5 % with the fallback aims, 93.3 % with the
                // closed-form IK, 91.8 % with the diagonal, 40 cm and 60°
                // leans: 11 more points reached and 11 % less time, the
                // plan nearer its 22 mJ/cm² (less slack above 25); 90.7 %
                // with the localization clearance (the left aisle, as for
                // Armbot-F)
                hot_area_pct: 90.7,
                // 22 191 s before lamp-only stops (issue 11), 16 505 s
                // before the other objects' stops were offered, 13 672 s
                // before the fallback aims, 10 098 s before the closed-form
                // IK (its other branches move the greedy's stops: seeds
                // 1-5 of the ward give 2 h 58 to 3 h 39, the clinic 3 h 06
                // to 3 h 51), 11 330 s before the diagonal, 40 cm and 60°
                // leans, 10 088 s before the localization clearance, 12 793 s
                // before the arm kept it too (174 arm configurations met
                // the room at the true pose)
                et_s: 12062.0,
            },
        ],
        // 41.5 % before issue 14's exact capsules made Armbot-F's arm reach
        // more (23.3 %), 41.7 % with lamp-only stops, 51.7 % with the
        // other objects' stops offered, 57.9 % with the fallback aims,
        // 54.1 % with the closed-form IK
        50.0,
    );
}
