//! The arm itself: the TM5-700 chain mounted on the chassis, its
//! reachability map, and the joint motion that carries the head along a
//! segment without changing IK branch.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use serde::Serialize;
use uvbot_core::{Isometry3, Vector3};
use uvbot_kinematics::{Chain, Facing, ReachMap, ReachSettings};
use uvbot_scene::Robot;

use uvbot_core::Pose2;

/// [`Arm::is_clear`] calls and the time spent in them (over all threads),
/// since the process started: the collision check's share of a plan.
static CLEAR_CHECKS: AtomicU64 = AtomicU64::new(0);
static CLEAR_NANOS: AtomicU64 = AtomicU64::new(0);

/// How many arm collision checks ([`Arm::is_clear`]) ran so far in this
/// process, and their summed time over all threads, s.
pub fn collision_checks() -> (u64, f64) {
    (
        CLEAR_CHECKS.load(Ordering::Relaxed),
        CLEAR_NANOS.load(Ordering::Relaxed) as f64 * 1e-9,
    )
}

/// Step of the joint-space check along a segment, m.
pub const FOLLOW_STEP_M: f64 = 0.02;
/// Largest joint change between two check points 2 cm apart: more is a
/// branch flip (or a pass near a singularity), rad.
pub const MAX_JOINT_STEP_RAD: f64 = 0.25;
/// Collision checks along a joint-space move: one per this much travel of
/// the joint that moves most, rad (≤ 4 cm at the arm's full reach).
pub const MOVE_CHECK_RAD: f64 = 0.05;
/// The arm's home: upright (the TM5-700's zero pose), the way out of a
/// move that would otherwise sweep through something.
pub const HOME: [f64; 6] = [0.0; 6];

/// Why the arm could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum ArmError {
    /// The chain or the map settings are inconsistent.
    #[error("arm: {0}")]
    Kinematics(String),
}

/// The TM5-700 on the chassis, with its reachability map.
#[derive(Debug, Clone)]
pub struct Arm {
    /// The chain, mounted where the scene's robot says.
    pub chain: Chain,
    /// Its reachability map (shared between plans of the same arm).
    pub map: Arc<ReachMap>,
    /// The link-capsule pairs checked for self-collision.
    pub self_pairs: Vec<(usize, usize)>,
    /// Whether sweeps try the fallback aims ([`crate::sweep::aims`]) where
    /// the paper's is blocked or out of reach (default true).
    pub fallback_aims: bool,
    /// How far the base may truly stand from the pose it is planned at, m
    /// (default 0): the links keep this much more clearance from the room,
    /// so that they clear it at the true pose too. The chassis carries the
    /// arm, so the links' clearance from the chassis does not grow.
    pub pose_margin_m: f64,
}

