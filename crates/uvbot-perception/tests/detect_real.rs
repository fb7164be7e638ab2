//! Both shipped detectors on the shared real frames: the TUM office's two chairs are found, and
//! the two models agree on them.
#![allow(clippy::unwrap_used)]

use uvbot_perception::decode::iou;
use uvbot_perception::{read_rgb, DetectSettings, Detector, Family, RiskTable};

mod common;
use common::{models, shared_data};

fn chairs(model: &str) -> Vec<uvbot_perception::Detection> {
    let det = Detector::load(&models().join(model), None).unwrap();
    let img = read_rgb(&shared_data("rgbd/tum_office_color.png")).unwrap();
    let found = det
        .detect(&img, &DetectSettings::default(), &RiskTable::default())
        .unwrap();
    found.into_iter().filter(|d| d.class == "chair").collect()
}

#[test]
fn both_models_find_both_chairs_of_the_tum_office_in_the_same_places() {
    let v8 = chairs("yolov8n_int8.onnx");
    let x = chairs("yolox_nano.onnx");
    assert_eq!(v8.len(), 2, "YOLOv8n: {v8:?}");
    assert_eq!(x.len(), 2, "YOLOX-nano: {x:?}");
    for c in &v8 {
        assert!(c.score > 0.8 && c.hotspot, "{c:?}");
        let same = x
            .iter()
            .map(|o| iou(o.box_xyxy_px, c.box_xyxy_px))
            .fold(0.0, f64::max);
        assert!(same > 0.7, "YOLOX's best match of {c:?} has IoU {same}");
    }
}

#[test]
fn the_family_and_class_names_come_from_the_model() {
    let v8 = Detector::load(&models().join("yolov8n_int8.onnx"), None).unwrap();
    assert_eq!((v8.family, v8.input_size), (Family::Yolov8, 640));
    let from_metadata = v8.classes.clone();
    let file =
        uvbot_perception::classes::read_class_file(&shared_data("classes/coco80.txt")).unwrap();
    assert_eq!(
        from_metadata, file,
        "the model's `names` metadata is COCO's order"
    );
    assert_eq!(file, uvbot_perception::COCO80.map(String::from).to_vec());
    let x = Detector::load(&models().join("yolox_nano.onnx"), None).unwrap();
    assert_eq!((x.family, x.input_size), (Family::Yolox, 416));
}

#[test]
fn a_file_that_is_not_onnx_or_not_a_detector_is_a_clear_error() {
    let dir = std::env::temp_dir().join(format!("uvbot-detect-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = dir.join("model.onnx");
    std::fs::write(&text, "this is not a protobuf").unwrap();
    let Err(e) = Detector::load(&text, None) else {
        panic!("a text file loaded as a model")
    };
    let msg = e.to_string();
    assert!(
        msg.contains("model.onnx") && msg.contains("not a model tract can read as ONNX"),
        "{msg}"
    );
    let Err(e) = Detector::load(&dir.join("missing.onnx"), None) else {
        panic!("a missing file loaded")
    };
    assert!(e.to_string().contains("missing.onnx: no such file"), "{e}");
    // A real detector with the wrong class list: 81 names do not fit an 80-class head.
    let mut names = uvbot_perception::COCO80.map(String::from).to_vec();
    names.push("door handle".into());
    let Err(e) = Detector::load(&models().join("yolox_nano.onnx"), Some(names)) else {
        panic!("81 classes accepted")
    };
    assert!(e.to_string().contains("neither YOLOv8's"), "{e}");
    let img = dir.join("image.png");
    std::fs::write(&img, [0x89, b'P', b'N', b'G', 0, 0]).unwrap();
    let e = read_rgb(&img).expect_err("a truncated PNG");
    assert!(
        e.to_string()
            .contains("image.png: not a readable PNG or JPEG image"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
