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

mod common;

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
    // the door's sensor trips at her first step in: no UV reaches her
    // (0.004–0.008 mJ/cm² with the scanners alone)
    assert!(p.exposure_mj_per_cm2 < 0.1 * p.limit_mj_per_cm2, "{p:?}");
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

/// Where a visitor stands in `scene`: on a line from its door's middle
/// (towards the room's centre, or up to 75° off it), 0.8–3.0 m in, in free
/// space 0.25 m or more from the walls and 0.2 m or more from the chassis at every one of `stops` (a
/// person does not stand where the robot does); the nearest such point, and
/// the line's point 0.1 m in.
fn visitor_spot(scene: &uvbot_scene::Scene, stops: &[uvbot_core::Pose2]) -> ([f64; 2], [f64; 2]) {
    let door = scene.objects.iter().find(|o| o.class == "door").unwrap();
    let (lo, hi) = door.bounds();
    let d = [0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y)];
    let k = scene.floor_polygon_m.len() as f64;
    let c =
        (scene.floor_polygon_m.iter()).fold([0.0, 0.0], |a, v| [a[0] + v[0] / k, a[1] + v[1] / k]);
    let inward = (c[1] - d[1]).atan2(c[0] - d[0]);
    // free, and room for two legs between the walls
    let free = |p: [f64; 2]| {
        uvbot_scene::checks::distance_to_boundary(&scene.floor_polygon_m, p[0], p[1]) >= 0.25
            && [0.3, 1.0, 1.6]
                .iter()
                .all(|&z| scene.is_free(&uvbot_core::Point3::new(p[0], p[1], z)))
    };
    for step in 0..=22 {
        let r = 0.8 + 0.1 * f64::from(step);
        for off_deg in [
            0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0, 60.0, -60.0, 75.0, -75.0,
        ] {
            let h = inward + f64::to_radians(off_deg);
            let p = [d[0] + r * h.cos(), d[1] + r * h.sin()];
            if free(p)
                && stops
                    .iter()
                    .all(|s| common::chassis_gap_m(scene, s, p) >= 0.2)
            {
                return (p, [d[0] + 0.1 * h.cos(), d[1] + 0.1 * h.sin()]);
            }
        }
    }
    panic!(
        "{}: nowhere to stand clear of the robot's stops",
        scene.name
    );
}

/// The scene of `source` (named `name`) with `n` people walking in through
/// its door at seeded times over `[from_s, to_s]`: each 3 s from the
/// doorway to `stand`, 30 s there, 3 s out.
fn with_entries(
    name: &str,
    source: &str,
    spot: ([f64; 2], [f64; 2]),
    n: usize,
    from_s: f64,
    to_s: f64,
) -> uvbot_scene::Scene {
    use rand::{Rng, SeedableRng};
    let (stand, door_in) = spot;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut src = source.to_string();
    for i in 0..n {
        let t: f64 = rng.random_range(from_s..to_s);
        src.push_str(&format!(
            "\n[[people]]\nid = \"visitor-{i}\"\npath = [\n  {{ t_s = {}, position_m = [{}, {}] }},\n  \
             {{ t_s = {}, position_m = [{}, {}] }},\n  {{ t_s = {}, position_m = [{}, {}] }},\n  \
             {{ t_s = {}, position_m = [{}, {}] }},\n]\n",
            t, door_in[0], door_in[1], t + 3.0, stand[0], stand[1], t + 33.0, stand[0], stand[1],
            t + 36.0, door_in[0], door_in[1]
        ));
    }
    let mut s =
        uvbot_scene::parse_scene(&src, &format!("{name}-visitors.toml"), Path::new(".")).unwrap();
    s.points_per_m2 = 40.0;
    s
}

