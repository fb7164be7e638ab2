//! `uvbot`: plans hotspot-aware UV-C disinfection by a mobile manipulator.

mod bench;
mod compare;
mod detect;
mod irradiance;
mod localize;
mod perceive;
mod perceived;
mod plan_out;
mod prepare;
mod progress;
mod suite;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use progress::{init_logging, quiet_on_broken_pipe, Bars};
use uvbot_plan::{output, Dosing, LampStops, PlanSettings, Policy, Spots};

/// Plans, verifies and reports hotspot-aware UV-C disinfection by an
/// autonomous mobile manipulator (three 4 W tubes on a TM5-700 arm, two 15 W
/// tubes on the chassis' back).
///
/// A scene is a TOML file (see scenes/README.md) or a built-in name:
/// `patient-ward` or `clinic-room`. Doses are printed in mJ/cm²; hotspot
/// surfaces are planned to 22 mJ/cm², all others to 5.
///
/// Exit codes: 0 = planned (a plan with surface the robot cannot dose says
/// so on a line of its own, `PARTIAL COVERAGE`); 1 = nothing usable (bad
/// input, named by file, line and field; an output folder that cannot be
/// written; a plan that doses nothing); 2 = a wrong command line.
#[derive(Parser)]
#[command(name = "uvbot", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Show the solver's detail (each LP round and interior-point iteration)
    /// and other debug logs on stderr; the same as `RUST_LOG=debug`.
    #[arg(long, short, global = true)]
    verbose: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Plan one scene: sample surfaces, sweep, build the dose matrix, solve and
    /// verify the dwell-time LP; print a summary and write plan.json,
    /// points.csv and cards.csv.
    Plan {
        /// A scene file (.toml) or a built-in name.
        scene: String,
        /// Output folder.
        #[arg(long, short, default_value = "out")]
        output: PathBuf,
        #[command(flatten)]
        opts: PlanOpts,
    },
    /// Run the paper's three robots (Towerbot, Armbot-F, Armbot-H) on one
    /// scene: stops, tour, simulated driving, UV time; print HCR / OCR / ET
    /// as in the paper's tables and write compare.json and the map
    /// (ROS PGM + YAML).
    Compare {
        /// A scene file (.toml) or a built-in name.
        scene: String,
        /// Output folder.
        #[arg(long, short, default_value = "out")]
        output: PathBuf,
        /// Drive on this ROS map (map_server YAML + PGM) instead of the map
        /// rasterized from the scene.
        #[arg(long)]
        map: Option<PathBuf>,
        /// Also survey the room in simulation (the D435 model and a simulated detector),
        /// perceive it, plan on what was perceived and score that plan on the truth beside the
        /// plan made on the truth; writes OUTPUT/perceived/ and OUTPUT/perception.json.
        #[arg(long)]
        perceive: bool,
        #[command(flatten)]
        opts: PlanOpts,
        #[command(flatten)]
        loc: LocOpts,
    },
    /// Run `compare` on rooms of the generated suite (six kinds of hospital
    /// room laid out as such rooms are: single and two-bed wards, ICU bays,
    /// isolation rooms, exam rooms, wards with an en-suite corner): one
    /// folder per room, and OUTPUT/suite.csv (one row per room and robot:
    /// room,kind,robot,hcr,ocr,hot_area,all_area,et_s,contacts,legs_reached,
    /// legs,unreachable_hot_area_m2; cards and area at the true poses, in %)
    /// with OUTPUT/summary.html.
    Suite(suite::SuiteArgs),
    /// Run `plan` and `compare` on both built-in rooms, into OUTPUT/<room>/.
    Demo {
        /// Output folder.
        #[arg(long, short, default_value = "out")]
        output: PathBuf,
        #[command(flatten)]
        opts: PlanOpts,
        #[command(flatten)]
        loc: LocOpts,
    },
    /// Write the scene's dwell-time LP as free MPS and print uvbot's own
    /// optimum as `objective: <seconds>`.
    ExportLp {
        /// A scene file (.toml) or a built-in name.
        scene: String,
        /// The MPS file to write.
        #[arg(long, short)]
        output: PathBuf,
        #[command(flatten)]
        opts: PlanOpts,
    },
    /// The lamp designer's calculator: irradiance of tubes on points, by the
    /// exact model and by the paper's Eq. 3 (no occlusion). Input CSV columns:
    /// cx,cy,cz,ax,ay,az,length_m,uvc_flux_w,px,py,pz,nx,ny,nz (header line
    /// required; metres, watts).
    Irradiance {
        /// Input CSV.
        #[arg(long, short)]
        input: PathBuf,
        /// Output CSV (default: standard output).
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
    /// Localize on a real CARMEN laser log (FLASER lines): build the map from
    /// the log's corrected poses (or read --map), make noisy odometry from
    /// the corrected motion, run the EKF and AMCL on the real scans; print
    /// ate_rmse_m, ate_max_m, converged_after_s and update_ms_median, and
    /// write DIR/trajectory.csv and the map used (DIR/map.pgm + map.yaml).
    Localize(localize::LocalizeArgs),
    /// Detect objects in colour images with a YOLOv8 or YOLOX ONNX model; print one JSON
    /// object per image: {"image", "detections": [{"class", "score", "box_xyxy_px", "hotspot"}]},
    /// boxes in the image's own pixels, hotspot from the risk table.
    Detect(detect::DetectArgs),
    /// Perceive a room from a TUM RGB-D folder: detections per frame, object instances, an
    /// OctoMap-compatible octree (octree.bt), a cloud with normals per hotspot instance (PLY), the
    /// floor map and its hotspot layer (ROS map_server format), into OUTPUT.
    Perceive(perceive::PerceiveArgs),
    /// Print speed figures: dose-matrix assembly (pairs/s, with and without
    /// shadows) and the LP at 10⁴ and 10⁵ points, constraint generation against
    /// the direct solve.
    Bench {
        /// Smaller sizes, for a quick look.
        #[arg(long)]
        quick: bool,
        /// No progress on stderr.
        #[arg(long, short)]
        quiet: bool,
        /// Run only these sections (comma-separated; default all).
        #[arg(long, value_enum, value_delimiter = ',')]
        only: Vec<bench::Section>,
    },
}

