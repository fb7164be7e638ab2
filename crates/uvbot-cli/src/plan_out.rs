//! What `uvbot plan` prints: the plan's summary, per object and per card,
//! and what was left out or short.

use std::path::Path;

use uvbot_core::{dose_mj_per_cm2, format_duration};
use uvbot_optimize::DwellStatus;
use uvbot_plan::output;

/// What the sampler left out or turned, per object, when anything.
fn print_exposure(s: &output::Summary) {
    let list = |count: &dyn Fn(&output::ObjectSummary) -> usize| {
        let parts: Vec<String> = s
            .objects
            .iter()
            .filter(|o| count(o) > 0)
            .map(|o| format!("{} {}", o.id, count(o)))
            .collect();
        let total: usize = s.objects.iter().map(count).sum();
        (total, parts.join(", "))
    };
    let (contact, _) = list(&|o| o.contact_points_dropped);
    let (enclosed, enclosed_by) = list(&|o| o.enclosed_points_dropped);
    let (flipped, flipped_by) = list(&|o| o.normals_flipped);
    let (turned, turned_by) = list(&|o| o.faces_turned);
    if enclosed + flipped + turned == 0 {
        return;
    }
    let mut line = format!(
        "exposed        only surface a free point of the room sees is a target: {contact} points on contact faces dropped"
    );
    if enclosed > 0 {
        line += &format!("; {enclosed} enclosed points dropped ({enclosed_by})");
    }
    if turned > 0 {
        line += &format!("; {turned} mesh faces' winding repaired ({turned_by})");
    }
    if flipped > 0 {
        line += &format!("; {flipped} normals turned toward free space ({flipped_by})");
    }
    println!("{line}");
}

/// The whole summary `uvbot plan` prints, part by part.
pub(crate) fn print_summary(
    scene: &uvbot_scene::Scene,
    plan: &uvbot_plan::Plan,
    s: &output::Summary,
    out: &Path,
) {
    println!("== {} ({}) ==", s.scene, scene.source);
    print_room_mesh(scene);
    print_clipped(scene);
    print_work(plan, s);
    print_verdict(plan, s);
    print_objects(s);
    print_cards(scene, plan);
    print_shortfalls(plan, s);
    println!(
        "wrote          {}/{{plan.json, points.csv, points.ply, cards.csv}}",
        out.display()
    );
}

/// The scanned objects cut to the room (below the floor, through a wall).
pub(crate) fn print_clipped(scene: &uvbot_scene::Scene) {
    for c in &scene.clipped {
        println!("clipped        {c}");
    }
}

/// What was derived from a room given as one mesh.
fn print_room_mesh(scene: &uvbot_scene::Scene) {
    if let Some(r) = &scene.room_mesh {
        let floor = if r.floor_corners > 0 {
            format!(
                "floor polygon derived ({} corners, {:.1} m²)",
                r.floor_corners, r.floor_area_m2
            )
        } else {
            format!("floor polygon as given ({:.1} m²)", r.floor_area_m2)
        };
        println!(
            "room mesh      {}: {} parts (split by {}); the room's shell {} ({} triangles, chosen {}, not a target); \
             {floor}, height {:.2} m; {} zero-area triangles dropped",
            r.file,
            r.parts,
            r.split_by,
            r.shell_parts.join(", "),
            r.shell_triangles,
            r.shell_chosen,
            r.height_m,
            r.degenerate_triangles,
        );
    }
}

/// The plan's size and each stage's work and time.
fn print_work(plan: &uvbot_plan::Plan, s: &output::Summary) {
    let t = &plan.timings;
    let st = &plan.matrix_stats;
    println!(
        "surface points {:>8}   segments {:>6}   stops {:>3}   LP columns {:>6}",
        s.points, s.segments, s.stops, s.lp_columns
    );
    print_exposure(s);
    println!(
        "arm            {} segments from {} stops ({} at a fallback aim: 15-45 cm, or leaning 30-60°): reach map, then IK along each segment, {:.2} s",
        s.segments,
        s.stops - s.lamp_only_stops,
        s.fallback_segments,
        t.sweeps_s
    );
    if s.spots > 0 {
        println!(
            "spots          {} of the segments hold the head still, facing the points the LP found dearest (3 rounds, by its duals)",
            s.spots
        );
    }
    if s.lamp_only_stops > 0 {
        println!(
            "lamp stops     {} more stops where only the back lamps work, each given ≥ {:.0} s (kept of a {:.1} m lattice)",
            s.lamp_only_stops,
            uvbot_plan::LAMP_STOP_WORTH_S,
            uvbot_plan::LAMP_STOP_GRID_M
        );
    }
    println!(
        "dose matrix    {:>8} nonzeros, {} pairs, {} shadow rays, {:.2} s",
        s.lp_nonzeros, st.pairs_evaluated, st.rays_cast, t.matrix_s
    );
    println!(
        "LP             {} active rows, {} in the last LP, {} rounds, {} IPM iterations, {:.2} s",
        s.lp_active_rows, s.lp_rows_solved, s.lp_rounds, plan.solution.iterations, t.lp_s
    );
}

