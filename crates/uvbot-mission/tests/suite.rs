//! The room suite in CI: rooms of `uvbot_scene::suite` nobody arranged for
//! the planner (one of each of three kinds, at 40 points/m² to stay
//! quick), the three robots driven on localization and scored at the true
//! poses. What is asserted holds on the 20-room suite at 400 points/m²
//! (BENCHMARKS.md) and can fail: a dock in every room, Armbot-H's LP
//! optimal, Armbot-H at least 40 % faster than Armbot-F, no worse than the
//! Towerbot on hotspot cards, its unreachable hotspot area the sum of its
//! unreachable points' areas, every robot's true chassis and arm clear of
//! every object and wall (zero contacts, judged against the objects
//! themselves at every control step; the arm's links at every checkpoint
//! at the true stop poses; one chassis step pinned as a known miss: a seat
//! the collision monitor's scanners cannot see)
//! and every leg reached, and every card Armbot-H leaves short explained
//! by the head-pose oracle (no head pose sees it) but for the few it names.
//! The other figures the goals are about (HCR = OCR = 100 %, hot area ≥
//! 90 %) are printed, not yet asserted: the suite's rooms do not meet them
//! (BENCHMARKS.md says by how much).
#![allow(clippy::unwrap_used)]

use uvbot_mission::oracle::HeadPoseOracle;
use uvbot_mission::{run_all, MissionSettings, MissionStatus, RobotKind, Room};
use uvbot_scene::suite::{room, Kind};

#[test]
fn the_robots_on_rooms_nobody_arranged() {
    let settings = MissionSettings::default();
    let mut seen_short = 0;
    // rooms 2, 3, 4 of seed 1: an ICU bay, an isolation room, an exam room
    for i in [2, 3, 4] {
        let layout = room(1, i, &Kind::ALL);
        let scene = layout.scene(40.0).unwrap();
        let room = Room::new(&scene).unwrap_or_else(|e| panic!("{}: no dock: {e}", layout.name));
        let missions = run_all(&scene, &room, &settings, &()).unwrap();
        let of = |k: RobotKind| missions.iter().find(|m| m.robot == k).unwrap();
        let (h, f, t) = (
            of(RobotKind::ArmbotH),
            of(RobotKind::ArmbotF),
            of(RobotKind::Towerbot),
        );
        for m in &missions {
            let truth = m.truth.as_ref().unwrap();
            eprintln!(
                "{} {:<9} HCR {:5.1} % OCR {:5.1} % hot area {:5.1} % ET {:6.0} s contacts {:4} ({}) arm {} of {} legs {}/{} unreachable hot {:.2} m²",
                layout.name,
                m.robot.name(),
                truth.coverage.hcr_percent(),
                truth.coverage.ocr_percent(),
                100.0 * truth.area.hotspot_share_true,
                m.execution_time_s(),
                truth.localization.contacts,
                truth.localization.touched.join(" "),
                truth.arm.contacts,
                truth.arm.checks,
                m.legs_reached(),
                m.legs.len(),
                m.unreachable_hotspot_area_m2()
            );
            for id in &truth.localization.touched {
                assert!(
                    id == "wall" || scene.object_index(id).is_some(),
                    "{}: touched {id}",
                    layout.name
                );
            }
            assert!(truth.localization.touched.is_empty() == (truth.localization.contacts == 0));
            // zero is the goal; the one known miss, pinned so that more fail:
            // room-004's Armbot-H parks past a stool with its chassis' corner
            // believed 1.6 cm clear of the seat, and 2.4 cm of localization
            // error put it 1 control step onto the seat (since the arm kept
            // the clearance too, whose stops moved; the window preferring
            // commands that keep it closed this one and opened 288 steps on
            // the 20 rooms: BENCHMARKS.md). The collision monitor, which
            // stops the chassis short of whatever its scanners see, cannot
            // see a seat above their 25 cm plane
            let known =
                usize::from(layout.name == "room-004-exam-room" && m.robot == RobotKind::ArmbotH);
            assert!(
                truth.localization.contacts <= known,
                "{} {}: the true chassis met {} ({} steps)",
                layout.name,
                m.robot.name(),
                truth.localization.touched.join(", "),
                truth.localization.contacts
            );
            assert_eq!(
                truth.arm.contacts,
                0,
                "{} {}: the true arm met {}",
                layout.name,
                m.robot.name(),
                truth.arm.touched.join(", ")
            );
            if m.robot != RobotKind::Towerbot {
                assert!(
                    truth.arm.checks > 1000,
                    "{}: {} arm checks",
                    layout.name,
                    truth.arm.checks
                );
            }
            assert_eq!(
                m.legs_reached(),
                m.legs.len(),
                "{} {}: legs missed",
                layout.name,
                m.robot.name()
            );
        }
        assert_eq!(
            h.status,
            MissionStatus::Planned(uvbot_optimize::DwellStatus::Optimal),
            "{}",
            layout.name
        );
        let ratio = h.execution_time_s() / f.execution_time_s();
        assert!(
            ratio <= 0.6,
            "{}: Armbot-H's ET is {:.0} % of Armbot-F's",
            layout.name,
            100.0 * ratio
        );
        let hcr = |m: &uvbot_mission::Mission| m.truth.as_ref().unwrap().coverage.hcr_percent();
        assert!(
            hcr(h) >= hcr(t),
            "{}: Armbot-H {} % < Towerbot {} %",
            layout.name,
            hcr(h),
            hcr(t)
        );
        // the unreachable area, from the dose cloud's own points
        let cloud = h.dose_cloud.as_ref().unwrap();
        let (n, area) = cloud
            .points
            .points
            .iter()
            .zip(&cloud.unreachable)
            .filter(|(p, u)| **u && p.hotspot)
            .fold((0, 0.0), |(n, a), (p, _)| (n + 1, a + p.area_m2));
        assert!((h.unreachable_hotspot_area_m2() - area).abs() < 1e-12);
        assert!(n <= h.unreachable_points);
        seen_short += short_but_seen(&scene, &room, h, &layout.name);
        assert_eq!(
            h.legs.last().unwrap().to,
            0,
            "{}: the tour ends at the dock",
            layout.name
        );
    }
    assert!(
        seen_short <= SHORT_BUT_SEEN_AT_MOST,
        "{seen_short} cards are short though a head pose sees them (at most {SHORT_BUT_SEEN_AT_MOST})"
    );
}

