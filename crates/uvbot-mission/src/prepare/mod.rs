//! The room-preparation list: which movable furniture blocks the arm's
//! access to hotspot surface, where to move it, and what that unlocks —
//! found by planning the arm's sweeps again with the piece moved. A real
//! disinfection round starts by moving chairs, over-bed tables, carts, bins
//! and IV poles out of the way, and by pulling what is to be disinfected
//! (a bedside cabinet in its corner, a cart against a wall) out into the
//! open, where the lamps see its back and sides; the list says which, how
//! far, where to, and why.
//!
//! A piece of furniture is the movable objects (every class in
//! [`MOVABLE_CLASSES`]) sharing the id before the first `.` (`chair-1.seat`,
//! `chair-1.leg-2`) or touching one another (a chair's seat, back and legs).
//! The arm's access to a hotspot object is the area of its sampled points
//! that a sweep of it passes in front of (the head within [`REACH_M`], on
//! the point's side); the rest is out of its reach. Candidates are the
//! pieces within [`NEAR_M`] of a hotspot object with surface out of reach,
//! taken one at a time in the room the moves before them left; each is
//! tried at the nearest free spots against a wall (clear of the other
//! furniture, the door's manoeuvring space and the dock, and not against
//! another hotspot object) and, if it has hotspot parts, in the open
//! ([`OPEN_GAPS_M`] clear of walls and furniture), never near a card; the
//! sweeps the move may change are planned again, and the move kept where
//! every card the sweeps reached is still reached and the arm then reaches
//! at least [`MIN_GAIN_M2`] more.

mod spots;

use serde::Serialize;
use uvbot_core::Pose2;
use uvbot_scene::Scene;

use spots::{destinations, footprint, gap, piece_name, pieces};
pub use spots::{Spot, OPEN_GAPS_M};

use crate::{MissionError, MissionSettings, Room};

/// Classes of furniture staff move before a round (chairs, stools, over-bed
/// tables, carts, bins, IV poles and what hangs on them, bedside cabinets:
/// what stands on castors or is light enough to carry).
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
    "bedside_cabinet",
    "stool",
];

/// A piece is a candidate within this of a hotspot object the arm cannot
/// wholly reach, m (the chassis' width and then some).
pub const NEAR_M: f64 = 1.0;
/// A move is listed when the arm then reaches at least this much more
/// hotspot surface, m² (a face of about 30 × 30 cm: less is not worth the
/// staff's time, and is of the order of the estimate's own noise).
pub const MIN_GAIN_M2: f64 = 0.1;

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
    /// Where it then stands, in words (`against a wall`, `into the open, …`).
    pub to: String,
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
            "move {} {d:.1} m {}, {}: the arm then reaches {:.2} m² more hotspot surface",
            self.piece, self.direction, self.to, self.unlocks_hotspot_m2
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

    /// What the arm reaches of `objects` in `scene` (whose drivable floor
    /// is `room`); the points of the objects in `shifts` moved by their
    /// shift (the scene's cards move with their objects already).
    fn reach(
        &self,
        scene: &Scene,
        room: &Room,
        objects: &[usize],
        shifts: &[(usize, [f64; 2])],
    ) -> Result<Reach, MissionError> {
        let sweeps =
            uvbot_arm::plan_sweeps_where(scene, &self.arm, objects, &|p| room.admissible(p));
        let mut out = Reach {
            blocked: vec![0.0; scene.objects.len()],
            cards: vec![None; scene.cards.len()],
        };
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
            let reached = |p: &uvbot_core::Point3, n: &uvbot_core::Vector3| {
                heads
                    .iter()
                    .any(|h| (h - p).norm() <= REACH_M && (h - p).dot(n) > 0.0)
            };
            let d = shifts
                .iter()
                .find(|(j, _)| *j == k)
                .map_or([0.0, 0.0], |(_, d)| *d);
            let shift = uvbot_core::Vector3::new(d[0], d[1], 0.0);
            out.blocked[k] = self.points[k]
                .iter()
                .filter(|(p, n, _)| !reached(&(p + shift), n))
                .map(|(_, _, a)| a)
                .sum();
            for (c, card) in scene.cards.iter().enumerate() {
                if card.object == k {
                    out.cards[c] = Some(reached(&card.reading_point_m, &card.normal));
                }
            }
        }
        Ok(out)
    }
}

