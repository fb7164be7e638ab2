//! The Techman TM5-700 as a kinematic chain ([`Chain::tm5_700`]): six
//! revolute joints, each rotating about its local z axis after a fixed
//! origin transform in its parent link (URDF convention: translate by
//! `xyz`, then rotate by `Rz(yaw)·Ry(pitch)·Rx(roll)`), with joint and
//! speed limits; the UV head as a tool transform on the flange; the arm's
//! base mounted on the chassis.
//!
//! The figures are the manufacturer's nominal URDF's
//! (`../shared/data/robots/tm5-700-nominal.urdf`), written out here as the
//! project's own description; a test holds the chain to that file read by
//! an independent URDF reader. (The README table beside the file rounds
//! three offsets differently — 0.1451 / −0.1222 / −0.1144 m against the
//! file's 0.1452 / −0.1223 / −0.11315 m; the file is the source.)
//!
//! Units: metres, radians, seconds.
#![warn(missing_docs)]

mod closed;
mod ik;
pub mod reach;

pub use ik::{Facing, IkSettings};
pub use reach::{ReachAnswer, ReachMap, ReachSettings};

use serde::Serialize;
use uvbot_core::{Isometry3, Point3, Vector3};

/// One revolute joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Joint {
    /// Name, as in the URDF.
    pub name: &'static str,
    /// Origin translation in the parent link, m.
    pub xyz_m: [f64; 3],
    /// Origin rotation (roll, pitch, yaw), rad.
    pub rpy_rad: [f64; 3],
    /// Lower limit, rad.
    pub lower_rad: f64,
    /// Upper limit, rad.
    pub upper_rad: f64,
    /// Speed limit, rad/s.
    pub max_speed_rad_per_s: f64,
    /// The origin transform of `xyz_m` and `rpy_rad`, made once
    /// ([`Joint::new`]): forward kinematics needs it at every joint of
    /// every IK step, and its three sines and cosines were a tenth of
    /// planning the sweeps.
    #[serde(skip)]
    origin: Isometry3,
}

impl Joint {
    /// A joint from its URDF origin, limits and speed.
    pub fn new(
        name: &'static str,
        xyz_m: [f64; 3],
        rpy_rad: [f64; 3],
        (lower_rad, upper_rad): (f64, f64),
        max_speed_rad_per_s: f64,
    ) -> Joint {
        let [r, p, y] = rpy_rad;
        let origin = Isometry3::from_parts(
            Vector3::new(xyz_m[0], xyz_m[1], xyz_m[2]).into(),
            nalgebra::UnitQuaternion::from_euler_angles(r, p, y),
        );
        Joint {
            name,
            xyz_m,
            rpy_rad,
            lower_rad,
            upper_rad,
            max_speed_rad_per_s,
            origin,
        }
    }

    /// The fixed origin transform.
    pub fn origin(&self) -> Isometry3 {
        self.origin
    }
}

/// Bad chains, bad joint vectors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// A joint's limits are inconsistent.
    #[error("joint `{joint}`: limits [{lower}, {upper}] rad are not an interval (or speed {speed} rad/s is not positive)")]
    Limits {
        /// Joint name.
        joint: &'static str,
        /// rad.
        lower: f64,
        /// rad.
        upper: f64,
        /// rad/s.
        speed: f64,
    },
    /// A joint vector has the wrong length or a non-finite value.
    #[error("joint vector {0:?} is not 6 finite angles")]
    BadJoints(Vec<f64>),
    /// A transform setting is not finite.
    #[error("{0} is not a finite transform")]
    BadTransform(&'static str),
}

/// The arm: its joints, where its base sits on the chassis, and the UV
/// head on its flange.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chain {
    /// The six joints, base to flange.
    pub joints: [Joint; 6],
    /// The arm's base frame in the chassis frame.
    pub chassis_from_base: Isometry3,
    /// The UV head frame (tubes along x, facing +z) in the flange frame.
    pub flange_from_head: Isometry3,
    /// Radius of the capsules that stand in for the links: one per joint,
    /// around the offsets from that joint's parent frame to its origin, and
    /// last the head's body from the flange to the head, m.
    pub link_radius_m: [f64; 7],
}

/// A capsule: the points within `radius_m` of the segment `a`–`b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Capsule {
    /// One end of the axis.
    pub a: Point3,
    /// The other.
    pub b: Point3,
    /// m.
    pub radius_m: f64,
}