/// Cards Armbot-H leaves below their threshold at the true poses though a
/// head pose sees them, at most: today five (BENCHMARKS.md). In room 2,
/// card 7 on the top of a bed rail and card 11 on the bedside cabinet's
/// top beside it, seen only leaning in from the chair-blocked aisle's far
/// end, and card 16 on the over-bed table, planned at 25 and read a hair
/// below at the true poses; in rooms 3 and 4 a chair back's card, at 40
/// points/m² 8 cm from the nearest sampled point. Lower it as the planner
/// reaches them.
const SHORT_BUT_SEEN_AT_MOST: usize = 5;

/// The cards Armbot-H leaves below their threshold at the true poses that
/// a head pose sees: the brute-force oracle (not the planner's stops) finds
/// a collision-free head pose within the arm's reach, the chassis parked
/// with the clearance stops keep, that sees the card's face. Every other
/// short card is explained: no head pose sees it.
fn short_but_seen(
    scene: &uvbot_scene::Scene,
    room: &Room,
    h: &uvbot_mission::Mission,
    name: &str,
) -> usize {
    let oracle = HeadPoseOracle::new(scene, room, uvbot_arm::CHASSIS_MARGIN_M).unwrap();
    let dose = &h.truth.as_ref().unwrap().card_dose_j_per_m2;
    let mut seen_short = 0;
    for (k, card) in scene.cards.iter().enumerate() {
        if dose[k] >= scene.card_threshold_j_per_m2(k) {
            continue;
        }
        let seen = oracle.sees(&card.reading_point_m, &card.normal);
        let note = h.card_notes.iter().find(|n| n.card == card.id);
        eprintln!(
            "{name}: card {} on {} at {:.1} mJ/cm² (planned: {:?}): {}",
            card.id,
            scene.objects[card.object].id,
            dose[k] / 10.0,
            note.map(|n| &n.why),
            seen.map_or("no head pose sees it".into(), |w| format!(
                "seen from {w:?}"
            ))
        );
        seen_short += usize::from(seen.is_some());
    }
    seen_short
}