/// Where reachability maps are cached: `$UVBOT_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/uvbot`, else `~/.cache/uvbot`, else the temp dir.
pub fn cache_dir() -> PathBuf {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("UVBOT_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|p| p.join("uvbot")))
        .or_else(|| var("HOME").map(|p| p.join(".cache").join("uvbot")))
        .unwrap_or_else(|| std::env::temp_dir().join("uvbot"))
}

impl Arm {
    /// The scene robot's arm: the TM5-700 with its base on the chassis top,
    /// `arm_mount_forward_m` ahead of the centre. The map comes from memory,
    /// then from [`cache_dir`], else it is built (≈ 1 s on two cores with the
    /// closed-form IK) and
    /// cached; a cache that cannot be written is not an error.
    pub fn for_robot(robot: &Robot) -> Result<Arm, ArmError> {
        static MAPS: Mutex<Vec<(u64, Arc<ReachMap>)>> = Mutex::new(Vec::new());
        let mut chain = Chain::tm5_700();
        chain.chassis_from_base =
            Isometry3::translation(robot.arm_mount_forward_m, 0.0, robot.chassis_size_m.z);
        chain
            .validate()
            .map_err(|e| ArmError::Kinematics(e.to_string()))?;
        let settings = ReachSettings::default();
        let key = uvbot_kinematics::reach::chain_key(&chain, &settings);
        // hold the lock while building, so threads wait for one build
        let mut maps = MAPS.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, m)) = maps.iter().find(|(k, _)| *k == key) {
            return Ok(Arm {
                self_pairs: chain.self_collision_pairs(),
                fallback_aims: true,
                pose_margin_m: 0.0,
                chain,
                map: m.clone(),
            });
        }
        let map = match ReachMap::load_or_build(&chain, &settings, &cache_dir()) {
            Ok((m, _)) => m,
            Err(uvbot_kinematics::reach::ReachMapError::Io { .. }) => {
                ReachMap::build(&chain, &settings)
                    .map_err(|e| ArmError::Kinematics(e.to_string()))?
            }
            Err(e) => return Err(ArmError::Kinematics(e.to_string())),
        };
        let map = Arc::new(map);
        maps.push((key, map.clone()));
        Ok(Arm {
            fallback_aims: true,
            pose_margin_m: 0.0,
            self_pairs: chain.self_collision_pairs(),
            chain,
            map,
        })
    }

    /// How far from the chassis centre, horizontally, the map reaches the
    /// head, m.
    pub fn horizontal_reach_m(&self) -> f64 {
        self.map.reached_extent().0 + self.chain.chassis_from_base.translation.vector.xy().norm()
    }

    /// The heights above the floor the map reaches the head at, m.
    pub fn height_range_m(&self) -> (f64, f64) {
        let (_, lo, hi) = self.map.reached_extent();
        let z0 = self.chain.chassis_from_base.translation.z;
        (z0 + lo, z0 + hi)
    }

    /// The arm's base frame in the world, with the chassis at `pose`.
    pub fn world_from_base(&self, pose: &Pose2) -> Isometry3 {
        pose.to_isometry() * self.chain.chassis_from_base
    }

    /// A head pose (world) as a facing target in the base frame.
    pub fn facing(&self, base_from_world: &Isometry3, world_from_head: &Isometry3) -> Facing {
        let h = base_from_world * world_from_head;
        Facing {
            position_m: h.translation.vector,
            facing: h.rotation * Vector3::z(),
        }
    }

    /// What the map says (interpolated, no IK): whether the head pose is
    /// reached, well-conditioned, from the base frame.
    pub fn map_reaches(&self, base_from_world: &Isometry3, world_from_head: &Isometry3) -> bool {
        let (value, _) = self
            .map
            .lookup(&self.facing(base_from_world, world_from_head));
        value >= self.map.settings.min_manipulability
    }

    /// Joint configuration for one head pose, near `near` (same branch) when
    /// given, else the best-conditioned; roll set by joint 6 so the tubes
    /// lie along the head's x (either way round: the tubes are symmetric).
    fn solve(
        &self,
        base_from_world: &Isometry3,
        world_from_head: &Isometry3,
        near: Option<&[f64; 6]>,
        fresh: bool,
    ) -> Vec<[f64; 6]> {
        let f = self.facing(base_from_world, world_from_head);
        let sols = match near {
            Some(q) if !fresh => self.chain.ik_facing_near(&f, q).into_iter().collect(),
            _ => self.chain.ik_facing_all(&f).unwrap_or_default(),
        };
        let x = (base_from_world * world_from_head).rotation * Vector3::x();
        let q6_near = near.map_or(0.0, |q| q[5]);
        sols.iter()
            .filter(|q| {
                self.chain.manipulability(q).unwrap_or(0.0) >= self.map.settings.min_manipulability
            })
            .filter_map(|q| {
                let a = self.chain.with_roll(q, &x, q6_near);
                let b = self.chain.with_roll(q, &-x, q6_near);
                match (a, b) {
                    (Some(a), Some(b)) => {
                        Some(if (a[5] - q6_near).abs() <= (b[5] - q6_near).abs() {
                            a
                        } else {
                            b
                        })
                    }
                    (a, b) => a.or(b),
                }
            })
            .collect()
    }

    /// The joint motion carrying the head from `start` to `end` (world
    /// poses) on one IK branch, every 2 cm well-conditioned, within limits
    /// and `clear` (e.g. no link in collision). Starts from `previous` (the
    /// configuration the arm is in) when that continues onto the segment,
    /// else from the solution at `start` nearest it in joint time.
    pub fn follow(
        &self,
        base_from_world: &Isometry3,
        start: &Isometry3,
        end: &Isometry3,
        previous: Option<&[f64; 6]>,
        clear: &dyn Fn(&[f64; 6]) -> bool,
    ) -> Result<JointMotion, FollowFailure> {
        let len = (end.translation.vector - start.translation.vector).norm();
        let steps = ((len / FOLLOW_STEP_M).ceil() as usize).max(1);
        let poses: Vec<Isometry3> = (0..=steps)
            .map(|i| start.lerp_slerp(end, i as f64 / steps as f64))
            .collect();
        // the continuation from where the arm is first; the full IK (the
        // costly part) only if that does not carry the segment
        let continued = previous
            .map(|p| self.solve(base_from_world, &poses[0], Some(p), false))
            .unwrap_or_default();
        let fresh = || {
            let mut f = self.solve(base_from_world, &poses[0], previous, true);
            if let Some(p) = previous {
                f.sort_by(|a, b| self.transit_s(p, a).total_cmp(&self.transit_s(p, b)));
            }
            f
        };
        let starts = continued
            .into_iter()
            .chain(std::iter::once_with(fresh).flatten());
        let mut collided = false;
        for q0 in starts {
            if !clear(&q0) {
                collided = true;
                continue;
            }
            let Some(approach) = self.approach(previous, &q0, clear) else {
                collided = true;
                continue;
            };
            match self.carry(base_from_world, &poses[1..], q0, clear) {
                Ok(q) => {
                    let min_dwell_s = self.min_dwell_s(&q, steps);
                    return Ok(JointMotion {
                        approach,
                        q,
                        min_dwell_s,
                    });
                }
                Err(hit) => collided |= hit,
            }
        }
        Err(if collided {
            FollowFailure::ArmCollision
        } else {
            FollowFailure::NoBranch
        })
    }

    /// How the arm gets to `q0` from where it is: straight in joint space
    /// (no configurations between), else by way of the upright home pose;
    /// `None` if neither is clear.
    fn approach(
        &self,
        previous: Option<&[f64; 6]>,
        q0: &[f64; 6],
        clear: &dyn Fn(&[f64; 6]) -> bool,
    ) -> Option<Vec<[f64; 6]>> {
        match previous {
            None => Some(Vec::new()),
            Some(p) if self.moves_clear(p, q0, clear) => Some(Vec::new()),
            Some(p) if self.moves_clear(p, &HOME, clear) && self.moves_clear(&HOME, q0, clear) => {
                Some(vec![HOME])
            }
            Some(_) => None,
        }
    }

    /// The joints at `q0` and at each of `poses` on one branch, each step
    /// small and clear; `Err(true)` where a step's links would collide,
    /// `Err(false)` where the branch ends.
    fn carry(
        &self,
        base_from_world: &Isometry3,
        poses: &[Isometry3],
        q0: [f64; 6],
        clear: &dyn Fn(&[f64; 6]) -> bool,
    ) -> Result<Vec<[f64; 6]>, bool> {
        let mut q = vec![q0];
        for pose in poses {
            let last = q[q.len() - 1];
            let next = self
                .solve(base_from_world, pose, Some(&last), false)
                .first()
                .copied()
                .ok_or(false)?;
            if (0..6).any(|k| (next[k] - last[k]).abs() > MAX_JOINT_STEP_RAD) {
                return Err(false);
            }
            if !self.moves_clear(&last, &next, clear) {
                return Err(true);
            }
            q.push(next);
        }
        Ok(q)
    }

    /// The shortest time the head can take along `steps` equal steps of
    /// the checkpoints `q` with no joint over its speed limit: the head
    /// moves at a constant speed and the joints linearly between
    /// checkpoints, so the fastest joint step sets the pace.
    fn min_dwell_s(&self, q: &[[f64; 6]], steps: usize) -> f64 {
        q.windows(2)
            .flat_map(|w| {
                (0..6)
                    .map(move |k| (w[1][k] - w[0][k]).abs())
                    .zip(&self.chain.joints)
                    .map(|(d, j)| d / j.max_speed_rad_per_s)
            })
            .fold(0.0, f64::max)
            * steps as f64
    }

    /// Whether the arm's links and head body at `q` keep clear of each
    /// other ([`Chain::self_collides`]), of the scene (objects, walls,
    /// floor, ceiling, by `radius + clearance`; exact capsule queries,
    /// [`uvbot_scene::Scene::capsule_is_clear`]) and of the chassis (the
    /// links beyond the shoulder, against the chassis box).
    pub fn is_clear(
        &self,
        scene: &uvbot_scene::Scene,
        world_from_base: &Isometry3,
        pose: &Pose2,
        q: &[f64; 6],
    ) -> bool {
        let started = std::time::Instant::now();
        let clear = self.is_clear_untimed(scene, world_from_base, pose, q);
        CLEAR_CHECKS.fetch_add(1, Ordering::Relaxed);
        CLEAR_NANOS.fetch_add(started.elapsed().as_nanos() as u64, Ordering::Relaxed);
        clear
    }

    fn is_clear_untimed(
        &self,
        scene: &uvbot_scene::Scene,
        world_from_base: &Isometry3,
        pose: &Pose2,
        q: &[f64; 6],
    ) -> bool {
        let Ok(caps) = self.chain.link_capsules(q) else {
            return false;
        };
        if self.chain.self_collides(q, &self.self_pairs) {
            return false;
        }
        let robot = &scene.robot;
        let chassis_from_world = pose.to_isometry().inverse();
        caps.iter().enumerate().all(|(k, c)| {
            let (a, b) = (world_from_base * c.a, world_from_base * c.b);
            let inflated = c.radius_m + robot.clearance_m.min(0.02) + self.pose_margin_m;
            scene.capsule_is_clear(&a, &b, inflated)
                // the first capsule (joint 1's housing) stands on the chassis
                && (k == 0
                    || !robot.chassis_meets_capsule(
                        &(chassis_from_world * a),
                        &(chassis_from_world * b),
                        c.radius_m,
                    ))
        })
    }

    /// Whether the straight joint-space move from `a` to `b` is clear at
    /// `b` and at every [`MOVE_CHECK_RAD`] of the largest joint's travel
    /// in between (`a` itself is taken as checked).
    pub fn moves_clear(
        &self,
        a: &[f64; 6],
        b: &[f64; 6],
        clear: &dyn Fn(&[f64; 6]) -> bool,
    ) -> bool {
        let span = (0..6).map(|k| (b[k] - a[k]).abs()).fold(0.0, f64::max);
        let n = ((span / MOVE_CHECK_RAD).ceil() as usize).max(1);
        (1..=n).all(|i| {
            let t = i as f64 / n as f64;
            clear(&std::array::from_fn(|k| a[k] + t * (b[k] - a[k])))
        })
    }

    /// The arm's moves from `from` through `via` to `to`, in joint space at
    /// the speed limits, s.
    pub fn path_transit_s(&self, from: &[f64; 6], via: &[[f64; 6]], to: &[f64; 6]) -> f64 {
        let mut at = *from;
        let mut t = 0.0;
        for q in via.iter().chain(std::iter::once(to)) {
            t += self.transit_s(&at, q);
            at = *q;
        }
        t
    }

    /// Time to move between two configurations in joint space, every joint
    /// at most at its speed limit, s.
    pub fn transit_s(&self, a: &[f64; 6], b: &[f64; 6]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.chain.joints)
            .map(|((a, b), j)| (a - b).abs() / j.max_speed_rad_per_s)
            .fold(0.0, f64::max)
    }
}

