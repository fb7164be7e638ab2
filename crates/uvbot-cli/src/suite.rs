//! `uvbot suite`: `compare` on rooms of the generated suite
//! (`uvbot_scene::suite`), one folder per room, and the table of them all:
//! `DIR/suite.csv` (one row per room and robot) and `DIR/summary.html`.
//!
//! `--shard K/N` runs rooms `K-1, K-1+N, …` only, so that any batch system
//! can split a suite; each shard gathers every room folder it finds into
//! `DIR/suite.csv`, and `--gather` does only that, once all have run.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use uvbot_core::format_duration;
use uvbot_mission::{Mission, RobotKind};
use uvbot_scene::suite::{self, Kind};

use crate::{load, mission_settings, LocOpts, PlanOpts};

mod access;
mod table;

pub use table::Row;

/// `uvbot suite`'s arguments.
#[derive(clap::Args)]
pub struct SuiteArgs {
    /// Rooms in the suite (room i is of kind i mod the number of kinds).
    #[arg(long, default_value_t = 6)]
    rooms: usize,
    /// Seed of the suite: room i is drawn from it and i alone.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Kinds of room, comma-separated (default: all six): single-ward,
    /// two-bed-ward, icu-bay, isolation-room, exam-room, ensuite-ward.
    #[arg(long, value_delimiter = ',')]
    kinds: Vec<String>,
    /// Run only shard K of N (K from 1 to N): rooms K-1, K-1+N, K-1+2N, …
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Run nothing: gather the room folders already in OUTPUT into
    /// suite.csv and summary.html (after the shards of a batch).
    #[arg(long)]
    gather: bool,
    /// Output folder: OUTPUT/rooms/<room>.toml, OUTPUT/<room>/ (compare's
    /// files), OUTPUT/suite.csv, OUTPUT/summary.html.
    #[arg(long, short, default_value = "suite")]
    output: PathBuf,
    #[command(flatten)]
    opts: PlanOpts,
    #[command(flatten)]
    loc: LocOpts,
}

/// Parses `K/N` (1 ≤ K ≤ N).
fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--shard must be K/N with 1 ≤ K ≤ N (K counts from 1), got `{s}`");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

fn parse_kinds(names: &[String]) -> Result<Vec<Kind>> {
    if names.is_empty() {
        return Ok(Kind::ALL.to_vec());
    }
    names
        .iter()
        .map(|n| {
            Kind::parse(n.trim()).with_context(|| {
                let all: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
                format!("--kinds: no kind `{n}`; the kinds are {}", all.join(", "))
            })
        })
        .collect()
}

/// Runs the suite (or this shard of it), then gathers the table.
pub fn run(a: &SuiteArgs) -> Result<()> {
    let kinds = parse_kinds(&a.kinds)?;
    let (k, n) = a.shard.as_deref().map_or(Ok((1, 1)), parse_shard)?;
    uvbot_core::check_output_dir(&a.output).map_err(anyhow::Error::msg)?;
    if !a.gather {
        if a.rooms == 0 {
            bail!("--rooms must be at least 1");
        }
        let settings = mission_settings(&a.opts, &a.loc)?;
        for i in (k - 1..a.rooms).step_by(n) {
            let layout = suite::room(a.seed, i, &kinds);
            let rows = run_room(&layout, suite::room_kind(i, &kinds), &settings, a)?;
            for r in &rows {
                println!("{}", r.line());
            }
        }
    }
    let rows = table::gather(&a.output)?;
    let access = access::gather(&a.output)?;
    table::write(&rows, &access, &a.output)?;
    table::print_kinds(&rows, &access);
    println!(
        "wrote {}/{{suite.csv, summary.html}} ({} rows)",
        a.output.display(),
        rows.len()
    );
    Ok(())
}

/// One room: its scene file written, `compare` run on it into its folder,
/// its rows written there; a room with no mission (no dock, …) is a row
/// saying so.
fn run_room(
    layout: &suite::Layout,
    kind: Kind,
    settings: &uvbot_mission::MissionSettings,
    a: &SuiteArgs,
) -> Result<Vec<Row>> {
    let rooms = a.output.join("rooms");
    std::fs::create_dir_all(&rooms).with_context(|| format!("creating {}", rooms.display()))?;
    let file = rooms.join(format!("{}.toml", layout.name));
    let text = layout.toml(a.opts.points_per_m2.unwrap_or(400.0));
    uvbot_core::write_atomic(&file, text.as_bytes())
        .with_context(|| format!("writing {}", file.display()))?;
    let out = a.output.join(&layout.name);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let scene = load(&file.to_string_lossy(), &a.opts)?;
    let bars = crate::Bars::new(a.opts.quiet);
    let prepared = crate::prepare::run(scene, settings, a.opts.prepare, &out);
    let rows = match prepared.and_then(|(scene, prep)| {
        let (room, missions) =
            crate::compare::simulate(&scene, None, settings, Some(&prep), &out, &bars)?;
        if let Some(h) = missions.iter().find(|m| m.robot == RobotKind::ArmbotH) {
            let figures = access::measure(&scene, &room, h, &layout.name, kind.name())?;
            access::write_room(&figures, &out)?;
        }
        Ok((scene, prep, missions))
    }) {
        Ok((scene, prep, missions)) => {
            let sections = uvbot_report::Sections {
                perception: None,
                preparation: Some(&prep),
                prepared: a.opts.prepare,
            };
            crate::compare::write_report(&scene, &missions, &sections, &out)?;
            missions
                .iter()
                .map(|m| row(&layout.name, kind, m))
                .collect()
        }
        Err(e) => {
            println!("{}: no mission: {e:#}", layout.name);
            vec![Row::failed(&layout.name, kind.name())]
        }
    };
    table::write_room(&rows, &out)?;
    Ok(rows)
}

/// A mission's row: cards and area at the true poses where it was driven
/// on localization (else as planned).
fn row(room: &str, kind: Kind, m: &Mission) -> Row {
    let (cards, hot, all, contacts) = match &m.truth {
        Some(t) => (
            &t.coverage,
            t.area.hotspot_share_true,
            t.area.share_true,
            t.contacts(),
        ),
        None => (
            &m.coverage.card_coverage(),
            m.coverage.hotspot_area_share,
            m.coverage.area_share,
            0,
        ),
    };
    Row {
        room: room.to_string(),
        kind: kind.name().to_string(),
        robot: m.robot.name().to_string(),
        hcr: Some(cards.hcr_percent()),
        ocr: Some(cards.ocr_percent()),
        hot_area: Some(100.0 * hot),
        all_area: Some(100.0 * all),
        et_s: Some(m.execution_time_s()),
        contacts: Some(contacts),
        legs_reached: Some(m.legs_reached()),
        legs: Some(m.legs.len()),
        unreachable_hot_area_m2: Some(m.unreachable_hotspot_area_m2()),
    }
}

impl Row {
    /// The row as the line printed per room and robot.
    pub fn line(&self) -> String {
        let f = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.1} %"));
        format!(
            "{:<28} {:<10} HCR {:>7} OCR {:>7} hot area {:>7} ET {:>12} contacts {:>6} legs {}/{}",
            self.room,
            self.robot,
            f(self.hcr),
            f(self.ocr),
            f(self.hot_area),
            self.et_s.map_or("—".into(), format_duration),
            self.contacts.map_or("—".into(), |c| c.to_string()),
            self.legs_reached.map_or("—".into(), |c| c.to_string()),
            self.legs.map_or("—".into(), |c| c.to_string()),
        )
    }
}
