//! The UV interlock on a mission: a nurse walks into the clinic at 600 s,
//! stands a minute and leaves. Armbot-H finds her in its own scans (front
//! and rear: at 600 s it stands with its back to the door), turns
//! every lamp off at that tick and keeps them off while she is in the
//! room (a person lost from view is presumed there until seen leaving: the
//! unit tests of `interlock`); they resume 30 s after she has gone, the dose is made up (the cards at the true poses
//! are those of the mission with nobody walking in); her exposure stays
//! far under the limit; the same seed gives the same account. The
//! Towerbot, whose front scanner's blind sector held her before the rear
//! one, sees her too and keeps her under the limit.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use uvbot_mission::{run, MissionSettings, RobotKind, Room};

/// When the nurse walks in, s.
const ENTERS_S: f64 = 600.0;

fn clinic_with_nurse() -> uvbot_scene::Scene {
    clinic(Some(ENTERS_S))
}

/// The clinic at 40 points/m², with the nurse walking in at `enters_s`:
/// 3 s to (1.0, 1.9), a minute there, 3 s out.
fn clinic(enters_s: Option<f64>) -> uvbot_scene::Scene {
    let mut src = uvbot_scene::builtin_source("clinic-room")
        .unwrap()
        .to_string();
    if let Some(t) = enters_s {
        src.push_str(&format!(
            r#"
[[people]]
id = "nurse"
path = [
  {{ t_s = {}, position_m = [1.0, 0.3] }},
  {{ t_s = {}, position_m = [1.0, 1.9] }},
  {{ t_s = {}, position_m = [1.0, 1.9] }},
  {{ t_s = {}, position_m = [1.0, 0.3] }},
]
"#,
            t,
            t + 3.0,
            t + 63.0,
            t + 66.0
        ));
    }
    let mut s = uvbot_scene::parse_scene(&src, "clinic-nurse.toml", Path::new(".")).unwrap();
    s.points_per_m2 = 40.0;
    s
}

#[test]
fn a_nurse_walking_in_turns_the_lamps_off_and_the_dose_is_made_up() {
    let scene = clinic_with_nurse();
    let room = Room::new(&scene).unwrap();
    let settings = MissionSettings::default();
    let m = run(&scene, &room, RobotKind::ArmbotH, &settings, &()).unwrap();
    let s = m
        .safety
        .as_ref()
        .expect("people in the scene: the interlock reports");
    assert_eq!(s.people.len(), 1);
    let p = &s.people[0];
    assert_eq!((p.entered_s, p.left_s), (ENTERS_S, ENTERS_S + 66.0));
    // seen at once, within 0.5 s: the robot stands with its back to the
    // door then (before the rear scanner it saw her only at 602.9 s, from
    // its front one, and never saw her leave)
    let detected = p.detected_s.expect("seen");
    assert!(
        (ENTERS_S..=ENTERS_S + 0.5).contains(&detected),
        "detected at {detected} s"
    );
    assert_eq!(
        p.lamps_off_s,
        Some(detected),
        "lamps off at the tick of detection"
    );
    let tick = settings.interlock.tick_s;
    let resumed = p.resumed_s.expect("resumed");
    assert!(
        resumed >= ENTERS_S + 66.0 + settings.interlock.resume_after_s - tick
            && resumed <= ENTERS_S + 66.0 + 32.0,
        "resumed at {resumed} s"
    );
    assert!(
        p.exposure_mj_per_cm2 > 0.0 && p.exposure_mj_per_cm2 < 0.1 * p.limit_mj_per_cm2,
        "{p:?}"
    );
    assert_eq!(s.false_alarms, 0);
    assert_eq!(s.pauses.len(), 1);
    assert!(
        (s.paused_s - (resumed - detected)).abs() < 2.0 * tick,
        "{s:?}"
    );
    // the pause is in ET; the dose is the plan's (made up)
    assert!(
        (m.execution_time_s()
            - (m.uv_time_s() + m.drive_time_s() + m.arm_transit_s() + s.paused_s))
            .abs()
            < 1e-6
    );
    // the cards at the true poses are those of the same mission with
    // nobody walking in
    let empty = clinic(None);
    let alone = run(
        &empty,
        &Room::new(&empty).unwrap(),
        RobotKind::ArmbotH,
        &settings,
        &(),
    )
    .unwrap();
    let (t, t_alone) = (m.truth.as_ref().unwrap(), alone.truth.as_ref().unwrap());
    assert_eq!(t.coverage.hcr_percent(), t_alone.coverage.hcr_percent());
    assert_eq!(t.coverage.ocr_percent(), t_alone.coverage.ocr_percent());
    // the same seed, the same account
    let again = run(&scene, &room, RobotKind::ArmbotH, &settings, &()).unwrap();
    assert_eq!(
        serde_json::to_string(&m.safety).unwrap(),
        serde_json::to_string(&again.safety).unwrap()
    );
    // the Towerbot sees her, and she stays under the limit
    let tower = run(&scene, &room, RobotKind::Towerbot, &settings, &()).unwrap();
    let p = &tower.safety.as_ref().unwrap().people[0];
    let seen = p.detected_s.expect("the Towerbot sees her");
    assert!((ENTERS_S..=ENTERS_S + 0.5).contains(&seen), "{p:?}");
    assert!(p.exposure_mj_per_cm2 < p.limit_mj_per_cm2, "{p:?}");
    // without localization nothing is watched (belief is truth, no sensors)
    let off = MissionSettings {
        localization: None,
        ..MissionSettings::default()
    };
    let m = run(&scene, &room, RobotKind::Towerbot, &off, &()).unwrap();
    assert!(m.safety.is_none() && m.truth.is_none());
}

