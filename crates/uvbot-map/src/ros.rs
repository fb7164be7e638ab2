//! ROS `map_server` maps: a YAML file naming a greyscale image (PGM here)
//! with the resolution, origin and thresholds, read as `mode: trinary`.
//!
//! ```yaml
//! image: ward.pgm
//! resolution: 0.05
//! origin: [-0.05, -0.05, 0.0]
//! negate: 0
//! occupied_thresh: 0.65
//! free_thresh: 0.25
//! ```
//!
//! A pixel `v` (0–255) has occupancy `p = (255 − v) / 255` (`v / 255` with
//! `negate: 1`); `p > occupied_thresh` is occupied, `p < free_thresh` free,
//! the rest unknown. Image row 0 is the map's top (highest y).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{GridMap, MapError, Occupancy};

/// Coarsest map resolution read, m per cell.
pub const MAX_RESOLUTION_M: f64 = 0.25;
/// Largest map image side read, pixels.
pub const MAX_IMAGE_SIDE_PX: u32 = 10_000;

/// The YAML fields.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MapYaml {
    /// Image file, relative to the YAML's folder.
    pub image: String,
    /// Cell edge, m.
    pub resolution: f64,
    /// Lower-left corner `[x, y, yaw]`, m and rad; yaw must be 0.
    pub origin: [f64; 3],
    /// 1 when white means occupied.
    #[serde(default)]
    pub negate: u8,
    /// Occupancy above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy below which a cell is free.
    pub free_thresh: f64,
    /// Only `trinary` is read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<String>,
}

fn yaml_err(file: &Path, line: usize, message: String) -> MapError {
    MapError::Yaml {
        file: file.display().to_string(),
        line,
        message,
    }
}

/// Line of a top-level key in the YAML text (for value errors).
fn key_line(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().starts_with(&format!("{key}:")))
        .map_or(0, |k| k + 1)
}

/// Reads a map from its YAML file.
pub fn read(yaml_path: &Path) -> Result<GridMap, MapError> {
    let (text, y) = parse_yaml(yaml_path)?;
    check_yaml(yaml_path, &text, &y)?;
    let grey = read_image(yaml_path, &text, &y)?;
    Ok(cells_of(&y, &grey))
}

/// The YAML file's text and its keys.
fn parse_yaml(yaml_path: &Path) -> Result<(String, MapYaml), MapError> {
    // a map's YAML is a dozen lines
    let bytes =
        uvbot_core::read_regular_file(yaml_path, 1 << 20).map_err(|error| MapError::Io {
            file: yaml_path.display().to_string(),
            error,
        })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..good].iter().filter(|&&b| b == b'\n').count() + 1;
        yaml_err(
            yaml_path,
            line,
            format!("byte {good} is not valid UTF-8; a map YAML must be UTF-8 text"),
        )
    })?;
    let y: MapYaml = serde_norway::from_str(&text).map_err(|e| {
        yaml_err(
            yaml_path,
            e.location().map_or(0, |l| l.line()),
            format!(
                "{e}; expected the map_server keys image, resolution, origin, negate, occupied_thresh, free_thresh"
            ),
        )
    })?;
    Ok((text, y))
}

/// Each key's value in its range, or an error naming the line.
fn check_yaml(yaml_path: &Path, text: &str, y: &MapYaml) -> Result<(), MapError> {
    let bad = |key: &str, msg: String| yaml_err(yaml_path, key_line(text, key), msg);
    if !(y.resolution.is_finite() && y.resolution > 0.0 && y.resolution <= MAX_RESOLUTION_M) {
        return Err(bad(
            "resolution",
            format!(
                "resolution is {}; expected a cell edge in (0, {MAX_RESOLUTION_M}] m \
                 (a navigation map resolves the 60 cm chassis; ROS maps are typically 0.05)",
                y.resolution
            ),
        ));
    }
    if y.origin.iter().any(|v| !v.is_finite()) {
        return Err(bad(
            "origin",
            format!("origin {:?} is not finite", y.origin),
        ));
    }
    if y.origin[2] != 0.0 {
        return Err(bad(
            "origin",
            format!("origin yaw is {}; only 0 is supported", y.origin[2]),
        ));
    }
    if y.negate > 1 {
        return Err(bad(
            "negate",
            format!("negate is {}; expected 0 or 1", y.negate),
        ));
    }
    for (key, v) in [
        ("occupied_thresh", y.occupied_thresh),
        ("free_thresh", y.free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(bad(
                key,
                format!("{key} is {v}; expected a value in [0, 1]"),
            ));
        }
    }
    if y.free_thresh >= y.occupied_thresh {
        return Err(bad(
            "free_thresh",
            format!(
                "free_thresh {} is not below occupied_thresh {}",
                y.free_thresh, y.occupied_thresh
            ),
        ));
    }
    if let Some(mode) = &y.mode {
        if mode != "trinary" {
            return Err(bad(
                "mode",
                format!("mode is `{mode}`; only `trinary` is read"),
            ));
        }
    }
    Ok(())
}

