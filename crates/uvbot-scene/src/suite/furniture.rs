//! The pieces of hospital furniture, each drawn as the boxes and cylinders
//! it is made of, with its cards on the faces a hand touches: rail outer
//! faces and tops, table and seat tops, cabinet tops and fronts, handles,
//! switches, dispensers. Sizes are those of common hospital furniture
//! (`../shared/ROOMS.md`: bed 1.0 × 2.1 m, mattress 0.5–0.7 m, rails
//! 0.3–0.4 m above it; over-bed tables 0.75–1.1 m high on a base a chassis
//! cannot pass under).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::layout::{Geometry, Layout, Rect, Wall};

/// A footprint and the direction its front faces (unit, along x or y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spot {
    /// Its floor footprint, m.
    pub rect: Rect,
    /// Its front's outward normal.
    pub front: [f64; 2],
}

impl Spot {
    /// A piece against `wall`: `width_m` along it, `depth_m` deep, its
    /// back `gap_m` off the wall, its middle `t_m` along it.
    pub fn against(wall: &Wall, t_m: f64, width_m: f64, depth_m: f64, gap_m: f64) -> Spot {
        Spot {
            rect: wall.footprint(t_m, width_m, depth_m, gap_m),
            front: wall.inward(),
        }
    }
}

/// Tries `tries` spots drawn by `draw` and takes the first that fits with
/// `gap_m` to everything taken; marks it taken.
pub fn place(
    l: &mut Layout,
    rng: &mut ChaCha8Rng,
    what: &str,
    gap_m: f64,
    mut draw: impl FnMut(&mut ChaCha8Rng, &Layout) -> Option<Spot>,
) -> Option<Spot> {
    for _ in 0..60 {
        if let Some(s) = draw(rng, l) {
            if l.fits(&s.rect, gap_m) {
                l.taken.push(s.rect);
                return Some(s);
            }
        }
    }
    l.skipped.push(format!("{what}: no free spot"));
    None
}

/// The centre of a box's face with outward normal `n` (horizontal) at
/// height `z_m`.
fn side_point(r: &Rect, n: [f64; 2], z_m: f64) -> [f64; 3] {
    let [cx, cy] = r.centre();
    [
        cx + n[0] * (r.x1 - r.x0) / 2.0,
        cy + n[1] * (r.y1 - r.y0) / 2.0,
        z_m,
    ]
}

fn size(r: &Rect, h: f64) -> Geometry {
    Geometry::Box([r.x1 - r.x0, r.y1 - r.y0, h])
}

fn foot(r: &Rect, z: f64) -> [f64; 3] {
    let [cx, cy] = r.centre();
    [cx, cy, z]
}

/// A box on the floor with cards on its top and front.
pub fn cabinet(l: &mut Layout, id: &str, class: &str, s: Spot, h: f64, top_card: bool) {
    l.item(id, class, foot(&s.rect, 0.0), size(&s.rect, h));
    if top_card {
        let [cx, cy] = s.rect.centre();
        l.card(id, [cx, cy, h], [0.0, 0.0, 1.0]);
    }
    let z = if h > 1.5 { 1.1 } else { h * 0.6 };
    l.card(
        id,
        side_point(&s.rect, s.front, z),
        [s.front[0], s.front[1], 0.0],
    );
}

