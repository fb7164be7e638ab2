//! `uvbot bench --only perception`: the detectors' time per frame and the octree's insertion
//! speed, on the shared real frames (`$UVBOT_DATA`, else `../shared/data`; models from
//! `$UVBOT_MODELS`, else `../shared/models`). Without them it says where it looked.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use uvbot_perception::{read_rgb, DetectSettings, Detector, RiskTable};

fn folder(var: &str, default: &str) -> PathBuf {
    std::env::var_os(var)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(default))
}

/// Runs the section.
pub fn run(quick: bool) -> Result<()> {
    let (models, data) = (
        folder("UVBOT_MODELS", "../shared/models"),
        folder("UVBOT_DATA", "../shared/data"),
    );
    let frame = data.join("rgbd/tum_office_color.png");
    if !frame.is_file() {
        println!(
            "perception: no frames at {} (set UVBOT_DATA)",
            data.display()
        );
        return Ok(());
    }
    let img = read_rgb(&frame)?;
    for (file, runs) in [("yolox_nano.onnx", 20), ("yolov8n_int8.onnx", 4)] {
        let path = models.join(file);
        if !path.is_file() {
            println!(
                "detector {file}: not at {} (set UVBOT_MODELS)",
                models.display()
            );
            continue;
        }
        let det = Detector::load(&path, None)?;
        let runs = if quick { 2 } else { runs };
        let (mut pre, mut infer, mut post) = (0.0, 0.0, 0.0);
        let mut found = 0;
        for _ in 0..runs {
            let t = Instant::now();
            let (input, placement) = det.preprocess(&img);
            pre += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let raw = det.infer(input)?;
            infer += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let c = uvbot_perception::decode::nms(
                det.decode(&raw, 0.25),
                det.family.default_iou(),
                300,
            );
            found = c.len();
            std::hint::black_box((c, placement));
            post += t.elapsed().as_secs_f64();
        }
        let ms = |s: f64| 1e3 * s / runs as f64;
        println!(
            "detector {file} ({:?}, {}² input) on a 640×480 frame: {:.1} ms per frame (preprocess {:.1}, network {:.1}, decode + NMS {:.2}), {found} boxes",
            det.family,
            det.input_size,
            ms(pre + infer + post),
            ms(pre),
            ms(infer),
            ms(post)
        );
        let _ = det.detect(&img, &DetectSettings::default(), &RiskTable::default())?;
    }
    octree(&data.join("rgbd-seq"), quick)
}

/// Insertion of the TUM slice's depth frames into a 2-cm octree, per point and discretized.
fn octree(dir: &std::path::Path, quick: bool) -> Result<()> {
    use uvbot_perception::{cloud, tum};
    if !dir.join("camera.yaml").is_file() {
        println!("octree: no sequence at {}", dir.display());
        return Ok(());
    }
    let seq = tum::read_sequence(dir)?;
    let frames = if quick { 3 } else { 15 };
    let scans: Vec<_> = seq
        .frames
        .iter()
        .step_by(seq.frames.len() / frames)
        .take(frames)
        .map(|f| {
            let d = tum::read_depth(&f.depth, &seq.camera)?;
            Ok(cloud::backproject(
                &d,
                &seq.camera,
                &f.world_from_camera,
                1,
                f64::INFINITY,
            ))
        })
        .collect::<Result<_, uvbot_perception::PerceptionError>>()?;
    let points: usize = scans.iter().map(|s| s.0.len()).sum();
    for (label, discrete) in [("per point", false), ("discretized", true)] {
        for max_range in [4.0] {
            let mut tree = uvbot_map::Octree::new(0.02);
            let t = Instant::now();
            let mut updates = 0;
            for (pts, origin) in &scans {
                let u = if discrete {
                    tree.insert_scan_discrete(pts, *origin, Some(max_range))
                } else {
                    tree.insert_scan(pts, *origin, Some(max_range))
                };
                updates += u.free + u.occupied;
            }
            let secs = t.elapsed().as_secs_f64();
            let bt = Instant::now();
            let bytes = uvbot_map::bt::to_bytes(&tree);
            let bt_s = bt.elapsed().as_secs_f64();
            println!(
                "octree 2 cm, {frames} TUM frames ({points} points, full 640×480, range {max_range} m), {label}: {:.2} M points/s, {:.1} M voxel updates/s, {} nodes; .bt {} kB in {:.0} ms",
                points as f64 / secs / 1e6,
                updates as f64 / secs / 1e6,
                tree.size(),
                bytes.len() / 1000,
                1e3 * bt_s
            );
        }
    }
    Ok(())
}
