//! Rooms nobody tuned: patient rooms generated from a seed with the
//! furniture where it stands in a real room (the bed's head against the back
//! wall with rails on it, a bedside cabinet and an IV pole at its head, an
//! over-bed table at its foot, a chair in a front corner, a sink on a side
//! wall, the door in the front wall), cards on the high-touch surfaces.
//! Armbot-H runs on each; what it cannot do there is printed, not hidden,
//! and the checks that must hold anywhere are asserted.
#![allow(clippy::unwrap_used)]

use rand::{Rng, SeedableRng};
use uvbot_mission::{run, MissionSettings, MissionStatus, RobotKind, Room};

fn object(out: &mut String, id: &str, class: &str, pos: [f64; 3], geometry: &str) {
    out.push_str(&format!(
        "[[objects]]\nid = \"{id}\"\nclass = \"{class}\"\nposition_m = [{:.3}, {:.3}, {:.3}]\ngeometry = {geometry}\n\n",
        pos[0], pos[1], pos[2]
    ));
}

fn card(out: &mut String, id: usize, object: &str, pos: [f64; 3], normal: [f64; 3]) {
    out.push_str(&format!(
        "[[cards]]\nid = \"{id}\"\nobject = \"{object}\"\nposition_m = [{:.3}, {:.3}, {:.3}]\nnormal = [{}, {}, {}]\n\n",
        pos[0], pos[1], pos[2], normal[0], normal[1], normal[2]
    ));
}

/// A patient room from a seed, as scene TOML.
fn patient_room(seed: u64) -> String {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (w, d): (f64, f64) = (rng.random_range(3.4..4.6), rng.random_range(4.8..6.5));
    let mut s = format!(
        "name = \"generated-{seed}\"\n[sampling]\npoints_per_m2 = 40\n\n[room]\nfloor_polygon_m = [[0, 0], [{w:.3}, 0], [{w:.3}, {d:.3}], [0, {d:.3}]]\nheight_m = 2.7\n\n"
    );
    let bx = rng.random_range(1.4..w - 1.4);
    let by = d - 1.07;
    object(
        &mut s,
        "bed",
        "bed",
        [bx, by, 0.0],
        "{ type = \"box\", size_m = [1.0, 2.1, 0.6] }",
    );
    for (k, side) in [-1.0, 1.0].iter().enumerate() {
        let id = ["rail-left", "rail-right"][k];
        object(
            &mut s,
            id,
            "bed_rail",
            [bx + side * 0.47, by + 0.3, 0.6],
            "{ type = \"box\", size_m = [0.03, 1.2, 0.35] }",
        );
        card(
            &mut s,
            k + 1,
            id,
            [bx + side * 0.47, by + 0.3, 0.95],
            [0.0, 0.0, 1.0],
        );
    }
    let head_side = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let cab = [bx + head_side * 0.85, d - 0.25, 0.0];
    object(
        &mut s,
        "bedside-cabinet",
        "bedside_cabinet",
        cab,
        "{ type = \"box\", size_m = [0.45, 0.45, 0.7] }",
    );
    card(
        &mut s,
        3,
        "bedside-cabinet",
        [cab[0], cab[1], 0.7],
        [0.0, 0.0, 1.0],
    );
    object(
        &mut s,
        "iv-pole",
        "iv_pole",
        [bx + head_side * 0.8, d - 0.75, 0.0],
        "{ type = \"cylinder\", radius_m = 0.015, height_m = 1.8 }",
    );
    let tx = bx - head_side * 0.85;
    object(
        &mut s,
        "overbed-table",
        "overbed_table",
        [tx, d - 1.7, 0.76],
        "{ type = \"box\", size_m = [0.4, 0.7, 0.04] }",
    );
    object(
        &mut s,
        "overbed-post",
        "overbed_table",
        [tx, d - 1.7, 0.0],
        "{ type = \"cylinder\", radius_m = 0.025, height_m = 0.76 }",
    );
    card(
        &mut s,
        4,
        "overbed-table",
        [tx, d - 1.6, 0.8],
        [0.0, 0.0, 1.0],
    );
    // the chair in a front corner, the door in the other half of the front wall
    let left = rng.random::<bool>();
    let cx = if left { 0.35 } else { w - 0.35 };
    object(
        &mut s,
        "chair-seat",
        "chair",
        [cx, 0.45, 0.0],
        "{ type = \"box\", size_m = [0.45, 0.45, 0.45] }",
    );
    card(&mut s, 5, "chair-seat", [cx, 0.45, 0.45], [0.0, 0.0, 1.0]);
    let door_x = if left {
        rng.random_range(w * 0.5 + 0.5..w - 0.6)
    } else {
        rng.random_range(0.6..w * 0.5 - 0.5)
    };
    object(
        &mut s,
        "door",
        "door",
        [door_x, 0.025, 0.0],
        "{ type = \"box\", size_m = [0.9, 0.05, 2.0] }",
    );
    card(&mut s, 6, "door", [door_x, 0.05, 1.0], [0.0, 1.0, 0.0]);
    // the sink on the chair's side wall, between the chair and the bed
    let sx = if left { 0.2 } else { w - 0.2 };
    let sy = rng.random_range(1.4..d - 2.6);
    object(
        &mut s,
        "sink",
        "sink",
        [sx, sy, 0.0],
        "{ type = \"box\", size_m = [0.4, 0.5, 0.85] }",
    );
    card(&mut s, 7, "sink", [sx, sy, 0.85], [0.0, 0.0, 1.0]);
    card(&mut s, 8, "bed", [bx, by - 0.6, 0.6], [0.0, 0.0, 1.0]);
    card(&mut s, 9, "bed", [bx, by - 1.05, 0.3], [0.0, -1.0, 0.0]);
    s
}

