//! CARMEN logs: the parser (beam geometry, offsets, time, every malformed
//! line named by its number), the map made from a log against the exact
//! geometry of a simulated room, and AMCL on the two real logs (tracking
//! and global, against their corrected poses).
#![allow(clippy::unwrap_used)]

use std::io::Write as _;
use std::path::PathBuf;

use uvbot_core::Pose2;
use uvbot_localize::carmen::{parse_log, read_log, LogError};
use uvbot_localize::mapping::{self, MappingSettings};
use uvbot_map::{DistanceField, Occupancy};
use uvbot_sense::LidarSpec;
use uvbot_sim::{replay, ReplaySettings};
use uvbot_sim::{Lidar, Section};

fn shared(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/lidar")
        .join(name)
}

fn flaser(ranges: &[f64], pose: [f64; 3], t: f64) -> String {
    let r: Vec<String> = ranges.iter().map(|v| format!("{v}")).collect();
    format!(
        "FLASER {} {} {} {} {} {} {} {} {t} host {t}\n",
        ranges.len(),
        r.join(" "),
        pose[0],
        pose[1],
        pose[2],
        pose[0],
        pose[1],
        pose[2]
    )
}

#[test]
fn beams_offsets_and_time_are_read_as_carmen_writes_them() {
    let mut text = String::from("# a comment\nPARAM robot_frontlaser_offset 0.25 nohost 0\n");
    text += "ODOM 0 0 0 0 0 0 1.0 host 1.0\n";
    text += &flaser(&[1.0; 180], [1.0, 2.0, 0.5], 10.0);
    text += &flaser(&[2.0; 180], [1.5, 2.0, 0.5], 10.5);
    let log = parse_log("t.log", text.as_bytes()).unwrap();
    assert_eq!(log.scans.len(), 2);
    assert_eq!(log.scans[1].line, 5);
    assert_eq!(log.laser_forward_m, 0.25);
    assert!(!log.time_from_index);
    assert_eq!(log.scans[1].t_s, 0.5);
    let (a0, da) = log.scans[0].angles();
    assert_eq!(a0, -std::f64::consts::FRAC_PI_2);
    assert!((da - 1f64.to_radians()).abs() < 1e-12);
    let c = log.chassis_pose(&log.scans[0]);
    assert!((c.x_m - (1.0 - 0.25 * 0.5f64.cos())).abs() < 1e-12);
    // 361 beams over 180°, both ends; equal timestamps → time counts scans
    let mut text = flaser(&[1.0; 361], [0.0; 3], 1.13486e9);
    text += &flaser(&[1.0; 361], [0.1, 0.0, 0.0], 1.13486e9);
    let log = parse_log("u.log", text.as_bytes()).unwrap();
    let (a0, da) = log.scans[0].angles();
    assert!((a0 + 360.0 * da - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!(log.time_from_index);
    assert_eq!(log.scans[1].t_s, 1.0);
}

#[test]
fn gzip_and_plain_logs_read_alike() {
    let text = flaser(&[1.0; 180], [0.0; 3], 1.0) + &flaser(&[1.5; 180], [0.2, 0.0, 0.1], 2.0);
    let dir = std::env::temp_dir().join(format!("uvbot-logs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plain = dir.join("a.log");
    std::fs::write(&plain, &text).unwrap();
    let gz = dir.join("a.log.gz");
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(text.as_bytes()).unwrap();
    std::fs::write(&gz, e.finish().unwrap()).unwrap();
    let (a, b) = (read_log(&plain).unwrap(), read_log(&gz).unwrap());
    assert_eq!(a.scans, b.scans);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_malformed_line_is_named_with_what_was_expected() {
    let good = flaser(&[1.0; 180], [0.0; 3], 1.0);
    let cases: Vec<(String, &str)> = vec![
        ("FLASER x 1 2\n".into(), "beam count is `x`"),
        (
            "FLASER 1 1.0 0 0 0 0 0 0 1 h 1\n".into(),
            "beam count is `1`",
        ),
        ("FLASER 3 1.0 2.0\n".into(), "range of beam 3 of 3"),
        (
            "FLASER 3 1.0 nan 1.0 0 0 0 0 0 0 1 h 1\n".into(),
            "field 4 is `nan`",
        ),
        (
            "FLASER 3 1.0 -2 1.0 0 0 0 0 0 0 1 h 1\n".into(),
            "expected a range ≥ 0 m",
        ),
        ("FLASER 3 1.0 1.0 1.0 0 0\n".into(), "laser θ"),
        ("FLASER 3 1.0 1.0 1.0 0 0 0 0 0 0\n".into(), "ipc timestamp"),
        (
            "FLASER 3 1 1 1 1e9 0 0 0 0 0 1 h 1\n".into(),
            "more than 100 km",
        ),
        (
            "PARAM robot_frontlaser_offset abc h 0\n".into(),
            "robot_frontlaser_offset",
        ),
        // one range more than the count says: the pose would be read one
        // field off
        (
            "FLASER 2 1.0 1.0 1.0 0 0 0 0 0 0 1 h 1\n".into(),
            "holds 13 field(s) after FLASER; a beam count of 2 needs 12",
        ),
        // 180 ranges under a count of 2
        (
            format!(
                "FLASER 2 {} 0 0 0 0 0 0 1 h 1\n",
                vec!["1.0"; 180].join(" ")
            ),
            "a beam count of 2 needs 12",
        ),
        (
            "FLASER 3 1.0 1.0 1.0 0 0 0 0 0 0 1 h\n".into(),
            "logger timestamp",
        ),
    ];
    for (bad, want) in cases {
        let text = format!("# header\n{good}{bad}{good}");
        let e = parse_log("bad.log", text.as_bytes()).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, LogError::Line { line: 3, .. }),
            "{bad:?}: {msg}"
        );
        assert!(msg.starts_with("bad.log:3: "), "{msg}");
        assert!(msg.contains(want), "{bad:?}: {msg} lacks {want:?}");
    }
    let mut bytes = good.clone().into_bytes();
    bytes.extend_from_slice(b"FLASER \xff\n");
    let e = parse_log("bin.log", &bytes).unwrap_err().to_string();
    assert!(
        e.starts_with("bin.log:2: ") && e.contains("not UTF-8"),
        "{e}"
    );
    let e = parse_log("one.log", good.as_bytes())
        .unwrap_err()
        .to_string();
    assert!(e.contains("holds 1 FLASER line(s)"), "{e}");
}

/// Distance from a point to the room's cross-section, exactly.
fn distance_to(section: &Section, p: [f64; 2]) -> f64 {
    let seg = |a: [f64; 2], b: [f64; 2]| {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
    };
    let s = section.segments.iter().map(|s| seg(s[0], s[1]));
    let c = section
        .circles
        .iter()
        .map(|(c, r)| ((p[0] - c[0]).hypot(p[1] - c[1]) - r).abs());
    s.chain(c).fold(f64::INFINITY, f64::min)
}

#[test]
fn a_simulated_room_s_log_maps_onto_its_true_walls() {
    let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    // a 180° scanner at the chassis centre, noise as the UTM's
    let spec = LidarSpec {
        fov_rad: std::f64::consts::PI,
        step_rad: std::f64::consts::PI / 360.0,
        mount_forward_m: 0.0,
        ..LidarSpec::default()
    };
    let mut lidar = Lidar::new(&scene, spec, 9);
    let map0 =
        uvbot_map::GridMap::from_scene(&scene, &uvbot_map::RasterSettings::for_scene(&scene))
            .unwrap();
    let mut text = String::new();
    let mut t = 0.0;
    for j in 0..map0.height {
        for i in 0..map0.width {
            // free floor every ~0.5 m, eight headings
            if i % 20 != 10 || j % 20 != 10 || !map0.is_free(i, j) {
                continue;
            }
            let c = map0.center(i, j);
            for h in 0..8 {
                let pose = [c[0], c[1], h as f64 * std::f64::consts::FRAC_PI_4 - 3.0];
                let scan = lidar.scan(Pose2::from_array(pose));
                text += &flaser(&scan.ranges_m, pose, t);
                t += 0.025;
            }
        }
    }
    let log = parse_log("sim.log", text.as_bytes()).unwrap();
    assert!(log.scans.len() > 100, "{} scans", log.scans.len());
    let map = mapping::build_map(&log, &MappingSettings::default()).unwrap();
    let section = lidar.section.clone();
    // precision: occupied cells inside the room lie on the true walls
    // (within a cell's half diagonal and the noise); the scanner's spurious
    // readings inside are cleared by the rays through them (beyond the
    // walls, where no ray passes, they stay)
    let occupied: Vec<[f64; 2]> = (0..map.height)
        .flat_map(|j| (0..map.width).map(move |i| (i, j)))
        .filter(|&(i, j)| map.get(i, j) == Occupancy::Occupied)
        .map(|(i, j)| map.center(i, j))
        .filter(|p| uvbot_scene::point_in_polygon(&scene.floor_polygon_m, p[0], p[1]))
        .collect();
    assert!(occupied.len() > 200);
    let near = occupied
        .iter()
        .filter(|p| distance_to(&section, **p) < 0.05)
        .count();
    assert!(
        near as f64 >= 0.97 * occupied.len() as f64,
        "{near} of {} occupied cells on a wall",
        occupied.len()
    );
    // recall: the true end points of the beams land on occupied cells
    let field = DistanceField::to_occupied(&map);
    let (mut total, mut hit) = (0, 0);
    for s in log.scans.iter().step_by(7) {
        let truth = lidar.true_ranges(log.chassis_pose(s));
        let (a0, da) = s.angles();
        for (k, r) in truth.iter().enumerate().filter(|(_, r)| **r < 30.0) {
            let a = s.laser_pose.yaw_rad + a0 + k as f64 * da;
            let e = [
                s.laser_pose.x_m + r * a.cos(),
                s.laser_pose.y_m + r * a.sin(),
            ];
            let (i, j) = map.cell_of(e[0], e[1]).unwrap();
            total += 1;
            hit += usize::from(field.at(i, j) <= 0.05);
        }
    }
    assert!(
        hit as f64 >= 0.97 * total as f64,
        "{hit} of {total} true end points on an occupied cell"
    );
    // the log's own map agrees with it; free space where the robot stood
    let a = mapping::agreement(&log, &map, 30.0);
    assert!(a.explained > 0.95 && a.poses_on_free > 0.99, "{a:?}");
}

#[test]
fn amcl_tracks_both_real_logs_within_ten_centimetres() {
    for (name, bound) in [
        ("aces-corrected.log.gz", 0.07),
        ("csail-corrected.log.gz", 0.10),
    ] {
        let log = read_log(&shared(name)).unwrap();
        let map = mapping::build_map(&log, &MappingSettings::default()).unwrap();
        let s = ReplaySettings::default();
        let r = replay::replay(&log, &map, &s);
        let (rmse, max) = r.ate_m(0);
        assert!(rmse < bound, "{name}: ATE RMSE {rmse:.3} m");
        assert!(max < 0.35, "{name}: ATE max {max:.3} m");
        assert_eq!(r.converged_row, Some(0), "{name}");
        // the same seed, the same trajectory
        assert_eq!(replay::replay(&log, &map, &s).rows, r.rows);
    }
}

/// One parameter set (the replay's defaults) tracks every real log within
/// 10 cm RMSE, seeds 1 and 2: it was chosen on aces, csail and
/// freiburg-101; edmonton, fhw and orebro were held out (with the former
/// settings, tuned on aces and csail alone, fhw read 0.111 m and orebro
/// 0.338 m).
#[test]
fn one_parameter_set_tracks_all_six_real_logs_within_ten_centimetres() {
    for name in ["aces", "csail", "freiburg-101", "edmonton", "fhw", "orebro"] {
        let file = format!("{name}-corrected.log.gz");
        let log = read_log(&shared(&file)).unwrap();
        let map = mapping::build_map(&log, &MappingSettings::default()).unwrap();
        for seed in [1, 2] {
            let s = ReplaySettings {
                seed,
                ..ReplaySettings::default()
            };
            let (rmse, _) = replay::replay(&log, &map, &s).ate_m(0);
            assert!(rmse <= 0.10, "{name} seed {seed}: ATE RMSE {rmse:.3} m");
        }
    }
}

#[test]
fn amcl_localizes_both_real_logs_globally() {
    for name in ["aces-corrected.log.gz", "csail-corrected.log.gz"] {
        let log = read_log(&shared(name)).unwrap();
        let map = mapping::build_map(&log, &MappingSettings::default()).unwrap();
        let mut converged = 0;
        for seed in 1..=3 {
            let s = ReplaySettings {
                global: true,
                seed,
                ..ReplaySettings::default()
            };
            let r = replay::replay(&log, &map, &s);
            // the first scan cannot know where it is among 10⁵ free cells
            assert!(replay::Replay::error_m(&r.rows[0]) > 0.3, "{name}");
            if let Some(k) = r.converged_row {
                let (rmse, _) = r.ate_m(k);
                assert!(
                    rmse < 0.12,
                    "{name} seed {seed}: ATE after convergence {rmse:.3}"
                );
                assert!(
                    k < r.rows.len() / 2,
                    "{name} seed {seed}: converged at scan {k}"
                );
                converged += 1;
            }
        }
        assert!(converged >= 2, "{name}: {converged} of 3 seeds converged");
    }
}

#[test]
fn a_map_of_another_place_is_refused() {
    let aces = read_log(&shared("aces-corrected.log.gz")).unwrap();
    let csail = read_log(&shared("csail-corrected.log.gz")).unwrap();
    let map = mapping::build_map(&csail, &MappingSettings::default()).unwrap();
    let e = mapping::check_map(&aces, &map, "csail.yaml", 30.0)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("csail.yaml: does not match the log"), "{e}");
    let own = mapping::build_map(&aces, &MappingSettings::default()).unwrap();
    let a = mapping::check_map(&aces, &own, "aces.yaml", 30.0).unwrap();
    assert!(a.explained > 0.9 && a.poses_on_free > 0.99, "{a:?}");
}

#[test]
fn a_device_or_folder_given_as_a_log_is_refused_before_reading() {
    // /dev/zero would be read to the 2 GiB cap before it failed
    for p in ["/dev/zero", "/tmp"] {
        let path = std::path::Path::new(p);
        if !path.exists() {
            continue;
        }
        let e = read_log(path).unwrap_err().to_string();
        assert!(e.contains(p) && e.contains("not a regular file"), "{e}");
    }
}

#[test]
fn a_log_of_more_scans_than_the_cap_is_refused_at_the_first_one_over() {
    let line = "FLASER 2 1 1 0 0 0 0 0 0 1 h 1\n";
    let n = uvbot_localize::carmen::MAX_SCANS;
    let text = line.repeat(n + 1);
    let e = parse_log("many.log", text.as_bytes()).unwrap_err();
    assert!(
        matches!(e, LogError::Line { line, .. } if line == n + 1),
        "{e}"
    );
    assert!(e.to_string().contains("at most 200000"), "{e}");
    // the cap itself is accepted
    assert_eq!(
        parse_log("cap.log", line.repeat(n).as_bytes())
            .unwrap()
            .scans
            .len(),
        n
    );
}
