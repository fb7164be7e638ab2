//! The arm's part of a plan: for each object to sweep, the rows of head
//! poses at the standoff (see [`sweep`]), the base stops that reach them
//! (see [`stops`]), and the segments the LP will give dwell times to.
//!
//! Reach is the TM5-700's ([`joints::Arm`]): a stop covers a segment when
//! the reachability map says both ends are reached, well-conditioned, and
//! then a joint motion on one IK branch carries the head along the whole
//! segment (checked every 2 cm). Segments that no free stop reaches, or
//! whose head pose would collide, are reported as [`Unswept`] with the
//! reason.
//!
//! Units: metres, radians.
#![warn(missing_docs)]

mod cover;
pub mod joints;
pub mod patches;
pub mod stops;
pub mod sweep;

use rayon::prelude::*;
use serde::Serialize;
use uvbot_core::{Isometry3, Pose2};
use uvbot_scene::Scene;

pub use joints::{Arm, ArmError, FollowFailure, JointMotion};

/// Spacing of candidate base positions, m.
pub const STOP_GRID_M: f64 = 0.1;
/// Candidate headings per position.
pub const STOP_HEADINGS: usize = 8;
/// Clearance of the chassis from objects and walls, m.
pub const CHASSIS_MARGIN_M: f64 = 0.05;
/// Offsets across the heading tried in turn when a lattice pose cannot be
/// stood on or driven to, m: a stop a few centimetres aside may have room
/// to turn where the lattice's has none (a corridor beside a wall), so the
/// base can approach and leave it.
pub const STOP_NUDGES_M: [f64; 5] = [0.0, 0.025, -0.025, 0.05, -0.05];

/// One base stop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stop {
    /// The object this stop serves; `None` at a stop where only the back
    /// lamps work.
    pub object: Option<usize>,
    /// Chassis pose.
    pub pose: Pose2,
}

/// One segment of the head's path: a straight move between two waypoints of a row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Segment {
    /// The object swept.
    pub object: usize,
    /// The stop the arm works from.
    pub stop: usize,
    /// What it is: a move along a sweep row, or the head held still.
    pub kind: SegmentKind,
    /// Head pose at the start.
    pub start: Isometry3,
    /// Head pose at the end.
    pub end: Isometry3,
    /// How the head is held over the surface.
    pub aim: sweep::Aim,
    /// The arm's joints along it.
    pub joints: JointMotion,
}

/// What a segment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SegmentKind {
    /// A stretch of a sweep row over a patch (face) of the object.
    Sweep {
        /// The patch's index among the object's.
        patch: u32,
    },
    /// The head held still at one pose, facing a point (a spot the planner
    /// offers its LP): on no patch.
    Spot,
}

impl Segment {
    /// Whether the head is held still here (a spot).
    pub fn is_spot(&self) -> bool {
        self.kind == SegmentKind::Spot
    }

    /// Length travelled by the head, m.
    pub fn length_m(&self) -> f64 {
        (self.end.translation.vector - self.start.translation.vector).norm()
    }
}

/// Why a part of a sweep is not in the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, PartialOrd, Ord)]
pub enum UnsweptReason {
    /// The head would be inside or too close to an object, a wall, the floor or the ceiling.
    HeadCollision,
    /// The arm reaches it, but its links would hit an object, a wall or
    /// the chassis from every stop that reaches it.
    ArmCollision,
    /// Higher than the arm reaches from the chassis top.
    TooHigh,
    /// Lower than the arm reaches (facing this way).
    TooLow,
    /// Within the arm's height range, but no free base stop brings it into
    /// reach (obstacles or walls keep the chassis too far away, or the
    /// facing cannot be taken from where the chassis fits).
    OutOfReach,
}

impl UnsweptReason {
    /// A few words for reports.
    pub fn describe(&self) -> &'static str {
        match self {
            UnsweptReason::HeadCollision => "segments where the head would collide",
            UnsweptReason::ArmCollision => "segments where the arm's links would collide",
            UnsweptReason::TooHigh => "segments too high for the arm",
            UnsweptReason::TooLow => "segments too low for the arm",
            UnsweptReason::OutOfReach => "segments no free stop reaches",
        }
    }
}