#[derive(clap::Args, Clone)]
struct PlanOpts {
    /// Override the scene's sampling seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Override the scene's sampling density, points per m².
    #[arg(long)]
    points_per_m2: Option<f64>,
    /// Ignore shadows (no ray casts).
    #[arg(long)]
    no_occlusion: bool,
    /// Solve the LP directly instead of by constraint generation.
    #[arg(long)]
    direct_lp: bool,
    /// Offer the LP no stops where only the back lamps work: the arm's
    /// stops only.
    #[arg(long)]
    no_lamp_stops: bool,
    /// Sweep only at the paper's aim (the robot's standoff, straight over
    /// the surface): no fallback standoffs (15-45 cm) or leans (30°-60°)
    /// where it is blocked or out of reach.
    #[arg(long)]
    paper_aim_only: bool,
    /// Offer the LP spots (tiered dosing: `plan`, Armbot-H): the head held
    /// still from a stop of the plan, facing the points the LP's duals find
    /// dearest, in rounds (column generation). Shorter plans at the same
    /// targets; they are tighter, so more hotspot surface lies between the
    /// 22 mJ/cm² planned and the 25 scored.
    #[arg(long)]
    spots: bool,
    /// Soft hotspot targets: spend at most this many minutes of lamp time
    /// to bring one m² of hotspot surface to its target; points that cost
    /// more are left short, and listed. Default: hard targets.
    #[arg(long, value_name = "MIN_PER_M2")]
    hotspot_price: Option<f64>,
    /// Soft targets on the other surfaces, as --hotspot-price.
    #[arg(long, value_name = "MIN_PER_M2")]
    other_price: Option<f64>,
    /// Plan the room as prepared: make the moves of the room-preparation
    /// list first (movable furniture that blocks the arm's access to hotspot
    /// surface, moved to the nearest free spot where the arm then reaches
    /// more; the list is printed either way).
    #[arg(long)]
    prepare: bool,
    /// No progress bars.
    #[arg(long, short)]
    quiet: bool,
}

/// How the robots localize on a mission (`compare`, `demo`).
#[derive(clap::Args, Clone)]
struct LocOpts {
    /// Belief is truth: no simulated sensors, no localization error.
    #[arg(long)]
    no_localization: bool,
    /// Seed of the simulated sensors and filters.
    #[arg(long, default_value_t = 1)]
    localization_seed: u64,
    /// Factor on the odometry's noise and systematic errors.
    #[arg(long, default_value_t = 1.0)]
    odometry_noise: f64,
}

fn load(scene: &str, opts: &PlanOpts) -> Result<uvbot_scene::Scene> {
    let mut s = uvbot_scene::resolve(scene).map_err(anyhow::Error::new)?;
    if let Some(seed) = opts.seed {
        s.seed = seed;
    }
    if let Some(d) = opts.points_per_m2 {
        anyhow::ensure!(
            d.is_finite() && d > 0.0 && d <= 1e6,
            "--points-per-m2 must be in (0, 1e6], got {d}"
        );
        s.points_per_m2 = d;
    }
    Ok(s)
}

