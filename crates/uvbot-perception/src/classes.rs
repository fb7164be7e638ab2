//! Class names and the risk table: which detector class is which scene class, and whether it is a hotspot.

use std::collections::BTreeMap;
use std::path::Path;

use crate::PerceptionError;

/// The 80 COCO classes in the order both shipped detectors number them (index = class id).
pub const COCO80: [&str; 80] = [
    "person",
    "bicycle",
    "car",
    "motorcycle",
    "airplane",
    "bus",
    "train",
    "truck",
    "boat",
    "traffic light",
    "fire hydrant",
    "stop sign",
    "parking meter",
    "bench",
    "bird",
    "cat",
    "dog",
    "horse",
    "sheep",
    "cow",
    "elephant",
    "bear",
    "zebra",
    "giraffe",
    "backpack",
    "umbrella",
    "handbag",
    "tie",
    "suitcase",
    "frisbee",
    "skis",
    "snowboard",
    "sports ball",
    "kite",
    "baseball bat",
    "baseball glove",
    "skateboard",
    "surfboard",
    "tennis racket",
    "bottle",
    "wine glass",
    "cup",
    "fork",
    "knife",
    "spoon",
    "bowl",
    "banana",
    "apple",
    "sandwich",
    "orange",
    "broccoli",
    "carrot",
    "hot dog",
    "pizza",
    "donut",
    "cake",
    "chair",
    "couch",
    "potted plant",
    "bed",
    "dining table",
    "toilet",
    "tv",
    "laptop",
    "mouse",
    "remote",
    "keyboard",
    "cell phone",
    "microwave",
    "oven",
    "toaster",
    "sink",
    "refrigerator",
    "book",
    "clock",
    "vase",
    "scissors",
    "teddy bear",
    "hair drier",
    "toothbrush",
];

/// Reads a class list: one name per line, index = line number − 1; blank lines end nothing and
/// are refused, since they would shift every later id.
pub fn read_class_file(path: &Path) -> Result<Vec<String>, PerceptionError> {
    let text = std::fs::read_to_string(path).map_err(|e| PerceptionError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut names = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let name = line.trim();
        if name.is_empty() {
            if text.lines().skip(i).all(|l| l.trim().is_empty()) {
                break;
            }
            return Err(PerceptionError::Parse {
                path: path.to_path_buf(),
                line: i + 1,
                reason: "an empty line inside the class list (class id = line − 1)".into(),
            });
        }
        names.push(name.to_string());
    }
    if names.is_empty() {
        return Err(PerceptionError::Parse {
            path: path.to_path_buf(),
            line: 1,
            reason: "no class names".into(),
        });
    }
    Ok(names)
}

/// Class names from an Ultralytics model's `names` metadata, a Python dict literal such as
/// `{0: 'person', 1: 'bicycle'}`. `None` when it is not that shape or the ids are not 0..n.
pub fn parse_names_metadata(text: &str) -> Option<Vec<String>> {
    let body = text.trim().strip_prefix('{')?.strip_suffix('}')?;
    let mut names = BTreeMap::new();
    let mut rest = body.trim();
    while !rest.is_empty() {
        let (id, after) = rest.split_once(':')?;
        let id: usize = id.trim().parse().ok()?;
        let after = after.trim_start();
        let quote = after.chars().next()?;
        if quote != '\'' && quote != '"' {
            return None;
        }
        let end = after[1..].find(quote)? + 1;
        names.insert(id, after[1..end].to_string());
        rest = after[end + 1..].trim_start();
        rest = rest.strip_prefix(',').unwrap_or(rest).trim_start();
    }
    let n = names.len();
    (n > 0 && names.keys().copied().eq(0..n)).then(|| names.into_values().collect())
}

/// What a detector class means for disinfection.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Risk {
    /// The scene format's class for objects of this kind (`scenes/README.md`).
    pub scene_class: String,
    /// Whether its surfaces get the hotspot dose.
    pub hotspot: bool,
}

/// The risk table: detector class name → [`Risk`]. Classes not in the table are not hotspots and
/// keep their own name (spaces as underscores) as scene class.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RiskTable {
    rows: BTreeMap<String, Risk>,
}