/// Segments of an object left out, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Unswept {
    /// The object.
    pub object: usize,
    /// Why.
    pub reason: UnsweptReason,
    /// How many segments.
    pub segments: usize,
}

/// Stops and segments for a set of objects.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ArmPlan {
    /// Stops, grouped by object in the order given.
    pub stops: Vec<Stop>,
    /// Segments, in sweep order, grouped by stop.
    pub segments: Vec<Segment>,
    /// What could not be swept.
    pub unswept: Vec<Unswept>,
}

impl ArmPlan {
    /// The part of this plan for `objects`, a subsequence (in the same
    /// order) of the objects it was planned for. Each object's stops and
    /// segments are planned on their own, so this is what
    /// [`plan_sweeps_where`] gives for `objects` alone.
    pub fn restricted_to(&self, objects: &[usize]) -> ArmPlan {
        let keep = |o: usize| objects.contains(&o);
        let mut new_stop = vec![usize::MAX; self.stops.len()];
        let mut out = ArmPlan::default();
        for (k, s) in self.stops.iter().enumerate() {
            if s.object.is_some_and(keep) {
                new_stop[k] = out.stops.len();
                out.stops.push(*s);
            }
        }
        out.segments = self
            .segments
            .iter()
            .filter(|s| keep(s.object))
            .map(|s| Segment {
                stop: new_stop[s.stop],
                ..s.clone()
            })
            .collect();
        out.unswept = self
            .unswept
            .iter()
            .filter(|u| keep(u.object))
            .copied()
            .collect();
        out
    }
}

