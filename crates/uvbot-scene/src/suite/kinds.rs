//! The rooms, one function per kind, laid out by the rules of
//! `../shared/ROOMS.md` (US FGI Guidelines, SCCM ICU design): beds head to
//! a wall with at least 0.91 m beside and at the foot (1.22 m at the foot
//! in multi-bed rooms), at least 9.3 m² for a single room and 7.4 m² per
//! bed, ICU rooms at least 23 m² and 4.5 m on the shorter side, an
//! anteroom of at least 1.9 m² to an isolation room. Fixed pieces first
//! (doors, sinks, tall cabinets), then what staff leave where it is used
//! (chairs and over-bed tables in the bed's aisles, carts at its head).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::furniture::{self, place, Fixture, Spot};
use super::layout::{Layout, Rect, Wall};

fn rect_floor(w: f64, d: f64) -> Vec<[f64; 2]> {
    vec![[0.0, 0.0], [w, 0.0], [w, d], [0.0, d]]
}

/// A rectangle `w` × `d` with a `nw` × `nd` notch cut from its front-left
/// corner (an en-suite bathroom, an anteroom): six walls, the notch's two
/// being walls 4 (along x, at y = nd) and 5 (along y, at x = nw).
fn notched_floor(w: f64, d: f64, nw: f64, nd: f64) -> Vec<[f64; 2]> {
    vec![[nw, 0.0], [w, 0.0], [w, d], [0.0, d], [0.0, nd], [nw, nd]]
}

/// A spot `width` × `depth` against a random wall of the room, its back
/// 2–20 cm off it; near a corner when `corner`.
fn wall_spot(
    rng: &mut ChaCha8Rng,
    l: &Layout,
    width: f64,
    depth: f64,
    corner: bool,
) -> Option<Spot> {
    let wall = l.wall(rng.random_range(0..l.floor.len()));
    let len = wall.length_m();
    if len < width + 0.1 {
        return None;
    }
    let gap = rng.random_range(0.02..0.2);
    let t = if corner {
        let e = rng.random_range(0.02..0.2) + width / 2.0;
        if rng.random::<bool>() {
            e
        } else {
            len - e
        }
    } else {
        rng.random_range(width / 2.0 + 0.02..len - width / 2.0 - 0.02)
    };
    Some(Spot::against(&wall, t, width, depth, gap))
}

/// The entrance on `wall`: the door, the light switch and a hand-rub
/// dispenser beside its latch edge.
fn entrance(l: &mut Layout, rng: &mut ChaCha8Rng, wall: Wall, t_range: (f64, f64)) {
    let width = rng.random_range(0.9..1.1);
    let t = rng.random_range(t_range.0..t_range.1);
    let latch = if rng.random::<bool>() { 1.0 } else { -1.0 };
    furniture::door(l, &wall, "door", t, width, latch);
    // beside the latch edge, or beyond the hinge where the wall ends first
    let len = wall.length_m();
    let beside = |off: f64| {
        [latch, -latch]
            .map(|side| t + side * (width / 2.0 + off))
            .into_iter()
            .find(|t1| *t1 > 0.2 && *t1 < len - 0.2)
    };
    if let Some(s) = beside(rng.random_range(0.12..0.25)) {
        let f = Fixture {
            id: "light-switch",
            class: "switch",
            size_m: [0.08, 0.02, 0.12],
            z_m: 1.1,
            hotspot: None,
        };
        furniture::on_wall(l, &wall, s, &f);
    }
    if let Some(s) = beside(0.45) {
        // hand-rub dispensers are high-touch; the class is not in the risk table
        let f = Fixture {
            id: "dispenser",
            class: "dispenser",
            size_m: [0.12, 0.1, 0.25],
            z_m: 1.15,
            hotspot: Some(true),
        };
        furniture::on_wall(l, &wall, s, &f);
    }
}

/// A patient's bay around the bed `n` (head toward +y, centred on `cx`,
/// the head `head_y`): a bedside cabinet at one side of the head, an IV
/// pole (with a pump in `icu`) at the other, an over-bed table and a chair
/// where staff leave them: in the aisles beside the bed or at its foot.
/// The side of the cabinet comes back.
fn bay(l: &mut Layout, rng: &mut ChaCha8Rng, n: usize, cx: f64, head_y: f64, icu: bool) -> f64 {
    let bed = furniture::bed(l, rng, n, cx, head_y);
    let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
    let b = Bay {
        n,
        bed,
        cx,
        head_y,
        icu,
    };
    let mut sides = Sides { tries: 0 };
    let side = head_pieces(l, rng, &b, side, &mut sides);
    aisle_pieces(l, rng, &b, side, &mut sides);
    side
}

