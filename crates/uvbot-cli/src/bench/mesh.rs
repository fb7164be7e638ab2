//! `uvbot bench`'s mesh rooms: plan time against room size and density.

use std::time::Instant;

use anyhow::Result;
use rand::{Rng, SeedableRng};
use uvbot_plan::{PlanSettings, Progress};

/// Plan time against room size: the patient ward with every solid a
/// scanned-like mesh ([`uvbot_scene::synth`]) at three triangle counts;
/// each stage's time and the cost of one clearance query (a point against
/// every object) and of one link capsule query (the arm's collision check)
/// at that size; then the clinic
/// (15 objects) and the ward (21) at three sampling densities.
pub(super) fn mesh_rooms(quick: bool, progress: &dyn Progress) -> Result<()> {
    let edges: &[f64] = if quick {
        &[0.15]
    } else {
        &[0.085, 0.048, 0.026]
    };
    for &edge_m in edges {
        mesh_ward(edge_m, progress)?;
    }
    // against sampled points and against objects, at the smallest mesh
    let (rooms, densities): (&[&str], &[f64]) = if quick {
        (&["clinic-room"], &[100.0])
    } else {
        (&["clinic-room", "patient-ward"], &[100.0, 400.0, 1600.0])
    };
    for &room in rooms {
        for &density in densities {
            mesh_room_at(room, edges[0], density, progress)?;
        }
    }
    Ok(())
}

/// The ward meshed at `edge_m`: its plan's stages and the queries' costs.
fn mesh_ward(edge_m: f64, progress: &dyn Progress) -> Result<()> {
    let dir = std::env::temp_dir().join(format!("uvbot-bench-mesh-{}", std::process::id()));
    // scanned-like: 3 mm noise, internal layers, 5 % of the faces inward
    let settings = uvbot_scene::synth::MeshedSettings {
        edge_m,
        noise_m: 0.003,
        seed: 1,
        internal_layers: true,
        turned_share: 0.05,
    };
    let (scene, triangles) = uvbot_scene::synth::meshed_builtin("patient-ward", &dir, &settings)
        .map_err(anyhow::Error::msg)?;
    let _ = std::fs::remove_dir_all(&dir);
    let (checks0, check_s0) = uvbot_arm::joints::collision_checks();
    let t = Instant::now();
    let plan = uvbot_plan::plan(&scene, &PlanSettings::default(), progress)?;
    let total = t.elapsed().as_secs_f64();
    let (checks1, check_s1) = uvbot_arm::joints::collision_checks();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let q = queries(&scene, &plan);
    let tm = &plan.timings;
    println!(
        "mesh ward, {triangles:>6} triangles, {:>5} points, {:>4} segments: plan {total:.1} s \
         (sampling {:.2}, sweeps and stops {:.1}, dose matrix {:.1}, LP {:.1}); clearance query {:.2} µs ({} of {} probes clear); \
         link capsule query {:.2} µs ({} of {} clear); \
         arm collision checks {} in {:.1} s over all threads, {:.0} % of the sweeps stage's {:.1} s × {threads} threads",
        plan.points.points.len(),
        plan.arm.segments.len(),
        tm.sampling_s,
        tm.sweeps_s,
        tm.matrix_s,
        tm.lp_s,
        q.clearance_us,
        q.clear,
        q.probes,
        q.capsule_us,
        q.links_clear,
        q.probes,
        checks1 - checks0,
        check_s1 - check_s0,
        100.0 * (check_s1 - check_s0) / (tm.sweeps_s * threads),
        tm.sweeps_s,
    );
    Ok(())
}

/// What the clearance and capsule queries cost.
struct Queries {
    probes: usize,
    clearance_us: f64,
    clear: usize,
    capsule_us: f64,
    links_clear: usize,
}

/// One clearance query at random points within 30 cm of the objects, and
/// one capsule query (as for each arm link: 30 cm from each probe, 5 cm in
/// radius), each timed over 20 000 probes.
fn queries(scene: &uvbot_scene::Scene, plan: &uvbot_plan::Plan) -> Queries {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let probes: Vec<uvbot_core::Point3> = (0..20_000)
        .map(|k| {
            let p = &plan.points.points[k % plan.points.points.len()];
            p.position_m + p.normal.into_inner() * rng.random_range(0.0..0.3)
        })
        .collect();
    let t = Instant::now();
    let clear = probes
        .iter()
        .filter(|p| scene.is_clear_of_everything(p, 0.05))
        .count();
    let clearance_us = 1e6 * t.elapsed().as_secs_f64() / probes.len() as f64;
    let links: Vec<(uvbot_core::Point3, uvbot_core::Point3)> = probes
        .iter()
        .map(|a| {
            let d = uvbot_core::Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            (*a, a + d.normalize() * 0.3)
        })
        .collect();
    let t = Instant::now();
    let links_clear = links
        .iter()
        .filter(|(a, b)| scene.capsule_is_clear(a, b, 0.05))
        .count();
    let capsule_us = 1e6 * t.elapsed().as_secs_f64() / links.len() as f64;
    Queries {
        probes: probes.len(),
        clearance_us,
        clear,
        capsule_us,
        links_clear,
    }
}

/// A built-in room meshed at `edge_m`, sampled at `density` points per m².
fn mesh_room_at(room: &str, edge_m: f64, density: f64, progress: &dyn Progress) -> Result<()> {
    let dir = std::env::temp_dir().join(format!("uvbot-bench-mesh-{}", std::process::id()));
    let settings = uvbot_scene::synth::MeshedSettings {
        edge_m,
        internal_layers: true,
        turned_share: 0.05,
        ..Default::default()
    };
    let (mut scene, triangles) =
        uvbot_scene::synth::meshed_builtin(room, &dir, &settings).map_err(anyhow::Error::msg)?;
    let _ = std::fs::remove_dir_all(&dir);
    scene.points_per_m2 = density;
    let t = Instant::now();
    let plan = uvbot_plan::plan(&scene, &PlanSettings::default(), progress)?;
    let tm = &plan.timings;
    println!(
        "mesh {room}, {:>2} objects, {triangles:>6} triangles, {density:>5.0} points/m² = {:>6} points, {:>4} segments: \
         plan {:.1} s (sweeps and stops {:.1}, dose matrix {:.1}, LP {:.1})",
        scene.objects.len(),
        plan.points.points.len(),
        plan.arm.segments.len(),
        t.elapsed().as_secs_f64(),
        tm.sweeps_s,
        tm.matrix_s,
        tm.lp_s,
    );
    Ok(())
}
