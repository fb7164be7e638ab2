//! Both shipped detectors against onnxruntime, the models' reference runtime, on shared real
//! frames: YOLOX-nano on six (the TUM office, the chair, frames 1, 30, 60 and 90 of the RGB-D
//! sequence), the int8 YOLOv8n on three (the office, frames 1 and 90: tract runs it in ~9 s a
//! frame on this machine, against 1 s for YOLOX). The fixtures in
//! `data/onnxruntime/` are the output of `tools/peers/detect_onnxruntime.py --anchors` (onnxruntime
//! 1.32.0, OpenCV 5.1, numpy 2.4; its pre- and post-processing written independently of ours), run
//! from `../shared/data` as its `README` says. Two levels are checked:
//!
//! - **the runtime**: every anchor either runtime scores ≥ 0.5, before suppression, has the same
//!   class in both, |Δscore| ≤ 0.05 and box IoU ≥ 0.85 (for the int8 model, see its test);
//! - **the whole pipeline** (our decoding and suppression too): every detection scoring ≥ 0.5 in
//!   one has a detection of the same class in the other with |Δscore| ≤ 0.05 and IoU ≥ 0.85.
//!   For the int8 YOLOv8n the IoU bound is 0.7, its own suppression threshold: its dynamic
//!   quantization makes per-anchor scores differ between the runtimes (median 0.006), so where
//!   two anchors of one object are that close the runtimes keep different ones (a bottle of the
//!   TUM office: 0.558 at anchor 1304 for onnxruntime, 0.603 at anchor 1303 here, IoU 0.74
//!   between their boxes). The float YOLOX-nano is held to 0.85 and at every anchor.
#![allow(clippy::unwrap_used)]

use serde::Deserialize;
use uvbot_perception::decode::iou;
use uvbot_perception::{read_rgb, DetectSettings, Detection, Detector, RiskTable};

mod common;
use common::{models, shared_data};

#[derive(Deserialize)]
struct PeerDetection {
    class: String,
    score: f64,
    box_xyxy_px: [f64; 4],
}

/// One line of a fixture: an image (relative to the shared data), its detections, and its
/// anchors above 0.25 as `[index, class, score, x0, y0, x1, y1]` in input pixels.
#[derive(Deserialize)]
struct PeerImage {
    image: String,
    detections: Vec<PeerDetection>,
    anchors: Vec<[f64; 7]>,
}

fn fixture(model: &str) -> Vec<PeerImage> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/onnxruntime")
        .join(format!("{model}.jsonl"));
    let text = std::fs::read_to_string(&path).unwrap();
    let images: Vec<PeerImage> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(images.len() >= 3, "{}", path.display());
    images
}

const SCORE: f64 = 0.5;
const MAX_DSCORE: f64 = 0.05;

/// |Δscore| and box IoU at each anchor either runtime scores ≥ 0.5; panics on a class that
/// differs or an anchor onnxruntime does not list (it lists all above 0.25).
fn compare_anchors(
    det: &Detector,
    raw: &[f32],
    peer: &PeerImage,
    anchors: usize,
) -> Vec<(f64, f64)> {
    let ours = det.decode(raw, f64::NEG_INFINITY);
    assert_eq!(ours.len(), anchors, "every anchor decoded, in order");
    let listed: std::collections::HashMap<usize, &[f64; 7]> =
        peer.anchors.iter().map(|a| (a[0] as usize, a)).collect();
    let strong: std::collections::BTreeSet<usize> = ours
        .iter()
        .enumerate()
        .filter(|(_, c)| c.score >= SCORE)
        .map(|(i, _)| i)
        .chain(
            listed
                .iter()
                .filter(|(_, a)| a[2] >= SCORE)
                .map(|(i, _)| *i),
        )
        .collect();
    strong
        .iter()
        .map(|&a| {
            let p = listed.get(&a).unwrap_or_else(|| {
                panic!(
                    "{}: anchor {a} scores {} here, under 0.25 in onnxruntime",
                    peer.image, ours[a].score
                )
            });
            let c = &ours[a];
            assert_eq!(c.class, p[1] as usize, "{}: anchor {a}'s class", peer.image);
            (
                (c.score - p[2]).abs(),
                iou(c.box_xyxy, [p[3], p[4], p[5], p[6]]),
            )
        })
        .collect()
}