/// A bed and what its bay's pieces are placed around.
struct Bay {
    n: usize,
    bed: Rect,
    cx: f64,
    head_y: f64,
    icu: bool,
}

impl Bay {
    /// The bed's long edge on `side` (±1: +x, −x), its x.
    fn edge(&self, side: f64) -> f64 {
        if side > 0.0 {
            self.bed.x1
        } else {
            self.bed.x0
        }
    }
}

/// Each piece on its side of the bed for 30 tries, then on the other (a
/// bed against a wall), counting every try of the bay.
struct Sides {
    tries: usize,
}

impl Sides {
    fn either(&mut self, s: f64) -> f64 {
        self.tries += 1;
        if self.tries % 60 < 30 {
            s
        } else {
            -s
        }
    }
}

/// The bedside cabinet at the head on `side` (or the other), the IV pole
/// opposite; the cabinet's side.
fn head_pieces(
    l: &mut Layout,
    rng: &mut ChaCha8Rng,
    b: &Bay,
    mut side: f64,
    sides: &mut Sides,
) -> f64 {
    let (n, head_y) = (b.n, b.head_y);
    if let Some(s) = place(l, rng, "bedside cabinet", 0.02, |r, _| {
        let side = sides.either(side);
        let x = b.edge(side) + side * (r.random_range(0.03..0.3) + 0.225);
        let y = head_y - r.random_range(0.0..0.15) - 0.225;
        Some(Spot {
            rect: Rect::centred(x, y, 0.45, 0.45),
            front: [0.0, -1.0],
        })
    }) {
        let h = rng.random_range(0.7..0.85);
        side = (s.rect.centre()[0] - b.cx).signum();
        furniture::cabinet(
            l,
            &format!("bedside-cabinet-{n}"),
            "bedside_cabinet",
            s,
            h,
            true,
        );
    }
    if let Some(s) = place(l, rng, "IV pole", 0.0, |r, _| {
        let side = -sides.either(-side);
        let x = b.edge(-side) - side * r.random_range(0.3..0.55);
        let y = head_y - r.random_range(0.3..1.2);
        Some(Spot {
            rect: Rect::centred(x, y, 0.56, 0.56),
            front: [-side, 0.0],
        })
    }) {
        let [x, y] = s.rect.centre();
        furniture::iv_pole(l, rng, &format!("iv-pole-{n}"), x, y, s.front, b.icu);
    }
    side
}

/// The over-bed table in an aisle or at the foot, the chair in an aisle
/// (in an ICU, the other one) or a corner.
fn aisle_pieces(l: &mut Layout, rng: &mut ChaCha8Rng, b: &Bay, side: f64, sides: &mut Sides) {
    let (n, bed, icu) = (b.n, b.bed, b.icu);
    let table_side = if rng.random::<bool>() { side } else { -side };
    let at_foot = rng.random_bool(0.3);
    if let Some(s) = place(l, rng, "over-bed table", 0.03, |r, _| {
        Some(if at_foot {
            let y = bed.y0 - r.random_range(0.05..0.4) - 0.225;
            let x = b.cx + r.random_range(-0.3..0.3);
            Spot {
                rect: Rect::centred(x, y, 0.75, 0.45),
                front: [0.0, -1.0],
            }
        } else {
            let table_side = sides.either(table_side);
            let x = b.edge(table_side) + table_side * (r.random_range(0.05..0.4) + 0.225);
            let y = r.random_range(bed.y0 + 0.4..bed.y1 - 0.5);
            Spot {
                rect: Rect::centred(x, y, 0.45, 0.75),
                front: [table_side, 0.0],
            }
        })
    }) {
        furniture::overbed_table(l, rng, &format!("overbed-table-{n}"), s);
    }
    let chair_side = if icu {
        -table_side
    } else if rng.random::<bool>() {
        side
    } else {
        -side
    };
    if let Some(s) = place(l, rng, "chair", 0.03, |r, l| {
        if r.random_bool(if icu { 0.85 } else { 0.6 }) {
            let x = b.edge(chair_side) + chair_side * (r.random_range(0.05..0.5) + 0.25);
            let y = r.random_range(bed.y0 + 0.2..bed.y1 - 0.6);
            Some(Spot {
                rect: Rect::centred(x, y, 0.5, 0.5),
                front: [-chair_side, 0.0],
            })
        } else {
            wall_spot(r, l, 0.5, 0.5, true)
        }
    }) {
        furniture::chair(l, rng, &format!("chair-{n}"), s);
    }
}

