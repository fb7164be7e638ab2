//! `uvbot bench`: speed figures printed, never asserted.

use std::time::Instant;

mod mesh;
mod perception;

use anyhow::Result;
use uvbot_core::Pose2;
use uvbot_dose::{DoseMatrix, DoseMatrixSettings};
use uvbot_localize::{Amcl, AmclSettings, Ekf, EkfSettings};
use uvbot_optimize::{LpSettings, Strategy};
use uvbot_plan::{PlanSettings, Progress};
use uvbot_sense::LidarSpec;
use uvbot_sim::Lidar;

/// A table 4 m × 2 m × 5 cm in a 8 m × 6 m room: one object of 16.6 m², sampled at `density`
/// (600 per m² ≈ 10⁴ points, 6000 ≈ 10⁵).
fn table_scene(density: f64) -> Result<uvbot_scene::Scene> {
    let src = format!(
        "name = \"bench-table\"\n[room]\nfloor_polygon_m = [[0,0],[8,0],[8,6],[0,6]]\nheight_m = 3\n\
         [sampling]\npoints_per_m2 = {density}\nseed = 1\n\
         [[objects]]\nid = \"table\"\nclass = \"table\"\nposition_m = [4, 3, 0.75]\n\
         geometry = {{ type = \"box\", size_m = [4.0, 2.0, 0.05] }}\n"
    );
    Ok(uvbot_scene::parse_scene(
        &src,
        "<bench>",
        std::path::Path::new("."),
    )?)
}

/// The simulated LiDAR on the patient ward: noisy 1 081-beam scans from
/// free poses for about a second, on one thread.
fn sensing() -> Result<()> {
    let ward = uvbot_scene::builtin("patient-ward").expect("built-in")?;
    let mut lidar = Lidar::new(&ward, LidarSpec::default(), 1);
    bench_lidar(&mut lidar);
    bench_ekf();
    let start = Pose2::new(1.2, 1.5, 0.3);
    bench_amcl(&ward, &mut lidar, start)?;
    bench_watch(&mut lidar, start);
    Ok(())
}

/// Noisy scans from four free poses for about a second.
fn bench_lidar(lidar: &mut Lidar) {
    let poses = [
        Pose2::new(1.2, 1.5, 0.3),
        Pose2::new(2.5, 2.2, 1.9),
        Pose2::new(1.0, 3.0, -2.4),
        Pose2::new(2.8, 0.9, 3.0),
    ];
    let t = Instant::now();
    let mut scans = 0usize;
    while t.elapsed().as_secs_f64() < 1.0 {
        let scan = lidar.scan(poses[scans % poses.len()]);
        std::hint::black_box(&scan);
        scans += 1;
    }
    let secs = t.elapsed().as_secs_f64();
    let beams = scans * lidar.spec.beams();
    println!(
        "LiDAR simulation, patient ward ({} segments, {} circles in the scan plane): {scans} scans of {} beams in {secs:.2} s → {:.2e} beams/s, {:.0} scans/s (the scanner runs at {} Hz)",
        lidar.section.segments.len(),
        lidar.section.circles.len(),
        lidar.spec.beams(),
        beams as f64 / secs,
        scans as f64 / secs,
        lidar.spec.rate_hz
    );
}

/// The EKF: one predict and one gyro update per 100 Hz step, a twist every 5th.
fn bench_ekf() {
    let mut ekf = Ekf::new(
        EkfSettings::default(),
        nalgebra::Vector5::new(0.0, 0.0, 0.0, 0.2, 0.1),
        nalgebra::Matrix5::identity() * 1e-3,
    );
    let n = 200_000;
    let t = Instant::now();
    for k in 0..n {
        ekf.predict(0.01);
        ekf.update_gyro(0.1, 6e-6);
        if k % 5 == 0 {
            ekf.update_twist(0.2, 0.1, [4e-4, 2.5e-3]);
        }
    }
    std::hint::black_box(&ekf);
    let secs = t.elapsed().as_secs_f64();
    println!(
        "EKF: {n} steps (predict + gyro, twist every 5th) in {secs:.2} s → {:.2} µs per step",
        1e6 * secs / n as f64
    );
}

