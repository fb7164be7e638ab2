//! The arm itself: the TM5-700 chain mounted on the chassis, its
//! reachability map, and the joint motion that carries the head along a
//! segment without changing IK branch.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use serde::Serialize;
use uvbot_core::{Isometry3, Vector3};
use uvbot_kinematics::{Chain, Facing, IkSettings, ReachMap, ReachSettings};
use uvbot_scene::Robot;

use crate::BasePose;

/// Step of the joint-space check along a segment, m.
pub const FOLLOW_STEP_M: f64 = 0.02;
/// Largest joint change between two check points 2 cm apart: more is a
/// branch flip (or a pass near a singularity), rad.
pub const MAX_JOINT_STEP_RAD: f64 = 0.25;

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
    /// then from [`cache_dir`], else it is built (≈ 30 s on two cores) and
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
        Ok(Arm { chain, map })
    }

    /// How far from the chassis centre, horizontally, the map reaches the
    /// head, m.
    pub fn horizontal_reach_m(&self) -> f64 {
        self.map.reached_extent().0 + self.chain.chassis_from_base.translation.vector.xy().norm()
    }

    /// The heights above the floor the map reaches the head at, m.
    pub fn height_range_m(&self, _robot: &Robot) -> (f64, f64) {
        let (_, lo, hi) = self.map.reached_extent();
        let z0 = self.chain.chassis_from_base.translation.z;
        (z0 + lo, z0 + hi)
    }

    /// The arm's base frame in the world, with the chassis at `pose`.
    pub fn world_from_base(&self, pose: &BasePose) -> Isometry3 {
        pose.world_from_chassis() * self.chain.chassis_from_base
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
        let s = if fresh {
            IkSettings::default()
        } else {
            IkSettings {
                seeds: 0,
                max_solutions: 1,
                ..IkSettings::default()
            }
        };
        let seeds: Vec<[f64; 6]> = near.into_iter().copied().collect();
        let sols = self.chain.ik_facing(&f, &seeds, &s).unwrap_or_default();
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
    /// poses) on one IK branch, every 2 cm well-conditioned and within
    /// limits. Starts from `previous` (the configuration the arm is in)
    /// when that continues onto the segment, else from the solution at
    /// `start` nearest it in joint time. `None` if no branch carries it.
    pub fn follow(
        &self,
        base_from_world: &Isometry3,
        start: &Isometry3,
        end: &Isometry3,
        previous: Option<&[f64; 6]>,
    ) -> Option<JointMotion> {
        let len = (end.translation.vector - start.translation.vector).norm();
        let steps = ((len / FOLLOW_STEP_M).ceil() as usize).max(1);
        let poses: Vec<Isometry3> = (0..=steps)
            .map(|i| start.lerp_slerp(end, i as f64 / steps as f64))
            .collect();
        let mut starts = Vec::new();
        if let Some(p) = previous {
            starts.extend(self.solve(base_from_world, &poses[0], Some(p), false));
        }
        let mut fresh = self.solve(base_from_world, &poses[0], previous, true);
        if let Some(p) = previous {
            fresh.sort_by(|a, b| self.transit_s(p, a).total_cmp(&self.transit_s(p, b)));
        }
        starts.extend(fresh);
        'start: for q0 in starts {
            let mut q = q0;
            // the head moves at a constant speed along the segment, so the
            // fastest joint step sets the pace
            let mut peak = [0.0f64; 6];
            for pose in &poses[1..] {
                let Some(next) = self
                    .solve(base_from_world, pose, Some(&q), false)
                    .first()
                    .copied()
                else {
                    continue 'start;
                };
                for k in 0..6 {
                    let d = (next[k] - q[k]).abs();
                    if d > MAX_JOINT_STEP_RAD {
                        continue 'start;
                    }
                    peak[k] = peak[k].max(d);
                }
                q = next;
            }
            let min_dwell_s = peak
                .iter()
                .zip(&self.chain.joints)
                .map(|(d, j)| d * steps as f64 / j.max_speed_rad_per_s)
                .fold(0.0, f64::max);
            return Some(JointMotion {
                q_start: q0,
                q_end: q,
                min_dwell_s,
            });
        }
        None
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

/// The joints along one segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointMotion {
    /// Joints at the segment's start.
    pub q_start: [f64; 6],
    /// Joints at its end.
    pub q_end: [f64; 6],
    /// The shortest time the segment can take without a joint exceeding
    /// its speed limit, s.
    pub min_dwell_s: f64,
}
