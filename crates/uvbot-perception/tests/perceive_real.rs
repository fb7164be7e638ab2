//! `perceive` on the real TUM fr1/rpy slice (every third frame): what it finds, the floor and
//! desk heights against the dataset's own geometry, the clouds' invariants, the `.bt` it writes;
//! and the sequence reader's errors on broken folders.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use uvbot_perception::perceive::{perceive, PerceiveSettings};
use uvbot_perception::tum::read_sequence;
use uvbot_perception::{Detector, RiskTable};

mod common;

/// The models' folder, checked to have the TUM slice beside it.
fn shared() -> PathBuf {
    common::shared_data("rgbd-seq/camera.yaml");
    common::models()
}

#[test]
fn the_office_s_chairs_desk_and_floor_are_found_where_they_are() {
    let models = shared();
    let seq = read_sequence(&models.join("../data/rgbd-seq")).unwrap();
    assert_eq!(seq.frames.len(), 90);
    let det = Detector::load(&models.join("yolox_nano.onnx"), None).unwrap();
    let s = PerceiveSettings {
        every_nth_frame: 3,
        ..PerceiveSettings::default()
    };
    let p = perceive(&seq, &det, &RiskTable::default(), &s, &|_, _| {}).unwrap();
    assert_eq!(p.frames.len(), 30);
    let classes: Vec<&str> = p.instances.iter().map(|i| i.class.as_str()).collect();
    for want in ["chair", "keyboard", "tv", "person"] {
        assert!(classes.contains(&want), "no {want} among {classes:?}");
    }
    assert!(
        p.instances
            .iter()
            .all(|i| i.frames_seen >= 3 && i.spread_m < 0.5),
        "{:#?}",
        p.instances
    );
    let floor = p.floor_z_m.unwrap();
    assert!(
        (-0.03..=0.05).contains(&floor),
        "floor at {floor} m; the dataset's is ≈ 0"
    );
    // Desk-level things (keyboard, laptops on the desk): their tops near the desk's 0.73 m.
    let keyboard = p.instances.iter().find(|i| i.class == "keyboard").unwrap();
    let cloud = p.clouds.iter().find(|c| c.instance == keyboard.id).unwrap();
    let top = cloud.top.unwrap().z_m;
    assert!(
        (0.70..=0.85).contains(&top),
        "the keyboard's top at {top} m"
    );
    for c in &p.clouds {
        let inst = &p.instances[c.instance - 1];
        let [lo, hi] = inst.box_m;
        let mean_view =
            inst.viewpoints.iter().sum::<nalgebra::Vector3<f64>>() / inst.viewpoints.len() as f64;
        let mut facing = 0;
        for q in &c.points {
            assert!((q.normal.norm() - 1.0).abs() < 1e-9 && q.area_m2 > 0.0);
            assert!((0..3)
                .all(|a| q.position_m[a] >= lo[a] - 0.051 && q.position_m[a] <= hi[a] + 0.051));
            facing += usize::from(q.normal.dot(&(mean_view - q.position_m)) > 0.0);
        }
        assert!(
            facing * 10 >= c.points.len() * 9,
            "{}: {facing} of {} face the cameras",
            inst.class,
            c.points.len()
        );
    }
    // what is written is read back as written
    let bytes = uvbot_map::bt::to_bytes(&p.octree);
    let back = uvbot_map::bt::from_bytes(&bytes).unwrap();
    assert_eq!(uvbot_map::bt::to_bytes(&back), bytes);
}

fn copy_slice(dir: &Path, frames: usize) -> Vec<String> {
    let src = shared().join("../data/rgbd-seq");
    std::fs::create_dir_all(dir.join("rgb")).unwrap();
    std::fs::create_dir_all(dir.join("depth")).unwrap();
    std::fs::copy(src.join("camera.yaml"), dir.join("camera.yaml")).unwrap();
    let assoc = std::fs::read_to_string(src.join("associations.txt")).unwrap();
    let lines: Vec<String> = assoc
        .lines()
        .filter(|l| !l.starts_with('#'))
        .take(frames)
        .map(str::to_string)
        .collect();
    for l in &lines {
        let w: Vec<&str> = l.split_whitespace().collect();
        std::fs::copy(src.join(w[1]), dir.join(w[1])).unwrap();
        std::fs::copy(src.join(w[3]), dir.join(w[3])).unwrap();
    }
    std::fs::write(dir.join("associations.txt"), lines.join("\n") + "\n").unwrap();
    std::fs::copy(src.join("groundtruth.txt"), dir.join("groundtruth.txt")).unwrap();
    lines
}

