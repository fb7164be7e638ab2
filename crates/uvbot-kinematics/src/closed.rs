//! The roll-free IK in closed form, for arms of the TM5-700's (and the UR
//! arms') geometry: joints 2, 3 and 4 parallel, joint 5 across joint 4 with
//! its origin along its own axis from joint 4's, joint 6 across joint 5
//! with the flange on its axis, and an axial tool. A head position and
//! facing then fix joint 5's point (the flange, back along the facing);
//! joint 1 puts that point at the shoulder's offset along the parallel
//! axes (two answers), joint 5's axis is across both the parallel axes and
//! the facing (two signs), joints 2 and 3 are a planar two-link arm onto
//! joint 4's point (elbow up or down), and joints 4 and 5 turn their axes
//! onto what is left: up to eight branches (Hawkins 2013 works the same
//! steps for the UR arms in Denavit–Hartenberg frames).
//!
//! Each angle is read off the chain's own frames (the direction it must
//! turn a vector fixed in its link onto, in its joint's frame before the
//! turn), so no frame convention is written into the steps. The URDF's
//! right angles are six-decimal (3.3e-7 rad short), so the steps are exact
//! only for the ideal arm; each branch is finished by the damped
//! least-squares descent from it (one or two steps), and every returned
//! solution meets the same tolerances as the numeric IK.

use uvbot_core::{Isometry3, Point3, Vector3};

use crate::{rz, Chain, Facing, IkSettings};

/// How far from ideal (rad, or m per m) the geometry may be for the closed
/// form's branches to seed the finishing descent.
const NEAR_IDEAL: f64 = 1e-5;

/// Below this, the facing lies along the parallel axes (a wrist
/// singularity: joint 5's axis is not fixed) and the branch is left out.
const SINGULAR: f64 = 1e-9;

/// The chain's constants the steps use, each read off its joints.
struct Steps {
    /// The head's distance out along the flange's z, m.
    tool_m: f64,
    /// Joint 5's point to the flange, along joint 6's axis, m.
    wrist_m: f64,
    /// Joint 4's point to joint 5's, along joint 5's axis, m.
    forearm_m: f64,
    /// Joint 2's axis in joint 1's link frame.
    axis2_in_1: Vector3,
    /// The offset of joint 5's point along joint 2's axis from joint 1's
    /// frame origin (the same in every configuration), m.
    shoulder_offset_m: f64,
    /// Joint 5's axis in joint 4's link frame.
    axis5_in_4: Vector3,
    /// Joint 6's axis in joint 5's link frame.
    axis6_in_5: Vector3,
}

/// The angle that turns `from` onto `to` about z (their xy parts).
fn turn(from: &Vector3, to: &Vector3) -> f64 {
    to.y.atan2(to.x) - from.y.atan2(from.x)
}

impl Steps {
    /// The constants, or `None` when the chain is not of this geometry.
    fn of(chain: &Chain) -> Option<Steps> {
        if !chain.tool_is_axial() {
            return None;
        }
        let o = |k: usize| chain.joints[k].origin();
        let z = Vector3::z();
        // joints 3 and 4 parallel to 2: exactly (the planar steps rely on it)
        let keeps_z = |k: usize| (o(k).rotation * z - z).norm() < 1e-12;
        let axis5_in_4 = o(4).rotation * z;
        let axis6_in_5 = o(5).rotation * z;
        let (t5, t6) = (o(4).translation.vector, o(5).translation.vector);
        let along = |t: &Vector3, axis: &Vector3| (t - axis * t.dot(axis)).norm();
        let near_ideal = keeps_z(2)
            && keeps_z(3)
            && axis5_in_4.z.abs() < NEAR_IDEAL
            && axis6_in_5.z.abs() < NEAR_IDEAL
            && along(&t5, &axis5_in_4) < NEAR_IDEAL * t5.norm().max(1.0)
            && along(&t6, &axis6_in_5) < NEAR_IDEAL * t6.norm().max(1.0);
        if !near_ideal {
            return None;
        }
        let f = chain.link_frames(&[0.0; 6]).ok()?;
        let axis2 = (f[1] * o(1)).rotation * z;
        let shoulder_offset_m = axis2.dot(&(f[5].translation.vector - f[0].translation.vector));
        Some(Steps {
            tool_m: chain.flange_from_head.translation.z,
            wrist_m: t6.dot(&axis6_in_5),
            forearm_m: t5.dot(&axis5_in_4),
            axis2_in_1: o(1).rotation * z,
            shoulder_offset_m: shoulder_offset_m - axis2.dot(&o(0).translation.vector),
            axis5_in_4,
            axis6_in_5,
        })
    }