/// A hospital bed, head toward +y at `head_y`, centred on `cx`: the bed,
/// head rails (and foot rails on some beds), cards on each rail's outer
/// face or top, on the mattress and the foot end.
pub fn bed(l: &mut Layout, rng: &mut ChaCha8Rng, n: usize, cx: f64, head_y: f64) -> Rect {
    let id = format!("bed-{n}");
    let r = Rect::centred(cx, head_y - 1.05, 1.0, 2.1);
    let mattress = rng.random_range(0.5..0.7);
    l.item(&id, "bed", foot(&r, 0.0), size(&r, mattress));
    l.taken.push(r);
    let rail_h = rng.random_range(0.3..0.4);
    let foot_rails = rng.random::<bool>();
    for (k, side) in [-1.0, 1.0].into_iter().enumerate() {
        let x = cx + side * 0.48;
        let mut rails = vec![("head", head_y - 0.55, rng.random_range(0.8..1.0))];
        if foot_rails {
            rails.push(("foot", head_y - 1.55, rng.random_range(0.7..0.8)));
        }
        for (part, y, len) in rails {
            let rid = format!("{id}.rail-{}-{part}", ["left", "right"][k]);
            l.item(
                &rid,
                "bed_rail",
                [x, y, mattress],
                Geometry::Box([0.04, len, rail_h]),
            );
            l.card(&rid, [x, y, mattress + rail_h], [0.0, 0.0, 1.0]);
            l.card(
                &rid,
                [x + side * 0.02, y + 0.2, mattress + rail_h / 2.0],
                [side, 0.0, 0.0],
            );
        }
    }
    l.card(&id, [cx, head_y - 1.8, mattress], [0.0, 0.0, 1.0]);
    l.card(
        &id,
        [cx + 0.2, head_y - 2.1, mattress / 2.0],
        [0.0, -1.0, 0.0],
    );
    r
}

/// An over-bed table on `s` (its base's footprint, 0.45 × 0.75 m): an
/// H-base 5 cm high, a post at the front end, the top above the base.
pub fn overbed_table(l: &mut Layout, rng: &mut ChaCha8Rng, id: &str, s: Spot) {
    let top = rng.random_range(0.75..1.1);
    let r = s.rect;
    let [cx, cy] = r.centre();
    l.item(
        &format!("{id}.base"),
        "table_base",
        foot(&r, 0.0),
        size(&r, 0.05),
    );
    let (px, py) = (cx + s.front[0] * 0.15, cy + s.front[1] * 0.15);
    l.item(
        &format!("{id}.post"),
        "overbed_table",
        [px, py, 0.05],
        Geometry::Cylinder(0.025, top - 0.08),
    );
    let (sx, sy) = (r.x1 - r.x0, r.y1 - r.y0);
    let tid = format!("{id}.top");
    let (w, d) = if sx < sy { (0.4, 0.8) } else { (0.8, 0.4) };
    l.item(
        &tid,
        "overbed_table",
        [cx, cy, top - 0.03],
        Geometry::Box([w, d, 0.03]),
    );
    l.card(&tid, [cx + 0.05, cy - 0.05, top], [0.0, 0.0, 1.0]);
    let rr = Rect::centred(cx, cy, w, d);
    l.card(
        &tid,
        side_point(&rr, s.front, top - 0.015),
        [s.front[0], s.front[1], 0.0],
    );
}

/// A chair on `s` (0.5 × 0.5 m): seat, back on the side away from its
/// front, four legs; a card on the seat and on the back's top.
pub fn chair(l: &mut Layout, rng: &mut ChaCha8Rng, id: &str, s: Spot) {
    let seat_z = rng.random_range(0.42..0.47);
    let [cx, cy] = s.rect.centre();
    let sid = format!("{id}.seat");
    l.item(
        &sid,
        "chair",
        [cx, cy, seat_z],
        Geometry::Box([0.45, 0.45, 0.05]),
    );
    l.card(&sid, [cx, cy, seat_z + 0.05], [0.0, 0.0, 1.0]);
    let (bx, by) = (cx - s.front[0] * 0.205, cy - s.front[1] * 0.205);
    let back = if s.front[0].abs() > 0.5 {
        [0.04, 0.45, 0.45]
    } else {
        [0.45, 0.04, 0.45]
    };
    let bid = format!("{id}.back");
    l.item(
        &bid,
        "chair_back",
        [bx, by, seat_z + 0.05],
        Geometry::Box(back),
    );
    l.card(&bid, [bx, by, seat_z + 0.5], [0.0, 0.0, 1.0]);
    for (k, (dx, dy)) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        l.item(
            &format!("{id}.leg-{}", k + 1),
            "chair_leg",
            [cx + dx * 0.19, cy + dy * 0.19, 0.0],
            Geometry::Cylinder(0.015, seat_z),
        );
    }
}