/// The gap between two capsules (negative when they overlap), m; the
/// closest points of the axes are parry's.
pub fn capsule_gap_m(a: &Capsule, b: &Capsule) -> f64 {
    use parry3d_f64::math::{Pose, Vector as V};
    use parry3d_f64::shape::Segment;
    let v = |p: &Point3| V::new(p.x, p.y, p.z);
    let (s1, s2) = (
        Segment::new(v(&a.a), v(&a.b)),
        Segment::new(v(&b.a), v(&b.b)),
    );
    let (l1, l2) =
        parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations(
            &Pose::IDENTITY,
            &s1,
            &s2,
        );
    (s1.point_at(&l1) - s2.point_at(&l2)).length() - a.radius_m - b.radius_m
}

/// A turn by `v` rad about z: a revolute joint's motion in its own frame.
pub(crate) fn rz(v: f64) -> Isometry3 {
    Isometry3::from_parts(
        Vector3::zeros().into(),
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), v),
    )
}

/// Link frames of a configuration: `[link_0 (base), link_1, …, link_6 (flange)]`.
pub type LinkFrames = [Isometry3; 7];

impl Chain {
    /// The TM5-700 with its base on the chassis top (0.9 m, 0.25 m ahead of
    /// the chassis centre) and the UV head 0.12 m out along the flange's z,
    /// facing along it.
    pub fn tm5_700() -> Chain {
        use std::f64::consts::PI;
        // the URDF writes its right angles to six decimals (3.3e-7 rad short
        // of π/2, 1e-7 m at the flange); so do we, to be the same chain
        #[allow(clippy::approx_constant)]
        const RIGHT: f64 = 1.570796;
        let j = |name, xyz_m, rpy_rad, limit: f64, speed| {
            Joint::new(name, xyz_m, rpy_rad, (-limit, limit), speed)
        };
        Chain {
            joints: [
                j("joint_1", [0.0, 0.0, 0.1452], [0.0, 0.0, 0.0], 1.5 * PI, PI),
                j("joint_2", [0.0, 0.0, 0.0], [-RIGHT, -RIGHT, 0.0], PI, PI),
                j(
                    "joint_3",
                    [0.329, 0.0, 0.0],
                    [0.0, 0.0, 0.0],
                    2.705260340591211,
                    PI,
                ),
                j(
                    "joint_4",
                    [0.3115, 0.0, -0.1223],
                    [0.0, 0.0, RIGHT],
                    PI,
                    1.25 * PI,
                ),
                j(
                    "joint_5",
                    [0.0, -0.106, 0.0],
                    [RIGHT, 0.0, 0.0],
                    PI,
                    1.25 * PI,
                ),
                j(
                    "joint_6",
                    [0.0, -0.11315, 0.0],
                    [RIGHT, 0.0, 0.0],
                    1.5 * PI,
                    1.25 * PI,
                ),
            ],
            chassis_from_base: Isometry3::translation(0.25, 0.0, 0.9),
            flange_from_head: Isometry3::translation(0.0, 0.0, 0.12),
            // the TM5-700's housings: Ø ≈ 0.15 m at the shoulder and the
            // elbow, ≈ 0.12 m along the arm, ≈ 0.10 m at the wrist; the UV
            // head's body ≈ 0.12 m across
            link_radius_m: [0.075, 0.075, 0.065, 0.06, 0.05, 0.05, 0.06],
        }
    }

    /// Checks limits and transforms.
    pub fn validate(&self) -> Result<(), KinematicsError> {
        for j in &self.joints {
            let limits_ok =
                j.lower_rad.is_finite() && j.upper_rad.is_finite() && j.lower_rad < j.upper_rad;
            let speed_ok = j.max_speed_rad_per_s.is_finite() && j.max_speed_rad_per_s > 0.0;
            if !(limits_ok && speed_ok) {
                return Err(KinematicsError::Limits {
                    joint: j.name,
                    lower: j.lower_rad,
                    upper: j.upper_rad,
                    speed: j.max_speed_rad_per_s,
                });
            }
            let finite = j.xyz_m.iter().chain(&j.rpy_rad).all(|v| v.is_finite());
            if !finite {
                return Err(KinematicsError::BadTransform(j.name));
            }
        }
        let finite = |t: &Isometry3| {
            t.translation.vector.iter().all(|v| v.is_finite())
                && t.rotation.coords.iter().all(|v| v.is_finite())
        };
        if !finite(&self.chassis_from_base) {
            return Err(KinematicsError::BadTransform("the arm's mount"));
        }
        if !finite(&self.flange_from_head) {
            return Err(KinematicsError::BadTransform("the tool transform"));
        }
        if self
            .link_radius_m
            .iter()
            .any(|r| !(r.is_finite() && *r >= 0.0))
        {
            return Err(KinematicsError::BadTransform("a link radius"));
        }
        Ok(())
    }

