//! Where the shared real fixtures are: `$UVBOT_TEST_MODELS`, else `../shared/models` beside the
//! checkout; the data beside it in `../shared/data`. A missing fixture fails the test, saying
//! where it looked.
#![allow(dead_code)]

use std::path::PathBuf;

/// The folder holding `yolov8n_int8.onnx` and `yolox_nano.onnx`.
pub fn models() -> PathBuf {
    let dir = std::env::var_os("UVBOT_TEST_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models")
        });
    assert!(
        dir.join("yolox_nano.onnx").is_file(),
        "the detector models are not at {} (set UVBOT_TEST_MODELS to the folder holding \
         yolov8n_int8.onnx and yolox_nano.onnx)",
        dir.display()
    );
    dir
}

/// A file or folder of the shared data (`rel` below `../shared/data`).
pub fn shared_data(rel: &str) -> PathBuf {
    let p = models().join("../data").join(rel);
    assert!(p.exists(), "the shared data {} is missing", p.display());
    p
}
