//! Inverse kinematics by damped least squares (Levenberg–Marquardt with an
//! adaptive damping), from several seeds; the geometric Jacobian; Yoshikawa's
//! manipulability.
//!
//! The roll-free IK the planner uses is in closed form (`closed`), with
//! this descent only finishing each branch; the full-pose IK here is
//! seeded (a seeded Newton-type solver converges quadratically near a
//! solution, which is what the 1e-6 round-trip acceptance needs), and it
//! is the independent check of the closed form. Every returned solution
//! is checked by forward kinematics and lies within the joint limits.

use nalgebra::{Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use uvbot_core::{Isometry3, Vector3};

use crate::{Chain, KinematicsError};

/// Settings of the IK; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IkSettings {
    /// Seeds tried (the zero pose, then seeded random in-limit poses). Default 24.
    pub seeds: usize,
    /// Iterations per seed. Default 100.
    pub max_iterations: usize,
    /// Position tolerance, m. Default 1e-9.
    pub tolerance_m: f64,
    /// Orientation tolerance, rad. Default 1e-9.
    pub tolerance_rad: f64,
    /// Seed of the random seeds. Default 1.
    pub seed: u64,
    /// Stop after this many distinct solutions. Default 8.
    pub max_solutions: usize,
}

impl Default for IkSettings {
    fn default() -> Self {
        IkSettings {
            seeds: 24,
            max_iterations: 100,
            tolerance_m: 1e-9,
            tolerance_rad: 1e-9,
            seed: 1,
            max_solutions: 8,
        }
    }
}

/// Adds `q` to `found` unless one there is within 1e-4 rad of it in the
/// first `joints` joints; whether `found` now holds `max` solutions.
pub(crate) fn push_distinct(
    found: &mut Vec<[f64; 6]>,
    q: [f64; 6],
    joints: usize,
    max: usize,
) -> bool {
    let new = found.iter().all(|f| {
        f[..joints]
            .iter()
            .zip(&q[..joints])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            > 1e-4
    });
    if new {
        found.push(q);
    }
    found.len() >= max
}

/// Pose error `[position; rotation vector]` from `current` to `target`, in the base frame.
fn pose_error(current: &Isometry3, target: &Isometry3) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

impl Chain {
    /// The geometric Jacobian of the flange (linear rows on top) in the base frame.
    pub fn jacobian(&self, q: &[f64; 6]) -> Result<nalgebra::Matrix6<f64>, KinematicsError> {
        let f = self.link_frames(q)?;
        let p = f[6].translation.vector;
        let mut j = Matrix6::zeros();
        for i in 0..6 {
            let z = f[i + 1].rotation * Vector3::z();
            let o = f[i + 1].translation.vector;
            let v = z.cross(&(p - o));
            for r in 0..3 {
                j[(r, i)] = v[r];
                j[(r + 3, i)] = z[r];
            }
        }
        Ok(j)
    }

    /// Yoshikawa's manipulability `√det(J·Jᵀ)` (0 at a singularity).
    pub fn manipulability(&self, q: &[f64; 6]) -> Result<f64, KinematicsError> {
        let j = self.jacobian(q)?;
        Ok((j * j.transpose()).determinant().max(0.0).sqrt())
    }

    /// The solutions sorted by manipulability, best first.
    pub(crate) fn best_conditioned_first(&self, found: Vec<[f64; 6]>) -> Vec<[f64; 6]> {
        let mut scored: Vec<(f64, [f64; 6])> = found
            .into_iter()
            .map(|q| (self.manipulability(&q).unwrap_or(0.0), q))
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        scored.into_iter().map(|(_, q)| q).collect()
    }

    /// Brings each joint into its limits by whole turns where it can.
    fn wrap_into_limits(&self, q: &mut [f64; 6]) -> bool {
        let tau = std::f64::consts::TAU;
        for (v, j) in q.iter_mut().zip(&self.joints) {
            while *v > j.upper_rad && *v - tau >= j.lower_rad {
                *v -= tau;
            }
            while *v < j.lower_rad && *v + tau <= j.upper_rad {
                *v += tau;
            }
        }
        self.within_limits(q)
    }

    /// One damped-least-squares descent from `q0`; `Some` if it converges
    /// within limits.
    fn descend(&self, target: &Isometry3, q0: [f64; 6], s: &IkSettings) -> Option<[f64; 6]> {
        let mut q = q0;
        let mut err = pose_error(&self.flange(&q).ok()?, target);
        let mut lambda = 1e-2;
        for _ in 0..s.max_iterations {
            let (ep, eo) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
            if ep <= s.tolerance_m && eo <= s.tolerance_rad {
                let mut out = q;
                return self.wrap_into_limits(&mut out).then_some(out);
            }
            let j = self.jacobian(&q).ok()?;
            let a = j * j.transpose() + Matrix6::identity() * (lambda * lambda);
            let step = j.transpose() * a.lu().solve(&err)?;
            let mut trial = q;
            for k in 0..6 {
                trial[k] += step[k];
            }
            let e2 = pose_error(&self.flange(&trial).ok()?, target);
            if e2.norm() < err.norm() {
                q = trial;
                err = e2;
                lambda = (lambda * 0.3).max(1e-12);
            } else {
                lambda = (lambda * 4.0).min(1e3);
            }
        }
        None
    }

