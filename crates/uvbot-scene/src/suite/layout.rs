//! The generator's drawing board: a floor polygon with axis-aligned walls,
//! the furniture placed on it (each with its floor footprint), the cards,
//! and the test that a new piece fits (inside the walls, clear of what is
//! already there and of the door's manoeuvring space).

use std::fmt::Write as _;

/// An axis-aligned rectangle on the floor, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Lower x, m.
    pub x0: f64,
    /// Lower y, m.
    pub y0: f64,
    /// Upper x, m.
    pub x1: f64,
    /// Upper y, m.
    pub y1: f64,
}

impl Rect {
    /// The rectangle of size `sx` × `sy` centred on `(cx, cy)`.
    pub fn centred(cx: f64, cy: f64, sx: f64, sy: f64) -> Rect {
        Rect {
            x0: cx - sx / 2.0,
            y0: cy - sy / 2.0,
            x1: cx + sx / 2.0,
            y1: cy + sy / 2.0,
        }
    }

    /// Whether the two overlap once this one is grown by `gap_m` on every side.
    pub fn overlaps(&self, o: &Rect, gap_m: f64) -> bool {
        self.x0 - gap_m < o.x1
            && o.x0 < self.x1 + gap_m
            && self.y0 - gap_m < o.y1
            && o.y0 < self.y1 + gap_m
    }

    /// Its centre.
    pub fn centre(&self) -> [f64; 2] {
        [(self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0]
    }
}

/// A wall of the floor polygon: from `a` to `b`, counter-clockwise, with
/// the room on its left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Start corner, m.
    pub a: [f64; 2],
    /// End corner, m.
    pub b: [f64; 2],
}

impl Wall {
    /// Its length, m.
    pub fn length_m(&self) -> f64 {
        (self.b[0] - self.a[0]).hypot(self.b[1] - self.a[1])
    }

    /// Unit direction from `a` to `b`.
    pub fn along(&self) -> [f64; 2] {
        let l = self.length_m();
        [(self.b[0] - self.a[0]) / l, (self.b[1] - self.a[1]) / l]
    }

    /// Unit normal into the room.
    pub fn inward(&self) -> [f64; 2] {
        let d = self.along();
        [-d[1], d[0]]
    }

    /// The point `t_m` along the wall and `off_m` into the room.
    pub fn at(&self, t_m: f64, off_m: f64) -> [f64; 2] {
        let (d, n) = (self.along(), self.inward());
        [
            self.a[0] + d[0] * t_m + n[0] * off_m,
            self.a[1] + d[1] * t_m + n[1] * off_m,
        ]
    }

    /// The footprint of a piece `width_m` along the wall and `depth_m`
    /// deep, its back `gap_m` from the wall, its middle `t_m` along it.
    pub fn footprint(&self, t_m: f64, width_m: f64, depth_m: f64, gap_m: f64) -> Rect {
        let c = self.at(t_m, gap_m + depth_m / 2.0);
        let d = self.along();
        if d[0].abs() > 0.5 {
            Rect::centred(c[0], c[1], width_m, depth_m)
        } else {
            Rect::centred(c[0], c[1], depth_m, width_m)
        }
    }
}

/// A shape as the scene file writes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// A box standing on its position, `[x, y, z]` edges, m.
    Box([f64; 3]),
    /// A vertical cylinder standing on its position: radius, height, m.
    Cylinder(f64, f64),
}

/// One object of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// Object id; parts of one piece of furniture share the part before
    /// the first `.` (`chair-1.seat`, `chair-1.leg-2`).
    pub id: String,
    /// Object class (the risk table's names).
    pub class: String,
    /// Overrides the risk table where the class is not in it.
    pub hotspot: Option<bool>,
    /// Where it stands, m (boxes and cylinders stand on it, centred in x, y).
    pub position_m: [f64; 3],
    /// Its shape.
    pub geometry: Geometry,
}

/// A dosimeter card.
#[derive(Debug, Clone, PartialEq)]
pub struct CardSpec {
    /// The object it lies on.
    pub object: String,
    /// Where, m.
    pub position_m: [f64; 3],
    /// Its face's outward normal.
    pub normal: [f64; 3],
}

/// A room being laid out.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Scene name.
    pub name: String,
    /// Counter-clockwise floor corners, m; every wall along x or y.
    pub floor: Vec<[f64; 2]>,
    /// Ceiling height, m.
    pub height_m: f64,
    /// The objects.
    pub items: Vec<Item>,
    /// The cards.
    pub cards: Vec<CardSpec>,
    /// Floor taken: furniture footprints and kept-clear areas (the door's
    /// manoeuvring space), m.
    pub taken: Vec<Rect>,
    /// What the generator could not place, with why (a piece for which no
    /// spot fit in its attempts).
    pub skipped: Vec<String>,
}