fn settings(opts: &PlanOpts) -> Result<PlanSettings> {
    let mut s = PlanSettings::default();
    let price = |flag: &str, v: Option<f64>| -> Result<f64> {
        match v {
            None => Ok(f64::INFINITY),
            Some(m) if m.is_finite() && m > 0.0 => Ok(m * 60.0),
            Some(m) => anyhow::bail!("{flag} must be a positive number of minutes per m², got {m}"),
        }
    };
    if opts.hotspot_price.is_some() || opts.other_price.is_some() {
        s.surface_price = Some(uvbot_plan::SurfacePrice {
            hotspot_s_per_m2: price("--hotspot-price", opts.hotspot_price)?,
            other_s_per_m2: price("--other-price", opts.other_price)?,
        });
    }
    s.dose.occlusion = !opts.no_occlusion;
    if opts.direct_lp {
        s.lp.strategy = uvbot_optimize::Strategy::Direct;
    }
    s.policy = Policy {
        lamp_stops: lamp_stops(opts),
        dosing: Dosing::Tiered { spots: spots(opts) },
        ..Policy::default()
    };
    s.paper_aim_only = opts.paper_aim_only;
    Ok(s)
}

fn lamp_stops(opts: &PlanOpts) -> LampStops {
    if opts.no_lamp_stops {
        LampStops::Off
    } else {
        LampStops::Offered
    }
}

fn spots(opts: &PlanOpts) -> Spots {
    if opts.spots {
        Spots::Offered
    } else {
        Spots::Off
    }
}

/// The plan `uvbot plan` makes and `uvbot export-lp` exports: only stops
/// the base can drive to and park on, the arm keeping the localization
/// clearance, as in `compare`.
fn make_plan(
    scene: &uvbot_scene::Scene,
    opts: &PlanOpts,
) -> Result<(uvbot_plan::Plan, PlanSettings)> {
    let room = uvbot_mission::Room::new(scene)?;
    let settings = PlanSettings {
        arm_pose_margin_m: room.clearance_m(),
        ..settings(opts)?
    };
    let bars = Bars::new(opts.quiet);
    let plan = uvbot_plan::plan_where(scene, &settings, &|p| room.admissible(p), &bars)?;
    Ok((plan, settings))
}

fn run_plan(scene_name: &str, out: &Path, opts: &PlanOpts) -> Result<()> {
    let scene = load(scene_name, opts)?;
    uvbot_core::check_output_dir(out).map_err(anyhow::Error::msg)?;
    let arm_only = uvbot_mission::MissionSettings {
        plan: settings(opts)?,
        armbot_h: Policy::armbot_h(lamp_stops(opts), spots(opts)),
        ..Default::default()
    };
    let (scene, _) = prepare::run(scene, &arm_only, opts.prepare, out)?;
    let (plan, settings) = make_plan(&scene, opts)?;
    let summary = output::summarize(&scene, &plan, settings.dose.relative_drop);
    output::write_plan(&scene, &plan, &summary, out)
        .with_context(|| format!("writing the plan into {}", out.display()))?;
    plan_out::print_summary(&scene, &plan, &summary, out);
    if plan.columns.is_empty() && scene.objects.is_empty() {
        anyhow::bail!(
            "nothing planned for scene `{}`: it has no objects to disinfect (for a room mesh: every part was taken as the room's shell; see its shell patterns)",
            scene.name
        );
    }
    if plan.columns.is_empty() {
        anyhow::bail!(
            "nothing planned for scene `{}`: the arm can sweep no segment of any object from a stop the base reaches (the reasons per object are above)",
            scene.name
        );
    }
    Ok(())
}

fn run_compare(
    scene_name: &str,
    map: Option<&Path>,
    out: &Path,
    opts: &PlanOpts,
    loc: &LocOpts,
    perceive: bool,
) -> Result<()> {
    if !(loc.odometry_noise.is_finite() && (0.0..=100.0).contains(&loc.odometry_noise)) {
        anyhow::bail!(
            "--odometry-noise is {}; expected a factor from 0 to 100",
            loc.odometry_noise
        );
    }
    let scene = load(scene_name, opts)?;
    let settings = mission_settings(opts, loc)?;
    let bars = Bars::new(opts.quiet);
    uvbot_core::check_output_dir(out).map_err(anyhow::Error::msg)?;
    let (scene, preparation) = prepare::run(scene, &settings, opts.prepare, out)?;
    let missions = compare::run(&scene, map, &settings, Some(&preparation), out, &bars)?;
    // with --perceive: the room surveyed, perceived and planned on too
    let perception = if perceive {
        Some(perceived::run(&scene, &settings, out, &bars)?)
    } else {
        None
    };
    let sections = uvbot_report::Sections {
        perception: perception.as_ref(),
        preparation: Some(&preparation),
        prepared: opts.prepare,
    };
    compare::write_report(&scene, &missions, &sections, out)?;
    compare::check_exposure(&missions)
}