    /// Joint solutions (within limits, distinct by more than 1e-4 rad) that
    /// put the flange at `target` (in the base frame), the best-conditioned
    /// first. Empty when the pose is out of reach. A non-finite target is an
    /// error.
    pub fn ik_flange(
        &self,
        target: &Isometry3,
        s: &IkSettings,
    ) -> Result<Vec<[f64; 6]>, KinematicsError> {
        let finite = target.translation.vector.iter().all(|v| v.is_finite())
            && target.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(KinematicsError::BadTransform("the IK target"));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        let mut found: Vec<[f64; 6]> = Vec::new();
        for k in 0..s.seeds {
            let q0: [f64; 6] = if k == 0 {
                [0.0; 6]
            } else {
                std::array::from_fn(|i| {
                    rng.random_range(self.joints[i].lower_rad..self.joints[i].upper_rad)
                })
            };
            if let Some(q) = self.descend(target, q0, s) {
                if push_distinct(&mut found, q, 6, s.max_solutions) {
                    break;
                }
            }
        }
        Ok(self.best_conditioned_first(found))
    }

    /// The same for the UV head's pose in the chassis frame.
    pub fn ik_head(
        &self,
        head_in_chassis: &Isometry3,
        s: &IkSettings,
    ) -> Result<Vec<[f64; 6]>, KinematicsError> {
        let flange =
            self.chassis_from_base.inverse() * head_in_chassis * self.flange_from_head.inverse();
        self.ik_flange(&flange, s)
    }
}

/// A head target with its roll free: where the head is and which way it
/// faces (its +z), in the arm's base frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Facing {
    /// Head position, m.
    pub position_m: Vector3,
    /// Facing direction (unit).
    pub facing: Vector3,
}

impl Chain {
    /// Whether the head sits on the flange's z axis, facing along it: then
    /// joint 6 only rolls the head, and [`Chain::ik_facing`] leaves it free.
    pub fn tool_is_axial(&self) -> bool {
        let t = self.flange_from_head.translation.vector;
        let z = self.flange_from_head.rotation * Vector3::z();
        t.x.abs() < 1e-12 && t.y.abs() < 1e-12 && (z - Vector3::z()).norm() < 1e-12
    }

    /// Where the head is and which way it faces, in the base frame.
    pub fn facing_of(&self, q: &[f64; 6]) -> Result<Facing, KinematicsError> {
        let h = self.flange(q)? * self.flange_from_head;
        Ok(Facing {
            position_m: h.translation.vector,
            facing: h.rotation * Vector3::z(),
        })
    }

    /// Position and facing error (rotation vector taking the current facing
    /// onto the target's), and the Jacobian of joints 1–5 for them.
    fn facing_error(
        &self,
        q: &[f64; 6],
        target: &Facing,
    ) -> Option<(Vector6<f64>, nalgebra::Matrix6x5<f64>)> {
        let f = self.link_frames(q).ok()?;
        let head = f[6] * self.flange_from_head;
        let p = head.translation.vector;
        let z = head.rotation * Vector3::z();
        let axis = z.cross(&target.facing);
        let (s, c) = (axis.norm(), z.dot(&target.facing));
        let dr = if s > 1e-15 {
            axis * (s.atan2(c) / s)
        } else if c > 0.0 {
            Vector3::zeros()
        } else {
            // facing exactly away: any perpendicular axis, by π
            let perp = if z.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            z.cross(&perp).normalize() * std::f64::consts::PI
        };
        let dp = target.position_m - p;
        let err = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        // the facing does not change with a rotation about itself
        let proj = nalgebra::Matrix3::identity() - z * z.transpose();
        let mut j = nalgebra::Matrix6x5::zeros();
        for i in 0..5 {
            let zi = f[i + 1].rotation * Vector3::z();
            let v = zi.cross(&(p - f[i + 1].translation.vector));
            let w = proj * zi;
            for r in 0..3 {
                j[(r, i)] = v[r];
                j[(r + 3, i)] = w[r];
            }
        }
        Some((err, j))
    }

