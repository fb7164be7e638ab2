#![allow(clippy::unwrap_used)]
//! Mesh objects as they are: point queries against the real triangles
//! (parry's BVH), closed meshes with an inside, against closed forms; the
//! scanned-like meshes of the synth module; a meshed built-in room loads.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_core::{Isometry3, Point3, Vector3};
use uvbot_scene::synth::{box_grid, cylinder_grid, meshed, MeshedSettings};
use uvbot_scene::{MeshGeometry, Object, Shape};

fn mesh_object(tris: Vec<[Point3; 3]>) -> Object {
    Object::new(
        "m".into(),
        "table".into(),
        true,
        true,
        Isometry3::identity(),
        Shape::Mesh {
            file: "m.obj".into(),
        },
        tris,
    )
}

/// Distance from a point to the solid box `|x| ≤ hx, |y| ≤ hy, 0 ≤ z ≤ h`
/// (0 inside): the closed form.
fn box_distance(p: &Point3, hx: f64, hy: f64, h: f64) -> f64 {
    let dx = (p.x.abs() - hx).max(0.0);
    let dy = (p.y.abs() - hy).max(0.0);
    let dz = (-p.z).max(p.z - h).max(0.0);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// Signed volume of a closed triangle surface (divergence theorem).
fn volume(tris: &[[Point3; 3]]) -> f64 {
    tris.iter()
        .map(|t| t[0].coords.dot(&t[1].coords.cross(&t[2].coords)) / 6.0)
        .sum()
}

#[test]
fn a_meshed_box_answers_like_the_solid_box_on_random_points() {
    let size = [1.2, 0.7, 0.45];
    let (hx, hy, h) = (0.6, 0.35, 0.45);
    let tris = box_grid(size, 0.1);
    assert!(
        (volume(&tris) - 1.2 * 0.7 * 0.45).abs() < 1e-9,
        "outward winding"
    );
    let object = mesh_object(tris);
    let geometry = object.mesh_geometry().unwrap();
    assert!(geometry.closed);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut inside = 0;
    let mut near = 0;
    for _ in 0..4_000 {
        let p = Point3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-0.8..0.8),
            rng.random_range(-0.4..0.9),
        );
        let margin = rng.random_range(0.0..0.2);
        let d = box_distance(&p, hx, hy, h);
        let on_face = (p.x.abs() - hx)
            .abs()
            .min((p.y.abs() - hy).abs())
            .min(p.z.abs())
            .min((p.z - h).abs());
        // away from the faces and from the margin's edge, the answer is exact
        if on_face < 1e-6 || (d - margin).abs() < 1e-6 {
            continue;
        }
        let expected = if d == 0.0 { true } else { d < margin };
        assert_eq!(
            object.contains_inflated(&p, margin),
            expected,
            "{p} margin {margin} distance {d}"
        );
        assert_eq!(object.contains(&p), d == 0.0, "{p}");
        inside += usize::from(d == 0.0);
        near += usize::from(d > 0.0 && d < margin);
    }
    assert!(inside > 300 && near > 300, "{inside} inside, {near} near");
}

#[test]
fn a_cylinder_grid_is_closed_with_its_prism_volume() {
    let (r, h) = (0.3, 0.8);
    let tris = cylinder_grid(r, h, 0.05);
    // the polygonal prism: n sides around
    let around = tris
        .iter()
        .filter(|t| t.iter().all(|v| v.z == h) && t.iter().any(|v| v.x == 0.0 && v.y == 0.0))
        .count();
    let prism = 0.5 * around as f64 * r * r * (std::f64::consts::TAU / around as f64).sin() * h;
    assert!(
        (volume(&tris) - prism).abs() < 1e-9,
        "{} vs {prism}",
        volume(&tris)
    );
    let g = MeshGeometry::new(&tris).unwrap();
    assert!(g.closed);
    assert!(g.within(&Point3::new(0.1, 0.05, 0.4), 0.0));
    assert!(!g.within(&Point3::new(0.35, 0.0, 0.4), 0.04));
    assert!(g.within(&Point3::new(0.35, 0.0, 0.4), 0.06));
}

