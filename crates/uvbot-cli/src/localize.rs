//! `uvbot localize`: AMCL on a real CARMEN log, against the log's own map
//! (mapped with its corrected poses) or a given ROS map.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use uvbot_localize::mapping::{self, MappingSettings};
use uvbot_localize::{read_log, AmclStatus};
use uvbot_sim::{replay, ReplaySettings};

/// The command's options.
#[derive(clap::Args)]
pub struct LocalizeArgs {
    /// The log (.log or .log.gz).
    pub log: PathBuf,
    /// Localize on this ROS map (map_server YAML + PGM, in the log's frame).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Seed of the odometry's, the gyro's and the filter's draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Global localization: start from particles spread over the free space.
    #[arg(long)]
    pub global: bool,
    /// Factor on the odometry's noise and systematic errors.
    #[arg(long, default_value_t = 1.0)]
    pub odometry_noise: f64,
    /// Output folder.
    #[arg(long, short)]
    pub output: PathBuf,
}

pub fn run(a: &LocalizeArgs) -> Result<()> {
    uvbot_core::check_output_dir(&a.output).map_err(anyhow::Error::msg)?;
    if !(a.odometry_noise.is_finite() && (0.0..=100.0).contains(&a.odometry_noise)) {
        anyhow::bail!(
            "--odometry-noise is {}; expected a factor from 0 to 100",
            a.odometry_noise
        );
    }
    let log = read_log(&a.log)?;
    if log.time_from_index {
        eprintln!(
            "note: {}'s timestamps do not increase from scan to scan (too few digits); \
             time counts scans, 1 s each",
            log.file
        );
    }
    let ms = MappingSettings::default();
    let (map, source) = match &a.map {
        Some(p) => {
            let map = uvbot_map::ros::read(p)?;
            mapping::check_map(&log, &map, &p.display().to_string(), ms.max_range_m)?;
            (map, p.display().to_string())
        }
        None => (
            mapping::build_map(&log, &ms)?,
            format!("mapped from the log at {} m", ms.resolution_m),
        ),
    };
    if a.global && map.free_cells() == 0 {
        anyhow::bail!(
            "the map ({source}) has no free cell; global localization spreads its particles \
             over the free cells (a map whose free space is known, or tracking from the log's first pose without --global)"
        );
    }
    let yaml = uvbot_map::ros::write(&map, &a.output, "map")?;
    let mut settings = ReplaySettings {
        global: a.global,
        seed: a.seed,
        ..ReplaySettings::default()
    };
    settings.dead_reckoning.odometry_noise = a.odometry_noise;
    let r = replay::replay(&log, &map, &settings);
    let csv = a.output.join("trajectory.csv");
    let mut text = String::from("t,x_ref,y_ref,theta_ref,x_est,y_est,theta_est\n");
    for row in &r.rows {
        let [x, y, th] = row.reference.to_array();
        let [u, v, ph] = row.estimate.to_array();
        let _ = writeln!(
            text,
            "{:.3},{x:.4},{y:.4},{th:.5},{u:.4},{v:.4},{ph:.5}",
            row.t_s
        );
    }
    uvbot_core::write_atomic(&csv, text.as_bytes())
        .with_context(|| format!("cannot write {}", csv.display()))?;
    print_figures(&log, &r, &settings, &source, &yaml, &csv);
    Ok(())
}

fn print_figures(
    log: &uvbot_localize::CarmenLog,
    r: &uvbot_sim::Replay,
    s: &ReplaySettings,
    source: &str,
    yaml: &Path,
    csv: &Path,
) {
    let n = r.rows.len();
    let beams = log.scans[0].ranges.len();
    println!(
        "log: {} — {n} scans × {beams} beams over {:.0} s",
        log.file,
        r.rows.last().map_or(0.0, |x| x.t_s)
    );
    println!("map: {source} → {}", yaml.display());
    println!(
        "mode: {}, seed {}, odometry noise ×{}",
        if s.global { "global" } else { "tracking" },
        s.seed,
        s.dead_reckoning.odometry_noise
    );
    // tracking: ATE over the whole run; global: from convergence on
    let from = if s.global {
        r.converged_row.unwrap_or(0)
    } else {
        0
    };
    let (rmse, max) = r.ate_m(from);
    println!("ate_rmse_m: {rmse:.4}");
    println!("ate_max_m: {max:.4}");
    match r.converged_row {
        Some(k) => println!("converged_after_s: {:.1}", r.rows[k].t_s),
        None => println!("converged_after_s: nan"),
    }
    println!("update_ms_median: {:.3}", r.update_ms_median());
    let last = r.rows.last().map(|x| x.status);
    println!(
        "status: {}; {} AMCL updates; ATE over scans {}–{n}{}",
        match (r.converged_row, last) {
            (None, _) => format!("never converged (error stayed ≥ {} m)", s.converged_m),
            (Some(_), Some(AmclStatus::Lost)) => "converged, but the particles are spread".into(),
            (Some(_), _) => "tracking".into(),
        },
        r.update_ms.len(),
        from + 1,
        if s.global {
            " (from convergence on)"
        } else {
            ""
        }
    );
    println!("trajectory: {}", csv.display());
}
