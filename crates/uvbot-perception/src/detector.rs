//! A COCO object detector in ONNX, run by tract: the family is told by the output's shape, and
//! each family gets its own preprocessing and decoding.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use image::RgbImage;
use tract_onnx::prelude::*;

use crate::classes::{parse_names_metadata, RiskTable, COCO80};
use crate::decode::{self, Candidate};
use crate::preprocess::{letterbox_rgb01, topleft_bgr255, Placement};
use crate::PerceptionError;

/// The two head layouts the detector understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// Ultralytics YOLOv8: RGB 0–1 letterboxed, output `[1, 4 + C, N]`.
    Yolov8,
    /// Megvii YOLOX: BGR 0–255 top-left, output `[1, N, 5 + C]` on the stride-8/16/32 grid.
    Yolox,
}

impl Family {
    /// The IoU above which a box is suppressed by a better one of its class: each family's own
    /// default (Ultralytics 0.7, YOLOX's demo 0.45).
    pub fn default_iou(self) -> f64 {
        match self {
            Family::Yolov8 => 0.7,
            Family::Yolox => 0.45,
        }
    }
}

/// Thresholds of the decoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectSettings {
    /// Boxes scoring at or below this are dropped (0.25, Ultralytics' default).
    pub min_score: f64,
    /// Suppression IoU; `None` takes the family's default.
    pub max_iou: Option<f64>,
    /// At most this many boxes per image (300, Ultralytics' default).
    pub max_detections: usize,
}

impl Default for DetectSettings {
    fn default() -> Self {
        DetectSettings {
            min_score: 0.25,
            max_iou: None,
            max_detections: 300,
        }
    }
}

/// One detected object, in the original image's pixels.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Detection {
    /// Detector class name.
    pub class: String,
    /// Confidence in 0–1.
    pub score: f64,
    /// `[x0, y0, x1, y1]`, original image pixels.
    pub box_xyxy_px: [f64; 4],
    /// Whether the risk table makes it a hotspot.
    pub hotspot: bool,
}

/// A loaded detector.
pub struct Detector {
    plan: Arc<TypedRunnableModel>,
    /// Which head it has.
    pub family: Family,
    /// Side of the square input, px.
    pub input_size: usize,
    /// Class names, by id.
    pub classes: Vec<String>,
    /// Where the model was read from.
    pub path: PathBuf,
}

