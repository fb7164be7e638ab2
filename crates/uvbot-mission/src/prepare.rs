//! The room-preparation list: which movable furniture blocks the arm's
//! access to hotspot surface, where to move it, and what that unlocks —
//! found by planning the arm's sweeps again with the piece moved. A real
//! disinfection round starts by moving chairs, over-bed tables, carts, bins
//! and IV poles out of the way; the list says which, how far, and why.
//!
//! A piece of furniture is the movable objects (every class in
//! [`MOVABLE_CLASSES`]) sharing the id before the first `.` (`chair-1.seat`,
//! `chair-1.leg-2`) or touching one another (a chair's seat, back and legs).
//! The arm's access to a hotspot object is the area of its sampled points
//! that a sweep of it passes in front of (the head within [`REACH_M`], on
//! the point's side); the rest is out of its reach. Candidates are the
//! pieces within [`NEAR_M`] of a hotspot object with surface out of reach;
//! each is tried at the nearest free spots against a wall (clear of the
//! other furniture, the door's manoeuvring space and the dock, and not
//! against another hotspot object), the sweeps of the objects out of reach and of
//! those near its new place planned again, and kept where the arm then reaches at least
//! [`MIN_GAIN_M2`] more.

use serde::Serialize;
use uvbot_core::Pose2;
use uvbot_scene::Scene;

use crate::{MissionError, MissionSettings, Room};

/// Classes of furniture staff move before a round (chairs, over-bed tables,
/// carts, bins, IV poles and what hangs on them).
pub const MOVABLE_CLASSES: &[&str] = &[
    "chair",
    "armless_chair",
    "office_chair",
    "chair_back",
    "chair_leg",
    "chair_base",
    "overbed_table",
    "table_base",
    "iv_pole",
    "iv_pole_base",
    "medical_device",
    "medical_machine",
    "waste_bin",
];

/// A piece is a candidate within this of a hotspot object the arm cannot
/// wholly reach, m (the chassis' width and then some).
pub const NEAR_M: f64 = 1.0;
/// A move is listed when the arm then reaches at least this much more
/// hotspot surface, m².
pub const MIN_GAIN_M2: f64 = 0.02;
/// Farthest a piece is moved, m.
const MAX_MOVE_M: f64 = 2.5;
/// Clearance of a moved piece to the other furniture and the walls, m.
const GAP_M: f64 = 0.05;
/// … to the hotspot objects (not parked against one), m.
const HOTSPOT_GAP_M: f64 = 0.6;
/// A moved piece stands with a corner at most this far from a wall, m.
const AGAINST_M: f64 = 0.15;
/// Destinations tried per piece, nearest first.
const TRIES: usize = 2;

/// One move of the list.
#[derive(Debug, Clone, Serialize)]
pub struct Move {
    /// The piece (the id before the first `.`).
    pub piece: String,
    /// Its parts' object ids.
    pub parts: Vec<String>,
    /// The shift, m.
    pub shift_m: [f64; 2],
    /// In words (`toward the door`, …).
    pub direction: String,
    /// Hotspot surface the arm's sweeps then reach that they did not, m².
    pub unlocks_hotspot_m2: f64,
    /// Cards on the objects that gain.
    pub cards: Vec<String>,
}

impl std::fmt::Display for Move {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let d = self.shift_m[0].hypot(self.shift_m[1]);
        write!(
            f,
            "move {} {d:.1} m {}: the arm then reaches {:.2} m² more hotspot surface",
            self.piece, self.direction, self.unlocks_hotspot_m2
        )?;
        if !self.cards.is_empty() {
            write!(f, " (cards {})", self.cards.join(", "))?;
        }
        Ok(())
    }
}

/// The list, and the arm's hotspot access before and after all its moves.
#[derive(Debug, Clone, Serialize)]
pub struct Preparation {
    /// The moves, largest gain first.
    pub moves: Vec<Move>,
    /// Hotspot surface the arm's sweeps leave out as the room is, m².
    pub blocked_m2: f64,
    /// … once every move is made, m².
    pub blocked_prepared_m2: f64,
}