    /// Joint 1's answers: joint 5's point `p5` at the shoulder's offset
    /// along joint 2's axis.
    fn joint1(&self, chain: &Chain, p5: &Vector3) -> Vec<f64> {
        // (an isometry times a vector only turns it: points here)
        let w = (chain.joints[0].origin().inverse() * Point3::from(*p5)).coords;
        let u = &self.axis2_in_1;
        // (Rz(q)·u)·w = a cos q + b sin q + u_z w_z
        let (a, b) = (u.x * w.x + u.y * w.y, u.x * w.y - u.y * w.x);
        let (r, c) = (a.hypot(b), self.shoulder_offset_m - u.z * w.z);
        if r < 1e-12 || c.abs() > r {
            return Vec::new();
        }
        let (base, spread) = (b.atan2(a), (c / r).acos());
        vec![base + spread, base - spread]
    }

    /// Joints 2 and 3 (both elbows) putting joint 4's point at `p4`, with
    /// joint 2's frame before its turn `pre2`.
    fn joints23(&self, chain: &Chain, pre2: &Isometry3, p4: &Vector3) -> Vec<(f64, f64)> {
        let p = (pre2.inverse() * Point3::from(*p4)).coords;
        let t3 = chain.joints[2].origin();
        let (l3, l4) = (
            t3.translation.vector,
            chain.joints[3].origin().translation.vector,
        );
        // joint 3's frame is turned about z from link 2's by `gamma`
        let x3 = t3.rotation * Vector3::x();
        let gamma = x3.y.atan2(x3.x);
        let (a, b) = (l3.xy().norm(), l4.xy().norm());
        let (alpha3, alpha4) = (l3.y.atan2(l3.x), l4.y.atan2(l4.x));
        if a < 1e-9 || b < 1e-9 {
            return Vec::new();
        }
        let d2 = p.xy().norm_squared();
        let cos = (d2 - a * a - b * b) / (2.0 * a * b);
        if cos.abs() > 1.0 {
            return Vec::new();
        }
        let theta = cos.acos();
        [theta, -theta]
            .into_iter()
            .map(|th| {
                let q2 = p.y.atan2(p.x) - (b * th.sin()).atan2(a + b * th.cos()) - alpha3;
                let q3 = th - gamma - alpha4 + alpha3;
                (q2, q3)
            })
            .collect()
    }

    /// The ideal arm's branches (joint 6 at 0), unfinished.
    fn branches(&self, chain: &Chain, target: &Facing) -> Vec<[f64; 6]> {
        let fz = target.facing;
        let p5 = target.position_m - fz * (self.tool_m + self.wrist_m);
        let o = |k: usize| chain.joints[k].origin();
        let mut out = Vec::with_capacity(8);
        for q1 in self.joint1(chain, &p5) {
            let pre2 = o(0) * rz(q1) * o(1);
            let n = pre2.rotation * Vector3::z();
            let across = n.cross(&fz);
            if across.norm() < SINGULAR {
                continue;
            }
            for sign in [1.0, -1.0] {
                let z5 = across.normalize() * sign;
                let p4 = p5 - z5 * self.forearm_m;
                for (q2, q3) in self.joints23(chain, &pre2, &p4) {
                    let pre4 = pre2 * rz(q2) * o(2) * rz(q3) * o(3);
                    let q4 = turn(&self.axis5_in_4, &(pre4.rotation.inverse() * z5));
                    let pre5 = pre4 * rz(q4) * o(4);
                    let q5 = turn(&self.axis6_in_5, &(pre5.rotation.inverse() * fz));
                    out.push([q1, q2, q3, q4, q5, 0.0].map(wrap_pi));
                }
            }
        }
        out
    }
}