/// Why no joint motion carries a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FollowFailure {
    /// No IK branch carries the head along it, well-conditioned.
    NoBranch,
    /// Branches do, but the arm's links would collide on each.
    ArmCollision,
}

/// The joints along one segment: checkpoints evenly spaced along the head's
/// straight path (at most 2 cm apart), joined linearly in joint space.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointMotion {
    /// Configurations the arm passes through on its way from the previous
    /// segment's end to this one's start (empty: straight in joint space).
    pub approach: Vec<[f64; 6]>,
    /// Joints at each checkpoint, start to end.
    pub q: Vec<[f64; 6]>,
    /// The shortest time the segment can take without a joint exceeding
    /// its speed limit, s.
    pub min_dwell_s: f64,
}

impl JointMotion {
    /// Joints at the start.
    pub fn q_start(&self) -> [f64; 6] {
        self.q[0]
    }

    /// Joints at the end.
    pub fn q_end(&self) -> [f64; 6] {
        self.q[self.q.len() - 1]
    }

    /// The timed trajectory at dwell `dwell_s`: `(t, q)` at each checkpoint.
    pub fn timed(&self, dwell_s: f64) -> Vec<(f64, [f64; 6])> {
        let n = (self.q.len() - 1).max(1) as f64;
        self.q
            .iter()
            .enumerate()
            .map(|(i, q)| (dwell_s * i as f64 / n, *q))
            .collect()
    }
}