/// The default table: COCO's high-touch furniture, fixtures and devices (the paper's III.A, and
/// infection-control practice: what hands touch), mapped onto the scene format's classes.
const DEFAULT_RISK: &[(&str, &str, bool)] = &[
    ("chair", "chair", true),
    ("couch", "couch", true),
    ("bench", "bench", true),
    ("bed", "bed", true),
    ("dining table", "table", true),
    ("toilet", "toilet", true),
    ("sink", "sink", true),
    ("refrigerator", "refrigerator", true),
    ("microwave", "microwave", true),
    ("oven", "oven", true),
    ("toaster", "toaster", true),
    ("tv", "monitor", true),
    ("laptop", "laptop", true),
    ("mouse", "mouse", true),
    ("keyboard", "keyboard", true),
    ("remote", "remote", true),
    ("cell phone", "cell_phone", true),
    ("person", "person", false),
];

impl Default for RiskTable {
    fn default() -> Self {
        let rows = DEFAULT_RISK
            .iter()
            .map(|&(class, scene, hotspot)| {
                let risk = Risk {
                    scene_class: scene.into(),
                    hotspot,
                };
                (class.to_string(), risk)
            })
            .collect();
        RiskTable { rows }
    }
}

/// The file form of a risk table: `[classes]` rows such as
/// `"dining table" = { scene_class = "table", hotspot = true }`, on top of (or, with
/// `replace = true`, instead of) the default table.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RiskFile {
    #[serde(default)]
    replace: bool,
    classes: BTreeMap<String, Risk>,
}

impl RiskTable {
    /// Reads a TOML risk file (see [`RiskTable::from_toml`]).
    pub fn read(path: &Path) -> Result<RiskTable, PerceptionError> {
        let text = std::fs::read_to_string(path).map_err(|e| PerceptionError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        RiskTable::from_toml(&text).map_err(|(line, reason)| PerceptionError::Parse {
            path: path.to_path_buf(),
            line,
            reason,
        })
    }

    /// Parses a risk file's text; an error gives the line and what was wrong.
    pub fn from_toml(text: &str) -> Result<RiskTable, (usize, String)> {
        let file: RiskFile = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map_or(1, |s| text[..s.start].lines().count().max(1));
            (line, e.message().to_string())
        })?;
        let mut table = if file.replace {
            RiskTable {
                rows: BTreeMap::new(),
            }
        } else {
            RiskTable::default()
        };
        table.rows.extend(file.classes);
        Ok(table)
    }

    /// The risk of a detector class.
    pub fn risk(&self, class: &str) -> Risk {
        self.rows.get(class).cloned().unwrap_or_else(|| Risk {
            scene_class: class.replace(' ', "_"),
            hotspot: false,
        })
    }

    /// The rows, by detector class.
    pub fn rows(&self) -> impl Iterator<Item = (&str, &Risk)> {
        self.rows.iter().map(|(k, v)| (k.as_str(), v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_metadata_is_read_in_id_order() {
        let names = parse_names_metadata("{0: 'person', 1: \"traffic light\", 2: 'a:b'}");
        assert_eq!(
            names,
            Some(vec!["person".into(), "traffic light".into(), "a:b".into()])
        );
        assert_eq!(
            parse_names_metadata("{1: 'x'}"),
            None,
            "ids must start at 0"
        );
        assert_eq!(parse_names_metadata("['x']"), None);
    }

    #[test]
    fn risk_file_overrides_and_replaces() {
        let t =
            RiskTable::from_toml("[classes]\nbook = { scene_class = \"chart\", hotspot = true }\n")
                .expect("valid");
        assert!(t.risk("book").hotspot);
        assert!(t.risk("chair").hotspot, "defaults kept");
        assert_eq!(t.risk("potted plant").scene_class, "potted_plant");
        let t = RiskTable::from_toml("replace = true\n[classes]\n").expect("valid");
        assert!(!t.risk("chair").hotspot);
        let (line, reason) =
            RiskTable::from_toml("[classes]\n\nbook = { scene = \"x\" }\n").expect_err("bad field");
        assert_eq!(line, 3, "{reason}");
    }
}
