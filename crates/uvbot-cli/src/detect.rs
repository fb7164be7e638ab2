//! `uvbot detect`: the object detector on images, one JSON object per image.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use uvbot_perception::{classes, read_rgb, DetectSettings, Detector, RiskTable};

/// The command's options.
#[derive(clap::Args)]
pub struct DetectArgs {
    /// Colour images (PNG or JPEG).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    #[command(flatten)]
    pub detector: DetectorArgs,
    /// Suppress a box overlapping a better one of its class by more than this IoU (default: 0.7 for YOLOv8, 0.45 for YOLOX).
    #[arg(long)]
    pub iou: Option<f64>,
    /// Print JSON, one object per image per line (the only output format).
    #[arg(long)]
    pub json: bool,
}

/// The detector and what its classes mean (`detect` and `perceive`).
#[derive(clap::Args)]
pub struct DetectorArgs {
    /// The detector: a YOLOv8 or YOLOX COCO model in ONNX (e.g. ../shared/models/yolox_nano.onnx).
    #[arg(long)]
    pub model: PathBuf,
    /// Class names, one per line (id = line − 1); default: the model's `names` metadata, else COCO's 80.
    #[arg(long)]
    pub classes: Option<PathBuf>,
    /// Risk table (TOML, `[classes]` rows `"name" = { scene_class = "...", hotspot = true }`) over the default.
    #[arg(long)]
    pub risk: Option<PathBuf>,
    /// Keep boxes scoring above this.
    #[arg(long, default_value_t = 0.25)]
    pub score: f64,
}

impl DetectorArgs {
    /// The model loaded, and the risk table.
    pub fn load(&self) -> Result<(Detector, RiskTable)> {
        anyhow::ensure!(
            self.score.is_finite() && (0.0..=1.0).contains(&self.score),
            "--score is {}; expected a value from 0 to 1",
            self.score
        );
        let names = self
            .classes
            .as_deref()
            .map(classes::read_class_file)
            .transpose()?;
        let risk = match &self.risk {
            Some(p) => RiskTable::read(p)?,
            None => RiskTable::default(),
        };
        Ok((Detector::load(&self.model, names)?, risk))
    }
}

pub fn run(a: &DetectArgs) -> Result<()> {
    if let Some(iou) = a.iou {
        anyhow::ensure!(
            iou.is_finite() && (0.0..=1.0).contains(&iou),
            "--iou is {iou}; expected a value from 0 to 1"
        );
    }
    let (det, risk) = a.detector.load()?;
    let settings = DetectSettings {
        min_score: a.detector.score,
        max_iou: a.iou,
        ..DetectSettings::default()
    };
    let mut out = std::io::stdout().lock();
    for path in &a.images {
        let img = read_rgb(path)?;
        let found = det.detect(&img, &settings, &risk)?;
        let line = serde_json::json!({ "image": path, "detections": found });
        writeln!(out, "{line}")?;
    }
    Ok(())
}
