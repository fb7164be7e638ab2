#![allow(clippy::unwrap_used)]
//! The grid, its distance field and the footprint test against brute force;
//! ROS map files round trip and bad ones are refused with file and line.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_map::{ros, DistanceField, Footprint, GridMap, MapError, Occupancy, RasterSettings};

fn random_map(rng: &mut ChaCha8Rng, w: usize, h: usize, p_occ: f64) -> GridMap {
    let mut m = GridMap::new(
        0.05,
        [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)],
        w,
        h,
        Occupancy::Free,
    );
    for c in &mut m.cells {
        let u: f64 = rng.random();
        if u < p_occ {
            *c = Occupancy::Occupied;
        } else if u < p_occ * 1.2 {
            *c = Occupancy::Unknown;
        }
    }
    m
}

#[test]
fn distance_field_matches_brute_force() {
    // the map's outside counts as an obstacle: brute force over the blocked
    // cells and a ring of blocked cells just outside the map
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut by_obstacle, mut cells) = (0usize, 0usize);
    for case in 0..60 {
        let (w, h) = (rng.random_range(1..80), rng.random_range(1..80));
        let p = [0.001, 0.003, 0.01, 0.05, 0.3][case % 5];
        let mut m = random_map(&mut rng, w, h, p);
        if case % 5 == 0 {
            m.cells[0] = Occupancy::Occupied;
        }
        let f = DistanceField::new(&m);
        let (wi, hi) = (w as i64, h as i64);
        let blocked: Vec<(i64, i64)> = (0..hi)
            .flat_map(|j| (0..wi).map(move |i| (i, j)))
            .filter(|&(i, j)| !m.is_free(i as usize, j as usize))
            .collect();
        let ring: Vec<(i64, i64)> = (-1..=wi)
            .flat_map(|i| [(i, -1), (i, hi)])
            .chain((0..hi).flat_map(|j| [(-1, j), (wi, j)]))
            .collect();
        let nearest = |set: &[(i64, i64)], i: i64, j: i64| {
            set.iter()
                .map(|&(a, b)| (((a - i).pow(2) + (b - j).pow(2)) as f64).sqrt())
                .fold(f64::INFINITY, f64::min)
                * m.resolution_m
        };
        for j in 0..hi {
            for i in 0..wi {
                let (inner, outer) = (nearest(&blocked, i, j), nearest(&ring, i, j));
                let want = inner.min(outer);
                let got = f.at(i as usize, j as usize);
                assert!(
                    (got - want).abs() < 1e-9,
                    "case {case} cell ({i},{j}): {got} vs {want}"
                );
                cells += 1;
                if inner < outer {
                    by_obstacle += 1;
                }
            }
        }
    }
    // most cells are decided by an obstacle inside the map, not by its edge
    assert!(by_obstacle * 2 > cells, "{by_obstacle} of {cells}");
}

/// Whether two convex polygons (counter-clockwise corners) meet, by
/// brute geometry: a corner of one inside the other, or two edges that
/// cross.
fn polygons_meet(p: &[[f64; 2]], q: &[[f64; 2]]) -> bool {
    let inside = |poly: &[[f64; 2]], [x, y]: [f64; 2]| {
        (0..poly.len()).all(|k| {
            let ([ax, ay], [bx, by]) = (poly[k], poly[(k + 1) % poly.len()]);
            (bx - ax) * (y - ay) - (by - ay) * (x - ax) >= 0.0
        })
    };
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let edges_cross = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]| {
        cross(a, b, c) * cross(a, b, d) <= 0.0 && cross(c, d, a) * cross(c, d, b) <= 0.0
    };
    p.iter().any(|&c| inside(q, c))
        || q.iter().any(|&c| inside(p, c))
        || (0..p.len()).any(|i| {
            (0..q.len())
                .any(|j| edges_cross(p[i], p[(i + 1) % p.len()], q[j], q[(j + 1) % q.len()]))
        })
}