/// The sink (a counter 0.85 m high, its card on the top and front), a tall
/// cabinet (1.8–2.0 m) and a waste bin, against walls.
fn fixed_pieces(l: &mut Layout, rng: &mut ChaCha8Rng, cabinets: usize) {
    let (sw, sd) = (rng.random_range(0.5..0.65), rng.random_range(0.45..0.6));
    if let Some(s) = place(l, rng, "sink", 0.05, |r, l| wall_spot(r, l, sw, sd, false)) {
        furniture::cabinet(l, "sink", "sink", s, 0.85, true);
    }
    for k in 1..=cabinets {
        let (w, d) = (rng.random_range(0.6..1.0), rng.random_range(0.45..0.6));
        let h = rng.random_range(1.8..2.0);
        if let Some(s) = place(l, rng, "tall cabinet", 0.03, |r, l| {
            let corner = r.random::<bool>();
            wall_spot(r, l, w, d, corner)
        }) {
            furniture::cabinet(
                l,
                &format!("storage-cabinet-{k}"),
                "storage_cabinet",
                s,
                h,
                false,
            );
        }
    }
    if let Some(s) = place(l, rng, "waste bin", 0.03, |r, l| {
        wall_spot(r, l, 0.35, 0.35, true)
    }) {
        let [x, y] = s.rect.centre();
        let h = rng.random_range(0.4..0.6);
        l.item(
            "waste-bin",
            "waste_bin",
            [x, y, 0.0],
            super::layout::Geometry::Cylinder(0.17, h),
        );
        l.card("waste-bin", [x, y, h], [0.0, 0.0, 1.0]);
    }
}

/// A single-patient ward: one bed, its head on the back wall, aisles of
/// 0.91–1.5 m, a foot clearance of at least 0.91 m, the door in the front wall.
pub fn single_ward(rng: &mut ChaCha8Rng, name: String) -> Layout {
    let (a1, a2) = (rng.random_range(0.91..1.5), rng.random_range(0.91..1.5));
    let (w, d) = (1.0 + a1 + a2, rng.random_range(4.6..6.0));
    let mut l = Layout::new(name, rect_floor(w, d), rng.random_range(2.6..3.0));
    let front = l.wall(0);
    entrance(&mut l, rng, front, (0.9, w - 0.9));
    let head = d - rng.random_range(0.02..0.1);
    bay(&mut l, rng, 1, a1 + 0.5, head, false);
    fixed_pieces(&mut l, rng, 1);
    l
}

/// A two-bed ward: two beds side by side at the minimum clearances (0.91 m
/// to the walls and between them, 1.22 m at the foot), a bedside cabinet
/// between the heads, a monitor cart at the head of one outer aisle; on
/// half the rooms an L-shaped floor (a wardrobe niche cut from a corner).
pub fn two_bed_ward(rng: &mut ChaCha8Rng, name: String) -> Layout {
    let aisles = [0.91, 0.91, 0.91].map(|m: f64| m + rng.random_range(0.0..0.3));
    let w = 2.0 + aisles.iter().sum::<f64>();
    let d = 2.1 + rng.random_range(1.22..1.6) + rng.random_range(1.3..1.9);
    let floor = if rng.random::<bool>() {
        notched_floor(w, d, rng.random_range(0.9..1.3), rng.random_range(1.0..1.6))
    } else {
        rect_floor(w, d)
    };
    let notch = floor.len() > 4;
    let mut l = Layout::new(name, floor, rng.random_range(2.6..3.0));
    let front = l.wall(0);
    entrance(&mut l, rng, front, (0.8, front.length_m() - 0.8));
    let head = d - rng.random_range(0.02..0.08);
    let cx = [aisles[0] + 0.5, aisles[0] + 1.0 + aisles[1] + 0.5];
    for (k, x) in cx.iter().enumerate() {
        bay(&mut l, rng, k + 1, *x, head, false);
    }
    let outer = rng.random::<bool>();
    if let Some(s) = place(&mut l, rng, "monitor cart", 0.02, |r, _| {
        let x = if outer {
            w - aisles[2] / 2.0
        } else {
            aisles[0] / 2.0
        } + r.random_range(-0.1..0.1);
        let y = head - r.random_range(0.25..1.2);
        Some(Spot {
            rect: Rect::centred(x, y, 0.5, 0.45),
            front: [0.0, -1.0],
        })
    }) {
        let h = rng.random_range(1.1..1.4);
        furniture::cabinet(&mut l, "monitor-cart", "medical_machine", s, h, true);
    }
    fixed_pieces(&mut l, rng, if notch { 1 } else { 2 });
    l
}

