//! The head-pose oracle against what can be told without it: its
//! witnesses checked by forward kinematics, the true chassis body and a
//! shadow ray; faces no head can get at (against a wall, boxed in) unseen;
//! faces in the open seen.
#![allow(clippy::unwrap_used)]

use rand::{Rng, SeedableRng};
use uvbot_core::{LineOfSight, Point3, UnitVector3, Vector3};
use uvbot_mission::oracle::{HeadPoseOracle, Witness};
use uvbot_mission::Room;
use uvbot_scene::Scene;

/// A 4 m × 4 m room with a cabinet `gap_m` off the north wall, a table in
/// the middle and, in the south-west corner, a box walled in by three
/// tall cabinets.
fn room(gap_m: f64) -> Scene {
    let y = 4.0 - gap_m - 0.25;
    let toml = format!(
        r#"name = "oracle-room"
[room]
floor_polygon_m = [[0, 0], [4, 0], [4, 4], [0, 4]]
height_m = 2.7
[[objects]]
id = "cabinet"
class = "cabinet"
position_m = [2.0, {y}, 0.0]
geometry = {{ type = "box", size_m = [0.8, 0.5, 0.9] }}
[[objects]]
id = "table"
class = "table"
position_m = [2.2, 1.8, 0.0]
geometry = {{ type = "box", size_m = [0.8, 0.6, 0.75] }}
[[objects]]
id = "boxed"
class = "box"
position_m = [0.3, 0.3, 0.0]
geometry = {{ type = "box", size_m = [0.3, 0.3, 0.5] }}
[[objects]]
id = "wall-east"
class = "cabinet"
position_m = [0.75, 0.4, 0.0]
geometry = {{ type = "box", size_m = [0.1, 0.8, 2.0] }}
[[objects]]
id = "wall-north"
class = "cabinet"
position_m = [0.4, 0.75, 0.0]
geometry = {{ type = "box", size_m = [0.8, 0.1, 2.0] }}
"#
    );
    uvbot_scene::parse_scene(&toml, "oracle-room.toml", std::path::Path::new(".")).unwrap()
}

fn unit(x: f64, y: f64, z: f64) -> UnitVector3 {
    UnitVector3::new_normalize(Vector3::new(x, y, z))
}

/// Checks a witness without the oracle: the joints put the head where it
/// says, facing the point, the chassis body clear, the point in sight.
fn check(scene: &Scene, p: &Point3, n: &UnitVector3, w: &Witness) {
    let arm = uvbot_arm::Arm::for_robot(&scene.robot).unwrap();
    let world_from_base = arm.world_from_base(&w.base);
    let head = world_from_base * arm.chain.flange(&w.q).unwrap() * arm.chain.flange_from_head;
    let at: Point3 = head.translation.vector.into();
    assert!(
        (at - w.head_m).norm() < 1e-6,
        "head at {at}, said {}",
        w.head_m
    );
    let facing = head.rotation * Vector3::z();
    let to_p = (p - at).normalize();
    assert!(facing.angle(&to_p) < 1e-6, "the head faces off the point");
    assert!(((p - at).norm() - w.distance_m).abs() < 1e-9);
    assert!(n.angle(&(at - p)) <= w.tilt_rad + 1e-6);
    assert!(w.tilt_rad <= 75f64.to_radians() + 1e-9);
    assert!(arm.chain.within_limits(&w.q));
    assert!(arm.chain.manipulability(&w.q).unwrap() >= arm.map.settings.min_manipulability);
    assert!(arm.is_clear(scene, &world_from_base, &w.base, &w.q));
    assert!(uvbot_sim::Body::new(scene).touches(w.base).is_none());
    assert!(scene.is_clear(&(p + n.into_inner() * 1e-4), &at));
}

#[test]
fn faces_against_a_wall_or_boxed_in_are_unseen_and_open_ones_seen() {
    for gap in [0.02, 0.05] {
        let scene = room(gap);
        let room = Room::new(&scene).unwrap();
        let oracle = HeadPoseOracle::new(&scene, &room, 0.0).unwrap();
        let y_back = 4.0 - gap;
        // the cabinet's back, gap cm off the wall: no head fits behind it
        for z in [0.2, 0.45, 0.7] {
            let p = Point3::new(2.0, y_back, z);
            assert_eq!(
                oracle.sees(&p, &unit(0.0, 1.0, 0.0)),
                None,
                "gap {gap}, z {z}"
            );
        }
        // the boxed-in box's top: three walls and the room's corner around it
        let p = Point3::new(0.3, 0.3, 0.5);
        assert_eq!(oracle.sees(&p, &unit(0.0, 0.0, 1.0)), None);
        // the cabinet's front and top, the table's top and sides
        for (p, n) in [
            (Point3::new(2.0, y_back - 0.5, 0.5), unit(0.0, -1.0, 0.0)),
            (Point3::new(2.1, y_back - 0.25, 0.9), unit(0.0, 0.0, 1.0)),
            (Point3::new(2.2, 1.8, 0.75), unit(0.0, 0.0, 1.0)),
            (Point3::new(2.6, 1.8, 0.4), unit(1.0, 0.0, 0.0)),
            (Point3::new(2.2, 1.5, 0.4), unit(0.0, -1.0, 0.0)),
        ] {
            let w = oracle
                .sees(&p, &n)
                .unwrap_or_else(|| panic!("gap {gap}: {p} unseen"));
            check(&scene, &p, &n, &w);
        }
    }
}

#[test]
fn every_witness_on_the_built_in_rooms_checks_out() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for name in ["clinic-room", "patient-ward"] {
        let scene = uvbot_scene::builtin(name).unwrap().unwrap();
        let room = Room::new(&scene).unwrap();
        let oracle = HeadPoseOracle::new(&scene, &room, 0.05).unwrap();
        let points = uvbot_surface::sample_scene(&scene);
        let (mut seen, mut unseen) = (0, 0);
        for _ in 0..60 {
            let s = &points.points[rng.random_range(0..points.points.len())];
            match oracle.sees(&s.position_m, &s.normal) {
                Some(w) => {
                    check(&scene, &s.position_m, &s.normal, &w);
                    seen += 1;
                }
                None => unseen += 1,
            }
        }
        eprintln!("{name}: {seen} seen, {unseen} unseen of 60 sampled points");
        assert!(seen > 40, "{name}: {seen}");
    }
}