    /// Damped least squares over joints 1–5 from `q0` towards a facing
    /// target, the solution brought into the limits by whole turns.
    pub(crate) fn descend_facing(
        &self,
        target: &Facing,
        q0: [f64; 6],
        s: &IkSettings,
    ) -> Option<[f64; 6]> {
        let mut q = self.descend_facing_unwrapped(target, q0, s)?;
        self.wrap_into_limits(&mut q).then_some(q)
    }

    /// The same descent, its solution as it converged.
    pub(crate) fn descend_facing_unwrapped(
        &self,
        target: &Facing,
        q0: [f64; 6],
        s: &IkSettings,
    ) -> Option<[f64; 6]> {
        let mut q = q0;
        let (mut err, mut j) = self.facing_error(&q, target)?;
        let mut lambda = 1e-2;
        let mut stalls = 0;
        for _ in 0..s.max_iterations {
            let (ep, eo) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
            if ep <= s.tolerance_m && eo <= s.tolerance_rad {
                return Some(q);
            }
            let a = j.transpose() * j + nalgebra::Matrix5::identity() * (lambda * lambda);
            let step = a.lu().solve(&(j.transpose() * err))?;
            let mut trial = q;
            for k in 0..5 {
                trial[k] += step[k];
            }
            let (e2, j2) = self.facing_error(&trial, target)?;
            if e2.norm() < err.norm() {
                q = trial;
                err = e2;
                j = j2;
                lambda = (lambda * 0.3).max(1e-12);
                stalls = 0;
            } else {
                lambda *= 4.0;
                stalls += 1;
                // a minimum of the error that is not a solution: out of reach
                if lambda > 1e3 || stalls > 12 {
                    return None;
                }
            }
        }
        None
    }

    /// Joint solutions within limits that put the head at `target` facing
    /// its way, distinct in joints 1–5 by more than 1e-4 rad, the
    /// best-conditioned first. Joint 6 is left as in the seed (0): with an
    /// axial tool ([`Chain::tool_is_axial`]) it only rolls the head, so the
    /// roll is free; [`Chain::with_roll`] sets it. `extra_seeds` are tried
    /// first (e.g. the solution at the previous pose of a path). Empty when
    /// out of reach; a non-finite target is an error.
    pub fn ik_facing(
        &self,
        target: &Facing,
        extra_seeds: &[[f64; 6]],
        s: &IkSettings,
    ) -> Result<Vec<[f64; 6]>, KinematicsError> {
        let finite = target.position_m.iter().all(|v| v.is_finite())
            && target.facing.iter().all(|v| v.is_finite())
            && target.facing.norm() > 1e-9;
        if !finite {
            return Err(KinematicsError::BadTransform("the IK facing target"));
        }
        let target = Facing {
            facing: target.facing.normalize(),
            ..*target
        };
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        let mut found: Vec<[f64; 6]> = Vec::new();
        for k in 0..extra_seeds.len() + s.seeds {
            let q0: [f64; 6] = if k < extra_seeds.len() {
                extra_seeds[k]
            } else if k == extra_seeds.len() {
                [0.0; 6]
            } else {
                let mut q: [f64; 6] = std::array::from_fn(|i| {
                    rng.random_range(self.joints[i].lower_rad..self.joints[i].upper_rad)
                });
                q[5] = 0.0;
                q
            };
            if let Some(q) = self.descend_facing(&target, q0, s) {
                if push_distinct(&mut found, q, 5, s.max_solutions) {
                    break;
                }
            }
        }
        Ok(self.best_conditioned_first(found))
    }

    /// `q` with joint 6 turned so the head's x axis lies along `x_axis`
    /// (projected normal to the facing), choosing among whole turns the
    /// value nearest `near`; `None` if no turn is within joint 6's limits
    /// or the tool is not axial.
    pub fn with_roll(&self, q: &[f64; 6], x_axis: &Vector3, near: f64) -> Option<[f64; 6]> {
        if !self.tool_is_axial() {
            return None;
        }
        let mut q0 = *q;
        q0[5] = 0.0;
        let head = (self.flange(&q0).ok()? * self.flange_from_head).rotation;
        let (x, y, z) = (
            head * Vector3::x(),
            head * Vector3::y(),
            head * Vector3::z(),
        );
        let want = x_axis - z * x_axis.dot(&z);
        if want.norm() < 1e-9 {
            return None;
        }
        let angle = want.dot(&y).atan2(want.dot(&x));
        let j6 = &self.joints[5];
        let tau = std::f64::consts::TAU;
        let k = ((near - angle) / tau).round();
        let best = [k - 1.0, k, k + 1.0]
            .iter()
            .map(|k| angle + k * tau)
            .filter(|v| *v >= j6.lower_rad && *v <= j6.upper_rad)
            .min_by(|a, b| (a - near).abs().total_cmp(&(b - near).abs()))?;
        q0[5] = best;
        Some(q0)
    }
}