impl Preparation {
    /// The scene with every move made.
    pub fn apply(&self, scene: &Scene) -> Result<Scene, String> {
        scene.moved(&self.shifts(scene))
    }

    /// Each moved object of `scene` with its shift.
    fn shifts(&self, scene: &Scene) -> Vec<(usize, [f64; 2])> {
        self.moves
            .iter()
            .flat_map(|m| {
                m.parts
                    .iter()
                    .filter_map(|id| scene.object_index(id))
                    .map(move |k| (k, m.shift_m))
            })
            .collect()
    }
}

/// A sweep passes in front of a point when the head comes within this of
/// it, m (the farthest fallback standoff, 45 cm, and 5 cm more).
pub const REACH_M: f64 = 0.5;

/// What the search works on: the robot's arm and policy, the hotspot
/// points per object.
struct Access<'a> {
    settings: &'a MissionSettings,
    arm: uvbot_arm::Arm,
    /// Hotspot points `(position, normal, area)` per object.
    points: Vec<Vec<(uvbot_core::Point3, uvbot_core::Vector3, f64)>>,
}

impl<'a> Access<'a> {
    fn new(scene: &Scene, settings: &'a MissionSettings) -> Result<Self, MissionError> {
        let mut arm = uvbot_arm::Arm::for_robot(&scene.robot)?;
        arm.fallback_aims = !settings.plan.paper_aim_only;
        let mut points = vec![Vec::new(); scene.objects.len()];
        for p in uvbot_surface::sample_scene(scene)
            .points
            .iter()
            .filter(|p| p.hotspot)
        {
            points[p.object as usize].push((p.position_m, p.normal.into_inner(), p.area_m2));
        }
        Ok(Access {
            settings,
            arm,
            points,
        })
    }

    /// The hotspot objects the arm sweeps.
    fn targets(&self, scene: &Scene) -> Vec<usize> {
        let plan = crate::PlanSettings {
            policy: self.settings.armbot_h,
            ..self.settings.plan.clone()
        };
        uvbot_plan::arm_targets(scene, &plan)
            .into_iter()
            .filter(|&k| scene.objects[k].hotspot)
            .collect()
    }

    /// Area out of the arm's reach per object of `objects` (the others 0),
    /// m²; the points of the objects in `shifts` moved by their shift.
    fn out_of_reach(
        &self,
        scene: &Scene,
        objects: &[usize],
        shifts: &[(usize, [f64; 2])],
    ) -> Result<Vec<f64>, MissionError> {
        let room = Room::new(scene)?;
        let sweeps =
            uvbot_arm::plan_sweeps_where(scene, &self.arm, objects, &|p| room.admissible(p));
        let mut out = vec![0.0; scene.objects.len()];
        for &k in objects {
            let heads: Vec<uvbot_core::Point3> = sweeps
                .segments
                .iter()
                .filter(|s| s.object == k)
                .flat_map(|s| {
                    [
                        s.start.translation.vector.into(),
                        s.end.translation.vector.into(),
                    ]
                })
                .collect();
            let d = shifts
                .iter()
                .find(|(j, _)| *j == k)
                .map_or([0.0, 0.0], |(_, d)| *d);
            let shift = uvbot_core::Vector3::new(d[0], d[1], 0.0);
            out[k] = self.points[k]
                .iter()
                .filter(|(p, n, _)| {
                    let p = p + shift;
                    !heads
                        .iter()
                        .any(|h| (h - p).norm() <= REACH_M && (h - p).dot(n) > 0.0)
                })
                .map(|(_, _, a)| a)
                .sum();
        }
        Ok(out)
    }
}

