//! The `uvbot` binary as a user runs it: exit codes, errors before work,
//! and the exported LP re-solved from its file.
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn uvbot(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_uvbot"))
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("uvbot-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn bad_input_exits_1_before_any_work() {
    let dir = tempdir("bad");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let (code, _, err) = uvbot(&["plan", "clinic-room", "-o", file.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("is a file"), "{err}");
    let (code, _, err) = uvbot(&["plan", "clinc-room", "-o", dir.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("patient-ward, clinic-room"), "{err}");
    // a room with nothing to disinfect plans nothing: not a success
    let scene = dir.join("empty.toml");
    std::fs::write(
        &scene,
        "name = \"empty\"\n[room]\nfloor_polygon_m = [[0, 0], [4, 0], [4, 4], [0, 4]]\nheight_m = 2.5\n\n[[objects]]\nid = \"crate\"\nclass = \"box\"\ntarget = false\nposition_m = [3, 3, 0]\ngeometry = { type = \"box\", size_m = [0.5, 0.5, 0.5] }\n",
    )
    .unwrap();
    let (code, out, err) = uvbot(&["plan", scene.to_str().unwrap(), "-o", dir.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("nothing planned"), "{err}");
    let (code, _, _) = uvbot(&["plan"]);
    assert_eq!(code, 2, "a wrong command line");
    std::fs::remove_dir_all(&dir).ok();
}

/// `uvbot export-lp` writes the LP whose optimum it prints: read back and
/// solved by one plain clarabel solve (every row, no screening), the same
/// optimum. (On the patient ward that plain solve takes minutes in the
/// test profile; the ward's file was checked with HiGHS, see the README.)
#[test]
fn the_exported_lp_has_the_printed_optimum() {
    let dir = tempdir("lp");
    let scene = dir.join("office.toml");
    std::fs::write(
        &scene,
        "name = \"office\"\n[room]\nfloor_polygon_m = [[0, 0], [4, 0], [4, 3.5], [0, 3.5]]\nheight_m = 2.5\n\n\
         [[objects]]\nid = \"table\"\nclass = \"table\"\nposition_m = [2.6, 1.8, 0]\ngeometry = { type = \"box\", size_m = [1.0, 0.6, 0.72] }\n\n\
         [[objects]]\nid = \"cabinet\"\nclass = \"cabinet\"\nposition_m = [3.7, 3.2, 0]\ngeometry = { type = \"box\", size_m = [0.5, 0.5, 0.9] }\n\n\
         [sampling]\npoints_per_m2 = 200\n",
    )
    .unwrap();
    let mps = dir.join("office.mps");
    // hard targets, then soft ones (the file prices each shortfall)
    for prices in [
        &[][..],
        &["--hotspot-price", "60", "--other-price", "20"][..],
    ] {
        let mut args = vec![
            "export-lp",
            scene.to_str().unwrap(),
            "-o",
            mps.to_str().unwrap(),
        ];
        args.extend_from_slice(prices);
        let (code, out, err) = uvbot(&args);
        assert_eq!(code, 0, "{out}{err}");
        assert!(out.contains("status: Optimal"), "{out}");
        let printed: f64 = out
            .lines()
            .find_map(|l| l.strip_prefix("objective: "))
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        let text = std::fs::read_to_string(&mps).unwrap();
        assert!(
            text.starts_with("* uvbot dwell-time LP"),
            "the header says what was left out"
        );
        let shortfall_columns = text.lines().any(|l| {
            l.strip_prefix(" U")
                .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit()))
        });
        assert_eq!(shortfall_columns, !prices.is_empty());
        let lp = uvbot_optimize::read_mps(&text).unwrap();
        assert!(lp.rows.len() > 100, "{} rows", lp.rows.len());
        let (optimum, _) = uvbot_optimize::solve_program(&lp).unwrap();
        assert!(
            (optimum - printed).abs() <= 1e-6 * printed,
            "{prices:?}: file {optimum} vs printed {printed}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn localize(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_uvbot"))
        .arg("localize")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn figure(out: &str, key: &str) -> f64 {
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{key}: ")))
        .unwrap_or_else(|| panic!("no `{key}:` line in {out}"));
    line.trim().parse().unwrap()
}

#[test]
fn localize_prints_its_figures_and_writes_the_trajectory_and_map() {
    let dir = tempdir("localize");
    let log = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/lidar/aces-corrected.log.gz"
    );
    let (code, out, err) = localize(&[log, "--seed", "2", "-o", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(figure(&out, "ate_rmse_m") < 0.1, "{out}");
    assert!(figure(&out, "ate_max_m") >= figure(&out, "ate_rmse_m"));
    assert_eq!(figure(&out, "converged_after_s"), 0.0);
    assert!(figure(&out, "update_ms_median") > 0.0);
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t,x_ref,y_ref,theta_ref,x_est,y_est,theta_est")
    );
    assert_eq!(lines.count(), 440);
    assert!(dir.join("map.yaml").exists() && dir.join("map.pgm").exists());
    // the map written is read back and accepted for the same log
    let map = dir.join("map.yaml");
    let again = tempdir("localize-again");
    let (code, out2, err) = localize(&[
        log,
        "--seed",
        "2",
        "--map",
        map.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(figure(&out2, "ate_rmse_m"), figure(&out, "ate_rmse_m"));
    // a malformed line: its number, exit 1
    let bad = dir.join("bad.log");
    std::fs::write(
        &bad,
        "FLASER 2 1 1 0 0 0 0 0 0 1 h 1\nFLASER 2 1 zz 0 0 0 0 0 0 2 h 2\n",
    )
    .unwrap();
    let (code, _, err) = localize(&[bad.to_str().unwrap(), "-o", dir.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.log:2: field 4 is `zz`"), "{err}");
    // an output folder whose name is not UTF-8 (a Linux path may be any
    // bytes): written, no panic
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let odd = dir.join(std::ffi::OsStr::from_bytes(b"out-\xff"));
        let out = Command::new(env!("CARGO_BIN_EXE_uvbot"))
            .arg("localize")
            .arg(log)
            .arg("-o")
            .arg(&odd)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{err}");
        assert!(odd.join("trajectory.csv").exists());
    }
    // scans that see nothing beyond zero range map no free cell: global
    // localization has nowhere to put its particles, and says so
    let blind = dir.join("blind.log");
    std::fs::write(
        &blind,
        "FLASER 2 0 0 0 0 0 0 0 0 1 h 1\nFLASER 2 0 0 0 0 0 0 0 0 2 h 2\n",
    )
    .unwrap();
    let (code, _, err) = localize(&[
        blind.to_str().unwrap(),
        "--global",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("has no free cell"), "{err}");
    // the other log's map: refused
    let csail = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/lidar/csail-corrected.log.gz"
    );
    let (code, _, err) = localize(&[
        csail,
        "--map",
        map.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("does not match the log"), "{err}");
}

#[test]
fn a_room_given_as_one_scanned_mesh_plans_and_says_what_was_derived() {
    let dir = tempdir("room-mesh");
    let source = uvbot_scene::builtin_source("clinic-room").unwrap();
    let file: uvbot_scene::format::SceneFile = toml::from_str(source).unwrap();
    // as scanned: noise, internal layers in the large boxes, 5 % of the
    // faces wound inward
    let settings = uvbot_scene::synth::MeshedSettings {
        edge_m: 0.1,
        noise_m: 0.003,
        seed: 4,
        internal_layers: true,
        turned_share: 0.05,
    };
    let (obj, scene) = uvbot_scene::synth::room_mesh(&file, &settings).unwrap();
    std::fs::write(dir.join("room.obj"), obj).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, toml::to_string(&scene).unwrap()).unwrap();
    let out = dir.join("out");
    let (code, stdout, err) = uvbot(&[
        "plan",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--points-per-m2",
        "100",
    ]);
    assert_eq!(code, 0, "{err}");
    let line = stdout.lines().find(|l| l.starts_with("room mesh")).unwrap();
    for words in [
        "21 parts (split by OBJ objects and groups)",
        "shell floor, ceiling, wall-1, wall-2, wall-3, wall-4",
        "floor polygon derived (4 corners, 12.0 m²), height 2.70 m",
    ] {
        assert!(line.contains(words), "{line}");
    }
    // the internal layers are not targets, the inward faces are repaired
    let exposed = stdout.lines().find(|l| l.starts_with("exposed")).unwrap();
    assert!(
        exposed.contains("enclosed points dropped (exam-table"),
        "{exposed}"
    );
    assert!(
        exposed.contains("mesh faces' winding repaired"),
        "{exposed}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let table = summary["summary"]["objects"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "exam-table-base")
        .unwrap();
    assert!(
        table["enclosed_points_dropped"].as_u64().unwrap() > 0,
        "{table}"
    );
    assert!(table["faces_turned"].as_u64().unwrap() > 0, "{table}");
    // the cards on the noisy surfaces read the dose planned there: every
    // one its target (a hotspot card the LP's 22 mJ/cm², which the paper's
    // HCR scores at 25: a card can pass the plan and not the score)
    let cards = stdout.lines().find(|l| l.starts_with("cards")).unwrap();
    assert!(cards.contains("OCR 14/14"), "{cards}");
    let csv = std::fs::read_to_string(out.join("cards.csv")).unwrap();
    let mut hot = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let dose: f64 = f[3].parse().unwrap();
        let target = if f[2] == "true" { 22.0 } else { 5.0 };
        hot += usize::from(f[2] == "true");
        assert!(dose >= target, "{line}");
    }
    assert_eq!(hot, 8, "{csv}");
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(
        plan["summary"]["room_mesh"]["floor_corners"], 4,
        "{}",
        plan["summary"]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_with_perceive_surveys_reconstructs_plans_and_scores_on_the_truth() {
    // the simulated loop end to end, as a user runs it (issue 13, item 6)
    let dir = tempdir("perceive");
    let (code, out, err) = uvbot(&[
        "compare",
        "clinic-room",
        "--perceive",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("perception (simulated survey"), "{out}");
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("perception.json")).unwrap()).unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    // the survey is the robot's tour: every place reached, a frame at each
    // heading, perceived at the estimate
    let driven = &j["survey"]["driven"];
    assert!(driven["places"].as_u64().unwrap() >= 3, "{driven}");
    assert_eq!(driven["places_reached"], driven["places"], "{driven}");
    assert_eq!(
        driven["frames"].as_u64().unwrap(),
        8 * driven["places"].as_u64().unwrap()
    );
    assert!(f(&driven["total_s"]) > f(&driven["driving_s"]), "{driven}");
    assert!(f(&driven["arrival_error_m"][0]) > 0.0, "{driven}");
    // localization's error reaches the clouds: 3.8 mm median and 18.6 mm
    // p95 with localization off, 11.2 and 42.8 mm with it (seed 1)
    let check = &j["check"];
    assert!(f(&check["cloud_error_median_m"]) < 0.02, "{check}");
    assert!(f(&check["cloud_error_p95_m"]) < 0.06, "{check}");
    assert!(f(&check["hotspot_area_reconstructed"]) > 0.6, "{check}");
    assert_eq!(check["missed"].as_array().unwrap().len(), 0, "{check}");
    let pl = &j["placement"];
    assert_eq!(pl["by_depth"], pl["detections"], "{pl}");
    // planned on what was perceived, scored on the truth: every hotspot card
    let rows = j["on_truth"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["planned_on"], "perception");
    let hcr = rows[1]["hcr"].as_array().unwrap();
    assert_eq!(hcr[0], hcr[1], "{}", rows[1]);
    assert!(f(&rows[1]["uv_time_s"]) > 0.0);
    // both tours driven in the true room: every leg reached here, and ET is
    // the UV time, the driving and the arm's transit
    for r in rows {
        let legs = r["legs"].as_array().unwrap();
        assert!(legs[1].as_u64().unwrap() > 2, "{r}");
        assert_eq!(legs[0], legs[1], "{r}");
        let (uv, drive, et) = (
            f(&r["uv_time_s"]),
            f(&r["drive_time_s"]),
            f(&r["execution_time_s"]),
        );
        assert!(drive > 0.0 && et > uv + drive, "{r}");
        assert!(et < 1.2 * (uv + drive), "{r}");
        assert!(r["hcr_true_pose"].is_array(), "{r}");
    }
    assert!(!j.to_string().contains("seconds"), "a wall time in a file");
    // what was perceived is a scene that loads, of cloud objects, and an
    // octree in OctoMap's format
    let perceived = dir.join("perceived");
    let scene = uvbot_scene::load_scene(&perceived.join("scene.toml")).unwrap();
    assert!(!scene.objects.is_empty());
    assert!(scene
        .objects
        .iter()
        .filter(|o| o.hotspot)
        .all(|o| matches!(o.shape, uvbot_scene::Shape::Cloud { .. })));
    let bt = std::fs::read(perceived.join("octree.bt")).unwrap();
    assert!(bt.starts_with(b"# Octomap OcTree binary file"));
    let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(report.contains("id=\"perception\""));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each line of a CSV file.
fn csv_lines(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn a_suite_split_in_shards_gathers_into_one_table() {
    let dir = tempdir("suite");
    let d = dir.to_str().unwrap();
    let common = [
        "suite",
        "--rooms",
        "3",
        "--seed",
        "4",
        "--kinds",
        "exam-room,isolation-room",
    ];
    let args = |shard: &'static str| {
        let mut a = common.to_vec();
        a.extend([
            "--points-per-m2",
            "10",
            "--no-localization",
            "--shard",
            shard,
            "-o",
            d,
        ]);
        a
    };
    let (code, out, err) = uvbot(&args("2/2"));
    assert_eq!(code, 0, "{err}");
    // shard 2 of 2 is room 1 alone, an isolation room (kinds in turn)
    assert!(out.contains("room-001-isolation-room"), "{out}");
    assert!(!out.contains("room-000"), "{out}");
    let (code, out, err) = uvbot(&args("1/2"));
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("room-000-exam-room") && out.contains("room-002-exam-room"),
        "{out}"
    );
    let table = csv_lines(&dir.join("suite.csv"));
    assert_eq!(
        table[0],
        "room,kind,robot,hcr,ocr,hot_area,all_area,et_s,contacts,legs_reached,legs,unreachable_hot_area_m2"
    );
    // three rooms × three robots, in room order, whichever shard ran last
    assert_eq!(table.len(), 1 + 9, "{table:?}");
    let rooms: Vec<&str> = table[1..]
        .iter()
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(rooms[0], "room-000-exam-room");
    assert_eq!(rooms[8], "room-002-exam-room");
    for line in &table[1..] {
        let f: Vec<&str> = line.split(',').collect();
        let pct: f64 = f[3].parse().unwrap();
        assert!((0.0..=100.0).contains(&pct), "{line}");
        let (reached, legs): (usize, usize) = (f[9].parse().unwrap(), f[10].parse().unwrap());
        assert!(reached <= legs && legs > 0, "{line}");
    }
    // the room's scene was written and is a scene compare takes as it is
    assert!(dir.join("rooms/room-001-isolation-room.toml").is_file());
    assert!(dir.join("room-001-isolation-room/report.html").is_file());
    assert!(std::fs::read_to_string(dir.join("summary.html"))
        .unwrap()
        .contains("isolation-room"));
    // the head-pose oracle's figures beside each room's rows, and
    // compare.json carrying the room-preparation list
    let access = csv_lines(&dir.join("room-001-isolation-room/access.csv"));
    assert_eq!(
        access[0],
        "room,kind,hot_surface_m2,short_cards,explained_cards,hot_area_seen,hot_area_short_seen"
    );
    let f: Vec<&str> = access[1].split(',').collect();
    assert_eq!(f[..2], ["room-001-isolation-room", "isolation-room"]);
    let (short, explained): (usize, usize) = (f[3].parse().unwrap(), f[4].parse().unwrap());
    assert!(explained <= short, "{access:?}");
    let (seen, short_seen): (f64, f64) = (f[5].parse().unwrap(), f[6].parse().unwrap());
    assert!(f[2].parse::<f64>().unwrap() > 0.5 && (0.0..=100.0).contains(&seen));
    assert!((0.0..=seen).contains(&short_seen), "{access:?}");
    let json = std::fs::read_to_string(dir.join("room-001-isolation-room/compare.json")).unwrap();
    assert_eq!(json.matches("\"room_preparation\"").count(), 3);
    // gathering again gives the same table
    let (code, _, err) = uvbot(&["suite", "--gather", "-o", d]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(csv_lines(&dir.join("suite.csv")), table);
    for bad in ["0/2", "3/2", "2", "a/b"] {
        let (code, _, err) = uvbot(&["suite", "--shard", bad, "-o", d]);
        assert_eq!(code, 1, "{bad}: {err}");
        assert!(err.contains("K/N"), "{err}");
    }
    let (code, _, err) = uvbot(&["suite", "--kinds", "ward", "-o", d]);
    assert_eq!(code, 1);
    assert!(err.contains("single-ward, two-bed-ward"), "{err}");
}

/// A visitor seated behind the bed from before the round, in the slot
/// between the bed and the wall that the wardrobe closes at the foot: the
/// bed hides her legs from both scanners (0.2 m up), the door never trips,
/// and the lamps burn in her view over the bed. The interlock cannot stop
/// that (the round's own check of the room is the operator's); `compare`
/// must then fail, not exit 0, with every file still written.
const HIDDEN_VISITOR: &str = r#"name = "hidden-visitor"
[room]
floor_polygon_m = [[0, 0], [4, 0], [4, 4], [0, 4]]
height_m = 2.6
[sampling]
points_per_m2 = 40
[[objects]]
id = "door"
class = "door"
position_m = [1.0, 0.02, 0]
geometry = { type = "box", size_m = [0.9, 0.04, 2.0] }
[[objects]]
id = "bed"
class = "bed"
position_m = [3.0, 2.95, 0]
geometry = { type = "box", size_m = [1.0, 2.1, 0.6] }
[[objects]]
id = "bed.rail-left"
class = "bed_rail"
position_m = [2.52, 3.2, 0.6]
geometry = { type = "box", size_m = [0.04, 0.9, 0.35] }
[[objects]]
id = "wardrobe"
class = "storage_cabinet"
position_m = [3.75, 1.65, 0]
geometry = { type = "box", size_m = [0.48, 0.5, 1.9] }
[[cards]]
id = "1"
object = "bed.rail-left"
position_m = [2.52, 3.2, 0.95]
normal = [0, 0, 1]
[[cards]]
id = "2"
object = "bed.rail-left"
position_m = [2.5, 3.2, 0.78]
normal = [-1, 0, 0]

# a visitor seated behind the bed from before the round, in the slot
# between the bed and the wall (closed at the foot by the wardrobe): the
# bed hides her legs from both scanners at 0.2 m, the door never trips
[[people]]
id = "visitor"
eye_height_m = 1.2
path = [
  { t_s = 0, position_m = [3.75, 3.0] },
  { t_s = 100000, position_m = [3.75, 3.0] },
]
"#;

#[test]
fn an_exposure_over_the_limit_fails_compare_after_its_files_are_written() {
    let dir = tempdir("hidden");
    let scene = dir.join("hidden.toml");
    std::fs::write(&scene, HIDDEN_VISITOR).unwrap();
    let out = dir.join("out");
    let (code, _, err) = uvbot(&[
        "compare",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("the UV exposure limit was exceeded"), "{err}");
    for robot in ["Towerbot", "Armbot-F", "Armbot-H"] {
        assert!(
            err.contains(&format!("{robot} exposed visitor to")),
            "{err}"
        );
    }
    assert!(out.join("report.html").is_file());
    // the figures in compare.json say the same: never detected, over 6
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let missions = json.as_array().unwrap();
    assert_eq!(missions.len(), 3);
    for m in missions {
        let p = &m["safety"]["people"][0];
        assert_eq!(p["person"], "visitor", "{p}");
        assert!(p["detected_s"].is_null(), "{p}");
        let (dose, limit) = (
            p["exposure_mj_per_cm2"].as_f64().unwrap(),
            p["limit_mj_per_cm2"].as_f64().unwrap(),
        );
        assert!(limit == 6.0 && dose > limit, "{p}");
    }
}