/// What the arm's sweeps reach: per object, the hotspot area out of reach
/// (m²); per card on the objects judged, whether a sweep passes in front
/// of its reading point (`None`: not judged).
struct Reach {
    blocked: Vec<f64>,
    cards: Vec<Option<bool>>,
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

/// The room-preparation list for `scene`: the pieces taken one at a time,
/// those next to the most hotspot surface out of reach first, each moved
/// (in the room as the moves before it left it) where the arm then reaches
/// the most more, if that is at least [`MIN_GAIN_M2`].
pub fn suggest(scene: &Scene, settings: &MissionSettings) -> Result<Preparation, MissionError> {
    let access = Access::new(scene, settings)?;
    let targets = access.targets(scene);
    let room = Room::new(scene)?;
    let first = access.reach(scene, &room, &targets, &[])?;
    let before = first.blocked.clone();
    let start = room.start;
    let near_short = |ks: &[usize]| -> f64 {
        let f = footprint(scene, ks);
        targets
            .iter()
            .filter(|&&k| gap(&f, &footprint(scene, &[k])) <= NEAR_M)
            .map(|&k| before[k])
            .sum()
    };
    let mut candidates: Vec<(f64, Vec<usize>)> = pieces(scene)
        .into_iter()
        .map(|ks| (near_short(&ks), ks))
        .filter(|(s, _)| *s > 0.0)
        .collect();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut state = Prepared {
        scene: scene.clone(),
        room,
        shifts: Vec::new(),
        reach: first,
    };
    let mut moves = Vec::new();
    for (_, ks) in candidates {
        if let Some((m, next)) = best_move(scene, &state, &access, &targets, &ks, start)? {
            moves.push(m);
            state = next;
        }
    }
    moves.sort_by(|a, b| b.unlocks_hotspot_m2.total_cmp(&a.unlocks_hotspot_m2));
    // the room as prepared judged whole, not from the moves' local figures
    let after = if moves.is_empty() {
        before.clone()
    } else {
        access
            .reach(&state.scene, &state.room, &targets, &state.shifts)?
            .blocked
    };
    Ok(Preparation {
        moves,
        blocked_m2: before.iter().sum(),
        blocked_prepared_m2: after.iter().sum(),
    })
}

/// The room as the moves so far left it.
struct Prepared {
    scene: Scene,
    room: Room,
    /// Each moved object (of the original scene) with its shift.
    shifts: Vec<(usize, [f64; 2])>,
    /// What the arm reaches there.
    reach: Reach,
}

/// The best of a piece's destinations in the room `state` (against a wall;
/// for a piece with hotspot parts also in the open), if it unlocks enough.
fn best_move(
    scene: &Scene,
    state: &Prepared,
    access: &Access,
    targets: &[usize],
    ks: &[usize],
    start: Pose2,
) -> Result<Option<(Move, Prepared)>, MissionError> {
    let mut tries: Vec<(Spot, [f64; 2])> = destinations(&state.scene, ks, start, Spot::AgainstWall)
        .into_iter()
        .map(|s| (Spot::AgainstWall, s))
        .collect();
    if ks.iter().any(|&k| scene.objects[k].hotspot) {
        // the widest open gap that has a spot at all
        if let Some(open) = OPEN_GAPS_M.iter().find_map(|&d| {
            let spot = Spot::Open((d * 100.0).round() as u32);
            let found = destinations(&state.scene, ks, start, spot);
            (!found.is_empty()).then(|| found.into_iter().map(move |s| (spot, s)))
        }) {
            tries.extend(open);
        }
    }
    let mut best: Option<(Move, Prepared)> = None;
    for (spot, s) in tries {
        let Some((m, next)) = try_move(scene, state, access, targets, ks, spot, s)? else {
            continue;
        };
        let better = best
            .as_ref()
            .is_none_or(|(b, _)| m.unlocks_hotspot_m2 > b.unlocks_hotspot_m2);
        if m.unlocks_hotspot_m2 >= MIN_GAIN_M2 && better {
            best = Some((m, next));
        }
    }
    Ok(best)
}

/// Piece `ks` shifted by `s` to a spot of kind `spot` in the room `state`:
/// the move and the room it leaves, the sweeps of the hotspot objects it
/// may change ([`affected`]) planned again; `None` if it leaves no dock.
fn try_move(
    scene: &Scene,
    state: &Prepared,
    access: &Access,
    targets: &[usize],
    ks: &[usize],
    spot: Spot,
    s: [f64; 2],
) -> Result<Option<(Move, Prepared)>, MissionError> {
    let here: Vec<(usize, [f64; 2])> = ks.iter().map(|&k| (k, s)).collect();
    let moved = state.scene.moved(&here).map_err(MissionError::Prepare)?;
    let Ok(room) = Room::new(&moved) else {
        return Ok(None);
    };
    let mut shifts = state.shifts.clone();
    shifts.extend(here);
    let places = [footprint(&state.scene, ks), footprint(&moved, ks)];
    let near = affected(&state.scene, targets, &state.room, &room, &places);
    let part = access.reach(&moved, &room, &near, &shifts)?;
    // the same objects' sweeps before the move, planned alike (sweeps are
    // planned together: a subset's differ from the whole room's)
    let base = if near.len() == targets.len() {
        None
    } else {
        Some(access.reach(&state.scene, &state.room, &near, &state.shifts)?)
    };
    let was = &state.reach;
    let base = base.as_ref().unwrap_or(was);
    // a card the sweeps reached stays reached: a move does not trade a
    // card (turned to a wall, cut off) for area elsewhere
    let loses_card =
        (0..part.cards.len()).any(|c| part.cards[c] == Some(false) && base.cards[c] == Some(true));
    if loses_card {
        return Ok(None);
    }
    let mut after = Reach {
        blocked: was.blocked.clone(),
        cards: was.cards.clone(),
    };
    for &k in &near {
        after.blocked[k] = (was.blocked[k] + part.blocked[k] - base.blocked[k]).max(0.0);
    }
    for (c, r) in part.cards.iter().enumerate() {
        if *r == Some(true) {
            after.cards[c] = Some(true);
        }
    }
    let gain: f64 = near
        .iter()
        .map(|&k| base.blocked[k] - part.blocked[k])
        .sum();
    let gaining: Vec<usize> = near
        .iter()
        .copied()
        .filter(|&k| part.blocked[k] + 1e-9 < base.blocked[k])
        .collect();
    let m = Move {
        piece: piece_name(scene, ks[0]),
        parts: ks.iter().map(|&k| scene.objects[k].id.clone()).collect(),
        shift_m: s,
        direction: direction(scene, ks, s),
        to: spot.words(),
        unlocks_hotspot_m2: gain,
        cards: scene
            .cards
            .iter()
            .filter(|c| gaining.contains(&c.object))
            .map(|c| c.id.clone())
            .collect(),
    };
    let next = Prepared {
        scene: moved,
        room,
        shifts,
        reach: after,
    };
    Ok(Some((m, next)))
}

/// A move changes the sweeps of objects within this of the piece's old or
/// new place, m: the farthest a stop for an object stands from it (the
/// arm's reach, 1.3 m) and the chassis' half length beyond.
const AFFECT_M: f64 = 2.0;

/// The targets whose sweeps a move from `places[0]` to `places[1]` may
/// change: those within [`AFFECT_M`] of either place, or every target when
/// the move changed which floor the robot reaches farther away than that
/// (a way opened or closed).
fn affected(
    scene: &Scene,
    targets: &[usize],
    before: &Room,
    after: &Room,
    places: &[[f64; 4]; 2],
) -> Vec<usize> {
    let far = |c: [f64; 2]| {
        let p = [c[0], c[1], c[0], c[1]];
        places.iter().all(|f| gap(f, &p) > AFFECT_M)
    };
    let map = &before.map;
    let local = before.connected.len() == after.connected.len()
        && (0..before.connected.len()).all(|i| {
            before.connected[i] == after.connected[i]
                || !far(map.center(i % map.width, i / map.width))
        });
    targets
        .iter()
        .copied()
        .filter(|&k| {
            !local
                || places
                    .iter()
                    .any(|f| gap(f, &footprint(scene, &[k])) <= AFFECT_M)
        })
        .collect()
}
