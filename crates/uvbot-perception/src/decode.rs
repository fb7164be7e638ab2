//! From a detector's output tensor to boxes: each family's decoding, then class-wise
//! non-maximum suppression.

/// A box before suppression: corners in the network input's pixels, score, class id.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// `[x0, y0, x1, y1]`, input pixels.
    pub box_xyxy: [f64; 4],
    /// Confidence in 0–1.
    pub score: f64,
    /// Class id (index into the class names).
    pub class: usize,
}

fn corners(cx: f64, cy: f64, w: f64, h: f64) -> [f64; 4] {
    [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0]
}

/// YOLOv8's head: `[4 + C, N]` (channels first): `cx, cy, w, h` in input pixels, then `C` class
/// scores already through the sigmoid. Each anchor gives its best class, kept when its score
/// is above `min_score` (Ultralytics' `non_max_suppression`, single label per box).
pub fn yolov8(out: &[f32], classes: usize, anchors: usize, min_score: f64) -> Vec<Candidate> {
    let at = |c: usize, a: usize| out[c * anchors + a] as f64;
    (0..anchors)
        .filter_map(|a| {
            let (class, score) =
                (0..classes)
                    .map(|c| (c, at(4 + c, a)))
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |best, x| if x.1 > best.1 { x } else { best },
                    );
            (score > min_score).then(|| Candidate {
                box_xyxy: corners(at(0, a), at(1, a), at(2, a), at(3, a)),
                score,
                class,
            })
        })
        .collect()
}

/// The anchor grid YOLOX's head predicts on: for strides 8, 16, 32, row by row, `(x, y, stride)`.
pub fn yolox_grid(size: usize) -> Vec<(f64, f64, f64)> {
    let mut grid = Vec::new();
    for stride in [8, 16, 32] {
        let n = size / stride;
        for y in 0..n {
            for x in 0..n {
                grid.push((x as f64, y as f64, stride as f64));
            }
        }
    }
    grid
}

/// YOLOX's head: `[N, 5 + C]` (anchors first) of raw regressions, objectness and class
/// probabilities (both already through the sigmoid). Decoded as YOLOX's `demo_postprocess`:
/// centre = (xy + grid)·stride, size = exp(wh)·stride; score = objectness × class probability,
/// the best class per anchor, kept when above `min_score`.
pub fn yolox(out: &[f32], classes: usize, size: usize, min_score: f64) -> Vec<Candidate> {
    let row = 5 + classes;
    yolox_grid(size)
        .into_iter()
        .enumerate()
        .filter_map(|(a, (gx, gy, s))| {
            let r = &out[a * row..(a + 1) * row];
            let obj = r[4] as f64;
            let (class, p) =
                r[5..]
                    .iter()
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |best, (c, &v)| {
                        if v as f64 > best.1 {
                            (c, v as f64)
                        } else {
                            best
                        }
                    });
            let score = obj * p;
            (score > min_score).then(|| {
                let (cx, cy) = ((r[0] as f64 + gx) * s, (r[1] as f64 + gy) * s);
                let (w, h) = ((r[2] as f64).exp() * s, (r[3] as f64).exp() * s);
                Candidate {
                    box_xyxy: corners(cx, cy, w, h),
                    score,
                    class,
                }
            })
        })
        .collect()
}

/// Whether the decoded candidates are what a detector gives: finite box
/// corners and scores from 0 to 1. A model whose head lacks its sigmoid
/// (scores of 5) or gives NaN boxes is not one this decoding understands;
/// the error says which anchor and what it held.
pub fn check_candidates(cands: &[Candidate]) -> Result<(), String> {
    for (k, c) in cands.iter().enumerate() {
        if !c.box_xyxy.iter().all(|v| v.is_finite()) {
            return Err(format!(
                "candidate {k} of its output has box corners {:?}; expected finite pixels \
                 (is this a YOLOv8 or YOLOX detector?)",
                c.box_xyxy
            ));
        }
        if !(0.0..=1.0 + 1e-6).contains(&c.score) {
            return Err(format!(
                "candidate {k} of its output has score {}; expected a probability from 0 to 1 \
                 (does the model's head end in a sigmoid?)",
                c.score
            ));
        }
    }
    Ok(())
}

/// Intersection over union of two corner boxes (0 when either has no area).
pub fn iou(a: [f64; 4], b: [f64; 4]) -> f64 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let area = |r: [f64; 4]| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    let union = area(a) + area(b) - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