/// AMCL: full updates (motion, 60-beam likelihood, KLD resampling) with
/// 2 000 particles held (min_particles = max_particles).
fn bench_amcl(ward: &uvbot_scene::Scene, lidar: &mut Lidar, start: Pose2) -> Result<()> {
    let map = uvbot_map::GridMap::from_scene(ward, &uvbot_map::RasterSettings::for_scene(ward))?;
    let settings = AmclSettings {
        min_particles: 2000,
        ..AmclSettings::default()
    };
    let mut amcl = Amcl::at_pose(
        settings,
        &map,
        lidar.spec.mount_forward_m,
        start,
        [0.1, 0.1, 0.1],
        1,
    );
    let scan = lidar.scan(start);
    let updates = 200;
    let t = Instant::now();
    for k in 0..updates {
        // the odometry alternates 0.3 m forth and back: every call is an update
        let x = if k % 2 == 0 { 1.5 } else { 1.2 };
        amcl.update(
            Pose2::new(x, 1.5, 0.3),
            scan.angle_min_rad,
            scan.angle_step_rad,
            &scan.ranges_m,
        );
    }
    let secs = t.elapsed().as_secs_f64();
    println!(
        "AMCL: {updates} updates of {} particles × {} beams in {secs:.2} s → {:.2} ms per update (one thread)",
        amcl.particles.len(),
        settings.max_beams,
        1e3 * secs / updates as f64
    );
    Ok(())
}

/// The interlock's watch at a stop: the room's ranges cached, a person's
/// legs cast, noise drawn, the detector run (one control tick).
fn bench_watch(lidar: &mut Lidar, start: Pose2) {
    let lmap = uvbot_sim::lidar_map(&lidar.section, 0.05);
    let mut det =
        uvbot_localize::PersonDetector::new(&lmap, uvbot_localize::DetectorSettings::default());
    let still = lidar.static_ranges(start);
    let body = uvbot_sim::legs([2.0, 2.5], 0.0);
    let sensor = lidar.sensor_pose(start);
    let ticks = 20_000;
    let t = Instant::now();
    let mut seen = 0;
    for _ in 0..ticks {
        let ranges = lidar.with_people(start, &still, &body);
        let scan = lidar.noisy(&ranges);
        seen += usize::from(det.update(sensor, &scan));
    }
    let secs = t.elapsed().as_secs_f64();
    println!(
        "Interlock watch: {ticks} ticks (1 081 beams, one person) in {secs:.2} s → {:.1} µs per tick; person confirmed on {seen} of them",
        1e6 * secs / ticks as f64
    );
}

