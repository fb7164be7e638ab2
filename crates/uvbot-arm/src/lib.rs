//! The arm's part of a plan: for each object to sweep, the rows of head
//! poses at the standoff (see [`sweep`]), the base stops that reach them
//! (see [`stops`]), and the segments the LP will give dwell times to.
//!
//! Reach is, for now, an envelope (a spherical shell around the shoulder,
//! outside the chassis); the TM5-700 kinematics replace it in a later issue.
//! Segments that no free stop reaches, or whose head pose would collide,
//! are reported as [`Unswept`] with the reason.
//!
//! Units: metres, radians.
#![warn(missing_docs)]

pub mod stops;
pub mod sweep;

use serde::Serialize;
use uvbot_core::Isometry3;
use uvbot_scene::Scene;

pub use stops::BasePose;

/// Spacing of candidate base positions, m.
pub const STOP_GRID_M: f64 = 0.1;
/// Candidate headings per position.
pub const STOP_HEADINGS: usize = 8;
/// Clearance of the chassis from objects and walls, m.
pub const CHASSIS_MARGIN_M: f64 = 0.05;

/// One base stop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stop {
    /// The object this stop serves.
    pub object: usize,
    /// Chassis pose.
    pub pose: BasePose,
}

/// One segment of the head's path: a straight move between two waypoints of a row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Segment {
    /// The object swept.
    pub object: usize,
    /// The stop the arm works from.
    pub stop: usize,
    /// Patch (face) of the object.
    pub patch: u32,
    /// Head pose at the start.
    pub start: Isometry3,
    /// Head pose at the end.
    pub end: Isometry3,
}

impl Segment {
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
    /// No free base stop brings it into the arm's reach.
    OutOfReach,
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

/// Plans stops and sweep segments for each object in `objects` (scene indices).
pub fn plan_sweeps(scene: &Scene, objects: &[usize]) -> ArmPlan {
    plan_sweeps_where(scene, objects, &|_| true)
}

/// [`plan_sweeps`] with base stops restricted to the poses `admissible`
/// accepts (e.g. those the base can drive to on the map).
pub fn plan_sweeps_where(
    scene: &Scene,
    objects: &[usize],
    admissible: &dyn Fn(&BasePose) -> bool,
) -> ArmPlan {
    let robot = &scene.robot;
    let footprints: Vec<_> = scene
        .objects
        .iter()
        .map(|o| stops::object_footprint(o, robot.chassis_size_m.z))
        .collect();
    // free candidate stops, once per scene
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &scene.floor_polygon_m {
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    let nx = ((hi[0] - lo[0]) / STOP_GRID_M).floor() as usize;
    let ny = ((hi[1] - lo[1]) / STOP_GRID_M).floor() as usize;
    let mut candidates = Vec::new();
    for i in 0..=nx {
        for j in 0..=ny {
            for h in 0..STOP_HEADINGS {
                let pose = BasePose {
                    x_m: lo[0] + i as f64 * STOP_GRID_M,
                    y_m: lo[1] + j as f64 * STOP_GRID_M,
                    yaw_rad: std::f64::consts::TAU * h as f64 / STOP_HEADINGS as f64,
                };
                if stops::chassis_is_free(scene, &footprints, &pose, CHASSIS_MARGIN_M)
                    && admissible(&pose)
                {
                    candidates.push(pose);
                }
            }
        }
    }

    let mut plan = ArmPlan::default();
    for &oi in objects {
        let obj = &scene.objects[oi];
        let rows = sweep::sweep_rows(scene, obj);
        let mut pending: Vec<(u32, Isometry3, Isometry3)> = Vec::new();
        let mut collided = 0;
        for row in &rows {
            for w in row.waypoints.windows(2) {
                if w[0].clear && w[1].clear {
                    pending.push((row.patch, w[0].world_from_head, w[1].world_from_head));
                } else {
                    collided += 1;
                }
            }
        }
        if collided > 0 {
            plan.unswept.push(Unswept {
                object: oi,
                reason: UnsweptReason::HeadCollision,
                segments: collided,
            });
        }
        // coverage of each candidate: the pending segments whose both ends it reaches
        let cover: Vec<Vec<u32>> = candidates
            .iter()
            .map(|c| {
                pending
                    .iter()
                    .enumerate()
                    .filter(|(_, (_, a, b))| {
                        stops::reaches(robot, c, &a.translation.vector.into())
                            && stops::reaches(robot, c, &b.translation.vector.into())
                    })
                    .map(|(k, _)| k as u32)
                    .collect()
            })
            .collect();
        let mut covered = vec![false; pending.len()];
        loop {
            let best = cover
                .iter()
                .enumerate()
                .map(|(ci, segs)| (ci, segs.iter().filter(|&&s| !covered[s as usize]).count()))
                .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)));
            let Some((ci, gain)) = best else { break };
            if gain == 0 {
                break;
            }
            let stop = plan.stops.len();
            plan.stops.push(Stop {
                object: oi,
                pose: candidates[ci],
            });
            for &s in &cover[ci] {
                if !covered[s as usize] {
                    covered[s as usize] = true;
                    let (patch, start, end) = pending[s as usize];
                    plan.segments.push(Segment {
                        object: oi,
                        stop,
                        patch,
                        start,
                        end,
                    });
                }
            }
        }
        let out_of_reach = covered.iter().filter(|c| !**c).count();
        if out_of_reach > 0 {
            plan.unswept.push(Unswept {
                object: oi,
                reason: UnsweptReason::OutOfReach,
                segments: out_of_reach,
            });
        }
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;
    use uvbot_core::Point3;

    #[test]
    fn every_planned_segment_is_reachable_clear_and_at_standoff() {
        let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
        let objects: Vec<usize> = (0..scene.objects.len()).collect();
        let plan = plan_sweeps(&scene, &objects);
        assert!(plan.segments.len() > 100);
        let footprints: Vec<_> = scene
            .objects
            .iter()
            .map(|o| stops::object_footprint(o, scene.robot.chassis_size_m.z))
            .collect();
        for s in &plan.stops {
            assert!(stops::chassis_is_free(
                &scene,
                &footprints,
                &s.pose,
                CHASSIS_MARGIN_M
            ));
        }
        for seg in &plan.segments {
            let stop = &plan.stops[seg.stop];
            assert_eq!(stop.object, seg.object);
            for pose in [seg.start, seg.end] {
                let p: Point3 = pose.translation.vector.into();
                assert!(stops::reaches(&scene.robot, &stop.pose, &p));
                assert!(scene.is_clear_of_everything(&p, scene.robot.clearance_m));
                // the head looks along its +z at the surface 30 cm away
                let facing = pose.rotation * uvbot_core::Vector3::z();
                let hit = p + facing * scene.robot.standoff_m;
                let obj = &scene.objects[seg.object];
                assert!(obj.contains_inflated(&hit, 1e-6), "{} at {hit}", obj.id);
            }
        }
    }

    #[test]
    fn convex_overlap_agrees_with_point_sampling() {
        let a = stops::convex_hull(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        let b = |dx: f64| vec![[dx, 0.2], [dx + 0.5, 0.2], [dx + 0.5, 0.6], [dx, 0.6]];
        assert!(stops::convex_overlap(&a, &b(0.9), 0.0));
        assert!(!stops::convex_overlap(&a, &b(1.01), 0.0));
        assert!(stops::convex_overlap(&a, &b(1.01), 0.02));
    }
}
