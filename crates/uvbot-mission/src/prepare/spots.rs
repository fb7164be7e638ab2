//! Where a piece of furniture may go: the movable pieces of a scene, their
//! footprints, and the free spots a piece is tried at — against a wall
//! (out of the way, as staff park a chair) or, for a piece that is itself
//! to be disinfected, out in the open with room for the arm's head on
//! every side (as a bedside cabinet is pulled from its corner before a
//! UV-C round, so that its back and sides are in the lamps' view).

use uvbot_core::Pose2;
use uvbot_scene::Scene;

use super::MOVABLE_CLASSES;

/// Farthest a piece is moved, m.
const MAX_MOVE_M: f64 = 2.5;
/// Clearance of a piece parked against a wall to the other furniture and
/// the walls, m.
const GAP_M: f64 = 0.05;
/// … to the hotspot objects (not parked against one), m.
const HOTSPOT_GAP_M: f64 = 0.6;
/// A parked piece stands with a corner at most this far from a wall, m.
const AGAINST_M: f64 = 0.15;
/// A piece put out in the open keeps one of these to the walls and to all
/// other furniture up to its height, m: the head's standoff (0.15–0.45 m)
/// and its own size beside it, tried widest first.
pub const OPEN_GAPS_M: [f64; 2] = [0.6, 0.45];
/// … and to the hotspot objects and cards: room for the chassis (0.6 m
/// wide, 5 cm clear each side) to stand between the piece and a hotspot
/// face, m.
const OPEN_HOTSPOT_GAP_M: f64 = 0.8;
/// Clearance of a moved piece to the door's swing and manoeuvring space, m.
const DOOR_GAP_M: f64 = 1.2;
/// Destinations tried per piece and kind of spot, nearest first.
const TRIES: usize = 2;

/// Where a piece is moved to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spot {
    /// Against a wall, out of the way.
    AgainstWall,
    /// Out in the open, this clear of walls and furniture (cm).
    Open(u32),
}

impl Spot {
    /// In words, for the list.
    pub fn words(self) -> String {
        match self {
            Spot::AgainstWall => "against a wall".into(),
            Spot::Open(cm) => format!("into the open, {} m clear all round", cm as f64 / 100.0),
        }
    }
}

/// The movable pieces: movable objects sharing the id before the first
/// `.`, or touching (bounds within 1 cm).
pub fn pieces(scene: &Scene) -> Vec<Vec<usize>> {
    let movable: Vec<usize> = (0..scene.objects.len())
        .filter(|&k| MOVABLE_CLASSES.contains(&scene.objects[k].class.as_str()))
        .collect();
    let mut root: Vec<usize> = (0..movable.len()).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while p[r] != r {
            r = p[r];
        }
        p[i] = r;
        r
    }
    for i in 0..movable.len() {
        for j in i + 1..movable.len() {
            let (a, b) = (movable[i], movable[j]);
            let touching = gap(&footprint(scene, &[a]), &footprint(scene, &[b])) <= 0.01;
            if piece_name(scene, a) == piece_name(scene, b) || touching {
                let (ri, rj) = (find(&mut root, i), find(&mut root, j));
                root[ri] = rj;
            }
        }
    }
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut roots: Vec<usize> = Vec::new();
    for (i, &k) in movable.iter().enumerate() {
        let r = find(&mut root, i);
        match roots.iter().position(|&x| x == r) {
            Some(q) => out[q].push(k),
            None => {
                roots.push(r);
                out.push(vec![k]);
            }
        }
    }
    out
}

/// The id of object `k` before its first `.`.
pub fn piece_name(scene: &Scene, k: usize) -> String {
    scene.objects[k]
        .id
        .split('.')
        .next()
        .unwrap_or("")
        .to_string()
}

/// 2-D bounds `[x0, y0, x1, y1]` of objects `ks`.
pub fn footprint(scene: &Scene, ks: &[usize]) -> [f64; 4] {
    ks.iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, &k| {
            let (lo, hi) = scene.objects[k].bounds();
            [
                b[0].min(lo.x),
                b[1].min(lo.y),
                b[2].max(hi.x),
                b[3].max(hi.y),
            ]
        },
    )
}

/// Distance between two boxes (0 when they overlap), m.
pub fn gap(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let dx = (b[0] - a[2]).max(a[0] - b[2]).max(0.0);
    let dy = (b[1] - a[3]).max(a[1] - b[3]).max(0.0);
    dx.hypot(dy)
}

/// `f` shifted by `s`.
pub fn shifted(f: &[f64; 4], s: [f64; 2]) -> [f64; 4] {
    [f[0] + s[0], f[1] + s[1], f[2] + s[0], f[3] + s[1]]
}