/// The footprint test without the distance-field shortcuts or the
/// separating axes: the chassis rectangle against every blocked cell's
/// square.
fn collides_brute(fp: &Footprint, m: &GridMap, x: f64, y: f64, yaw: f64) -> bool {
    let (hl, hw) = (0.5 * fp.length_m, 0.5 * fp.width_m);
    let (s, c) = yaw.sin_cos();
    let rect: Vec<[f64; 2]> = [(hl, -hw), (hl, hw), (-hl, hw), (-hl, -hw)]
        .iter()
        .map(|(a, b)| [x + c * a - s * b, y + s * a + c * b])
        .collect();
    // every corner must be on the map
    if rect.iter().any(|p| m.cell_of(p[0], p[1]).is_none()) {
        return true;
    }
    let h = 0.5 * m.resolution_m;
    for j in 0..m.height {
        for i in 0..m.width {
            if m.is_free(i, j) {
                continue;
            }
            let [px, py] = m.center(i, j);
            let square = [
                [px - h, py - h],
                [px + h, py - h],
                [px + h, py + h],
                [px - h, py + h],
            ];
            if polygons_meet(&rect, &square) {
                return true;
            }
        }
    }
    false
}

#[test]
fn footprint_test_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let fp = Footprint {
        length_m: 0.8,
        width_m: 0.6,
    };
    let mut edge_cases = 0;
    for _ in 0..20 {
        let p = rng.random_range(0.0..0.01);
        let m = random_map(&mut rng, 80, 80, p);
        let f = DistanceField::new(&m);
        for _ in 0..300 {
            let x = m.origin_m[0] + rng.random_range(0.0..4.0);
            let y = m.origin_m[1] + rng.random_range(0.0..4.0);
            let yaw = rng.random_range(-3.2..3.2);
            let fast = fp.collides(&m, &f, x, y, yaw);
            let slow = collides_brute(&fp, &m, x, y, yaw);
            let interior = [x - m.origin_m[0], y - m.origin_m[1]]
                .iter()
                .all(|v| (0.6..3.4).contains(v));
            if interior {
                assert_eq!(fast, slow, "({x},{y},{yaw})");
            } else {
                // at the map's edge the bounding-box test may only be stricter
                assert!(fast || !slow, "({x},{y},{yaw})");
                edge_cases += 1;
            }
        }
    }
    assert!(edge_cases > 100);
}

#[test]
fn ros_files_round_trip() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let m = random_map(&mut rng, 37, 23, 0.2);
    let dir = tempdir("roundtrip");
    let yaml = ros::write(&m, &dir, "map").unwrap();
    let back = ros::read(&yaml).unwrap();
    assert_eq!(back.width, m.width);
    assert_eq!(back.height, m.height);
    assert_eq!(back.cells, m.cells);
    assert!((back.resolution_m - m.resolution_m).abs() < 1e-12);
    assert!((back.origin_m[0] - m.origin_m[0]).abs() < 1e-12);
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("uvbot-map-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bad_yaml(name: &str, yaml: &str) -> MapError {
    let dir = tempdir(name);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    ros::write(&random_map(&mut rng, 5, 4, 0.2), &dir, "good").unwrap();
    let p = dir.join("map.yaml");
    std::fs::write(&p, yaml).unwrap();
    ros::read(&p).unwrap_err()
}