/// Greedy non-maximum suppression within each class: by falling score (ties by input order),
/// a box is kept unless it overlaps a kept box of its class by more than `max_iou`; at most
/// `max_detections` kept, best first.
pub fn nms(mut cands: Vec<Candidate>, max_iou: f64, max_detections: usize) -> Vec<Candidate> {
    // Stable sort: equal scores keep the order the head produced them in.
    cands.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept: Vec<Candidate> = Vec::new();
    for c in cands {
        if kept.len() == max_detections {
            break;
        }
        if kept
            .iter()
            .all(|k| k.class != c.class || iou(k.box_xyxy, c.box_xyxy) <= max_iou)
        {
            kept.push(c);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(b: [f64; 4], score: f64, class: usize) -> Candidate {
        Candidate {
            box_xyxy: b,
            score,
            class,
        }
    }

    #[test]
    fn iou_of_known_boxes() {
        assert_eq!(iou([0.0, 0.0, 2.0, 2.0], [1.0, 1.0, 3.0, 3.0]), 1.0 / 7.0);
        assert_eq!(iou([0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 1.0]), 1.0);
        assert_eq!(
            iou([0.0, 0.0, 1.0, 1.0], [1.0, 0.0, 2.0, 1.0]),
            0.0,
            "touching"
        );
        assert_eq!(
            iou([0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]),
            0.0,
            "no area"
        );
    }

    #[test]
    fn nms_suppresses_within_a_class_only() {
        let a = cand([0.0, 0.0, 10.0, 10.0], 0.9, 0);
        let b = cand([1.0, 0.0, 11.0, 10.0], 0.8, 0); // IoU 90/110 = 0.818 with a
        let c = cand([1.0, 0.0, 11.0, 10.0], 0.7, 1); // same box, other class
        let d = cand([5.0, 0.0, 15.0, 10.0], 0.6, 0); // IoU 50/150 = 0.333 with a
        let kept = nms(vec![d, c, b, a], 0.7, 300);
        assert_eq!(kept, vec![a, c, d]);
        let kept = nms(vec![d, c, b, a], 0.85, 300);
        assert_eq!(kept, vec![a, b, c, d], "0.818 ≤ 0.85 keeps b");
        assert_eq!(nms(vec![d, c, b, a], 0.7, 2), vec![a, c]);
    }

    /// Hand-made YOLOv8 tensor: 3 anchors × (4 + 2 classes), channels first.
    #[test]
    fn yolov8_decode_of_a_hand_tensor() {
        #[rustfmt::skip]
        let out = [
            // cx        cy            w             h            class 0        class 1
            100.0, 50.0, 10.0,   200.0, 60.0, 20.0,   40.0, 20.0, 4.0,   80.0, 10.0, 8.0,
            0.10, 0.95, 0.20,    0.30, 0.05, 0.24,
        ];
        let c = yolov8(&out, 2, 3, 0.25);
        assert_eq!(c.len(), 2, "anchor 2's best is 0.24");
        assert_eq!(
            c[0],
            cand([80.0, 160.0, 120.0, 240.0], 0.30000001192092896, 1)
        );
        assert_eq!(c[1].box_xyxy, [40.0, 55.0, 60.0, 65.0]);
        assert_eq!(c[1].class, 0);
    }

    /// Hand-made YOLOX tensor on a 32-px input: 16 + 4 + 1 anchors × (5 + 2 classes).
    #[test]
    fn yolox_decode_of_a_hand_tensor() {
        let grid = yolox_grid(32);
        assert_eq!(grid.len(), 21);
        assert_eq!(grid[5], (1.0, 1.0, 8.0), "row-major: anchor 5 is x 1, y 1");
        assert_eq!(grid[16], (0.0, 0.0, 16.0));
        let mut out = vec![0.0f32; 21 * 7];
        // Anchor 6 (x 2, y 1, stride 8): offset (0.5, 0.25), size exp(0)·8, obj 0.8, classes 0.5 / 0.9.
        out[6 * 7..7 * 7].copy_from_slice(&[0.5, 0.25, 0.0, (2.0f32).ln(), 0.8, 0.5, 0.9]);
        // Anchor 20 (the stride-32 cell): obj 0.5 × 0.4 = 0.2, below 0.25.
        out[20 * 7..21 * 7].copy_from_slice(&[0.0, 0.0, 0.0, 0.0, 0.5, 0.4, 0.1]);
        let c = yolox(&out, 2, 32, 0.25);
        assert_eq!(c.len(), 1);
        let (cx, cy) = (2.5 * 8.0, 1.25 * 8.0);
        let want = [cx - 4.0, cy - 8.0, cx + 4.0, cy + 8.0];
        assert!(
            c[0].box_xyxy
                .iter()
                .zip(want)
                .all(|(a, b)| (a - b).abs() < 1e-5),
            "{:?}",
            c[0]
        );
        assert!((c[0].score - 0.72).abs() < 1e-6);
        assert_eq!(c[0].class, 1);
    }

    #[test]
    fn candidates_with_nan_boxes_or_scores_above_one_are_refused() {
        let good = Candidate {
            box_xyxy: [1.0, 2.0, 30.0, 40.0],
            score: 0.9,
            class: 3,
        };
        assert!(check_candidates(&[good, good]).is_ok());
        let nan = Candidate {
            box_xyxy: [f64::NAN, 2.0, 30.0, 40.0],
            ..good
        };
        let e = check_candidates(&[good, nan]).unwrap_err();
        assert!(e.contains("candidate 1") && e.contains("finite"), "{e}");
        let five = Candidate { score: 5.0, ..good };
        let e = check_candidates(&[five]).unwrap_err();
        assert!(e.contains("score 5") && e.contains("sigmoid"), "{e}");
        // decoded from a YOLOv8 head without its sigmoid: refused
        let (classes, anchors) = (2, 3);
        let mut raw = vec![0f32; (4 + classes) * anchors];
        for a in 0..anchors {
            raw[a] = 50.0;
            raw[anchors + a] = 50.0;
            raw[2 * anchors + a] = 10.0;
            raw[3 * anchors + a] = 10.0;
            raw[4 * anchors + a] = 5.0;
        }
        assert!(check_candidates(&yolov8(&raw, classes, anchors, 0.25)).is_err());
    }
}