/// The shifts of `ks` to free spots of kind `spot`, nearest first: on the
/// floor, clear of the other furniture, the door's manoeuvring space and
/// the dock (`start`).
pub fn destinations(scene: &Scene, ks: &[usize], start: Pose2, spot: Spot) -> Vec<[f64; 2]> {
    let f = footprint(scene, ks);
    let site = Site::new(scene, ks, start, spot);
    let mut out = Vec::new();
    let steps = (MAX_MOVE_M / 0.1) as usize;
    for i in 1..=steps {
        let d = i as f64 * 0.1;
        for a in 0..16 {
            let t = a as f64 * std::f64::consts::PI / 8.0;
            let s = [d * t.cos(), d * t.sin()];
            if site.fits(&shifted(&f, s)) {
                out.push(s);
            }
        }
        if out.len() >= TRIES {
            break;
        }
    }
    out.truncate(TRIES);
    out
}

/// What a spot of one kind for one piece must keep clear of.
struct Site<'a> {
    scene: &'a Scene,
    spot: Spot,
    /// Furniture up to the height that matters, and the other pieces'
    /// cards (as hotspot points: a piece put down in front of a card
    /// shades it), each with whether it is a hotspot.
    others: Vec<(bool, [f64; 4])>,
    door: Option<[f64; 4]>,
    dock: [f64; 4],
}

impl<'a> Site<'a> {
    fn new(scene: &'a Scene, ks: &[usize], start: Pose2, spot: Spot) -> Self {
        let chassis = scene.robot.chassis_size_m;
        let top = ks
            .iter()
            .map(|&k| scene.objects[k].bounds().1.z)
            .fold(0.0, f64::max);
        // furniture standing on the floor up to the chassis (parked) or up
        // to the piece's own top (in the open)
        let below = match spot {
            Spot::AgainstWall => chassis.z,
            Spot::Open(_) => top.max(chassis.z),
        };
        let others = (0..scene.objects.len())
            .filter(|k| !ks.contains(k))
            .filter(|&k| scene.objects[k].bounds().0.z < below)
            .map(|k| (scene.objects[k].hotspot, footprint(scene, &[k])))
            .chain(
                (scene.cards.iter())
                    .filter(|c| !ks.contains(&c.object))
                    .map(|c| {
                        let p = c.reading_point_m;
                        (true, [p.x, p.y, p.x, p.y])
                    }),
            )
            .collect();
        let door = scene
            .objects
            .iter()
            .position(|o| o.class == "door")
            .map(|k| footprint(scene, &[k]));
        let r = 0.5 * chassis.x.hypot(chassis.y) + 0.1;
        Site {
            scene,
            spot,
            others,
            door,
            dock: [start.x_m - r, start.y_m - r, start.x_m + r, start.y_m + r],
        }
    }

    fn wall(&self, p: &[f64; 2]) -> f64 {
        uvbot_scene::checks::distance_to_boundary(&self.scene.floor_polygon_m, p[0], p[1])
    }

    /// Whether the piece's box `g` may stand there.
    fn fits(&self, g: &[f64; 4]) -> bool {
        let corners = [[g[0], g[1]], [g[2], g[1]], [g[2], g[3]], [g[0], g[3]]];
        let (wall_gap, other_gap, hot_gap) = match self.spot {
            Spot::AgainstWall => (GAP_M, GAP_M, HOTSPOT_GAP_M),
            Spot::Open(cm) => {
                let d = cm as f64 / 100.0;
                (d, d, OPEN_HOTSPOT_GAP_M)
            }
        };
        let inside = corners
            .iter()
            .all(|p| self.scene.floor_contains(p[0], p[1]) && self.wall(p) >= wall_gap);
        // no corner of the floor poking into the piece's box (grown by the
        // wall gap), which the corners' test alone would miss
        let grown = [
            g[0] - wall_gap,
            g[1] - wall_gap,
            g[2] + wall_gap,
            g[3] + wall_gap,
        ];
        let corner_in = self
            .scene
            .floor_polygon_m
            .iter()
            .any(|c| c[0] > grown[0] && c[0] < grown[2] && c[1] > grown[1] && c[1] < grown[3]);
        let placed = match self.spot {
            // as staff park what they move out of the way
            Spot::AgainstWall => {
                corners
                    .iter()
                    .map(|p| self.wall(p))
                    .fold(f64::INFINITY, f64::min)
                    <= AGAINST_M
            }
            Spot::Open(_) => true,
        };
        let clear = self
            .others
            .iter()
            .all(|(hot, o)| gap(g, o) >= if *hot { hot_gap } else { other_gap });
        let door_clear = self.door.is_none_or(|dr| gap(g, &dr) >= DOOR_GAP_M);
        inside && !corner_in && placed && clear && door_clear && gap(g, &self.dock) > 0.0
    }
}