#[test]
fn malformed_map_files_are_refused_with_file_and_line() {
    let good = "image: good.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n";
    let cases: &[(&str, String, usize, &str)] = &[
        ("unknown", format!("{good}colour: red\n"), 7, "colour"),
        (
            "type",
            good.replace("resolution: 0.05", "resolution: fine"),
            2,
            "resolution",
        ),
        (
            "negres",
            good.replace("resolution: 0.05", "resolution: -0.05"),
            2,
            "resolution",
        ),
        (
            "thresh",
            good.replace("free_thresh: 0.25", "free_thresh: 0.7"),
            6,
            "free_thresh",
        ),
        (
            "range",
            good.replace("occupied_thresh: 0.65", "occupied_thresh: 1.5"),
            5,
            "occupied_thresh",
        ),
        (
            "yaw",
            good.replace("[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.5]"),
            3,
            "yaw",
        ),
        (
            "missing",
            good.replace("resolution: 0.05\n", ""),
            0,
            "resolution",
        ),
        // a metre per cell: coarser than the chassis (it made the Towerbot's loop endless)
        (
            "coarse",
            good.replace("resolution: 0.05", "resolution: 1.0"),
            2,
            "resolution",
        ),
        // the image is the folder the YAML is in
        ("folder", good.replace("good.pgm", "."), 1, "a folder"),
    ];
    for (name, text, line, word) in cases {
        let e = bad_yaml(name, text);
        let msg = e.to_string();
        assert!(msg.contains("map.yaml"), "{name}: {msg}");
        assert!(msg.contains(word), "{name}: {msg}");
        if *line > 0 {
            assert!(msg.contains(&format!("map.yaml:{line}:")), "{name}: {msg}");
        }
    }
    // an image that is missing, or not an image
    let e = bad_yaml("noimage", &good.replace("good.pgm", "nothere.pgm"));
    assert!(e.to_string().contains("nothere.pgm"), "{e}");
    // the OS error once, not twice
    assert_eq!(e.to_string().matches("os error").count(), 1, "{e}");
    // not UTF-8: the line of the bad byte
    let dir = tempdir("utf8");
    let mut bytes = good.as_bytes().to_vec();
    bytes[good.find("negate").unwrap()] = 0xff;
    std::fs::write(dir.join("map.yaml"), bytes).unwrap();
    let e = ros::read(&dir.join("map.yaml")).unwrap_err().to_string();
    assert!(e.contains("map.yaml:4:") && e.contains("UTF-8"), "{e}");
    let dir = tempdir("garbage");
    std::fs::write(dir.join("g.pgm"), b"P5\n10 10\n255\nshort").unwrap();
    std::fs::write(dir.join("map.yaml"), good.replace("good.pgm", "g.pgm")).unwrap();
    let e = ros::read(&dir.join("map.yaml")).unwrap_err();
    assert!(e.to_string().contains("g.pgm"), "{e}");
}

#[test]
fn built_in_rooms_rasterize_soundly() {
    for name in uvbot_scene::BUILTIN_NAMES {
        let scene = uvbot_scene::builtin(name).unwrap().unwrap();
        let s = RasterSettings::for_scene(&scene);
        let m = GridMap::from_scene(&scene, &s).unwrap();
        let r = m.resolution_m;
        let mut free = 0;
        for j in 0..m.height {
            for i in 0..m.width {
                let [x, y] = m.center(i, j);
                let under_object = scene.objects.iter().any(|o| {
                    let (lo, hi) = o.bounds();
                    lo.z < s.block_below_m
                        && x >= lo.x - r
                        && x <= hi.x + r
                        && y >= lo.y - r
                        && y <= hi.y + r
                });
                let in_floor = scene.floor_contains(x, y);
                if m.is_free(i, j) {
                    free += 1;
                    assert!(in_floor, "{name}: free cell outside the floor at ({x},{y})");
                    // boxes and cylinders fill their bounding boxes' cores
                    let inside_core = scene.objects.iter().any(|o| {
                        let (lo, hi) = o.bounds();
                        lo.z < s.block_below_m
                            && matches!(o.shape, uvbot_scene::Shape::Box { .. })
                            && x > lo.x
                            && x < hi.x
                            && y > lo.y
                            && y < hi.y
                    });
                    assert!(
                        !inside_core,
                        "{name}: free cell under an object at ({x},{y})"
                    );
                } else if in_floor && !under_object {
                    // occupied only near the floor's edge
                    assert!(
                        !scene.floor_contains(x - r, y)
                            || !scene.floor_contains(x + r, y)
                            || !scene.floor_contains(x, y - r)
                            || !scene.floor_contains(x, y + r),
                        "{name}: occupied cell in open floor at ({x},{y})"
                    );
                }
            }
        }
        assert!(free > 1000, "{name}: {free} free cells");
    }
}

