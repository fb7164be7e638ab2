#![allow(clippy::unwrap_used)]
//! Sweep patches grown from a mesh's own surface match the faces of the
//! solid it was meshed from, clean or with scanner-like noise.

use uvbot_arm::patches::{mesh_samples, surface_patches, PatchSettings};
use uvbot_arm::sweep::Patch;
use uvbot_core::{Isometry3, Point3, Vector3};
use uvbot_scene::synth::box_grid;
use uvbot_scene::{Object, Shape};

fn object(tris: Vec<[Point3; 3]>, pose: Isometry3) -> Object {
    let world = tris.iter().map(|t| t.map(|v| pose * v)).collect();
    Object::new(
        "bed".into(),
        "bed".into(),
        false,
        true,
        pose,
        Shape::Mesh {
            file: "bed.obj".into(),
        },
        world,
    )
}

/// The six faces of a box `size` standing on its pose's origin: centre,
/// normal, longer and shorter extent (the closed form).
fn faces(size: [f64; 3], pose: &Isometry3) -> Vec<(Point3, Vector3, f64, f64)> {
    let mut out = Vec::new();
    for k in 0..3 {
        for sign in [1.0, -1.0] {
            let mut c = Vector3::new(0.0, 0.0, 0.5 * size[2]);
            c[k] += sign * 0.5 * size[k];
            let mut n = Vector3::zeros();
            n[k] = sign;
            let (a, b) = (size[(k + 1) % 3], size[(k + 2) % 3]);
            out.push((
                pose * Point3::from(c),
                pose.rotation * n,
                a.max(b),
                a.min(b),
            ));
        }
    }
    out
}

fn matches(patches: &[Patch], size: [f64; 3], pose: &Isometry3, tol_m: f64, tol_deg: f64) {
    assert_eq!(patches.len(), 6, "{patches:#?}");
    for (c, n, long, short) in faces(size, pose) {
        let p = patches
            .iter()
            .find(|p| p.normal.dot(&n) > tol_deg.to_radians().cos())
            .unwrap_or_else(|| panic!("no patch facing {n}"));
        assert!((p.center - c).norm() < tol_m, "{} vs {c}", p.center);
        assert!((p.len_u_m - long).abs() < tol_m, "{} vs {long}", p.len_u_m);
        assert!(
            (p.len_v_m - short).abs() < tol_m,
            "{} vs {short}",
            p.len_v_m
        );
        assert!(p.u.dot(&n).abs() < 0.02 && p.v.dot(&n).abs() < 0.02);
        assert!((p.u.cross(&p.v) - p.normal).norm() < 1e-9);
    }
}

#[test]
fn a_meshed_box_gives_its_six_faces() {
    let size = [2.0, 0.9, 0.55];
    let pose = Isometry3::new(Vector3::new(3.0, 1.5, 0.0), Vector3::z() * 0.4);
    let obj = object(box_grid(size, 0.1), pose);
    let samples = mesh_samples(&obj.triangles, 0.02);
    let area: f64 = samples.iter().map(|s| s.area_m2).sum();
    assert!((area - obj.area_m2()).abs() < 1e-9 * area);
    matches(
        &surface_patches(&samples, &PatchSettings::default()),
        size,
        &pose,
        // the extent's padding of half a sample cell is approximate
        0.003,
        0.01,
    );
}

#[test]
fn a_noisy_scanned_box_still_gives_its_six_faces() {
    use rand::{Rng, SeedableRng};
    let size = [1.2, 0.6, 0.75];
    let pose = Isometry3::new(Vector3::new(1.0, 2.0, 0.0), Vector3::z() * -1.1);
    for seed in 0..5 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        // every vertex moved by up to 3 mm per axis, shared vertices alike
        let mut moved = std::collections::HashMap::new();
        let tris: Vec<[Point3; 3]> = box_grid(size, 0.06)
            .iter()
            .map(|t| {
                t.map(|v| {
                    let key = [v.x, v.y, v.z].map(|c| (c * 1e6).round() as i64);
                    *moved.entry(key).or_insert_with(|| {
                        v + Vector3::new(
                            rng.random_range(-0.003..0.003),
                            rng.random_range(-0.003..0.003),
                            rng.random_range(-0.003..0.003),
                        )
                    })
                })
            })
            .collect();
        let obj = object(tris, pose);
        let patches = surface_patches(
            &mesh_samples(&obj.triangles, 0.02),
            &PatchSettings::default(),
        );
        matches(&patches, size, &pose, 0.012, 3.0);
    }
}

/// A scan far finer than the sweep needs (here 1.1·10⁶ triangles of
/// 1.4 mm) still gives its six faces, and in bounded work: the samples are
/// thinned to 1 cm cells before regions grow (a 1 002 252-triangle room-mesh
/// part hung past 180 s growing over each sample's ~4 000 neighbours).
#[test]
fn a_box_of_a_million_triangles_gives_its_six_faces() {
    let size = [0.6, 0.4, 0.3];
    let pose = Isometry3::new(Vector3::new(1.0, 1.0, 0.0), Vector3::z() * 0.3);
    let obj = object(box_grid(size, 0.0014), pose);
    assert!(obj.triangles.len() > 1_000_000, "{}", obj.triangles.len());
    let samples = mesh_samples(&obj.triangles, 0.02);
    assert_eq!(samples.len(), obj.triangles.len());
    let patches = surface_patches(&samples, &PatchSettings::default());
    // the thinned cells at the faces' edges are partial, so the half-cell
    // padding may overshoot by up to a cell (1 cm)
    matches(&patches, size, &pose, 0.01, 0.01);
}
