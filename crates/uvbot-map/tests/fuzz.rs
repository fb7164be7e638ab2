#![allow(clippy::unwrap_used)]
//! The fuzz suite of the ROS map reader: seeded structured mutations of a
//! good `map.yaml` (values replaced by NaN, ∞, 1e308, 1e-300, strings,
//! lists; keys removed, repeated, added; the image named wrong) and random
//! byte mutations of its PGM. Every case ends in a map (a sound one: finite
//! resolution and origin, its cells as its size says, and the good map's
//! cells where nothing that sets them changed) or in an error that names
//! the YAML or the image file — never a panic.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_map::{ros, GridMap, Occupancy};

const YAML: [&str; 6] = [
    "image: map.pgm",
    "resolution: 0.05",
    "origin: [-0.5, -0.5, 0.0]",
    "negate: 0",
    "occupied_thresh: 0.65",
    "free_thresh: 0.196",
];
const VALUES: &[&str] = &[
    ".nan",
    ".inf",
    "-.inf",
    "1e308",
    "1e-300",
    "0",
    "-1",
    "1.0",
    "\"0.05\"",
    "[1, 2]",
    "[0, 0, 0, 0]",
    "{ a: 1 }",
    "",
    "true",
    ".",
    "missing.pgm",
    "map.yaml",
    "256",
];

fn mutate_yaml(rng: &mut ChaCha8Rng) -> String {
    let mut lines: Vec<String> = YAML.iter().map(|s| s.to_string()).collect();
    for _ in 0..rng.random_range(1..3) {
        let k = rng.random_range(0..lines.len());
        match rng.random_range(0..5) {
            0 | 1 => {
                let key = lines[k].split(':').next().unwrap_or("image").to_string();
                lines[k] = format!("{key}: {}", VALUES[rng.random_range(0..VALUES.len())]);
            }
            2 => {
                lines.remove(k);
            }
            3 => {
                let l = lines[k].clone();
                lines.insert(k, l);
            }
            _ => lines.insert(
                k,
                ["mode: raw", "colour: red", "mode: trinary", ":"][rng.random_range(0..4)].into(),
            ),
        }
        if lines.is_empty() {
            break;
        }
    }
    lines.join("\n") + "\n"
}

#[test]
fn mutated_map_files_end_in_a_map_or_a_named_error() {
    let dir = std::env::temp_dir().join(format!("uvbot-map-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut good = GridMap::new(0.05, [-0.5, -0.5], 40, 30, Occupancy::Free);
    for i in 0..40 {
        good.cells[i] = Occupancy::Occupied;
    }
    let yaml = ros::write(&good, &dir, "map").unwrap();
    let pgm = std::fs::read(dir.join("map.pgm")).unwrap();
    assert!(ros::read(&yaml).is_ok());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut ok, mut refused, mut same) = (0, 0, 0);
    for case in 0..1500 {
        let (text, bytes) = if case % 2 == 0 {
            (mutate_yaml(&mut rng), pgm.clone())
        } else {
            let mut b = pgm.clone();
            for _ in 0..rng.random_range(1..6) {
                let at = rng.random_range(0..b.len().min(64));
                match rng.random_range(0..3) {
                    0 => b[at] = rng.random(),
                    1 => {
                        b.remove(at);
                    }
                    _ => b.insert(at, b"0123456789 \nP5#"[rng.random_range(0..15)]),
                }
            }
            (YAML.join("\n") + "\n", b)
        };
        std::fs::write(dir.join("map.yaml"), &text).unwrap();
        std::fs::write(dir.join("map.pgm"), &bytes).unwrap();
        match ros::read(&yaml) {
            Ok(m) => {
                ok += 1;
                // what was accepted is a map: a finite positive resolution,
                // a finite origin, as many cells as its size says, and the
                // extent a finite box
                assert!(
                    m.resolution_m.is_finite()
                        && m.resolution_m > 0.0
                        && m.origin_m.iter().all(|c| c.is_finite())
                        && m.width * m.height == m.cells.len()
                        && m.width > 0
                        && m.height > 0,
                    "case {case}: {} m, origin {:?}, {} × {}",
                    m.resolution_m,
                    m.origin_m,
                    m.width,
                    m.height
                );
                let far = m.center(m.width - 1, m.height - 1);
                assert!(far.iter().all(|c| c.is_finite()), "case {case}");
                // the image untouched, the YAML's image, sign and
                // thresholds as they were (each once, no mode): the cells
                // are the good map's
                let kept = |l: &str| text.lines().filter(|t| *t == l).count() == 1;
                let sets_cells = ["image", "negate", "occupied_thresh", "free_thresh", "mode"];
                let others = text
                    .lines()
                    .filter(|t| sets_cells.iter().any(|k| t.trim_start().starts_with(k)));
                if case % 2 == 0
                    && [YAML[0], YAML[3], YAML[4], YAML[5]].iter().all(|l| kept(l))
                    && others.count() == 4
                {
                    assert_eq!(m.cells, good.cells, "case {case}");
                    same += 1;
                }
            }
            Err(e) => {
                refused += 1;
                let msg = e.to_string();
                assert!(
                    msg.contains("map.yaml")
                        || msg.contains("map.pgm")
                        || msg.contains(dir.to_str().unwrap()),
                    "case {case}: {msg}"
                );
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(ok > 50 && refused > 500, "{ok} accepted, {refused} refused");
    assert!(same > 10, "{same} maps checked cell by cell");
}