/// The area of `poly` inside the axis-aligned square `[x0, x1] × [y0, y1]`:
/// the polygon clipped by the square's four sides (Sutherland–Hodgman,
/// exact for a convex clip window whatever the polygon), by the shoelace.
fn area_in_square(poly: &[[f64; 2]], x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let mut pts = poly.to_vec();
    let sides: [(usize, f64, bool); 4] =
        [(0, x0, true), (0, x1, false), (1, y0, true), (1, y1, false)];
    for (axis, at, keep_above) in sides {
        let inside = |p: &[f64; 2]| {
            if keep_above {
                p[axis] >= at
            } else {
                p[axis] <= at
            }
        };
        let mut out = Vec::new();
        for k in 0..pts.len() {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            if inside(&a) {
                out.push(a);
            }
            if inside(&a) != inside(&b) {
                let t = (at - a[axis]) / (b[axis] - a[axis]);
                out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        pts = out;
        if pts.is_empty() {
            return 0.0;
        }
    }
    0.5 * (0..pts.len())
        .map(|k| {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        .abs()
}

/// A cell of the planning map is free exactly where its square lies wholly
/// on the floor: on seeded star-shaped floors (5–12 corners at random
/// angles and radii, so corners poke into cells anywhere), against the area
/// of the floor clipped to each cell's square.
#[test]
fn floor_cells_are_free_only_where_their_square_is_on_the_floor() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut free, mut cut) = (0, 0);
    for _ in 0..20 {
        let n = rng.random_range(5..=12);
        let mut angles: Vec<f64> = (0..n)
            .map(|_| rng.random_range(0.0..std::f64::consts::TAU))
            .collect();
        angles.sort_by(f64::total_cmp);
        let poly: Vec<[f64; 2]> = angles
            .iter()
            .map(|a| {
                let r = rng.random_range(1.5..3.0);
                [3.0 + r * a.cos(), 3.0 + r * a.sin()]
            })
            .collect();
        let corners: Vec<String> = poly
            .iter()
            .map(|p| format!("[{}, {}]", p[0], p[1]))
            .collect();
        let text = format!(
            "name = \"star\"\n[room]\nfloor_polygon_m = [{}]\nheight_m = 2.5\n",
            corners.join(", ")
        );
        let Ok(scene) = uvbot_scene::parse_scene(&text, "star.toml", std::path::Path::new("."))
        else {
            continue; // a self-touching draw
        };
        let m = GridMap::from_scene(&scene, &RasterSettings::for_scene(&scene)).unwrap();
        let h = 0.5 * m.resolution_m;
        let whole = m.resolution_m * m.resolution_m;
        for j in 0..m.height {
            for i in 0..m.width {
                let [x, y] = m.center(i, j);
                let a = area_in_square(&poly, x - h, x + h, y - h, y + h);
                if a > whole * (1.0 - 1e-9) {
                    assert!(m.is_free(i, j), "the cell at ({x}, {y}) lies on the floor");
                    free += 1;
                } else if a < whole * (1.0 - 1e-6) {
                    assert!(
                        !m.is_free(i, j),
                        "the cell at ({x}, {y}) is {:.4} off the floor",
                        1.0 - a / whole
                    );
                    cut += usize::from(a > 0.0 && scene.floor_contains(x, y));
                }
            }
        }
    }
    // cells whose centre is on the floor but not all of them: the ones the
    // old centre test called free
    assert!(free > 50_000 && cut > 1_000, "{free} free, {cut} cut");
}
