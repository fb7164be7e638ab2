//! One object's stops and segments: the sweep's segments covered by base
//! stops chosen greedily (a set cover), first at the paper's aim, then —
//! for what that leaves — at the fallback aims ([`crate::sweep::aims`]):
//! from the stops already chosen, then from new ones.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rayon::prelude::*;
use uvbot_core::{Isometry3, Point3};
use uvbot_scene::Scene;

use crate::sweep::{self, Slot};
use uvbot_core::Pose2;

use crate::{stops, Arm, ArmPlan, FollowFailure, Segment, Stop, Unswept, UnsweptReason};

/// The fewest segments a new stop must carry at the fallback aims: a stop
/// for one or two segments a few centimetres long is rarely worth its drive.
pub const MIN_FALLBACK_STOP_SEGMENTS: usize = 4;

/// The greedy cover's state over one object's slots.
pub(crate) struct Cover<'a> {
    scene: &'a Scene,
    arm: &'a Arm,
    object: usize,
    aims: Vec<sweep::Aim>,
    slots: Vec<Slot>,
    covered: Vec<bool>,
    arm_collided: Vec<bool>,
    /// Stops from which the joints failed to carry each slot.
    failed: Vec<u8>,
    plan: ArmPlan,
}

/// Stops a slot is tried from at the fallback aims before it is given up:
/// the reachability map is coarse, and each failed try is a full IK.
const FALLBACK_TRIES: u8 = 2;

/// Aims tried for one segment from one stop, in order (each failed one is a full IK).
const AIMS_PER_TRY: usize = 3;

/// One object's stops chosen greedily from `candidates` by the segments
/// they carry (the paper's aim, then the fallbacks); [`Cover::finish`]
/// gives its plan.
pub(crate) fn plan_object<'a>(
    scene: &'a Scene,
    arm: &'a Arm,
    candidates: &[Pose2],
    oi: usize,
) -> Cover<'a> {
    let aims = if arm.fallback_aims {
        sweep::aims(scene.robot.standoff_m)
    } else {
        vec![sweep::Aim::straight(scene.robot.standoff_m)]
    };
    let slots = sweep::sweep_slots(scene, &scene.objects[oi], &aims);
    let n = slots.len();
    let mut c = Cover {
        scene,
        arm,
        object: oi,
        aims,
        slots,
        covered: vec![false; n],
        arm_collided: vec![false; n],
        failed: vec![0; n],
        plan: ArmPlan::default(),
    };
    let all = 0..c.aims.len();
    // the paper's aim from new stops; then the fallbacks, from the stops
    // already chosen (no drive) before new ones
    c.greedy(candidates, false, 0..1, 1);
    c.failed.fill(0);
    let chosen: Vec<Pose2> = c.plan.stops.iter().map(|s| s.pose).collect();
    c.greedy(&chosen, true, 1..all.end, 1);
    c.greedy(candidates, false, 1..all.end, MIN_FALLBACK_STOP_SEGMENTS);
    c
}

impl<'a> Cover<'a> {
    /// The object's plan: each stop's segments together, in the order they
    /// were carried, and what is left unswept.
    pub(crate) fn finish(self) -> ArmPlan {
        let mut plan = self.plan;
        plan.segments.sort_by_key(|s| s.stop);
        plan.unswept = unswept(
            self.arm,
            self.object,
            &self.slots,
            &self.covered,
            &self.arm_collided,
        );
        plan
    }
}