/// The rooms the interlock is judged in: both built-in rooms and two of the
/// suite's (an ICU bay and an exam room of seed 1), as `(name, source)`.
fn interlock_rooms() -> Vec<(String, String)> {
    let mut rooms: Vec<(String, String)> = uvbot_scene::BUILTIN_NAMES
        .iter()
        .map(|n| {
            (
                n.to_string(),
                uvbot_scene::builtin_source(n).unwrap().to_string(),
            )
        })
        .collect();
    for i in [2, 4] {
        let layout = uvbot_scene::suite::room(1, i, &uvbot_scene::suite::Kind::ALL);
        rooms.push((layout.name.clone(), layout.toml(40.0)));
    }
    rooms
}

/// The interlock judged over 50 seeded entries through the door spread over
/// each robot's mission (issue 28, item 2), in both built-in rooms and two
/// suite rooms, for Armbot-H and the Towerbot: each visitor walks to a spot clear of the
/// robot's stops, stands half a minute and leaves. Whoever is in the room
/// while the robot watches (at a stop) is confirmed within 0.5 s of its
/// first tick with them there, the lamps go off at that tick if they were
/// on, nobody takes the limit (the worst per robot is printed), no stop is
/// given up, and the dose is made up: the cards at the true poses are
/// those of the mission with nobody walking in.
#[test]
fn fifty_entries_over_each_mission_are_seen_in_time_and_kept_under_the_limit() {
    let settings = MissionSettings::default();
    for (name, source) in interlock_rooms() {
        for robot in [RobotKind::ArmbotH, RobotKind::Towerbot] {
            let mut empty =
                uvbot_scene::parse_scene(&source, &format!("{name}.toml"), Path::new(".")).unwrap();
            empty.points_per_m2 = 40.0;
            let alone = run(&empty, &Room::new(&empty).unwrap(), robot, &settings, &()).unwrap();
            let span = alone.execution_time_s();
            let spot = visitor_spot(&empty, &alone.stops);
            let scene = with_entries(&name, &source, spot, 50, 0.02 * span, 0.9 * span);
            let m = run(&scene, &Room::new(&scene).unwrap(), robot, &settings, &()).unwrap();
            let s = m.safety.as_ref().unwrap();
            assert_eq!(s.people.len(), 50);
            let (mut watched, mut worst) = (0, 0.0f64);
            for p in &s.people {
                worst = worst.max(p.exposure_mj_per_cm2);
                assert!(
                    p.exposure_mj_per_cm2 < p.limit_mj_per_cm2,
                    "{name} {}: {p:?}",
                    robot.name()
                );
                let Some(from) = p.watched_from_s else {
                    assert!(
                        p.detected_s.is_none() && p.exposure_mj_per_cm2 == 0.0,
                        "{p:?}"
                    );
                    continue;
                };
                watched += 1;
                let seen = p
                    .detected_s
                    .unwrap_or_else(|| panic!("{name} {}: unseen {p:?}", robot.name()));
                assert!(
                    seen - from <= 0.5 + 1e-9,
                    "{name} {}: seen {:.1} s late: {p:?}",
                    robot.name(),
                    seen - from
                );
                if let Some(off) = p.lamps_off_s {
                    assert_eq!(off, seen, "{name} {}: lamps off late: {p:?}", robot.name());
                }
            }
            eprintln!(
                "{name} {}: {watched} of 50 entries while it watched (standing at {:.2?}); worst exposure \
                 {worst:.4} mJ/cm²; {} pauses, +{:.0} s",
                robot.name(),
                spot.0,
                s.pauses.len(),
                s.paused_s
            );
            assert!(
                watched >= 25,
                "{name} {}: only {watched} entries at stops",
                robot.name()
            );
            assert_eq!((s.stops_given_up, s.stops_skipped), (0, 0));
            let (t, t_alone) = (m.truth.as_ref().unwrap(), alone.truth.as_ref().unwrap());
            assert_eq!(
                t.coverage.hcr_percent(),
                t_alone.coverage.hcr_percent(),
                "{name} {}",
                robot.name()
            );
            assert_eq!(
                t.coverage.ocr_percent(),
                t_alone.coverage.ocr_percent(),
                "{name} {}",
                robot.name()
            );
        }
    }
}