/// The poses of a lattice over the floor (`grid_m` apart, `headings`
/// headings) where the chassis stands free by [`CHASSIS_MARGIN_M`] and
/// `admissible` accepts it; a pose that fails is nudged across its heading
/// ([`STOP_NUDGES_M`]) and the first nudge that passes is kept.
pub fn lattice_stops(
    scene: &Scene,
    grid_m: f64,
    headings: usize,
    admissible: &dyn Fn(&Pose2) -> bool,
) -> Vec<Pose2> {
    let robot = &scene.robot;
    let footprints: Vec<_> = scene
        .objects
        .iter()
        .flat_map(|o| stops::object_footprint(o, robot.chassis_size_m.z))
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &scene.floor_polygon_m {
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    let nx = ((hi[0] - lo[0]) / grid_m).floor() as usize;
    let ny = ((hi[1] - lo[1]) / grid_m).floor() as usize;
    let mut candidates = Vec::new();
    for i in 0..=nx {
        for j in 0..=ny {
            for h in 0..headings {
                let yaw_rad = std::f64::consts::TAU * h as f64 / headings as f64;
                let (across_x, across_y) = (-yaw_rad.sin(), yaw_rad.cos());
                let at = |d: &f64| Pose2 {
                    x_m: lo[0] + i as f64 * grid_m + d * across_x,
                    y_m: lo[1] + j as f64 * grid_m + d * across_y,
                    yaw_rad,
                };
                // the lattice pose, or the first one nudged across its
                // heading that the chassis fits on and the base can get to
                candidates.extend(STOP_NUDGES_M.iter().map(at).find(|pose| {
                    stops::chassis_is_free(scene, &footprints, pose, CHASSIS_MARGIN_M)
                        && admissible(pose)
                }));
            }
        }
    }
    candidates
}

/// Plans stops and sweep segments for each object in `objects` (scene indices).
pub fn plan_sweeps(scene: &Scene, arm: &Arm, objects: &[usize]) -> ArmPlan {
    plan_sweeps_where(scene, arm, objects, &|_| true)
}

/// [`plan_sweeps`] with base stops restricted to the poses `admissible`
/// accepts (e.g. those the base can drive to on the map).
pub fn plan_sweeps_where(
    scene: &Scene,
    arm: &Arm,
    objects: &[usize],
    admissible: &dyn Fn(&Pose2) -> bool,
) -> ArmPlan {
    let candidates = lattice_stops(scene, STOP_GRID_M, STOP_HEADINGS, admissible);
    // each object's stops and segments are planned on their own: in
    // parallel, then joined in the order given (stops renumbered)
    let covers: Vec<cover::Cover> = objects
        .par_iter()
        .map(|&oi| cover::plan_object(scene, arm, &candidates, oi))
        .collect();
    let parts: Vec<ArmPlan> = covers.into_iter().map(cover::Cover::finish).collect();
    let mut plan = ArmPlan::default();
    for part in parts {
        let first = plan.stops.len();
        plan.stops.extend(part.stops);
        plan.segments
            .extend(part.segments.into_iter().map(|s| Segment {
                stop: first + s.stop,
                ..s
            }));
        plan.unswept.extend(part.unswept);
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;
    use uvbot_core::Point3;

    #[test]
    fn every_planned_segment_is_reached_by_the_joints_clear_and_at_standoff() {
        let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
        let arm = Arm::for_robot(&scene.robot).unwrap();
        let objects: Vec<usize> = (0..scene.objects.len()).collect();
        let plan = plan_sweeps(&scene, &arm, &objects);
        assert!(plan.segments.len() > 100, "{}", plan.segments.len());
        let footprints: Vec<_> = scene
            .objects
            .iter()
            .flat_map(|o| stops::object_footprint(o, scene.robot.chassis_size_m.z))
            .collect();
        for s in &plan.stops {
            assert!(stops::chassis_is_free(
                &scene,
                &footprints,
                &s.pose,
                CHASSIS_MARGIN_M
            ));
        }
        let thr = arm.map.settings.min_manipulability;
        let mut worst_off: f64 = 0.0;
        // the fallback aims carry what the paper's leaves, and only those
        let aims = sweep::aims(scene.robot.standoff_m);
        let fallback = plan.segments.iter().filter(|s| s.aim != aims[0]).count();
        eprintln!(
            "{fallback} of {} segments at a fallback aim",
            plan.segments.len()
        );
        assert!(fallback > 20, "{fallback}");
        for seg in &plan.segments {
            assert!(aims.contains(&seg.aim), "{:?}", seg.aim);
            assert!((0.15..=0.45).contains(&seg.aim.standoff_m));
            let stop = &plan.stops[seg.stop];
            assert_eq!(stop.object, Some(seg.object));
            let world_from_base = arm.world_from_base(&stop.pose);
            for q in &seg.joints.q {
                assert!(arm.is_clear(&scene, &world_from_base, &stop.pose, q));
            }
            for (pose, q) in [
                (seg.start, seg.joints.q_start()),
                (seg.end, seg.joints.q_end()),
            ] {
                // the joints put the head on the pose: position, facing, tubes' axis (either way)
                assert!(arm.chain.within_limits(&q));
                assert!(arm.chain.manipulability(&q).unwrap() >= thr);
                let head =
                    world_from_base * arm.chain.flange(&q).unwrap() * arm.chain.flange_from_head;
                assert!((head.translation.vector - pose.translation.vector).norm() < 1e-6);
                let (z, x) = (uvbot_core::Vector3::z(), uvbot_core::Vector3::x());
                assert!((head.rotation * z).angle(&(pose.rotation * z)) < 1e-6);
                assert!((head.rotation * x).dot(&(pose.rotation * x)).abs() > 1.0 - 1e-9);
                let p: Point3 = pose.translation.vector.into();
                assert!(stops::head_clear_of_chassis(&scene.robot, &stop.pose, &p));
                assert!(scene.is_clear_of_everything(&p, scene.robot.clearance_m));
                // the head looks along its +z at the surface, its standoff away
                let facing = pose.rotation * uvbot_core::Vector3::z();
                let hit = p + facing * seg.aim.standoff_m;
                let obj = &scene.objects[seg.object];
                assert!(obj.contains_inflated(&hit, 1e-6), "{} at {hit}", obj.id);
            }
            // the minimum dwell is the least one the joints allow: timed at
            // it no joint exceeds its speed limit, timed 1 % faster one does
            let fastest = |dwell: f64| {
                let timed = seg.joints.timed(dwell);
                timed
                    .windows(2)
                    .flat_map(|w| {
                        let dt = w[1].0 - w[0].0;
                        arm.chain.joints.iter().enumerate().map(move |(k, j)| {
                            (w[1].1[k] - w[0].1[k]).abs() / dt / j.max_speed_rad_per_s
                        })
                    })
                    .fold(0.0f64, f64::max)
            };
            if seg.joints.min_dwell_s > 0.0 {
                assert!(fastest(seg.joints.min_dwell_s) <= 1.0 + 1e-9);
                assert!(fastest(0.99 * seg.joints.min_dwell_s) > 1.0);
            }
            // between checkpoints the joints move linearly: the head stays on its line
            for w in seg.joints.q.windows(2) {
                let mid: Vec<f64> = (0..6).map(|k| 0.5 * (w[0][k] + w[1][k])).collect();
                let h = (world_from_base
                    * arm.chain.flange(&mid).unwrap()
                    * arm.chain.flange_from_head)
                    .translation
                    .vector;
                let (a, b) = (seg.start.translation.vector, seg.end.translation.vector);
                let u = (b - a).normalize();
                let off = (h - a) - u * (h - a).dot(&u);
                worst_off = worst_off.max(off.norm());
            }
        }
        eprintln!(
            "head off its line between checkpoints: at most {:.2} mm",
            1e3 * worst_off
        );
        assert!(worst_off < 2e-3);
    }

    /// Distance between two convex polygons by their parts: 0 when a vertex
    /// of one lies in the other or two edges cross, else the least
    /// vertex-to-edge distance (written apart from the separating-axis test).
    fn polygon_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
        let inside = |p: [f64; 2], poly: &[[f64; 2]]| {
            (0..poly.len()).all(|i| {
                let (u, v) = (poly[i], poly[(i + 1) % poly.len()]);
                (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]) >= 0.0
            })
        };
        let seg_dist = |p: [f64; 2], u: [f64; 2], v: [f64; 2]| {
            let (dx, dy) = (v[0] - u[0], v[1] - u[1]);
            let t =
                (((p[0] - u[0]) * dx + (p[1] - u[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            (p[0] - u[0] - t * dx).hypot(p[1] - u[1] - t * dy)
        };
        let cross = |p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]| {
            let o = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
                (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            };
            o(p, q, r) * o(p, q, s) < 0.0 && o(r, s, p) * o(r, s, q) < 0.0
        };
        if a.iter().any(|&p| inside(p, b)) || b.iter().any(|&p| inside(p, a)) {
            return 0.0;
        }
        let mut d = f64::INFINITY;
        for i in 0..a.len() {
            for j in 0..b.len() {
                let (p, q) = (a[i], a[(i + 1) % a.len()]);
                let (r, s) = (b[j], b[(j + 1) % b.len()]);
                if cross(p, q, r, s) {
                    return 0.0;
                }
                d = d.min(seg_dist(p, r, s)).min(seg_dist(r, p, q));
            }
        }
        d
    }

    #[test]
    fn convex_overlap_agrees_with_an_exact_polygon_distance() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let polygon = |rng: &mut rand_chacha::ChaCha8Rng| {
            let (cx, cy) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let pts = (0..rng.random_range(3..9))
                .map(|_| {
                    [
                        cx + rng.random_range(-0.6..0.6),
                        cy + rng.random_range(-0.6..0.6),
                    ]
                })
                .collect();
            stops::convex_hull(pts)
        };
        let (mut overlapping, mut apart) = (0, 0);
        for case in 0..4000 {
            let (a, b) = (polygon(&mut rng), polygon(&mut rng));
            if a.len() < 3 || b.len() < 3 {
                continue;
            }
            let d = polygon_distance(&a, &b);
            // margin 0: exact
            assert_eq!(
                stops::convex_overlap(&a, &b, 0.0),
                d == 0.0,
                "case {case}: distance {d}"
            );
            if d == 0.0 {
                overlapping += 1;
            } else {
                apart += 1;
            }
            // a margin never misses polygons nearer than it (conservative)
            let m = rng.random_range(0.0..0.3);
            if d <= m {
                assert!(
                    stops::convex_overlap(&a, &b, m),
                    "case {case}: {d} ≤ margin {m}"
                );
            }
        }
        assert!(overlapping > 500 && apart > 500, "{overlapping} / {apart}");
    }
}
