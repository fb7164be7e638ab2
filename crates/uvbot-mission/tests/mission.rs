#![allow(clippy::unwrap_used)]
//! The three robots on the clinic room: invariants of the mission, not
//! its figures (those are printed by `uvbot compare`).

use uvbot_map::Footprint;
use uvbot_mission::mission::{run, MissionSettings, RobotKind, Room};
use uvbot_nav::dwa::LegStatus;

#[test]
fn three_robots_on_the_clinic_room() {
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 40.0;
    let room = Room::new(&scene).unwrap();
    let fp = Footprint {
        length_m: scene.robot.chassis_size_m.x,
        width_m: scene.robot.chassis_size_m.y,
    };
    assert!(!fp.collides(
        &room.map,
        &room.field,
        room.start.x_m,
        room.start.y_m,
        room.start.yaw_rad
    ));
    let settings = MissionSettings::default();
    for robot in RobotKind::ALL {
        let m = run(&scene, &room, robot, &settings, &()).unwrap();
        // the loop starts and ends at the start pose and visits every stop once
        assert_eq!(m.legs.len(), m.stops.len() + 1);
        assert_eq!(m.legs[0].from, 0);
        assert_eq!(m.legs[m.legs.len() - 1].to, 0);
        for leg in &m.legs {
            for p in &leg.trajectory {
                assert!(
                    !fp.collides(&room.map, &room.field, p[0], p[1], p[2]),
                    "{robot:?}: collision at {p:?}"
                );
            }
            if leg.status == LegStatus::Reached {
                assert!(leg.final_error_m <= 0.05 && leg.final_error_rad <= 5f64.to_radians());
            }
        }
        let et = m.uv_time_s + m.drive_time_s + m.arm_transit_s;
        assert!((m.execution_time_s - et).abs() < 1e-9);
        let c = &m.coverage;
        assert_eq!(c.cards, scene.cards.len());
        assert!(c.hotspot_cards_ok <= c.hotspot_cards && c.cards_ok <= c.cards);
        assert!((0.0..=1.0).contains(&c.area_share) && (0.0..=1.0).contains(&c.hotspot_area_share));
        if robot == RobotKind::Towerbot {
            assert!((m.uv_time_s - settings.tower.stop_time_s * m.stops.len() as f64).abs() < 1e-9);
        }
    }
}