#[test]
fn broken_folders_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("uvbot-tum-{}", std::process::id()));
    let lines = copy_slice(&dir, 3);
    let seq = read_sequence(&dir).unwrap();
    assert_eq!(
        seq.frames.len(),
        3,
        "poses interpolated from groundtruth.txt"
    );
    // a missing frame
    let depth1 = lines[1].split_whitespace().nth(3).unwrap().to_string();
    std::fs::rename(dir.join(&depth1), dir.join("moved.png")).unwrap();
    let e = read_sequence(&dir).unwrap_err().to_string();
    assert!(e.contains(&depth1) && e.contains("missing"), "{e}");
    // a depth image of the wrong size
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(320, 240)
        .save(dir.join(&depth1))
        .unwrap();
    let seq = read_sequence(&dir).unwrap();
    let e = uvbot_perception::tum::read_depth(&seq.frames[1].depth, &seq.camera)
        .unwrap_err()
        .to_string();
    assert!(e.contains("is 320×240 px; camera.yaml says 640×480"), "{e}");
    // a colour image where depth should be
    std::fs::copy(
        dir.join(lines[0].split_whitespace().nth(1).unwrap()),
        dir.join(&depth1),
    )
    .unwrap();
    let e = uvbot_perception::tum::read_depth(&seq.frames[1].depth, &seq.camera)
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be 16-bit grey"), "{e}");
    // a pose file with a gap over the second frame
    let t1: f64 = lines[1].split_whitespace().next().unwrap().parse().unwrap();
    let gt = std::fs::read_to_string(dir.join("groundtruth.txt")).unwrap();
    let kept: Vec<&str> = gt
        .lines()
        .filter(|l| {
            l.starts_with('#')
                || (l.split_whitespace().next().unwrap().parse::<f64>().unwrap() - t1).abs() > 0.2
        })
        .collect();
    std::fs::write(dir.join("groundtruth.txt"), kept.join("\n")).unwrap();
    let e = read_sequence(&dir).unwrap_err().to_string();
    assert!(e.contains("groundtruth.txt") && e.contains("gap"), "{e}");
    // a bad line in the pose file
    std::fs::write(dir.join("groundtruth.txt"), "1305031235.0 1 2 3 0 0 0\n").unwrap();
    let e = read_sequence(&dir).unwrap_err().to_string();
    assert!(e.contains("groundtruth.txt:1:"), "{e}");
    // camera.yaml without fy
    std::fs::write(
        dir.join("camera.yaml"),
        "width: 640\nheight: 480\nfx: 525\ncx: 319.5\ncy: 239.5\ndepth_scale: 5000\n",
    )
    .unwrap();
    let e = read_sequence(&dir).unwrap_err().to_string();
    assert!(e.contains("camera.yaml") && e.contains("fy"), "{e}");
    // a principal point that is no number, or off the image: its line named
    for (cx, cy, want) in [
        (".nan", "239.5", "camera.yaml:4: cx is NaN"),
        ("319.5", ".inf", "camera.yaml:5: cy is inf"),
        ("-3", "239.5", "camera.yaml:4: cx is -3"),
        ("319.5", "481", "camera.yaml:5: cy is 481"),
    ] {
        std::fs::write(
            dir.join("camera.yaml"),
            format!("width: 640\nheight: 480\nfx: 525\ncx: {cx}\ncy: {cy}\nfy: 525\ndepth_scale: 5000\n"),
        )
        .unwrap();
        let e = read_sequence(&dir).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("principal point"), "{e}");
    }
    // a FIFO as camera.yaml: refused at once, not read (with no writer it
    // would block for ever)
    std::fs::remove_file(dir.join("camera.yaml")).unwrap();
    let made = std::process::Command::new("mkfifo")
        .arg(dir.join("camera.yaml"))
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let e = read_sequence(&dir).unwrap_err().to_string();
        assert!(
            e.contains("camera.yaml") && e.contains("not a regular file"),
            "{e}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_camera_outside_the_octree_is_an_error_not_an_empty_tree() {
    use uvbot_perception::perceive::{perceive_frames, FrameInput, PerceiveSettings};
    let camera = uvbot_perception::tum::Camera {
        width: 8,
        height: 6,
        fx: 5.0,
        fy: 5.0,
        cx: 4.0,
        cy: 3.0,
        depth_scale: 5000.0,
    };
    let frame = |x: f64| {
        Ok(FrameInput {
            t: 1.5,
            image: "rgb/far.png".into(),
            depth: uvbot_perception::tum::DepthImage {
                width: 8,
                height: 6,
                m: vec![1.0; 48],
            },
            world_from_camera: nalgebra::Isometry3::translation(x, 0.0, 1.0),
            detections: Vec::new(),
        })
    };
    let s = PerceiveSettings::default();
    let risk = RiskTable::default();
    // in the room: a tree with what the depth saw
    let near = perceive_frames([frame(2.0)].into_iter(), 1, &camera, &risk, &s, &|_, _| {});
    let Ok(near) = near else {
        panic!("a camera in the room failed");
    };
    assert!(!near.octree.occupied_leaves().is_empty());
    // a million metres off (a pose in millimetres, say)
    let Err(e) = perceive_frames([frame(1e6)].into_iter(), 1, &camera, &risk, &s, &|_, _| {})
    else {
        panic!("a camera 10⁶ m away perceived");
    };
    let e = e.to_string();
    assert!(
        e.contains("rgb/far.png") && e.contains("outside the octree") && e.contains("frame 1"),
        "{e}"
    );
}