/// A* on a 400 × 400 grid, the tour solver at 12 and 50 stops, one full
/// `compare` on the patient ward.
fn navigation(quick: bool) -> Result<()> {
    use uvbot_map::{DistanceField, GridMap, Occupancy};
    use uvbot_nav::astar::{astar, NavGrid};
    // a 20 m × 20 m floor with a lattice of 1 m pillars, 5 cm cells
    let n = 400;
    let mut map = GridMap::new(0.05, [0.0, 0.0], n, n, Occupancy::Free);
    for j in 0..n {
        for i in 0..n {
            let edge = i == 0 || j == 0 || i == n - 1 || j == n - 1;
            let pillar = (i % 50) >= 20 && (i % 50) < 40 && (j % 50) >= 20 && (j % 50) < 40;
            if edge || pillar {
                map.cells[j * n + i] = Occupancy::Occupied;
            }
        }
    }
    let field = DistanceField::new(&map);
    let grid = NavGrid {
        map: &map,
        field: &field,
        robot_radius_m: 0.3,
        penalty_weight: 2.0,
        penalty_distance_m: 0.6,
    };
    let t = Instant::now();
    let reps = 20;
    let mut expanded = 0;
    for _ in 0..reps {
        let p = astar(&grid, [0.6, 0.6], [18.0, 18.0])
            .map_err(|e| anyhow::anyhow!("bench A*: {e:?}"))?;
        expanded = p.expanded;
    }
    let secs = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "A* 400 × 400 grid corner to corner: {:.1} ms per query, {} cells expanded ({:.2e} cells/s)",
        1e3 * secs,
        expanded,
        expanded as f64 / secs
    );
    for stops in [12usize, 50] {
        let pts: Vec<(f64, f64)> = (0..=stops)
            .map(|k| {
                let a = k as f64 * 2.399_963;
                let r = (k as f64).sqrt();
                (r * a.cos(), r * a.sin())
            })
            .collect();
        let cost: Vec<Vec<f64>> = pts
            .iter()
            .map(|a| pts.iter().map(|b| (a.0 - b.0).hypot(a.1 - b.1)).collect())
            .collect();
        let t = Instant::now();
        let tour = uvbot_nav::tour::solve(&cost, &uvbot_nav::tour::TourSettings::default());
        println!(
            "tour, {stops} stops: {:.1} ms, cost {:.3}, exact {}",
            1e3 * t.elapsed().as_secs_f64(),
            tour.cost,
            tour.exact
        );
    }
    if !quick {
        let ward = uvbot_scene::builtin("patient-ward").expect("built-in")?;
        let t = Instant::now();
        let room = uvbot_mission::Room::new(&ward)?;
        let settings = uvbot_mission::MissionSettings::default();
        for robot in uvbot_mission::RobotKind::ALL {
            uvbot_mission::run(&ward, &room, robot, &settings, &())?;
        }
        println!(
            "compare, patient ward (three robots, 400 pts/m²): {:.1} s",
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// TM5-700 IK: time per solve on poses made by FK from seeded joints.
fn kinematics() -> Result<()> {
    use rand::{Rng, SeedableRng};
    let chain = uvbot_kinematics::Chain::tm5_700();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let poses: Vec<_> = (0..2000)
        .map(|_| {
            let q: [f64; 6] = std::array::from_fn(|k| {
                rng.random_range(chain.joints[k].lower_rad..chain.joints[k].upper_rad)
            });
            chain.flange(&q)
        })
        .collect::<Result<_, _>>()?;
    bench_flange_ik(&chain, &poses)?;
    // the roll-free IK the planner uses, and the reachability map
    let facings: Vec<_> = poses
        .iter()
        .map(|p| {
            let h = p * chain.flange_from_head;
            uvbot_kinematics::Facing {
                position_m: h.translation.vector,
                facing: h.rotation * uvbot_core::Vector3::z(),
            }
        })
        .collect();
    let ik_s = bench_facing_ik(&chain, &facings)?;
    bench_reach_map(&chain, &facings, ik_s)
}

/// The full IK at random flange poses: the first solution, up to 8 branches.
fn bench_flange_ik(chain: &uvbot_kinematics::Chain, poses: &[uvbot_core::Isometry3]) -> Result<()> {
    for (label, max_solutions) in [("first solution", 1), ("up to 8 branches", 8)] {
        let s = uvbot_kinematics::IkSettings {
            max_solutions,
            ..Default::default()
        };
        let t = Instant::now();
        let mut solved = 0;
        for p in poses {
            solved += usize::from(!chain.ik_flange(p, &s)?.is_empty());
        }
        println!(
            "IK TM5-700 ({label}): {:.1} µs per solve, {solved} of {} solved",
            1e6 * t.elapsed().as_secs_f64() / poses.len() as f64,
            poses.len()
        );
    }
    Ok(())
}

/// The roll-free IK, by DLS and in closed form; returns the DLS solve's time, s.
fn bench_facing_ik(
    chain: &uvbot_kinematics::Chain,
    facings: &[uvbot_kinematics::Facing],
) -> Result<f64> {
    let s = uvbot_kinematics::IkSettings::default();
    let t = Instant::now();
    let mut solved = 0;
    for f in facings {
        solved += usize::from(!chain.ik_facing(f, &[], &s)?.is_empty());
    }
    let ik_s = t.elapsed().as_secs_f64() / facings.len() as f64;
    println!(
        "IK TM5-700 roll-free (up to 8 branches): {:.1} µs per solve, {solved} of {} solved",
        1e6 * ik_s,
        facings.len()
    );
    let t = Instant::now();
    let (mut solved, mut branches) = (0, 0);
    for f in facings {
        let all = chain.ik_facing_all(f)?;
        solved += usize::from(!all.is_empty());
        branches += all.len();
    }
    println!(
        "IK TM5-700 roll-free, closed form (every branch): {:.1} µs per solve, {solved} of {} solved, {:.1} solutions each",
        1e6 * t.elapsed().as_secs_f64() / facings.len() as f64,
        facings.len(),
        branches as f64 / facings.len() as f64
    );
    Ok(ik_s)
}

/// The reachability map: its build, its size, a lookup against the IK's `ik_s`.
fn bench_reach_map(
    chain: &uvbot_kinematics::Chain,
    facings: &[uvbot_kinematics::Facing],
    ik_s: f64,
) -> Result<()> {
    let settings = uvbot_kinematics::ReachSettings::default();
    let t = Instant::now();
    let map = uvbot_kinematics::ReachMap::build(chain, &settings)?;
    let build_s = t.elapsed().as_secs_f64();
    let bytes = serde_json::to_string(&map)?.len();
    let t = Instant::now();
    let mut reached = 0;
    let reps = 100;
    for _ in 0..reps {
        for f in facings {
            reached += usize::from(map.lookup(f).0 >= settings.min_manipulability);
        }
    }
    let lookup_s = t.elapsed().as_secs_f64() / (reps * facings.len()) as f64;
    println!(
        "reach map ({} cm, {}°): {} nodes built in {:.1} s, {:.1} MB as JSON; lookup {:.2} µs ({:.0}× faster than IK), {} of {} reached",
        100.0 * settings.cell_m,
        settings.direction_step_deg,
        map.len(),
        build_s,
        bytes as f64 / 1e6,
        1e6 * lookup_s,
        ik_s / lookup_s,
        reached / reps,
        facings.len()
    );
    Ok(())
}

/// A part of the bench.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Section {
    /// IK, the reach map.
    Kinematics,
    /// The simulated LiDAR.
    Sensing,
    /// A*, tours, DWA.
    Navigation,
    /// Plan time of scanned-like mesh rooms at three sizes.
    MeshRooms,
    /// Dose-matrix assembly, with and without shadows.
    DoseMatrix,
    /// The LP: constraint generation against the direct solve.
    Lp,
    /// The detectors per frame, the octree's insertion speed (shared real data).
    Perception,
}

/// Runs the bench's sections (all when `only` is empty).
pub fn run(quick: bool, only: &[Section], progress: &dyn Progress) -> Result<()> {
    println!("uvbot bench — {} threads", rayon_threads());
    let wanted = |s: Section| only.is_empty() || only.contains(&s);
    if wanted(Section::Kinematics) {
        progress.stage("bench: kinematics", 0);
        kinematics()?;
        progress.finish();
    }
    if wanted(Section::Sensing) {
        progress.stage("bench: sensing", 0);
        sensing()?;
        progress.finish();
    }
    if wanted(Section::Navigation) {
        progress.stage("bench: navigation", 0);
        navigation(quick)?;
        progress.finish();
    }
    if wanted(Section::MeshRooms) {
        mesh::mesh_rooms(quick, progress)?;
    }
    if wanted(Section::DoseMatrix) {
        dose_matrix(progress)?;
    }
    if wanted(Section::Lp) {
        lp(quick, progress)?;
    }
    if wanted(Section::Perception) {
        progress.stage("bench: perception", 0);
        perception::run(quick)?;
        progress.finish();
    }
    Ok(())
}

/// Dose-matrix assembly on the patient ward, with and without shadows.
fn dose_matrix(progress: &dyn Progress) -> Result<()> {
    // 1. dose-matrix assembly on the patient ward, with and without shadows
    let ward = uvbot_scene::builtin("patient-ward").expect("built-in")?;
    let plan = uvbot_plan::plan(&ward, &PlanSettings::default(), progress)?;
    let points = plan.points.positions();
    let normals = plan.points.normals();
    for occlusion in [false, true] {
        let settings = DoseMatrixSettings {
            occlusion,
            ..DoseMatrixSettings::default()
        };
        let t = Instant::now();
        progress.stage("bench: dose matrix", points.len() as u64);
        let (m, stats) =
            DoseMatrix::assemble(&points, &normals, &plan.emitters, &ward, &settings, &|n| {
                progress.inc(n)
            })?;
        progress.finish();
        let secs = t.elapsed().as_secs_f64();
        println!(
            "dose matrix, patient ward, occlusion {:<5}: {} points × {} emitters = {} pairs in {:.2} s → {:.2e} pairs/s; {} nonzeros, {} rays ({:.2e} rays/s)",
            occlusion,
            points.len(),
            plan.emitters.len(),
            stats.pairs_evaluated,
            secs,
            stats.pairs_evaluated as f64 / secs,
            m.nnz(),
            stats.rays_cast,
            stats.rays_cast as f64 / secs
        );
    }
    Ok(())
}

/// The LP at 10⁴ and 10⁵ points: constraint generation against the direct solve.
fn lp(quick: bool, progress: &dyn Progress) -> Result<()> {
    // 2. the LP at 10⁴ and 10⁵ points: constraint generation vs the direct solve
    let sizes: &[f64] = if quick { &[150.0] } else { &[600.0, 6_000.0] };
    for &density in sizes {
        let scene = table_scene(density)?;
        let settings = PlanSettings {
            dose: DoseMatrixSettings {
                occlusion: false,
                ..DoseMatrixSettings::default()
            },
            ..PlanSettings::default()
        };
        let plan = uvbot_plan::plan(&scene, &settings, progress)?;
        let problem = plan.dwell_problem();
        let mut results = Vec::new();
        for strategy in [Strategy::ConstraintGeneration, Strategy::Direct] {
            let t = Instant::now();
            progress.stage(&format!("bench: LP {strategy:?}, iterations"), 0);
            // the direct solve at 10⁵ rows takes over an hour here: cap it
            let sol = uvbot_optimize::solve_observed(
                &problem,
                &LpSettings {
                    strategy,
                    time_limit_s: Some(DIRECT_LIMIT_S),
                    ..LpSettings::default()
                },
                &|e| {
                    if let uvbot_optimize::LpEvent::Iteration { .. } = e {
                        progress.inc(1);
                    }
                },
            )?;
            progress.finish();
            let secs = t.elapsed().as_secs_f64();
            println!(
                "LP {:>7} points × {:>5} columns, {:>9} nonzeros, {:?}: {:.2} s, {} rows in last LP, {} rounds, objective {:.6} s, {:?}",
                plan.matrix.rows,
                plan.matrix.cols,
                plan.matrix.nnz(),
                strategy,
                secs,
                sol.rows_in_lp,
                sol.rounds,
                sol.total_s,
                sol.status
            );
            results.push((secs, sol.total_s));
        }
        if results[1].0 >= DIRECT_LIMIT_S {
            println!(
                "   the direct solve did not finish within {DIRECT_LIMIT_S:.0} s: speed-up > {:.1}×",
                results[1].0 / results[0].0
            );
        } else {
            println!(
                "   speed-up {:.1}×, objectives differ by {:.2e} relative",
                results[1].0 / results[0].0,
                (results[0].1 - results[1].1).abs() / results[1].1
            );
        }
    }
    Ok(())
}

/// Wall-time cap of each LP solve in the bench, s.
const DIRECT_LIMIT_S: f64 = 1200.0;

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
