//! Objects given as point clouds (what `uvbot perceive` writes) against the same objects given as
//! boxes: the cloud's voxel solid holds the box, its samples sit just outside it, and it plans
//! like the box; bad cloud files are clear errors.
#![allow(clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use uvbot_plan::{plan, PlanSettings};

/// The five exposed faces of a `size` box standing at `centre` (no bottom), sampled every
/// `step` m at cell centres, as an ASCII PLY cloud with outward normals and cell areas.
fn box_cloud(size: [f64; 3], centre: [f64; 2], step: f64) -> String {
    let mut rows = Vec::new();
    let lo = [centre[0] - size[0] / 2.0, centre[1] - size[1] / 2.0, 0.0];
    for axis in 0..3 {
        for side in [0.0, 1.0] {
            if axis == 2 && side == 0.0 {
                continue; // standing on the floor
            }
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let (nu, nv) = (
                (size[u] / step).round() as usize,
                (size[v] / step).round() as usize,
            );
            let area = (size[u] / nu as f64) * (size[v] / nv as f64);
            for a in 0..nu {
                for b in 0..nv {
                    let mut p = lo;
                    p[axis] += side * size[axis];
                    p[u] += (a as f64 + 0.5) * size[u] / nu as f64;
                    p[v] += (b as f64 + 0.5) * size[v] / nv as f64;
                    let mut n = [0.0; 3];
                    n[axis] = 2.0 * side - 1.0;
                    rows.push((p, n, area));
                }
            }
        }
    }
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nproperty float area\nend_header\n",
        rows.len()
    );
    for (p, n, a) in rows {
        writeln!(
            s,
            "{} {} {} {} {} {} {}",
            p[0], p[1], p[2], n[0], n[1], n[2], a
        )
        .unwrap();
    }
    s
}

const ROOM: &str = "name = \"cloud-room\"\n[room]\nfloor_polygon_m = [[0,0],[4,0],[4,3.5],[0,3.5]]\nheight_m = 2.6\n\
                    [sampling]\npoints_per_m2 = 300\nseed = 1\n";

fn scene_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("uvbot-cloud-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn parse(dir: &Path, objects: &str) -> Result<uvbot_scene::Scene, uvbot_scene::SceneError> {
    let text = format!("{ROOM}{objects}");
    std::fs::write(dir.join("scene.toml"), &text).unwrap();
    uvbot_scene::load_scene(&dir.join("scene.toml"))
}

#[test]
fn a_table_given_as_a_cloud_plans_like_the_table_as_a_box() {
    let dir = scene_dir("table");
    let size = [0.9, 0.6, 0.75];
    std::fs::write(dir.join("table.ply"), box_cloud(size, [2.0, 1.75], 0.01)).unwrap();
    let as_box = parse(
        &dir,
        "[[objects]]\nid = \"table\"\nclass = \"table\"\nposition_m = [2.0, 1.75, 0]\n\
         geometry = { type = \"box\", size_m = [0.9, 0.6, 0.75] }\n",
    )
    .unwrap();
    let as_cloud = parse(
        &dir,
        "[[objects]]\nid = \"table\"\nclass = \"table\"\nposition_m = [0, 0, 0]\n\
         geometry = { type = \"cloud\", file = \"table.ply\", voxel_m = 0.02 }\n",
    )
    .unwrap();
    let obj = &as_cloud.objects[0];
    let uvbot_scene::Shape::Cloud {
        samples, voxels, ..
    } = &obj.shape
    else {
        panic!("not a cloud")
    };
    // the solid: the cubes the surface passes through; the samples just outside them
    assert!(voxels.contains(&uvbot_core::Point3::new(2.0, 1.75, 0.745)));
    for s in samples.iter() {
        assert!(
            !voxels.contains(&s.position_m),
            "a sample left inside the solid"
        );
        assert!(
            obj.contains_inflated(&s.position_m, 0.002),
            "a sample {} more than 2 mm off the solid",
            s.position_m
        );
    }
    let exposed = 0.9 * 0.6 + 2.0 * 0.75 * (0.9 + 0.6);
    let area: f64 = samples.iter().map(|s| s.area_m2).sum();
    assert!(
        (area - exposed).abs() < 1e-6,
        "{area} m² of samples for {exposed}"
    );

    let settings = PlanSettings::default();
    let (pb, pc) = (
        plan(&as_box, &settings, &()).unwrap(),
        plan(&as_cloud, &settings, &()).unwrap(),
    );
    let (nb, nc) = (pb.points.points.len() as f64, pc.points.points.len() as f64);
    assert!(
        (nc - nb).abs() <= 0.15 * nb,
        "{nc} cloud points against {nb} box points"
    );
    let met = |p: &uvbot_plan::Plan| {
        1.0 - p.solution.unreachable_rows.len() as f64 / p.points.points.len() as f64
    };
    assert!(
        met(&pc) >= met(&pb) - 0.1,
        "cloud {:.3} of points met, box {:.3}",
        met(&pc),
        met(&pb)
    );
    let (tb, tc) = (pb.solution.total_s, pc.solution.total_s);
    assert!(
        tc > 0.0 && (tc - tb).abs() <= 0.35 * tb,
        "UV time: cloud {tc:.0} s, box {tb:.0} s"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_clouds_are_clear_errors() {
    let dir = scene_dir("bad");
    let obj = |file: &str, extra: &str| {
        format!(
            "[[objects]]\nid = \"c\"\nclass = \"chair\"\nposition_m = [0, 0, 0]\n{extra}\
             geometry = {{ type = \"cloud\", file = \"{file}\", voxel_m = 0.02 }}\n"
        )
    };
    let e = parse(&dir, &obj("missing.ply", ""))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("missing.ply") && e.contains("no such file"),
        "{e}"
    );
    std::fs::write(
        dir.join("no-area.ply"),
        box_cloud([0.4, 0.4, 0.4], [2.0, 1.5], 0.05)
            .replace("property float area\n", "")
            .replace(" 0.0025\n", "\n"),
    )
    .unwrap();
    let e = parse(&dir, &obj("no-area.ply", ""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no finite `area`"), "{e}");
    std::fs::write(
        dir.join("ok.ply"),
        box_cloud([0.4, 0.4, 0.4], [2.0, 1.5], 0.05),
    )
    .unwrap();
    let e = parse(&dir, &obj("ok.ply", "yaw_deg = 30\n"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("yaw_deg") && e.contains("room coordinates"),
        "{e}"
    );
    let e = parse(
        &dir,
        &obj("ok.ply", "").replace("voxel_m = 0.02", "voxel_m = -1"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("voxel_m"), "{e}");
    assert!(parse(&dir, &obj("ok.ply", "")).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}