/// `v` in (−π, π].
fn wrap_pi(v: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = v - tau * (v / tau).round();
    if w <= -std::f64::consts::PI {
        w + tau
    } else {
        w
    }
}

impl Chain {
    /// Whether [`Chain::ik_facing_all`] solves this chain in closed form
    /// (else it falls back to the seeded numeric IK).
    pub fn has_closed_form(&self) -> bool {
        Steps::of(self).is_some()
    }

    /// Every joint solution within limits that puts the head at `target`
    /// facing its way, joint 6 at 0 (the roll is free: [`Chain::with_roll`]),
    /// each whole-turn variant of a joint within its limits counted apart,
    /// distinct in joints 1–5 by more than 1e-4 rad, the best-conditioned
    /// first. In closed form where [`Chain::has_closed_form`], else
    /// [`Chain::ik_facing`] with its default seeds. Empty when out of
    /// reach; a non-finite target is an error.
    pub fn ik_facing_all(&self, target: &Facing) -> Result<Vec<[f64; 6]>, crate::KinematicsError> {
        let target = checked(target)?;
        let Some(steps) = Steps::of(self) else {
            return self.ik_facing(&target, &[], &IkSettings::default());
        };
        let s = IkSettings::default();
        let mut found: Vec<[f64; 6]> = Vec::new();
        for q in steps.branches(self, &target) {
            let Some(q) = self.descend_facing_unwrapped(&target, q, &s) else {
                continue;
            };
            for v in self.turn_variants(&q) {
                crate::ik::push_distinct(&mut found, v, 5, usize::MAX);
            }
        }
        Ok(self.best_conditioned_first(found))
    }

    /// The solution of [`Chain::ik_facing_all`] nearest `near` (largest
    /// joint difference over joints 1–5), joint 6 as in `near`: the branch
    /// a path continues on. `None` when out of reach or not finite.
    pub fn ik_facing_near(&self, target: &Facing, near: &[f64; 6]) -> Option<[f64; 6]> {
        let target = checked(target).ok()?;
        let Some(steps) = Steps::of(self) else {
            let s = IkSettings {
                seeds: 0,
                max_solutions: 1,
                ..IkSettings::default()
            };
            return self.ik_facing(&target, &[*near], &s).ok()?.first().copied();
        };
        let gap = |q: &[f64; 6]| (0..5).map(|k| (q[k] - near[k]).abs()).fold(0.0, f64::max);
        let mut best: Option<([f64; 6], f64)> = None;
        for q in steps.branches(self, &target) {
            for v in self.turn_variants(&q) {
                let g = gap(&v);
                if best.is_none_or(|(_, b)| g < b) {
                    best = Some((v, g));
                }
            }
        }
        let (mut q, _) = best?;
        q[5] = near[5];
        let q = self.descend_facing_unwrapped(&target, q, &IkSettings::default())?;
        self.within_limits(&q).then_some(q)
    }

    /// `q` with each of joints 1–5 at every whole-turn value within its
    /// limits (joint 6 as it is); empty if some joint has none.
    fn turn_variants(&self, q: &[f64; 6]) -> Vec<[f64; 6]> {
        let tau = std::f64::consts::TAU;
        let mut out = vec![*q];
        for k in 0..5 {
            let j = &self.joints[k];
            let mut next = Vec::with_capacity(out.len() * 2);
            for v in &out {
                let base = wrap_pi(v[k]);
                for turns in -2..=2 {
                    let value = base + f64::from(turns) * tau;
                    if value >= j.lower_rad && value <= j.upper_rad {
                        let mut w = *v;
                        w[k] = value;
                        next.push(w);
                    }
                }
            }
            out = next;
        }
        out.retain(|v| self.within_limits(v));
        out
    }
}

/// The target with its facing made unit; an error if not finite.
fn checked(target: &Facing) -> Result<Facing, crate::KinematicsError> {
    let finite = target.position_m.iter().all(|v| v.is_finite())
        && target.facing.iter().all(|v| v.is_finite())
        && target.facing.norm() > 1e-9;
    if !finite {
        return Err(crate::KinematicsError::BadTransform("the IK facing target"));
    }
    Ok(Facing {
        facing: target.facing.normalize(),
        ..*target
    })
}