impl Cover<'_> {
    /// For each pose, the slots not yet covered it reaches (both ends by the
    /// reachability map) with a mask of the aims in `aims` by which it does.
    fn reach(&self, poses: &[Pose2], aims: &std::ops::Range<usize>) -> Vec<Vec<(u32, u64)>> {
        let robot = &self.scene.robot;
        let reach = self.arm.horizontal_reach_m();
        // each open slot's ends at these aims in one circle (centre, radius):
        // a pose beyond reach of the circle reaches none of them
        let circles: Vec<Option<([f64; 2], f64)>> = self
            .slots
            .iter()
            .enumerate()
            .map(|(k, slot)| {
                let ends: Vec<[f64; 2]> = (!self.covered[k])
                    .then(|| slot.ends[aims.clone()].iter().flatten())
                    .into_iter()
                    .flatten()
                    .flat_map(|(a, b)| [a, b])
                    .map(|h| [h.translation.x, h.translation.y])
                    .collect();
                bounding_circle(&ends)
            })
            .collect();
        poses
            .par_iter()
            .map(|c| {
                let base_from_world = self.arm.world_from_base(c).inverse();
                let centre = Point3::new(c.x_m, c.y_m, 0.0);
                let reaches = |h: &Isometry3| {
                    let p: Point3 = h.translation.vector.into();
                    (p.xy() - centre.xy()).norm() < reach
                        && stops::head_clear_of_chassis(robot, c, &p)
                        && self.arm.map_reaches(&base_from_world, h)
                };
                self.slots
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| {
                        circles[*k]
                            .is_some_and(|(o, r)| (o[0] - c.x_m).hypot(o[1] - c.y_m) < reach + r)
                    })
                    .filter_map(|(k, slot)| {
                        let mask = aims.clone().fold(0u64, |m, a| match &slot.ends[a] {
                            Some((s, e)) if reaches(s) && reaches(e) => m | 1 << a,
                            _ => m,
                        });
                        (mask != 0).then_some((k as u32, mask))
                    })
                    .collect()
            })
            .collect()
    }

    /// Chooses stops among `poses` greedily, by the uncovered slots each
    /// carries at `aims`, until none carries `min_segments`. With
    /// `existing`, `poses` are this plan's stops, in order, and carry more
    /// segments as they are. At the fallback aims a slot is given up after
    /// [`FALLBACK_TRIES`] stops failed it.
    fn greedy(
        &mut self,
        poses: &[Pose2],
        existing: bool,
        aims: std::ops::Range<usize>,
        min_segments: usize,
    ) {
        let mut cover = self.reach(poses, &aims);
        let open_in = |c: &Self, list: &[(u32, u64)]| {
            list.iter()
                .filter(|(k, _)| {
                    !c.covered[*k as usize]
                        && (aims.start == 0 || c.failed[*k as usize] < FALLBACK_TRIES)
                })
                .count()
        };
        // lazy greedy: a pose's gain only falls as slots are covered or
        // given up, so the top of the heap is re-counted and taken only when
        // its count still stands (the same choice, ties to the lowest index,
        // as counting every pose each round)
        let mut heap: BinaryHeap<(usize, Reverse<usize>)> = cover
            .iter()
            .enumerate()
            .map(|(ci, list)| (open_in(self, list), Reverse(ci)))
            .filter(|(g, _)| *g > 0)
            .collect();
        while let Some((gain, Reverse(ci))) = heap.pop() {
            let now = open_in(self, &cover[ci]);
            if now < gain {
                if now > 0 {
                    heap.push((now, Reverse(ci)));
                }
                continue;
            }
            if gain < min_segments.max(1) {
                break;
            }
            let list = std::mem::take(&mut cover[ci]);
            let fallback = aims.start > 0;
            self.carry(
                poses[ci],
                existing.then_some(ci),
                &list,
                fallback,
                min_segments,
            );
        }
    }

    /// The joint motions from `pose` for the slots of `list` (each by the
    /// first aim of its mask the joints carry), in sweep order, continuing
    /// from the last; a stop for them (if at least `min_segments`), or more
    /// segments for stop `existing`.
    fn carry(
        &mut self,
        pose: Pose2,
        existing: Option<usize>,
        list: &[(u32, u64)],
        fallback: bool,
        min_segments: usize,
    ) {
        let (scene, arm) = (self.scene, self.arm);
        let world_from_base = arm.world_from_base(&pose);
        let base_from_world = world_from_base.inverse();
        let clear = |q: &[f64; 6]| arm.is_clear(scene, &world_from_base, &pose, q);
        let stop = existing.unwrap_or(self.plan.stops.len());
        let mut previous = existing.and_then(|k| {
            let last = self.plan.segments.iter().rfind(|s| s.stop == k);
            last.map(|s| s.joints.q_end())
        });
        let mut done = Vec::new();
        for &(k, mask) in list {
            if self.covered[k as usize] || (fallback && self.failed[k as usize] >= FALLBACK_TRIES) {
                continue;
            }
            let mut carried = false;
            let slot = &self.slots[k as usize];
            for a in (0..self.aims.len())
                .filter(|a| mask & 1 << a != 0)
                .take(AIMS_PER_TRY)
            {
                let (start, end) = slot.ends[a].expect("an aim in the mask is clear");
                match arm.follow(&base_from_world, &start, &end, previous.as_ref(), &clear) {
                    Ok(m) => {
                        previous = Some(m.q_end());
                        done.push((
                            k as usize,
                            Segment {
                                object: self.object,
                                stop,
                                kind: crate::SegmentKind::Sweep { patch: slot.patch },
                                start,
                                end,
                                aim: self.aims[a],
                                joints: m,
                            },
                        ));
                        carried = true;
                        break;
                    }
                    Err(FollowFailure::ArmCollision) => self.arm_collided[k as usize] = true,
                    Err(FollowFailure::NoBranch) => {}
                }
            }
            if !carried {
                self.failed[k as usize] = self.failed[k as usize].saturating_add(1);
            }
        }
        if done.len() < min_segments.max(1) {
            return;
        }
        for (k, _) in &done {
            self.covered[*k] = true;
        }
        if existing.is_none() {
            self.plan.stops.push(Stop {
                object: Some(self.object),
                pose,
            });
        }
        self.plan.segments.extend(done.into_iter().map(|(_, s)| s));
    }
}

/// A circle holding every point (the box's centre and half diagonal), or
/// `None` for no point.
fn bounding_circle(points: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    let first = points.first()?;
    let (mut lo, mut hi) = (*first, *first);
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let o = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    Some((o, 0.5 * (hi[0] - lo[0]).hypot(hi[1] - lo[1])))
}

/// What no aim from any stop carries, by why (judged at the paper's aim).
fn unswept(
    arm: &Arm,
    object: usize,
    slots: &[Slot],
    covered: &[bool],
    arm_collided: &[bool],
) -> Vec<Unswept> {
    let (z_lo, z_hi) = arm.height_range_m();
    let mut left = [0usize; 5];
    for (k, slot) in slots.iter().enumerate() {
        if covered[k] {
            continue;
        }
        left[match slot.ends[0] {
            None => 0,
            Some(_) if arm_collided[k] => 4,
            Some((a, b)) if a.translation.z.max(b.translation.z) > z_hi => 1,
            Some((a, b)) if a.translation.z.min(b.translation.z) < z_lo => 2,
            Some(_) => 3,
        }] += 1;
    }
    left.into_iter()
        .zip([
            UnsweptReason::HeadCollision,
            UnsweptReason::TooHigh,
            UnsweptReason::TooLow,
            UnsweptReason::OutOfReach,
            UnsweptReason::ArmCollision,
        ])
        .filter(|(n, _)| *n > 0)
        .map(|(segments, reason)| Unswept {
            object,
            reason,
            segments,
        })
        .collect()
}