/// A mission's settings from the plan and localization options.
fn mission_settings(opts: &PlanOpts, loc: &LocOpts) -> Result<uvbot_mission::MissionSettings> {
    let localization = (!loc.no_localization).then(|| {
        let mut l = uvbot_localize::OnboardSettings::default();
        l.dead_reckoning.odometry_noise = loc.odometry_noise;
        l
    });
    Ok(uvbot_mission::MissionSettings {
        plan: settings(opts)?,
        armbot_h: Policy::armbot_h(lamp_stops(opts), spots(opts)),
        armbot_f: Policy::armbot_f(lamp_stops(opts)),
        localization,
        localization_seed: loc.localization_seed,
        ..Default::default()
    })
}

fn main() -> std::process::ExitCode {
    quiet_on_broken_pipe();
    let cli = Cli::parse();
    init_logging(cli.verbose);
    let result = match cli.command {
        Command::Plan {
            scene,
            output,
            opts,
        } => run_plan(&scene, &output, &opts),
        Command::Compare {
            scene,
            output,
            map,
            perceive,
            opts,
            loc,
        } => run_compare(&scene, map.as_deref(), &output, &opts, &loc, perceive),
        Command::Demo { output, opts, loc } => uvbot_core::check_output_dir(&output)
            .map_err(anyhow::Error::msg)
            .and_then(|()| {
                uvbot_scene::BUILTIN_NAMES.iter().try_for_each(|name| {
                    run_plan(name, &output.join(name), &opts)?;
                    run_compare(name, None, &output.join(name), &opts, &loc, false)
                })
            }),
        Command::ExportLp {
            scene,
            output,
            opts,
        } => export_lp(&scene, &output, &opts),
        Command::Irradiance { input, output } => irradiance::run(&input, output.as_deref()),
        Command::Bench { quick, quiet, only } => bench::run(quick, &only, &Bars::new(quiet)),
        Command::Localize(args) => localize::run(&args),
        Command::Detect(args) => detect::run(&args),
        Command::Perceive(args) => perceive::run(&args),
        Command::Suite(args) => suite::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn export_lp(scene_name: &str, out: &Path, opts: &PlanOpts) -> Result<()> {
    let scene = load(scene_name, opts)?;
    if out.is_dir() {
        anyhow::bail!(
            "{} is a folder; expected the MPS file to write",
            out.display()
        );
    }
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty());
    uvbot_core::check_output_dir(parent.unwrap_or(Path::new("."))).map_err(anyhow::Error::msg)?;
    let (plan, _) = make_plan(&scene, opts)?;
    let problem = plan.dwell_problem();
    let unreachable = &plan.solution.unreachable_rows;
    let mut bytes = Vec::new();
    uvbot_optimize::write_mps(&problem, &scene.name, unreachable, &mut bytes)?;
    uvbot_core::write_atomic(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "wrote {} ({} point rows, {} columns; doses in J/m², times in s; {} unreachable points left out, as in the solve)",
        out.display(),
        plan.matrix.rows - unreachable.len(),
        plan.matrix.cols,
        unreachable.len()
    );
    println!("status: {:?}", plan.solution.status);
    // with soft targets the file's objective also prices each shortfall
    let dose = &plan.point_dose_j_per_m2;
    let penalty: f64 = (0..plan.matrix.rows)
        .filter(|i| unreachable.binary_search(i).is_err())
        .map(|i| (i, problem.price_of(i)))
        .filter(|(_, p)| p.is_finite())
        .map(|(i, p)| p * (plan.target_j_per_m2[i] - dose[i]).max(0.0))
        .sum();
    println!("objective: {:.9}", plan.solution.total_s + penalty);
    if !problem.shortfall_price.is_empty() {
        println!(
            "of it: lamp time {:.3} s, shortfall price {penalty:.3} s ({} points short)",
            plan.solution.total_s,
            plan.solution.short_rows.len()
        );
    }
    Ok(())
}