fn model_error(path: &Path, e: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::Model {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

impl Detector {
    /// Loads an ONNX detector. Class names: `classes` if given, else the model's `names`
    /// metadata (Ultralytics exports), else COCO's 80. The family is told by the output shape.
    pub fn load(path: &Path, classes: Option<Vec<String>>) -> Result<Detector, PerceptionError> {
        if !path.is_file() {
            return Err(PerceptionError::Io {
                path: path.to_path_buf(),
                reason: "no such file".into(),
            });
        }
        let err = |e: anyhow::Error| {
            model_error(path, format!("not a model tract can read as ONNX: {e:#}"))
        };
        let model = tract_onnx::onnx().model_for_path(path).map_err(err)?;
        let metadata_names = model
            .properties
            .get("onnx.metadata_props.names")
            .and_then(|t| {
                t.to_plain_array_view::<String>()
                    .ok()?
                    .iter()
                    .next()
                    .cloned()
            })
            .and_then(|s| parse_names_metadata(&s));
        let typed = model.into_optimized().map_err(err)?;
        let input_size = square_input(&typed).map_err(|r| model_error(path, r))?;
        let out_shape = concrete(&typed.output_fact(0).map_err(err)?.shape)
            .ok_or_else(|| model_error(path, "the output's shape is not fixed"))?;
        let classes = classes
            .or(metadata_names)
            .unwrap_or_else(|| COCO80.map(String::from).to_vec());
        let family =
            family_of(&out_shape, input_size, classes.len()).map_err(|r| model_error(path, r))?;
        let plan = typed.into_runnable().map_err(err)?;
        Ok(Detector {
            plan,
            family,
            input_size,
            classes,
            path: path.to_path_buf(),
        })
    }

    /// The network's input for `img`, and how the image was placed in it.
    pub fn preprocess(&self, img: &RgbImage) -> (Vec<f32>, Placement) {
        match self.family {
            Family::Yolov8 => letterbox_rgb01(img, self.input_size as u32),
            Family::Yolox => topleft_bgr255(img, self.input_size as u32),
        }
    }

    /// Runs the network on a preprocessed input; its raw output, flattened.
    pub fn infer(&self, input: Vec<f32>) -> Result<Vec<f32>, PerceptionError> {
        let s = self.input_size;
        let err = |e: anyhow::Error| model_error(&self.path, format!("inference failed: {e:#}"));
        let tensor = Tensor::from_shape(&[1, 3, s, s], &input).map_err(err)?;
        let out = self.plan.run(tvec!(tensor.into())).map_err(err)?;
        let view = out[0].to_plain_array_view::<f32>().map_err(err)?;
        Ok(view.iter().copied().collect())
    }

    /// Decodes a raw output into candidates in input pixels (before suppression).
    pub fn decode(&self, raw: &[f32], min_score: f64) -> Vec<Candidate> {
        let n = self.classes.len();
        match self.family {
            Family::Yolov8 => decode::yolov8(raw, n, raw.len() / (4 + n), min_score),
            Family::Yolox => decode::yolox(raw, n, self.input_size, min_score),
        }
    }

    /// Detects objects in an image.
    pub fn detect(
        &self,
        img: &RgbImage,
        settings: &DetectSettings,
        risk: &RiskTable,
    ) -> Result<Vec<Detection>, PerceptionError> {
        let (input, placement) = self.preprocess(img);
        let raw = self.infer(input)?;
        self.detections(&raw, &placement, settings, risk)
    }

    /// The detections in a raw output (of [`Detector::infer`] on an input placed as
    /// `placement`): decoded, checked, suppressed, in the image's own pixels.
    pub fn detections(
        &self,
        raw: &[f32],
        placement: &Placement,
        settings: &DetectSettings,
        risk: &RiskTable,
    ) -> Result<Vec<Detection>, PerceptionError> {
        let cands = self.decode(raw, settings.min_score);
        decode::check_candidates(&cands).map_err(|m| model_error(&self.path, m))?;
        let iou = settings.max_iou.unwrap_or(self.family.default_iou());
        let kept = decode::nms(cands, iou, settings.max_detections);
        Ok(kept
            .into_iter()
            .map(|c| {
                let class = self.classes[c.class].clone();
                Detection {
                    hotspot: risk.risk(&class).hotspot,
                    class,
                    score: c.score,
                    box_xyxy_px: placement.to_original(c.box_xyxy),
                }
            })
            .collect())
    }
}

fn concrete(shape: &ShapeFact) -> Option<Vec<usize>> {
    shape.as_concrete().map(|s| s.to_vec())
}

fn square_input(model: &TypedModel) -> Result<usize, String> {
    if model.inputs.len() != 1 || model.outputs.is_empty() {
        return Err(format!(
            "expected one image input, found {} inputs",
            model.inputs.len()
        ));
    }
    let fact = model.input_fact(0).map_err(|e| e.to_string())?;
    match concrete(&fact.shape).as_deref() {
        Some(&[1, 3, h, w]) if h == w && h % 32 == 0 => Ok(h),
        other => Err(format!(
            "expected a fixed [1, 3, S, S] input with S a multiple of 32, found {other:?}"
        )),
    }
}

/// The family from the output shape: YOLOv8 is `[1, 4 + C, N]`, YOLOX `[1, N, 5 + C]`, with N
/// the anchors of the stride-8/16/32 grid on the input.
fn family_of(out: &[usize], size: usize, classes: usize) -> Result<Family, String> {
    let anchors: usize = [8, 16, 32].iter().map(|s| (size / s) * (size / s)).sum();
    match *out {
        [1, c, n] if n == anchors && c == 4 + classes => Ok(Family::Yolov8),
        [1, n, c] if n == anchors && c == 5 + classes => Ok(Family::Yolox),
        _ => Err(format!(
            "output {out:?} is neither YOLOv8's [1, {}, {anchors}] nor YOLOX's [1, {anchors}, {}] \
             for {classes} classes on a {size}² input",
            4 + classes,
            5 + classes
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn family_from_output_shape() {
        assert_eq!(family_of(&[1, 84, 8400], 640, 80), Ok(Family::Yolov8));
        assert_eq!(family_of(&[1, 3549, 85], 416, 80), Ok(Family::Yolox));
        let e = family_of(&[1, 84, 8400], 640, 81).expect_err("81 classes do not fit");
        assert!(e.contains("[1, 85, 8400]"), "{e}");
    }
}