/// The `q`-quantile of `v` (sorted in place).
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The worst IoU of the matches, both ways, of the detections scoring ≥ 0.5; panics on one
/// matched under `min_iou`.
fn compare_detections(
    model: &str,
    ours: &[Detection],
    peer: &PeerImage,
    min_iou: f64,
) -> (f64, usize) {
    let theirs = || {
        peer.detections
            .iter()
            .map(|d| (d.class.as_str(), d.score, d.box_xyxy_px))
    };
    let mine = || {
        ours.iter()
            .map(|d| (d.class.as_str(), d.score, d.box_xyxy_px))
    };
    let (mut worst, mut n) = (1.0f64, 0);
    for (from, to, who) in [(0, 1, "onnxruntime's"), (1, 0, "our")] {
        let side = |k: usize| -> Vec<(&str, f64, [f64; 4])> {
            if k == 0 {
                theirs().collect()
            } else {
                mine().collect()
            }
        };
        for (class, score, b) in side(from).into_iter().filter(|d| d.1 >= SCORE) {
            let m = best_match(class, score, b, side(to).into_iter());
            assert!(
                m >= min_iou,
                "{model} {}: {who} {class} {score:.3} {b:?}: best IoU {m:.3}",
                peer.image
            );
            (worst, n) = (worst.min(m), n + 1);
        }
    }
    (worst, n)
}

/// The best match of a box among `others` of its class scoring within 0.05: its IoU.
fn best_match<'a>(
    class: &str,
    score: f64,
    b: [f64; 4],
    others: impl Iterator<Item = (&'a str, f64, [f64; 4])>,
) -> f64 {
    others
        .filter(|(c, s, _)| *c == class && (s - score).abs() <= MAX_DSCORE)
        .map(|(_, _, o)| iou(o, b))
        .fold(0.0, f64::max)
}

/// Both levels for one model, one inference per frame.
fn check(model: &str, anchors: usize, worst_dscore: f64, min_iou: f64) {
    let det = Detector::load(&models().join(model).with_extension("onnx"), None).unwrap();
    let (mut pairs, mut worst_match, mut matched) = (Vec::new(), 1.0f64, 0);
    for peer in fixture(model) {
        let img = read_rgb(&shared_data(&peer.image)).unwrap();
        let (input, placement) = det.preprocess(&img);
        let raw = det.infer(input).unwrap();
        pairs.extend(compare_anchors(&det, &raw, &peer, anchors));
        let ours = det
            .detections(
                &raw,
                &placement,
                &DetectSettings::default(),
                &RiskTable::default(),
            )
            .unwrap();
        let (w, n) = compare_detections(model, &ours, &peer, min_iou);
        (worst_match, matched) = (worst_match.min(w), matched + n);
    }
    let (mut dscore, mut ious): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let (median, worst) = (quantile(&mut dscore, 0.5), quantile(&mut dscore, 1.0));
    let worst_iou = quantile(&mut ious, 0.0);
    println!(
        "{model}: {} anchors ≥ {SCORE}: |Δscore| median {median:.4}, worst {worst:.4}; worst IoU {worst_iou:.4}; \
         {matched} detections ≥ {SCORE} matched both ways, worst IoU {worst_match:.4}",
        pairs.len()
    );
    assert!(
        pairs.len() > 50,
        "{model}: only {} strong anchors",
        pairs.len()
    );
    assert!(matched >= 20, "{model}: only {matched} detections");
    assert!(median <= 0.01, "{model}: median |Δscore| {median}");
    assert!(worst <= worst_dscore, "{model}: |Δscore| {worst}");
    assert!(worst_iou >= 0.85, "{model}: IoU {worst_iou}");
}

#[test]
fn yolox_nano_matches_onnxruntime_at_every_strong_anchor_and_detection() {
    check("yolox_nano", 3549, MAX_DSCORE, 0.85);
}

/// The int8 YOLOv8n cannot be held to the bounds at every anchor: its 59 dynamic quantizations
/// (`DynamicQuantizeLinear`, scales from each activation's range) make single anchors chaotic.
/// In onnxruntime itself, one pixel one grey level brighter moves some strong anchor's score by
/// 0.05–0.28 (six seeded pixels of the sequence's first frame; anchor 7059's person score
/// ranges 0.31–0.48 over them). So its median over the strong anchors is held to 0.01 (a
/// systematic error, a wrong scale or zero point, moves them all) and its worst to 0.2, under
/// what that one grey level does; its detections match at IoU ≥ 0.7 (see the file's head).
#[test]
fn yolov8n_int8_matches_onnxruntime_in_the_median_and_in_its_detections() {
    check("yolov8n_int8", 8400, 0.2, 0.7);
}