/// The movable pieces: movable objects sharing the id before the first
/// `.`, or touching (bounds within 1 cm).
fn pieces(scene: &Scene) -> Vec<Vec<usize>> {
    let movable: Vec<usize> = (0..scene.objects.len())
        .filter(|&k| MOVABLE_CLASSES.contains(&scene.objects[k].class.as_str()))
        .collect();
    let prefix = |k: usize| {
        scene.objects[k]
            .id
            .split('.')
            .next()
            .unwrap_or("")
            .to_string()
    };
    let mut piece: Vec<usize> = (0..movable.len()).collect();
    fn root(p: &mut [usize], i: usize) -> usize {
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
            if prefix(a) == prefix(b) || touching {
                let (ri, rj) = (root(&mut piece, i), root(&mut piece, j));
                piece[ri] = rj;
            }
        }
    }
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut roots: Vec<usize> = Vec::new();
    for (i, &k) in movable.iter().enumerate() {
        let r = root(&mut piece, i);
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

/// 2-D bounds `[x0, y0, x1, y1]` of objects `ks`.
fn footprint(scene: &Scene, ks: &[usize]) -> [f64; 4] {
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

fn gap(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let dx = (b[0] - a[2]).max(a[0] - b[2]).max(0.0);
    let dy = (b[1] - a[3]).max(a[1] - b[3]).max(0.0);
    dx.hypot(dy)
}

/// The shifts of `ks` to free spots against a wall, nearest first.
fn destinations(scene: &Scene, ks: &[usize], start: Pose2) -> Vec<[f64; 2]> {
    let f = footprint(scene, ks);
    let chassis = scene.robot.chassis_size_m;
    let others: Vec<(bool, [f64; 4])> = (0..scene.objects.len())
        .filter(|k| !ks.contains(k))
        .filter(|&k| scene.objects[k].bounds().0.z < chassis.z)
        .map(|k| (scene.objects[k].hotspot, footprint(scene, &[k])))
        .collect();
    let door = scene
        .objects
        .iter()
        .position(|o| o.class == "door")
        .map(|k| footprint(scene, &[k]));
    let r = 0.5 * chassis.x.hypot(chassis.y) + 0.1;
    let dock = [start.x_m - r, start.y_m - r, start.x_m + r, start.y_m + r];
    let mut out = Vec::new();
    let steps = (MAX_MOVE_M / 0.1) as usize;
    for i in 1..=steps {
        let d = i as f64 * 0.1;
        for a in 0..16 {
            let t = a as f64 * std::f64::consts::PI / 8.0;
            let s = [d * t.cos(), d * t.sin()];
            let g = [f[0] + s[0], f[1] + s[1], f[2] + s[0], f[3] + s[1]];
            let corners = [[g[0], g[1]], [g[2], g[1]], [g[2], g[3]], [g[0], g[3]]];
            let wall = |p: &[f64; 2]| {
                uvbot_scene::checks::distance_to_boundary(&scene.floor_polygon_m, p[0], p[1])
            };
            let inside = corners
                .iter()
                .all(|p| scene.floor_contains(p[0], p[1]) && wall(p) >= GAP_M);
            // against a wall, as staff park what they move out of the way
            let against = corners.iter().map(wall).fold(f64::INFINITY, f64::min) <= AGAINST_M;
            let corner_in = scene
                .floor_polygon_m
                .iter()
                .any(|c| c[0] > g[0] && c[0] < g[2] && c[1] > g[1] && c[1] < g[3]);
            let clear = others
                .iter()
                .all(|(hot, o)| gap(&g, o) >= if *hot { HOTSPOT_GAP_M } else { GAP_M });
            let door_clear = door.is_none_or(|dr| gap(&g, &dr) >= 1.2);
            if inside && against && !corner_in && clear && door_clear && gap(&g, &dock) > 0.0 {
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

/// Where a shift points, in words.
fn direction(scene: &Scene, ks: &[usize], s: [f64; 2]) -> String {
    let f = footprint(scene, ks);
    let c = [(f[0] + f[2]) / 2.0, (f[1] + f[3]) / 2.0];
    if let Some(door) = scene.objects.iter().find(|o| o.class == "door") {
        let (lo, hi) = door.bounds();
        let to = [(lo.x + hi.x) / 2.0 - c[0], (lo.y + hi.y) / 2.0 - c[1]];
        let cos =
            (to[0] * s[0] + to[1] * s[1]) / (to[0].hypot(to[1]) * s[0].hypot(s[1])).max(1e-12);
        if cos > std::f64::consts::FRAC_1_SQRT_2 {
            return "toward the door".into();
        }
        if cos < -std::f64::consts::FRAC_1_SQRT_2 {
            return "away from the door".into();
        }
    }
    format!("by ({:+.2}, {:+.2}) m", s[0], s[1])
}

/// The room-preparation list for `scene`.
pub fn suggest(scene: &Scene, settings: &MissionSettings) -> Result<Preparation, MissionError> {
    let access = Access::new(scene, settings)?;
    let targets = access.targets(scene);
    let before = access.out_of_reach(scene, &targets, &[])?;
    let start = Room::new(scene)?.start;
    let short: Vec<[f64; 4]> = targets
        .iter()
        .filter(|&&k| before[k] > 0.0)
        .map(|&k| footprint(scene, &[k]))
        .collect();
    let mut moves = Vec::new();
    for ks in pieces(scene) {
        let f = footprint(scene, &ks);
        if !short.iter().any(|h| gap(&f, h) <= NEAR_M) {
            continue;
        }
        if let Some(m) = best_move(scene, &access, &targets, &ks, &before, start)? {
            moves.push(m);
        }
    }
    moves.sort_by(|a, b| b.unlocks_hotspot_m2.total_cmp(&a.unlocks_hotspot_m2));
    let total: f64 = before.iter().sum();
    let mut prep = Preparation {
        moves,
        blocked_m2: total,
        blocked_prepared_m2: total,
    };
    if !prep.moves.is_empty() {
        let prepared = prep.apply(scene).map_err(MissionError::Prepare)?;
        // each piece's own points moved with it
        let after = access.out_of_reach(&prepared, &targets, &prep.shifts(scene))?;
        prep.blocked_prepared_m2 = after.iter().sum();
    }
    Ok(prep)
}

/// The best of a piece's destinations, if it unlocks enough: the sweeps of
/// the hotspot objects with surface out of reach, and of those within
/// [`NEAR_M`] of its new place, planned again.
fn best_move(
    scene: &Scene,
    access: &Access,
    targets: &[usize],
    ks: &[usize],
    before: &[f64],
    start: Pose2,
) -> Result<Option<Move>, MissionError> {
    let mut best: Option<Move> = None;
    let f = footprint(scene, ks);
    for s in destinations(scene, ks, start) {
        let g = [f[0] + s[0], f[1] + s[1], f[2] + s[0], f[3] + s[1]];
        let near: Vec<usize> = targets
            .iter()
            .copied()
            .filter(|&k| {
                // what may gain (a way opened reaches far) and what may lose
                ks.contains(&k) || before[k] > 0.0 || {
                    let b = footprint(scene, &[k]);
                    gap(&b, &g) <= NEAR_M
                }
            })
            .collect();
        let shifts: Vec<(usize, [f64; 2])> = ks.iter().map(|&k| (k, s)).collect();
        let moved = scene.moved(&shifts).map_err(MissionError::Prepare)?;
        let Ok(after) = access.out_of_reach(&moved, &near, &shifts) else {
            continue; // the move left no dock: not a move to make
        };
        let gain: f64 = near.iter().map(|&k| before[k] - after[k]).sum();
        if gain < MIN_GAIN_M2 || best.as_ref().is_some_and(|b| b.unlocks_hotspot_m2 >= gain) {
            continue;
        }
        let gaining: Vec<usize> = near
            .iter()
            .copied()
            .filter(|&k| after[k] + 1e-9 < before[k])
            .collect();
        let piece = scene.objects[ks[0]]
            .id
            .split('.')
            .next()
            .unwrap_or("")
            .to_string();
        best = Some(Move {
            piece,
            parts: ks.iter().map(|&k| scene.objects[k].id.clone()).collect(),
            shift_m: s,
            direction: direction(scene, ks, s),
            unlocks_hotspot_m2: gain,
            cards: scene
                .cards
                .iter()
                .filter(|c| gaining.contains(&c.object))
                .map(|c| c.id.clone())
                .collect(),
        });
    }
    Ok(best)
}
