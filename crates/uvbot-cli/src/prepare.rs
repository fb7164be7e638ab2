//! The room-preparation list (`uvbot_mission::prepare`) as `plan` and
//! `compare` print it and write it (`OUTPUT/preparation.json`), and
//! `--prepare`: the room planned with its moves made.

use std::path::Path;

use anyhow::{Context, Result};
use uvbot_mission::{prepare, MissionSettings};
use uvbot_scene::Scene;

/// Finds the list, prints and writes it; with `apply`, the scene as
/// prepared. The list comes back for the report.
pub fn run(
    scene: Scene,
    settings: &MissionSettings,
    apply: bool,
    out: &Path,
) -> Result<(Scene, prepare::Preparation)> {
    let prep = prepare::suggest(&scene, settings)?;
    let path = out.join("preparation.json");
    let text = serde_json::to_string_pretty(&prep)?;
    uvbot_core::write_atomic(&path, text.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    if prep.moves.is_empty() {
        if prep.blocked_m2 > 0.0 {
            println!(
                "room preparation: none found — moving no movable piece lets the arm reach more of the {:.2} m² of hotspot surface it cannot reach",
                prep.blocked_m2
            );
        }
        return Ok((scene, prep));
    }
    println!(
        "room preparation ({}): the arm cannot reach {:.2} m² of hotspot surface as the room is, {:.2} m² once prepared",
        if apply { "made: --prepare" } else { "plan with --prepare to make these moves" },
        prep.blocked_m2,
        prep.blocked_prepared_m2
    );
    for m in &prep.moves {
        println!("  {m}");
    }
    if !apply {
        return Ok((scene, prep));
    }
    let prepared = prep.apply(&scene).map_err(anyhow::Error::msg)?;
    Ok((prepared, prep))
}