#[test]
fn a_person_who_stays_ends_the_round_after_one_wait() {
    // she walks in at 600 s and sits down for the rest of the day
    let mut src = uvbot_scene::builtin_source("clinic-room")
        .unwrap()
        .to_string();
    src.push_str(
        r#"
[[people]]
id = "visitor"
path = [
  { t_s = 600, position_m = [1.0, 0.3] },
  { t_s = 603, position_m = [1.0, 1.9] },
  { t_s = 1000000, position_m = [1.0, 1.9] },
]
"#,
    );
    let mut scene = uvbot_scene::parse_scene(&src, "clinic-visitor.toml", Path::new(".")).unwrap();
    scene.points_per_m2 = 40.0;
    let room = Room::new(&scene).unwrap();
    let settings = MissionSettings::default();
    let m = run(&scene, &room, RobotKind::ArmbotH, &settings, &()).unwrap();
    let s = m.safety.as_ref().unwrap();
    let p = &s.people[0];
    // seen at once, under the limit: the lamps never came back on
    assert!((600.0..=600.5).contains(&p.detected_s.unwrap()), "{p:?}");
    assert!(p.resumed_s.is_none(), "{p:?}");
    assert!(p.exposure_mj_per_cm2 < p.limit_mj_per_cm2, "{p:?}");
    // one stop waited its longest and was given up; every later one was
    // left unlit, its time not counted
    assert_eq!(s.stops_given_up, 1, "{s:?}");
    let stop_of_entry = s.pauses[0][0];
    assert!(s.stops_skipped > 0 && s.skipped_s > 0.0, "{s:?}");
    let t = &m.time;
    assert!(
        (m.execution_time_s()
            - (t.uv_s() + t.driving_s + t.arm_transit_s + t.paused_s - t.skipped_s))
            .abs()
            < 1e-6
    );
    // ET: the lamps-on time before she came, the hour's wait, the driving;
    // not an hour at every stop
    let wait = settings.interlock.max_wait_s;
    assert!(
        m.execution_time_s() <= stop_of_entry + wait + t.driving_s + t.arm_transit_s + 60.0,
        "ET {} s: entry at {stop_of_entry} s, {s:?}",
        m.execution_time_s()
    );
    // and what was lost is said: the cards without the make-up fall short
    assert!(s.hcr_without_makeup_percent < 100.0 || s.ocr_without_makeup_percent < 100.0);
}