    /// Whether every joint is within its limits.
    pub fn within_limits(&self, q: &[f64; 6]) -> bool {
        self.joints
            .iter()
            .zip(q)
            .all(|(j, v)| *v >= j.lower_rad && *v <= j.upper_rad)
    }

    /// Every link frame in the arm's base frame.
    pub fn link_frames(&self, q: &[f64]) -> Result<LinkFrames, KinematicsError> {
        if q.len() != 6 || q.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::BadJoints(q.to_vec()));
        }
        let mut frames = [Isometry3::identity(); 7];
        let mut t = Isometry3::identity();
        for (k, (j, &v)) in self.joints.iter().zip(q).enumerate() {
            t = t * j.origin() * rz(v);
            frames[k + 1] = t;
        }
        Ok(frames)
    }

    /// The flange in the arm's base frame.
    pub fn flange(&self, q: &[f64]) -> Result<Isometry3, KinematicsError> {
        Ok(self.link_frames(q)?[6])
    }

    /// The UV head in the chassis frame.
    pub fn head_in_chassis(&self, q: &[f64]) -> Result<Isometry3, KinematicsError> {
        Ok(self.chassis_from_base * self.flange(q)? * self.flange_from_head)
    }

    /// The capsules standing in for the links and the head body at `q`, in
    /// the base frame, base to head. Each joint's origin offset is walked
    /// along its parent's x, then y, then z, one capsule per non-zero leg.
    pub fn link_capsules(&self, q: &[f64]) -> Result<Vec<Capsule>, KinematicsError> {
        let f = self.link_frames(q)?;
        let mut out = Vec::with_capacity(9);
        let mut walk = |frame: &Isometry3, xyz: [f64; 3], radius_m: f64| {
            let mut local = Vector3::zeros();
            for k in 0..3 {
                if xyz[k].abs() < 1e-9 {
                    continue;
                }
                let a = frame * Point3::from(local);
                local[k] = xyz[k];
                out.push(Capsule {
                    a,
                    b: frame * Point3::from(local),
                    radius_m,
                });
            }
        };
        for (k, j) in self.joints.iter().enumerate() {
            walk(&f[k], j.xyz_m, self.link_radius_m[k]);
        }
        let t = self.flange_from_head.translation.vector;
        walk(&f[6], [t.x, t.y, t.z], self.link_radius_m[6]);
        Ok(out)
    }

    /// The pairs of [`Chain::link_capsules`] checked for self-collision:
    /// two or more apart in the chain, and apart in the zero configuration
    /// (pairs that touch there are neighbours by construction, like the
    /// legs of one wrist housing; MoveIt's default allowed-collision rule).
    pub fn self_collision_pairs(&self) -> Vec<(usize, usize)> {
        let Ok(caps) = self.link_capsules(&[0.0; 6]) else {
            return Vec::new();
        };
        let mut pairs = Vec::new();
        for i in 0..caps.len() {
            for j in i + 2..caps.len() {
                if capsule_gap_m(&caps[i], &caps[j]) > 0.0 {
                    pairs.push((i, j));
                }
            }
        }
        pairs
    }

    /// Whether two checked link capsules overlap at `q`.
    pub fn self_collides(&self, q: &[f64], pairs: &[(usize, usize)]) -> bool {
        let Ok(caps) = self.link_capsules(q) else {
            return true;
        };
        pairs
            .iter()
            .any(|&(i, j)| capsule_gap_m(&caps[i], &caps[j]) <= 0.0)
    }

    /// The shoulder (joint 2's axis point) in the chassis frame.
    pub fn shoulder_in_chassis(&self) -> Point3 {
        self.chassis_from_base * self.joints[0].origin() * Point3::origin()
    }
}