/// The map's greyscale image, beside the YAML.
fn read_image(yaml_path: &Path, text: &str, y: &MapYaml) -> Result<image::GrayImage, MapError> {
    let bad = |key: &str, msg: String| yaml_err(yaml_path, key_line(text, key), msg);
    let image_path: PathBuf = yaml_path.parent().unwrap_or(Path::new(".")).join(&y.image);
    if y.image.trim().is_empty() || image_path.is_dir() {
        return Err(bad(
            "image",
            format!(
                "image `{}` is {}; expected the map's image file (PGM), relative to the YAML",
                y.image,
                if y.image.trim().is_empty() {
                    "empty"
                } else {
                    "a folder"
                }
            ),
        ));
    }
    let img_err = |message: String| MapError::Image {
        file: image_path.display().to_string(),
        message,
    };
    let img = image::ImageReader::open(&image_path)
        .map_err(|error| MapError::Io {
            file: image_path.display().to_string(),
            error,
        })?
        .with_guessed_format()
        .map_err(|e| img_err(e.to_string()))?;
    let mut img = img;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE_PX);
    limits.max_image_height = Some(MAX_IMAGE_SIDE_PX);
    img.limits(limits);
    let img = img
        .decode()
        .map_err(|e| img_err(format!("cannot decode: {e}")))?;
    if img.color().has_color() {
        return Err(img_err(
            "is a colour image; expected a greyscale map".into(),
        ));
    }
    let grey = img.to_luma8();
    let (w, h) = (grey.width() as usize, grey.height() as usize);
    if w == 0 || h == 0 {
        return Err(img_err("is empty".into()));
    }
    Ok(grey)
}

/// The cells from the image's pixels by map_server's trinary rule (the
/// image's top row is the map's last).
fn cells_of(y: &MapYaml, grey: &image::GrayImage) -> GridMap {
    let (w, h) = (grey.width() as usize, grey.height() as usize);
    let mut map = GridMap::new(
        y.resolution,
        [y.origin[0], y.origin[1]],
        w,
        h,
        Occupancy::Unknown,
    );
    for (px, py, v) in grey.enumerate_pixels() {
        let v = f64::from(v.0[0]);
        let p = if y.negate == 1 {
            v / 255.0
        } else {
            (255.0 - v) / 255.0
        };
        let cell = if p > y.occupied_thresh {
            Occupancy::Occupied
        } else if p < y.free_thresh {
            Occupancy::Free
        } else {
            Occupancy::Unknown
        };
        let j = h - 1 - py as usize;
        map.cells[j * w + px as usize] = cell;
    }
    map
}

/// Writes a map as `<stem>.yaml` + `<stem>.pgm` in `dir` (free 254,
/// occupied 0, unknown 205, thresholds 0.65 / 0.196, as ROS's `map_saver` does).
pub fn write(map: &GridMap, dir: &Path, stem: &str) -> Result<PathBuf, MapError> {
    let io = |file: &Path| {
        let file = file.display().to_string();
        move |error| MapError::Io { file, error }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let pgm = dir.join(format!("{stem}.pgm"));
    let yaml = dir.join(format!("{stem}.yaml"));
    let mut img = image::GrayImage::new(map.width as u32, map.height as u32);
    for j in 0..map.height {
        for i in 0..map.width {
            let v = match map.get(i, j) {
                Occupancy::Free => 254,
                Occupancy::Occupied => 0,
                Occupancy::Unknown => 205,
            };
            img.put_pixel(i as u32, (map.height - 1 - j) as u32, image::Luma([v]));
        }
    }
    let mut bytes = Vec::new();
    image::codecs::pnm::PnmEncoder::new(&mut bytes)
        .with_subtype(image::codecs::pnm::PnmSubtype::Graymap(
            image::codecs::pnm::SampleEncoding::Binary,
        ))
        .encode(
            img.as_raw().as_slice(),
            img.width(),
            img.height(),
            image::ExtendedColorType::L8,
        )
        .map_err(|e| MapError::Image {
            file: pgm.display().to_string(),
            message: e.to_string(),
        })?;
    uvbot_core::write_atomic(&pgm, &bytes).map_err(io(&pgm))?;
    let y = MapYaml {
        image: format!("{stem}.pgm"),
        resolution: map.resolution_m,
        origin: [map.origin_m[0], map.origin_m[1], 0.0],
        negate: 0,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode: None,
    };
    let text = serde_norway::to_string(&y).map_err(|e| MapError::Image {
        file: yaml.display().to_string(),
        message: e.to_string(),
    })?;
    uvbot_core::write_atomic(&yaml, text.as_bytes()).map_err(io(&yaml))?;
    Ok(yaml)
}