#[test]
fn armbot_h_on_rooms_nobody_tuned() {
    let settings = MissionSettings::default();
    let mut full = 0;
    // one room in the suite (seed 3: its mission is the quickest, one leg
    // fails; a room where a third of the legs fail takes ≈ 60 s in the test
    // profile); UVBOT_GENERATED_ROOMS=N runs N rooms, seeds 3, 1, 2, 4, …
    let rooms: usize = std::env::var("UVBOT_GENERATED_ROOMS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let seeds = [3u64, 1, 2].into_iter().chain(4..).take(rooms);
    for seed in seeds {
        let text = patient_room(seed);
        let scene = uvbot_scene::parse_scene(
            &text,
            &format!("generated-{seed}.toml"),
            std::path::Path::new("."),
        )
        .unwrap_or_else(|e| panic!("generated room {seed} is not a valid scene: {e}\n{text}"));
        let room = match Room::new(&scene) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("room {seed}: no mission: {e}");
                continue;
            }
        };
        let m = run(&scene, &room, RobotKind::ArmbotH, &settings, &()).unwrap();
        let c = &m.coverage;
        eprintln!(
            "room {seed}: HCR {:.1} % OCR {:.1} %, hotspot area {:.1} %, ET {:.0} s, {} of {} legs, {} of {} points unreachable, LP {}",
            c.hcr_percent(), c.ocr_percent(), 100.0 * c.hotspot_area_share, m.execution_time_s(),
            m.legs_reached(), m.legs.len(), m.unreachable_points, m.points, m.status.name()
        );
        for n in &m.card_notes {
            eprintln!(
                "  card {} on {}: {:.1} < {:.0} mJ/cm² — {}",
                n.card, n.object, n.dose_mj_per_cm2, n.threshold_mj_per_cm2, n.why
            );
        }
        for (id, why, k) in &m.unswept {
            eprintln!("  {id}: {k} segments unswept, {why}");
        }
        // what must hold in any room: the plan is optimal over what it can
        // reach, every card below its line is explained, the loop closes
        assert_eq!(
            m.status,
            MissionStatus::Planned(uvbot_optimize::DwellStatus::Optimal),
            "room {seed}"
        );
        let below = m
            .card_dose_j_per_m2
            .iter()
            .zip(&scene.cards)
            .filter(|(dose, card)| {
                let thr = if scene.objects[card.object].hotspot {
                    scene.standards.hcr_threshold_j_per_m2
                } else {
                    scene.standards.ocr_threshold_j_per_m2
                };
                **dose < thr
            })
            .count();
        assert_eq!(
            below,
            m.card_notes.len(),
            "room {seed}: every card below its line has a reason"
        );
        assert_eq!(m.legs.last().unwrap().to, 0);
        full += (c.hcr_percent() == 100.0 && c.ocr_percent() == 100.0) as usize;
    }
    eprintln!("{full} of {rooms} generated rooms at HCR = OCR = 100 %");
}
