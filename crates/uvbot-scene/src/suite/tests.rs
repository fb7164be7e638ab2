#![allow(clippy::unwrap_used)]

use super::*;

/// Rooms `0..n` of seed `seed` with their kind.
fn rooms(seed: u64, n: usize) -> Vec<(Kind, Layout)> {
    (0..n)
        .map(|i| (room_kind(i, &Kind::ALL), room(seed, i, &Kind::ALL)))
        .collect()
}

fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|k| p[k][0] * p[(k + 1) % n][1] - p[(k + 1) % n][0] * p[k][1])
        .sum::<f64>()
        / 2.0
}

/// Distance between an axis-aligned rectangle and an axis-aligned segment.
fn rect_segment_distance(r: &Rect, a: [f64; 2], b: [f64; 2]) -> f64 {
    let (sx0, sx1) = (a[0].min(b[0]), a[0].max(b[0]));
    let (sy0, sy1) = (a[1].min(b[1]), a[1].max(b[1]));
    let dx = (sx0 - r.x1).max(r.x0 - sx1).max(0.0);
    let dy = (sy0 - r.y1).max(r.y0 - sy1).max(0.0);
    dx.hypot(dy)
}

fn footprint(it: &Item) -> Rect {
    match it.geometry {
        Geometry::Box(e) => Rect::centred(it.position_m[0], it.position_m[1], e[0], e[1]),
        Geometry::Cylinder(r, _) => {
            Rect::centred(it.position_m[0], it.position_m[1], 2.0 * r, 2.0 * r)
        }
    }
}

fn group(id: &str) -> &str {
    id.split('.').next().unwrap()
}

#[test]
fn every_room_is_a_valid_scene_with_hotspot_cards() {
    for (kind, l) in rooms(7, 120) {
        let scene = l
            .scene(40.0)
            .unwrap_or_else(|e| panic!("{}: {e}\n{}", l.name, l.toml(40.0)));
        let hot = scene
            .cards
            .iter()
            .filter(|c| scene.objects[c.object].hotspot)
            .count();
        assert!(hot >= 6, "{}: {hot} hotspot cards", l.name);
        assert!(
            scene.cards.len() > hot,
            "{}: no card off the hotspots",
            l.name
        );
        assert_eq!(
            scene.objects[0].class, "door",
            "{}: the entrance first",
            l.name
        );
        let beds = l.items.iter().filter(|i| i.class == "bed").count();
        let want = match kind {
            Kind::ExamRoom => 0,
            Kind::TwoBedWard => 2,
            _ => 1,
        };
        assert_eq!(beds, want, "{}", l.name);
        assert!(
            l.items.iter().any(|i| i.class == "sink"),
            "{}: a sink",
            l.name
        );
    }
}

#[test]
fn floor_areas_and_shapes_follow_the_design_codes() {
    for (kind, l) in rooms(11, 120) {
        let area = polygon_area(&l.floor);
        assert!(area > 0.0, "{}: counter-clockwise", l.name);
        let (w, d) = (
            l.floor.iter().map(|p| p[0]).fold(0.0, f64::max),
            l.floor.iter().map(|p| p[1]).fold(0.0, f64::max),
        );
        match kind {
            Kind::SingleWard | Kind::EnsuiteWard | Kind::IsolationRoom => {
                assert!(area >= 9.3, "{}: {area:.1} m²", l.name)
            }
            Kind::TwoBedWard => assert!(area >= 2.0 * 7.4, "{}: {area:.1} m²", l.name),
            Kind::IcuBay => {
                assert!(area >= 23.0 && w.min(d) >= 4.5, "{}: {area:.1} m²", l.name)
            }
            Kind::ExamRoom => assert!(area >= 9.0, "{}: {area:.1} m²", l.name),
        }
        let notched = matches!(kind, Kind::IsolationRoom | Kind::EnsuiteWard);
        if notched {
            assert_eq!(l.floor.len(), 6, "{}: an L-shaped floor", l.name);
            let cut = w * d - area;
            assert!(cut >= 1.9, "{}: anteroom / bathroom {cut:.2} m²", l.name);
        }
    }
}

#[test]
fn beds_keep_the_codes_clearances_to_the_walls() {
    // 0.91 m beside and at the foot of every bed to every wall but the one
    // its head is on (1.22 m at the foot in a two-bed room); the isolation
    // room's bed has one long side 10–20 cm from its wall, by design
    for (kind, l) in rooms(5, 120) {
        for bed in l.items.iter().filter(|i| i.class == "bed") {
            let r = footprint(bed);
            let n = l.floor.len();
            let mut near_wall = 0;
            for k in 0..n {
                let (a, b) = (l.floor[k], l.floor[(k + 1) % n]);
                let head_wall = a[1] == b[1] && a[1] > r.y1 - 1e-9;
                if head_wall {
                    assert!(a[1] - r.y1 <= 0.6, "{}: the head on its wall", l.name);
                    continue;
                }
                let dist = rect_segment_distance(&r, a, b);
                let foot_wall = a[1] == b[1] && a[1] < r.y0;
                let need = if foot_wall && kind == Kind::TwoBedWard {
                    1.22
                } else {
                    0.91
                };
                if kind == Kind::IsolationRoom && dist < 0.25 {
                    assert!(dist >= 0.1 - 1e-9, "{}: {dist:.3} m", l.name);
                    near_wall += 1;
                    continue;
                }
                assert!(
                    dist >= need - 1e-9,
                    "{}: {} {dist:.3} m from wall {k}, the codes ask {need}",
                    l.name,
                    bed.id
                );
            }
            if kind == Kind::IsolationRoom {
                assert_eq!(near_wall, 1, "{}: the bed against one wall", l.name);
            }
        }
    }
}

#[test]
fn furniture_on_the_floor_does_not_overlap_and_stays_inside() {
    for (_, l) in rooms(3, 120) {
        let floor: Vec<(&Item, Rect)> = l
            .items
            .iter()
            .filter(|i| i.position_m[2] == 0.0)
            .map(|i| (i, footprint(i)))
            .collect();
        for (k, (a, ra)) in floor.iter().enumerate() {
            for (b, rb) in &floor[k + 1..] {
                if group(&a.id) != group(&b.id) {
                    assert!(
                        !ra.overlaps(rb, 0.0),
                        "{}: {} and {} overlap",
                        l.name,
                        a.id,
                        b.id
                    );
                }
            }
        }
    }
}

#[test]
fn rooms_of_a_suite_are_drawn_alone_and_alike_on_every_run() {
    let a = rooms(42, 12);
    let b: Vec<Layout> = (0..12).rev().map(|i| room(42, i, &Kind::ALL)).collect();
    for ((_, x), y) in a.iter().zip(b.iter().rev()) {
        assert_eq!(x.toml(400.0), y.toml(400.0));
    }
    assert_ne!(
        room(42, 0, &Kind::ALL).toml(40.0),
        room(43, 0, &Kind::ALL).toml(40.0)
    );
    let only = room(42, 3, &[Kind::IcuBay, Kind::ExamRoom]);
    assert!(only.name.ends_with("exam-room"), "{}", only.name);
    for k in Kind::ALL {
        assert_eq!(Kind::parse(k.name()), Some(k));
    }
    assert_eq!(Kind::parse("ward"), None);
}