/// An ICU bay: at least 23 m² and 4.5 m on its shorter side, the bed in
/// the middle; a ventilator at its head, a monitor on the wall above it,
/// an IV pole with a pump, a chair in one aisle and an over-bed table in
/// the other; a supply cabinet; a wide door.
pub fn icu_bay(rng: &mut ChaCha8Rng, name: String) -> Layout {
    let (w, d) = (rng.random_range(4.6..5.6), rng.random_range(5.0..6.2));
    let mut l = Layout::new(name, rect_floor(w, d), rng.random_range(2.7..3.0));
    let front = l.wall(0);
    entrance(&mut l, rng, front, (1.0, w - 1.0));
    let head = d - rng.random_range(0.3..0.6);
    let cx = w / 2.0 + rng.random_range(-0.3..0.3);
    let side = bay(&mut l, rng, 1, cx, head, true);
    let vent_side = -side;
    if let Some(s) = place(&mut l, rng, "ventilator", 0.02, |r, _| {
        let x = cx + vent_side * (0.5 + r.random_range(0.5..0.9));
        Some(Spot {
            rect: Rect::centred(x, head - r.random_range(0.0..1.2), 0.5, 0.5),
            front: [-vent_side, 0.0],
        })
    }) {
        let h = rng.random_range(1.2..1.4);
        furniture::cabinet(&mut l, "ventilator", "medical_machine", s, h, true);
    }
    let back = l.wall(2);
    let t = w - cx + side * rng.random_range(0.8..1.2);
    let f = Fixture {
        id: "wall-monitor",
        class: "monitor",
        size_m: [0.45, 0.08, 0.35],
        z_m: rng.random_range(1.5..1.7),
        hotspot: None,
    };
    furniture::on_wall(&mut l, &back, t, &f);
    fixed_pieces(&mut l, rng, 1);
    l
}

/// An isolation room: the anteroom (1.9–3.2 m²) cut from a front corner,
/// the door into the room in its side wall; the bed's long side 10–20 cm
/// from a side wall (one aisle only).
pub fn isolation_room(rng: &mut ChaCha8Rng, name: String) -> Layout {
    let (w, d) = (rng.random_range(3.4..4.2), rng.random_range(4.8..6.0));
    let (nw, nd) = (rng.random_range(1.4..1.8), rng.random_range(1.4..1.8));
    let mut l = Layout::new(
        name,
        notched_floor(w, d, nw, nd),
        rng.random_range(2.6..3.0),
    );
    let side_wall = l.wall(5);
    entrance(&mut l, rng, side_wall, (0.55, nd - 0.55));
    let against_left = rng.random::<bool>();
    let gap = rng.random_range(0.1..0.2);
    let cx = if against_left {
        gap + 0.5
    } else {
        w - gap - 0.5
    };
    let head = d - rng.random_range(0.02..0.1);
    bay(&mut l, rng, 1, cx, head, false);
    fixed_pieces(&mut l, rng, 1);
    l
}

