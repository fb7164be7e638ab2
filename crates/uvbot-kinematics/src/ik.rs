//! Inverse kinematics by damped least squares (Levenberg–Marquardt with an
//! adaptive damping), from several seeds; the geometric Jacobian; Yoshikawa's
//! manipulability.
//!
//! The TM5-700's wrist is offset (UR-like), so a closed form exists but is
//! long and frame-specific; a seeded Newton-type solver converges
//! quadratically near a solution, which is what the 1e-6 round-trip
//! acceptance needs. Every returned solution is checked by forward
//! kinematics and lies within the joint limits.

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
                let new = found.iter().all(|f| {
                    f.iter()
                        .zip(&q)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                        > 1e-4
                });
                if new {
                    found.push(q);
                    if found.len() >= s.max_solutions {
                        break;
                    }
                }
            }
        }
        let mut scored: Vec<(f64, [f64; 6])> = found
            .into_iter()
            .map(|q| (self.manipulability(&q).unwrap_or(0.0), q))
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        Ok(scored.into_iter().map(|(_, q)| q).collect())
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