#[test]
fn an_open_mesh_has_no_inside_but_keeps_its_margin() {
    let mut tris = box_grid([1.0, 1.0, 1.0], 0.25);
    // take the top away: a tub
    tris.retain(|t| !t.iter().all(|v| v.z == 1.0));
    let object = mesh_object(tris);
    assert!(!object.mesh_geometry().unwrap().closed);
    let centre = Point3::new(0.0, 0.0, 0.5);
    assert!(!object.contains(&centre));
    assert!(!object.contains_inflated(&centre, 0.3));
    assert!(object.contains_inflated(&Point3::new(0.45, 0.0, 0.5), 0.1));
    assert!(object.contains_inflated(&Point3::new(0.0, 0.0, -0.05), 0.1));
    assert!(!object.contains_inflated(&Point3::new(0.0, 0.0, 1.05), 0.04));
}

#[test]
fn bounds_are_the_triangles_extent() {
    let tris = box_grid([2.0, 1.0, 0.5], 0.3);
    let pose = Isometry3::new(Vector3::new(3.0, 2.0, 0.0), Vector3::z() * 0.3);
    let world: Vec<[Point3; 3]> = tris.iter().map(|t| t.map(|v| pose * v)).collect();
    let object = Object::new(
        "b".into(),
        "bed".into(),
        false,
        true,
        pose,
        Shape::Box {
            size_m: Vector3::new(2.0, 1.0, 0.5),
        },
        world.clone(),
    );
    let (lo, hi) = object.bounds();
    for k in 0..3 {
        let min = world
            .iter()
            .flatten()
            .map(|v| v[k])
            .fold(f64::INFINITY, f64::min);
        let max = world
            .iter()
            .flatten()
            .map(|v| v[k])
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!((lo[k], hi[k]), (min, max));
    }
}

#[test]
fn the_meshed_clinic_loads_with_every_object_a_closed_mesh() {
    let source = uvbot_scene::builtin_source("clinic-room").unwrap();
    let file: uvbot_scene::format::SceneFile = toml::from_str(source).unwrap();
    let dir = std::env::temp_dir().join(format!("uvbot-meshed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let settings = MeshedSettings {
        edge_m: 0.08,
        noise_m: 0.003,
        seed: 5,
        ..Default::default()
    };
    let (meshed_file, triangles) = meshed(&file, &dir, &settings).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, toml::to_string(&meshed_file).unwrap()).unwrap();
    let scene = uvbot_scene::load_scene(&path).unwrap();
    let primitive = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    assert_eq!(scene.objects.len(), primitive.objects.len());
    let total: usize = scene.objects.iter().map(|o| o.triangles.len()).sum();
    assert_eq!(total, triangles);
    for (m, p) in scene.objects.iter().zip(&primitive.objects) {
        assert!(m.mesh_geometry().unwrap().closed, "{}", m.id);
        // the same solid within the noise
        let (lo, hi) = m.bounds();
        let (plo, phi) = p.bounds();
        for k in 0..3 {
            assert!(
                (lo[k] - plo[k]).abs() <= 0.0031 && (hi[k] - phi[k]).abs() <= 0.0031,
                "{}",
                m.id
            );
        }
        assert!(
            (m.area_m2() - p.area_m2()).abs() < 0.05 * p.area_m2(),
            "{}",
            m.id
        );
    }
    // same seed, same files
    let again = dir.join("again");
    std::fs::create_dir_all(&again).unwrap();
    meshed(&file, &again, &settings).unwrap();
    for o in &file.objects {
        let name = format!("{}.obj", o.id);
        assert_eq!(
            std::fs::read(dir.join(&name)).unwrap(),
            std::fs::read(again.join(&name)).unwrap()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_winding_is_repaired_outward_on_many_seeded_meshes() {
    for seed in 0..20u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let size = [
            rng.random_range(0.2..2.0),
            rng.random_range(0.2..2.0),
            rng.random_range(0.2..2.0),
        ];
        let mut tris = box_grid(size, 0.15);
        // some faces turned at random; every other mesh wound inward
        let inward = seed % 2 == 1;
        let mut wrong = 0;
        for t in &mut tris {
            let flip = rng.random_bool(0.3) != inward;
            if flip {
                t.swap(1, 2);
            }
            wrong += usize::from(flip);
        }
        let object = mesh_object(tris);
        assert_eq!(object.faces_turned(), wrong, "seed {seed}");
        let v = volume(&object.triangles);
        assert!(
            (v - size[0] * size[1] * size[2]).abs() < 1e-9,
            "seed {seed}: {v}"
        );
        // every face outward: its normal points away from the box's middle
        let mid = Point3::new(0.0, 0.0, 0.5 * size[2]);
        for t in &object.triangles {
            let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
            let c = Point3::from((t[0].coords + t[1].coords + t[2].coords) / 3.0);
            assert!(n.dot(&(c - mid)) > 0.0, "seed {seed}");
        }
    }
}
