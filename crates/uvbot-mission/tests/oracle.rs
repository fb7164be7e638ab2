//! An oracle for the integrated plan, written apart from the planner: the
//! card doses of `cards.csv` recomputed from `plan.json` alone (segments'
//! poses and dwell times, stops' poses and times) by a simple line-source
//! integral — each tube cut into 16 Gauss–Legendre points, each point a
//! point source with its own cosine and its own shadow ray, the head's
//! motion over 5 Gauss–Legendre instants — with the tubes placed as the
//! README and the scene format describe them. Nothing is shared with the
//! planner but the scene reader and parry's ray cast.
#![allow(clippy::unwrap_used)]

use std::f64::consts::PI;

use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::TriMesh;
use serde_json::Value;
use uvbot_core::{Point3, Vector3};
use uvbot_plan::{output, plan_where, PlanSettings};

/// Gauss–Legendre nodes and weights on [−1, 1].
fn gauss(n: usize) -> Vec<(f64, f64)> {
    // Newton on the Legendre polynomial from the Chebyshev guesses
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

fn v3(v: &Value) -> Vector3 {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

/// The scene's triangles for shadow rays, and the nodes along a tube.
struct Shadows(TriMesh, Vec<(f64, f64)>);

impl Shadows {
    fn new(scene: &uvbot_scene::Scene) -> Shadows {
        let mut tris: Vec<[Point3; 3]> = scene
            .objects
            .iter()
            .flat_map(|o| o.triangles.iter().copied())
            .collect();
        let f = &scene.floor_polygon_m;
        for i in 0..f.len() {
            let (a, b) = (f[i], f[(i + 1) % f.len()]);
            let h = scene.height_m;
            let p = |c: [f64; 2], z: f64| Point3::new(c[0], c[1], z);
            tris.push([p(a, 0.0), p(b, 0.0), p(b, h)]);
            tris.push([p(a, 0.0), p(b, h), p(a, h)]);
        }
        let vertices = tris
            .iter()
            .flatten()
            .map(|v| parry3d_f64::math::Vector::new(v.x, v.y, v.z))
            .collect();
        let indices = (0..tris.len() as u32)
            .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
            .collect();
        Shadows(TriMesh::new(vertices, indices).unwrap(), gauss(16))
    }

    fn clear(&self, from: &Point3, to: &Point3) -> bool {
        let d = to - from;
        let ray = Ray::new(
            parry3d_f64::math::Vector::new(from.x, from.y, from.z),
            parry3d_f64::math::Vector::new(d.x, d.y, d.z),
        );
        !self.0.intersects_local_ray(&ray, 1.0 - 1e-9)
    }
}

/// Irradiance of a straight tube (centre, unit axis, length, flux) on a
/// point with normal `n`: Σ over source points of Φ/L · w · cos / (4π r²),
/// each point seen or shadowed by its own ray.
fn tube_irradiance(
    shadows: &Shadows,
    (centre, axis): (Point3, Vector3),
    length_m: f64,
    flux_w: f64,
    p: &Point3,
    n: &Vector3,
) -> f64 {
    let origin = p + n * 1e-4;
    let mut e = 0.0;
    for &(x, w) in &shadows.1 {
        let s = centre + axis * (0.5 * length_m * x);
        let d = s - p;
        let r2 = d.norm_squared();
        let cos = d.dot(n) / r2.sqrt();
        if cos <= 0.0 || !shadows.clear(&origin, &s) {
            continue;
        }
        e += 0.5 * w * cos / (4.0 * PI * r2);
    }
    flux_w * e
}

/// Card doses from the plan file, J/m².
fn card_doses(scene: &uvbot_scene::Scene, plan: &Value) -> Vec<f64> {
    let shadows = Shadows::new(scene);
    let instants = gauss(5);
    let r = &scene.robot;
    scene
        .cards
        .iter()
        .map(|card| {
            let (p, n) = (card.position_m, card.normal.into_inner());
            let mut dose = 0.0;
            // the head: three tubes along the tube axis, at ±d and 0 across
            // it in the head's plane, moving from start to end
            for seg in plan["segments"].as_array().unwrap() {
                let (a, b) = (v3(&seg["start_m"]), v3(&seg["end_m"]));
                let axis = v3(&seg["tube_axis"]).normalize();
                let across = v3(&seg["facing"]).cross(&axis).normalize();
                let mut mean = 0.0;
                for &(t, wt) in &instants {
                    let c = a + (b - a) * (0.5 * (t + 1.0));
                    for k in [-1.0, 0.0, 1.0] {
                        let centre = Point3::from(c + across * (k * r.head_spacing_m));
                        mean += 0.5
                            * wt
                            * tube_irradiance(
                                &shadows,
                                (centre, axis),
                                r.head_lamp.length_m,
                                r.head_lamp.uvc_flux_w,
                                &p,
                                &n,
                            );
                    }
                }
                dose += mean * seg["dwell_s"].as_f64().unwrap();
            }
            // the back: vertical tubes spread across the chassis' rear edge,
            // in from it and from its sides as the robot's data says,
            // burning the whole stop
            for stop in plan["stops"].as_array().unwrap() {
                let (x, y, yaw) = (
                    stop["x_m"].as_f64().unwrap(),
                    stop["y_m"].as_f64().unwrap(),
                    stop["yaw_rad"].as_f64().unwrap(),
                );
                let count = r.back_lamp_count;
                let half_w = 0.5 * r.chassis_size_m.y - r.back_lamp_side_inset_m;
                let bx = -0.5 * r.chassis_size_m.x + r.back_lamp_rear_inset_m;
                for k in 0..count {
                    let by = if count == 1 {
                        0.0
                    } else {
                        -half_w + 2.0 * half_w * k as f64 / (count - 1) as f64
                    };
                    let (s, c) = yaw.sin_cos();
                    let centre = Point3::new(
                        x + c * bx - s * by,
                        y + s * bx + c * by,
                        r.back_lamp_height_m,
                    );
                    dose += stop["stop_time_s"].as_f64().unwrap()
                        * tube_irradiance(
                            &shadows,
                            (centre, Vector3::z()),
                            r.back_lamp.length_m,
                            r.back_lamp.uvc_flux_w,
                            &p,
                            &n,
                        );
                }
            }
            dose
        })
        .collect()
}

#[test]
fn card_doses_recomputed_from_the_plan_files_agree() {
    for name in uvbot_scene::BUILTIN_NAMES {
        let mut scene = uvbot_scene::builtin(name).unwrap().unwrap();
        scene.points_per_m2 = 40.0;
        if *name == "clinic-room" {
            // back tubes placed otherwise than by default (both read the
            // robot's data, nothing else)
            scene.robot.back_lamp_rear_inset_m = 0.2;
            scene.robot.back_lamp_side_inset_m = 0.2;
        }
        let room = uvbot_mission::Room::new(&scene).unwrap();
        let settings = PlanSettings::default();
        let p = plan_where(&scene, &settings, &|q| room.admissible(q), &()).unwrap();
        let dir = std::env::temp_dir().join(format!("uvbot-oracle-{}-{name}", std::process::id()));
        let summary = output::summarize(&scene, &p, settings.dose.relative_drop);
        output::write_plan(&scene, &p, &summary, &dir).unwrap();
        let plan: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
        let cards = std::fs::read_to_string(dir.join("cards.csv")).unwrap();
        let written: Vec<f64> = cards
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
            .collect();
        let ours = card_doses(&scene, &plan);
        let mut errors = Vec::new();
        for (k, (w, o)) in written.iter().zip(&ours).enumerate() {
            let o = uvbot_core::dose_mj_per_cm2(*o);
            let rel = (w - o).abs() / o.max(1e-9);
            eprintln!(
                "{name} card {}: file {w:.3} oracle {o:.3} mJ/cm² ({:+.2} %)",
                scene.cards[k].id,
                100.0 * (w / o - 1.0)
            );
            // the planner decides a tube's shadow by 6 rays at the segment's
            // middle (1 ray beyond 1 m): under a partial shadow a card may
            // read a few per cent apart from the 16 rays × 5 instants here
            assert!(rel < 0.08, "{name} card {}: {w} vs {o}", scene.cards[k].id);
            errors.push(rel);
        }
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        assert!(median < 0.005, "{name}: median card error {median}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