impl Layout {
    /// An empty room.
    pub fn new(name: String, floor: Vec<[f64; 2]>, height_m: f64) -> Layout {
        Layout {
            name,
            floor,
            height_m,
            items: Vec::new(),
            cards: Vec::new(),
            taken: Vec::new(),
            skipped: Vec::new(),
        }
    }

    /// Wall `k` of the floor polygon (from corner `k` to corner `k + 1`).
    pub fn wall(&self, k: usize) -> Wall {
        let n = self.floor.len();
        Wall {
            a: self.floor[k % n],
            b: self.floor[(k + 1) % n],
        }
    }

    /// Whether `r` lies on the floor (inside the walls, no corner of the
    /// floor inside it) and clear of what is taken by at least `gap_m`.
    pub fn fits(&self, r: &Rect, gap_m: f64) -> bool {
        let inside = [[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]]
            .iter()
            .all(|p| crate::point_in_polygon(&self.floor, p[0], p[1]));
        let corner_in = self
            .floor
            .iter()
            .any(|c| c[0] > r.x0 && c[0] < r.x1 && c[1] > r.y0 && c[1] < r.y1);
        inside && !corner_in && !self.taken.iter().any(|t| t.overlaps(r, gap_m))
    }

    /// Adds an object.
    pub fn item(&mut self, id: &str, class: &str, position_m: [f64; 3], geometry: Geometry) {
        self.items.push(Item {
            id: id.to_string(),
            class: class.to_string(),
            hotspot: None,
            position_m,
            geometry,
        });
    }

    /// Adds a card on `object` at `position_m`, facing `normal`.
    pub fn card(&mut self, object: &str, position_m: [f64; 3], normal: [f64; 3]) {
        self.cards.push(CardSpec {
            object: object.to_string(),
            position_m,
            normal,
        });
    }

    /// The scene file. Hotspots are planned at the threshold their cards
    /// are judged by (25 mJ/cm², the owner's decision of issue 30), not the
    /// paper's 22: a suite room reproduces no figure of the paper.
    pub fn toml(&self, points_per_m2: f64) -> String {
        let mut s = String::new();
        let floor: Vec<String> = self
            .floor
            .iter()
            .map(|p| format!("[{:.3}, {:.3}]", p[0], p[1]))
            .collect();
        let _ = write!(
            s,
            "# Generated by uvbot's room suite (uvbot_scene::suite): {}.\nname = \"{}\"\n\n[room]\nfloor_polygon_m = [{}]\nheight_m = {:.3}\n\n[sampling]\npoints_per_m2 = {points_per_m2}\nseed = 1\n\n[dose]\nhotspot_target_mj_per_cm2 = 25.0\n\n",
            self.name,
            self.name,
            floor.join(", "),
            self.height_m
        );
        for why in &self.skipped {
            let _ = writeln!(s, "# not placed: {why}");
        }
        for it in &self.items {
            let geometry = match it.geometry {
                Geometry::Box(e) => format!(
                    "{{ type = \"box\", size_m = [{:.3}, {:.3}, {:.3}] }}",
                    e[0], e[1], e[2]
                ),
                Geometry::Cylinder(r, h) => {
                    format!("{{ type = \"cylinder\", radius_m = {r:.3}, height_m = {h:.3} }}")
                }
            };
            let p = it.position_m;
            let _ = write!(
                s,
                "[[objects]]\nid = \"{}\"\nclass = \"{}\"\n{}position_m = [{:.4}, {:.4}, {:.4}]\ngeometry = {geometry}\n\n",
                it.id,
                it.class,
                it.hotspot.map_or(String::new(), |h| format!("hotspot = {h}\n")),
                p[0],
                p[1],
                p[2]
            );
        }
        for (k, c) in self.cards.iter().enumerate() {
            let (p, n) = (c.position_m, c.normal);
            let _ = write!(
                s,
                "[[cards]]\nid = \"{}\"\nobject = \"{}\"\nposition_m = [{:.4}, {:.4}, {:.4}]\nnormal = [{}, {}, {}]\n\n",
                k + 1,
                c.object,
                p[0],
                p[1],
                p[2],
                n[0],
                n[1],
                n[2]
            );
        }
        s
    }
}
