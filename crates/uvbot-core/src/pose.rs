//! Poses on the floor: one 2-D rigid transform, [`Pose2`], with its algebra,
//! and the two things a pose can be on a mission — where the robot truly is
//! ([`TruePose`], known only to the simulator) and where it believes it is
//! ([`EstimatedPose`], what its own stack acts on).
//!
//! A pose is `world_from_body`: `(x, y)` is the body's origin in the world
//! (the map frame, REP 105), `yaw` the angle of the body's +x axis from the
//! world's +x, counter-clockwise, radians.

use serde::Serialize;

use crate::{wrap_angle, Isometry3, Vector3};

/// A rigid transform of the plane: a pose of a body (the chassis, a scanner)
/// in a frame (the map, odometry's origin), `frame_from_body`.
///
/// ```
/// use uvbot_core::Pose2;
/// let a = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
/// let b = Pose2::new(0.5, 0.0, 0.3);
/// // a ∘ b, then seen again from a, is b
/// let back = a.between(&a.compose(&b));
/// assert!((back.x_m - b.x_m).abs() < 1e-12 && (back.yaw_rad - b.yaw_rad).abs() < 1e-12);
/// // a ∘ a⁻¹ is the identity
/// let id = a.compose(&a.inverse());
/// assert!(id.x_m.abs() < 1e-12 && id.y_m.abs() < 1e-12 && id.yaw_rad.abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Pose2 {
    /// Position, m.
    pub x_m: f64,
    /// Position, m.
    pub y_m: f64,
    /// Heading, rad.
    pub yaw_rad: f64,
}

impl Pose2 {
    /// A pose.
    pub const fn new(x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Pose2 { x_m, y_m, yaw_rad }
    }

    /// From `[x, y, yaw]` (files, filters' state vectors).
    pub const fn from_array(p: [f64; 3]) -> Self {
        Pose2::new(p[0], p[1], p[2])
    }

    /// As `[x, y, yaw]` (files, filters' state vectors).
    pub const fn to_array(self) -> [f64; 3] {
        [self.x_m, self.y_m, self.yaw_rad]
    }

    /// `self ∘ b`: the pose `b`, given in this pose's frame, in the frame this
    /// pose is given in (heading wrapped into (−π, π]).
    pub fn compose(&self, b: &Pose2) -> Pose2 {
        let (s, c) = self.yaw_rad.sin_cos();
        Pose2::new(
            self.x_m + c * b.x_m - s * b.y_m,
            self.y_m + s * b.x_m + c * b.y_m,
            wrap_angle(self.yaw_rad + b.yaw_rad),
        )
    }

    /// `self⁻¹ ∘ b`: the pose `b` seen from this pose (heading wrapped).
    pub fn between(&self, b: &Pose2) -> Pose2 {
        let (s, c) = self.yaw_rad.sin_cos();
        let (dx, dy) = (b.x_m - self.x_m, b.y_m - self.y_m);
        Pose2::new(
            c * dx + s * dy,
            -s * dx + c * dy,
            wrap_angle(b.yaw_rad - self.yaw_rad),
        )
    }

    /// `self⁻¹`: the frame's origin seen from the body.
    pub fn inverse(&self) -> Pose2 {
        self.between(&Pose2::default())
    }

    /// Distance between the positions, m.
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.x_m - other.x_m).hypot(self.y_m - other.y_m)
    }

    /// The body's frame in 3-D (z = 0 at the floor).
    pub fn to_isometry(&self) -> Isometry3 {
        Isometry3::new(
            Vector3::new(self.x_m, self.y_m, 0.0),
            Vector3::z() * self.yaw_rad,
        )
    }
}

/// Writes a pose as `[x, y, yaw]` (files keep that form); for
/// `#[serde(serialize_with = "uvbot_core::pose_as_array")]`.
pub fn pose_as_array<S: serde::Serializer>(p: &Pose2, s: S) -> Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&p.to_array(), s)
}

/// Writes poses as `[[x, y, yaw], …]`; for
/// `#[serde(serialize_with = "uvbot_core::poses_as_arrays")]`.
pub fn poses_as_arrays<S: serde::Serializer>(p: &[Pose2], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(p.iter().map(|q| q.to_array()))
}

/// Where the robot truly is: the simulator's world state. Only the simulator
/// makes one or reads one; the robot's stack sees [`EstimatedPose`]s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(transparent)]
pub struct TruePose(Pose2);

impl TruePose {
    /// The world's pose of the robot.
    pub const fn new(pose: Pose2) -> Self {
        TruePose(pose)
    }

    /// The pose itself, for the simulator's own sums (moving the robot,
    /// rendering its sensors, scoring its doses).
    pub const fn pose(&self) -> Pose2 {
        self.0
    }

    /// The truth handed to the robot's stack as if it were its belief: for a
    /// run with localization off (belief is truth), and for a test double of
    /// the stack. Every place truth leaks into belief calls this.
    pub const fn as_perfect_estimate(&self) -> EstimatedPose {
        EstimatedPose(self.0)
    }
}

/// Where the robot believes it is: its localization's output, what its
/// controller, planner and arm act on.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(transparent)]
pub struct EstimatedPose(Pose2);

impl EstimatedPose {
    /// A belief.
    pub const fn new(pose: Pose2) -> Self {
        EstimatedPose(pose)
    }

    /// The pose itself.
    pub const fn pose(&self) -> Pose2 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_pose(rng: &mut impl Rng) -> Pose2 {
        Pose2::new(
            rng.random_range(-10.0..10.0),
            rng.random_range(-10.0..10.0),
            rng.random_range(-3.1..3.1),
        )
    }

    fn close(a: &Pose2, b: &Pose2) -> bool {
        (a.x_m - b.x_m).abs() < 1e-9
            && (a.y_m - b.y_m).abs() < 1e-9
            && wrap_angle(a.yaw_rad - b.yaw_rad).abs() < 1e-9
    }

    /// The algebra against 3-D isometries (nalgebra's, an independent
    /// implementation), over many random poses.
    #[test]
    fn compose_between_inverse_match_isometries() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let of = |i: &Isometry3| {
            Pose2::new(
                i.translation.vector.x,
                i.translation.vector.y,
                i.rotation.euler_angles().2,
            )
        };
        for _ in 0..2000 {
            let (a, b) = (random_pose(&mut rng), random_pose(&mut rng));
            let (ia, ib) = (a.to_isometry(), b.to_isometry());
            assert!(close(&a.compose(&b), &of(&(ia * ib))));
            assert!(close(&a.between(&b), &of(&(ia.inverse() * ib))));
            assert!(close(&a.inverse(), &of(&ia.inverse())));
            assert!(close(&a.compose(&a.between(&b)), &b));
        }
    }
}