/// The plan's verdict and its UV time, in plain words.
fn print_verdict(plan: &uvbot_plan::Plan, s: &output::Summary) {
    // plain words here; the solver's own (status, slack, bounds) are in plan.json
    let unreachable = plan.solution.unreachable_rows.len();
    // with soft targets, points may be left short at the surface price
    let priced = if s.short_points > 0 {
        " (or left short at the surface price)"
    } else {
        ""
    };
    let verdict = match &s.status {
        DwellStatus::Optimal if unreachable == 0 => format!(
            "every surface point planned to its target{priced}, in the shortest UV time (checked point by point)"
        ),
        DwellStatus::Optimal => format!(
            "every surface point the arm's stops can reach planned to its target{priced}, in the shortest UV time; \
             {unreachable} points ({:.1} %) cannot be reached (see below)",
            100.0 * unreachable as f64 / s.points.max(1) as f64
        ),
        DwellStatus::Infeasible => {
            "no dwell times bring every reachable point to its target within the time limits per \
             segment and stop (raise max_segment_dwell_s or max_stop_dwell_s)"
                .to_string()
        }
        DwellStatus::SolverFailed(m) => format!("the optimizer failed: {m}"),
    };
    println!("plan           {verdict}");
    println!(
        "UV time        {}: lamps on at the stops {:.0} s in all, the arm sweeping {:.0} s of it",
        format_duration(s.total_dwell_s),
        s.total_dwell_s,
        s.arm_dwell_s,
    );
}

/// The table of objects: targets, points short, lowest doses, time.
fn print_objects(s: &output::Summary) {
    println!(
        "{:<20} {:>3} {:>6} {:>6} {:>12} {:>12} {:>14} {:>8} {:>8} {:>9}",
        "object",
        "hot",
        "target",
        "points",
        "short of it",
        "lowest dose",
        "lowest reached",
        "segments",
        "arm s",
        "stop s"
    );
    for o in &s.objects {
        if o.points == 0 && o.segments == 0 {
            continue;
        }
        let mut note = String::new();
        if o.segments_out_of_reach > 0 {
            note += &format!(" {} segs out of reach", o.segments_out_of_reach);
        }
        if o.segments_head_collision > 0 {
            note += &format!(" {} segs blocked", o.segments_head_collision);
        }
        println!(
            "{:<20} {:>3} {:>6.0} {:>6} {:>12} {:>12.1} {:>14.1} {:>8} {:>8.1} {:>9.1}{}",
            o.id,
            if o.hotspot { "yes" } else { "" },
            o.target_mj_per_cm2,
            o.points,
            o.unreachable_points,
            o.lowest_dose_mj_per_cm2,
            o.min_dose_mj_per_cm2,
            o.segments,
            o.arm_time_s,
            o.stop_time_s,
            note
        );
    }
}

/// The dosimeter cards against HCR's and OCR's thresholds.
fn print_cards(scene: &uvbot_scene::Scene, plan: &uvbot_plan::Plan) {
    let hcr = scene.standards.hcr_threshold_j_per_m2;
    let ocr = scene.standards.ocr_threshold_j_per_m2;
    let c = uvbot_sim::card_coverage(scene, &plan.card_dose_j_per_m2);
    println!(
        "cards          HCR {}/{} ≥ {:.0} mJ/cm², OCR {}/{} ≥ {:.0} mJ/cm²; lowest card {:.1} mJ/cm²",
        c.hotspot_cards_ok,
        c.hotspot_cards,
        dose_mj_per_cm2(hcr),
        c.cards_ok,
        c.cards,
        dose_mj_per_cm2(ocr),
        dose_mj_per_cm2(plan.card_dose_j_per_m2.iter().copied().fold(f64::INFINITY, f64::min))
    );
}

/// The points that cannot reach their target, and those left short.
fn print_shortfalls(plan: &uvbot_plan::Plan, s: &output::Summary) {
    let unreachable = plan.solution.unreachable_rows.len();
    let per_object = |count: fn(&output::ObjectSummary) -> usize| {
        s.objects
            .iter()
            .filter(|o| count(o) > 0)
            .map(|o| format!("{} {}", o.id, count(o)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let share = |n: usize| 100.0 * n as f64 / s.points.max(1) as f64;
    if unreachable > 0 {
        println!(
            "PARTIAL COVERAGE: {unreachable} of {} surface points ({:.1} %) cannot reach their target from the arm's segments and stops; per object: {}",
            s.points,
            share(unreachable),
            per_object(|o| o.unreachable_points)
        );
    }
    let short = plan.solution.short_rows.len();
    if short > 0 {
        println!(
            "LEFT SHORT: {short} of {} surface points ({:.1} %) stay below target because meeting them costs more than the surface price; per object: {}",
            s.points,
            share(short),
            per_object(|o| o.short_points)
        );
    }
}