/// An IV pole at `(x, y)` on a five-star base (0.28 m radius, 5 cm high),
/// with an infusion pump clamped on it above hand height when `pump`;
/// cards on the pole at hand height (1.1 m, facing `front`, below the
/// pump) and on the pump's face.
pub fn iv_pole(
    l: &mut Layout,
    rng: &mut ChaCha8Rng,
    id: &str,
    x: f64,
    y: f64,
    front: [f64; 2],
    pump: bool,
) {
    let h = rng.random_range(1.8..2.0);
    l.item(
        &format!("{id}.base"),
        "iv_pole_base",
        [x, y, 0.0],
        Geometry::Cylinder(0.28, 0.05),
    );
    let pid = format!("{id}.pole");
    l.item(
        &pid,
        "iv_pole",
        [x, y, 0.05],
        Geometry::Cylinder(0.015, h - 0.05),
    );
    l.card(
        &pid,
        [x + front[0] * 0.015, y + front[1] * 0.015, 1.1],
        [front[0], front[1], 0.0],
    );
    if pump {
        let z = rng.random_range(1.25..1.45);
        let (px, py) = (x + front[0] * 0.1, y + front[1] * 0.1);
        let pid = format!("{id}.pump");
        let e = if front[0].abs() > 0.5 {
            [0.17, 0.2, 0.25]
        } else {
            [0.2, 0.17, 0.25]
        };
        l.item(&pid, "medical_device", [px, py, z], Geometry::Box(e));
        let r = Rect::centred(px, py, e[0], e[1]);
        l.card(
            &pid,
            side_point(&r, front, z + 0.12),
            [front[0], front[1], 0.0],
        );
    }
}

/// A fixture on a wall: a switch, a dispenser, a wall monitor.
pub struct Fixture<'a> {
    /// Object id.
    pub id: &'a str,
    /// Object class.
    pub class: &'a str,
    /// `[width along the wall, depth, height]`, m.
    pub size_m: [f64; 3],
    /// Height of its bottom, m.
    pub z_m: f64,
    /// Overrides the risk table (a class not in it).
    pub hotspot: Option<bool>,
}

/// Mounts `f` on `wall`, its middle `t_m` along it; a card on its face.
pub fn on_wall(l: &mut Layout, wall: &Wall, t_m: f64, f: &Fixture) {
    let e = f.size_m;
    let r = wall.footprint(t_m, e[0], e[1], 0.0);
    l.item(f.id, f.class, foot(&r, f.z_m), size(&r, e[2]));
    if let Some(it) = l.items.last_mut() {
        it.hotspot = f.hotspot;
    }
    let n = wall.inward();
    l.card(
        f.id,
        side_point(&r, n, f.z_m + e[2] / 2.0),
        [n[0], n[1], 0.0],
    );
}

/// A door in `wall`, `t_m` along it, `width_m` wide: the leaf (4 cm, in
/// the room), its handle at the latch edge, a card on the leaf's push
/// plate; the manoeuvring space in front of it kept clear (1.2 m deep, the
/// leaf's width and 0.45 m at the latch side, after ADA 404.2.4).
pub fn door(l: &mut Layout, wall: &Wall, id: &str, t_m: f64, width_m: f64, latch: f64) {
    let leaf = wall.footprint(t_m, width_m, 0.04, 0.0);
    l.item(id, "door", foot(&leaf, 0.0), size(&leaf, 2.05));
    let n = wall.inward();
    l.card(id, side_point(&leaf, n, 1.25), [n[0], n[1], 0.0]);
    let ht = t_m + latch * (width_m / 2.0 - 0.1);
    let h = wall.footprint(ht, 0.12, 0.05, 0.04);
    let hid = format!("{id}-handle");
    l.item(&hid, "door_handle", foot(&h, 0.98), size(&h, 0.04));
    l.card(&hid, side_point(&h, n, 1.0), [n[0], n[1], 0.0]);
    let (a, b) = if latch > 0.0 {
        (t_m - width_m / 2.0 - 0.1, t_m + width_m / 2.0 + 0.45)
    } else {
        (t_m - width_m / 2.0 - 0.45, t_m + width_m / 2.0 + 0.1)
    };
    let clear = wall.footprint((a + b) / 2.0, b - a, 1.2, 0.0);
    l.taken.push(clear);
}