/// A clinic / exam room: an exam table along a wall, a stool, a desk with
/// a monitor, a visitor chair, a device cart, a sink, a cabinet.
pub fn exam_room(rng: &mut ChaCha8Rng, name: String) -> Layout {
    let (w, d) = (rng.random_range(3.0..3.8), rng.random_range(3.4..4.4));
    let mut l = Layout::new(name, rect_floor(w, d), rng.random_range(2.6..3.0));
    let front = l.wall(0);
    entrance(&mut l, rng, front, (0.8, w - 0.8));
    if let Some(s) = place(&mut l, rng, "exam table", 0.05, |r, l| {
        let wall = l.wall(r.random_range(1..4));
        let len = wall.length_m();
        let t = r.random_range(1.0..(len - 1.0).max(1.01));
        Some(Spot::against(&wall, t, 1.9, 0.7, r.random_range(0.1..0.2)))
    }) {
        let h = rng.random_range(0.75..0.85);
        furniture::cabinet(&mut l, "exam-table", "examination_table", s, h, true);
        let [x, y] = s.rect.centre();
        l.card(
            "exam-table",
            [x + 0.2 * s.front[1], y + 0.2 * s.front[0], h],
            [0.0, 0.0, 1.0],
        );
    }
    if let Some(s) = place(&mut l, rng, "desk", 0.05, |r, l| {
        let corner = r.random::<bool>();
        wall_spot(r, l, 1.2, 0.6, corner)
    }) {
        furniture::cabinet(&mut l, "desk", "table", s, 0.74, true);
        let [x, y] = s.rect.centre();
        let (mx, my) = (x - s.front[0] * 0.15, y - s.front[1] * 0.15);
        let e = if s.front[0].abs() > 0.5 {
            [0.04, 0.5, 0.32]
        } else {
            [0.5, 0.04, 0.32]
        };
        l.item(
            "desk-monitor",
            "monitor",
            [mx, my, 0.74],
            super::layout::Geometry::Box(e),
        );
        let face = [
            mx + s.front[0] * e[0] / 2.0,
            my + s.front[1] * e[1] / 2.0,
            0.9,
        ];
        l.card("desk-monitor", face, [s.front[0], s.front[1], 0.0]);
    }
    for (id, size) in [("stool", 0.5), ("chair-1", 0.5)] {
        if let Some(s) = place(&mut l, rng, id, 0.03, |r, l| {
            let x = r.random_range(0.4..w - 0.4);
            let y = r.random_range(0.4..d - 0.4);
            if r.random::<bool>() {
                wall_spot(r, l, size, size, true)
            } else {
                Some(Spot {
                    rect: Rect::centred(x, y, size, size),
                    front: [0.0, -1.0],
                })
            }
        }) {
            furniture::chair(&mut l, rng, id, s);
        }
    }
    if let Some(s) = place(&mut l, rng, "device cart", 0.03, |r, l| {
        wall_spot(r, l, 0.5, 0.45, true)
    }) {
        let h = rng.random_range(0.9..1.1);
        furniture::cabinet(&mut l, "device-cart", "medical_device", s, h, true);
    }
    fixed_pieces(&mut l, rng, 1);
    l
}

/// A single ward with an en-suite bathroom in a front corner (an L-shaped
/// floor): the bathroom's door in its wall to the room, with its handle.
pub fn ensuite_ward(rng: &mut ChaCha8Rng, name: String) -> Layout {
    let (a1, a2) = (rng.random_range(0.91..1.5), rng.random_range(0.91..1.5));
    let (nw, nd) = (rng.random_range(1.6..2.2), rng.random_range(1.8..2.4));
    let w = 1.0 + a1 + a2 + rng.random_range(0.3..0.8);
    let d = nd + 2.2 + rng.random_range(0.95..1.8);
    let mut l = Layout::new(
        name,
        notched_floor(w, d, nw, nd),
        rng.random_range(2.6..3.0),
    );
    let front = l.wall(0);
    entrance(&mut l, rng, front, (0.6, front.length_m() - 0.6));
    let bath = l.wall(4);
    let bw = rng.random_range(0.8..0.9);
    furniture::door(
        &mut l,
        &bath,
        "bathroom-door",
        nw / 2.0,
        bw,
        if rng.random::<bool>() { 1.0 } else { -1.0 },
    );
    let head = d - rng.random_range(0.02..0.1);
    let cx = w - a2 - 0.5;
    bay(&mut l, rng, 1, cx, head, false);
    fixed_pieces(&mut l, rng, 1);
    l
}
