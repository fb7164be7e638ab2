//! `uvbot perceive`: detection, instances, octree and clouds from a TUM RGB-D folder.

use std::path::PathBuf;

use anyhow::Result;
use uvbot_perception::perceive::{perceive, PerceiveSettings};
use uvbot_perception::tum;
use uvbot_plan::Progress as _;

/// The command's options.
#[derive(clap::Args)]
pub struct PerceiveArgs {
    /// A TUM RGB-D folder: camera.yaml, associations.txt (or rgb.txt + depth.txt), groundtruth_at_rgb.txt (or groundtruth.txt).
    #[arg(long)]
    pub rgbd: PathBuf,
    #[command(flatten)]
    pub detector: crate::detect::DetectorArgs,
    /// Octree voxel edge, m.
    #[arg(long, default_value_t = 0.02)]
    pub resolution: f64,
    /// Use every N-th frame.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Output folder.
    #[arg(long, short)]
    pub output: PathBuf,
    /// No progress on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(a: &PerceiveArgs) -> Result<()> {
    anyhow::ensure!(
        a.resolution.is_finite() && (0.005..=0.5).contains(&a.resolution),
        "--resolution is {} m; expected 0.005 to 0.5",
        a.resolution
    );
    anyhow::ensure!(a.every >= 1, "--every must be at least 1");
    uvbot_core::check_output_dir(&a.output).map_err(anyhow::Error::msg)?;
    let seq = tum::read_sequence(&a.rgbd)?;
    let (det, risk) = a.detector.load()?;
    let mut s = PerceiveSettings {
        resolution_m: a.resolution,
        every_nth_frame: a.every,
        ..PerceiveSettings::default()
    };
    s.detect.min_score = a.detector.score;
    let bars = crate::progress::Bars::new(a.quiet);
    bars.stage(
        "perceiving frames (detect, place, insert)",
        seq.frames.len() as u64,
    );
    let t0 = std::time::Instant::now();
    let p = perceive(&seq, &det, &risk, &s, &|_, _| bars.inc(1))?;
    bars.finish();
    let files = uvbot_perception::output::write_all(&p, &a.output, &a.detector.model)?;
    let detections: usize = p.frames.iter().map(|f| f.detections.len()).sum();
    println!(
        "frames {}  detections {detections}  instances {}  in {:.1} s",
        seq.frames.len(),
        p.instances.len(),
        t0.elapsed().as_secs_f64()
    );
    for i in &p.instances {
        let [x, y, z] = i.position_m;
        println!(
            "  {:>2} {:<14} {:<8} score {:.2}  frames {:>2}  at ({x:.2}, {y:.2}, {z:.2}) m  spread {:.2} m  top {:.2} m",
            i.id,
            i.class,
            if i.hotspot { "hotspot" } else { "" },
            i.confidence,
            i.frames_seen,
            i.spread_m,
            i.box_m[1][2],
        );
    }
    for c in &p.clouds {
        let i = &p.instances[c.instance - 1];
        let top = c.top.map_or("no top".into(), |t| {
            format!(
                "top at {:.3} m: {} points, {:.0} % within 5° of vertical",
                t.z_m,
                t.points,
                100.0 * t.vertical_share
            )
        });
        println!(
            "  cloud of {} {}: {} points, {:.2} m², {top}",
            i.id,
            i.class,
            c.points.len(),
            c.points.iter().map(|q| q.area_m2).sum::<f64>()
        );
    }
    let (n, secs) = p.inserted;
    println!(
        "octree {} m: {} nodes, {} points inserted at {:.2} M points/s; floor at z = {}",
        p.octree.resolution_m(),
        p.octree.size(),
        n,
        n as f64 / secs.max(1e-9) / 1e6,
        p.floor_z_m.map_or("?".into(), |z| format!("{z:.3} m"))
    );
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
