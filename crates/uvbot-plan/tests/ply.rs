//! The dose cloud `points.ply`: read back byte by byte here (not by the
//! crate that wrote it), it holds every surface point with the position,
//! normal, planned dose, target, status and object of `points.csv`.
#![allow(clippy::unwrap_used)]

use uvbot_plan::{output, plan, PlanSettings};

#[test]
fn the_ply_holds_every_point_as_points_csv_does() {
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 40.0;
    let settings = PlanSettings::default();
    let p = plan(&scene, &settings, &()).unwrap();
    let summary = output::summarize(&scene, &p, settings.dose.relative_drop);
    let dir = std::env::temp_dir().join(format!("uvbot-ply-{}", std::process::id()));
    output::write_plan(&scene, &p, &summary, &dir).unwrap();
    let bytes = std::fs::read(dir.join("points.ply")).unwrap();
    let end = b"end_header\n";
    let h = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let header = std::str::from_utf8(&bytes[..h]).unwrap();
    assert!(
        header.starts_with("ply\nformat binary_little_endian 1.0\n"),
        "{header}"
    );
    let n = p.points.points.len();
    assert!(
        header.contains(&format!("element vertex {n}\n")),
        "{header}"
    );
    let props: Vec<&str> = header
        .lines()
        .filter_map(|l| l.strip_prefix("property "))
        .collect();
    assert_eq!(
        props,
        [
            "float x",
            "float y",
            "float z",
            "float nx",
            "float ny",
            "float nz",
            "float dose_mj_per_cm2",
            "float target_mj_per_cm2",
            "uchar status",
            "int object",
            "uchar hotspot",
            "uchar red",
            "uchar green",
            "uchar blue"
        ]
    );
    let rec = 8 * 4 + 1 + 4 + 4;
    assert_eq!(bytes.len() - h, n * rec);
    let csv = std::fs::read_to_string(dir.join("points.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), n);
    let f32_at = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as f64;
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for (k, row) in rows.iter().enumerate() {
        let o = h + k * rec;
        for (j, col) in [0, 1, 2, 3, 4, 5].iter().enumerate() {
            let want: f64 = row[*col].parse().unwrap();
            assert!(
                (f32_at(o + 4 * j) - want).abs() < 1e-4,
                "point {k} field {j}"
            );
        }
        let dose = f32_at(o + 24);
        let want: f64 = row[10].parse().unwrap();
        assert!(
            (dose - want).abs() <= 1e-3 + 1e-5 * want,
            "point {k}: {dose} vs {want}"
        );
        let target: f64 = row[9].parse().unwrap();
        assert!((f32_at(o + 28) - target).abs() < 1e-4);
        let status = bytes[o + 32];
        let want = match row[11] {
            "met" => 0,
            "short" => 1,
            _ => 2,
        };
        assert_eq!(status, want, "point {k}");
        let object = i32::from_le_bytes(bytes[o + 33..o + 37].try_into().unwrap());
        assert_eq!(scene.objects[object as usize].id, row[7]);
        lo = lo.min(dose);
        hi = hi.max(dose);
    }
    assert!(lo >= 0.0 && hi > 22.0, "dose range {lo}–{hi}");
    let _ = std::fs::remove_dir_all(&dir);
}
