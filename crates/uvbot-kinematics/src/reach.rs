//! The reachability map: for head positions around the arm's base and
//! facing directions, the best manipulability the arm reaches there (0 if
//! it cannot), precomputed once per chain and cached to disk.
//!
//! Joint 1 turns the whole arm about the base's z axis and spans more than
//! a turn, so what the arm reaches depends only on the head's distance `r`
//! from that axis, its height `z`, and its facing expressed in the local
//! cylindrical frame (radial, tangential, up) — not on the azimuth. The map
//! is therefore a grid over `(r, z)` (the voxels of a full 3D grid, folded
//! by that symmetry) × facing directions `(θ from up, φ from radial)`. Each
//! node holds the largest Yoshikawa manipulability among the IK branches
//! found there ([`Chain::ik_facing_all`], roll free: every branch, in closed
//! form for the TM5-700). A query interpolates the
//! 16 surrounding nodes multilinearly and compares with the threshold;
//! where those nodes disagree the answer is [`ReachAnswer::Edge`] and
//! [`ReachMap::reachable`] settles it by direct IK.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};
use uvbot_core::Vector3;

use crate::{Chain, Facing, IkSettings};

/// Settings of the map; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReachSettings {
    /// Grid step in `r` and `z`, m. Default 0.05.
    pub cell_m: f64,
    /// Grid step of the facing angles θ and φ, degrees. Default 15.
    pub direction_step_deg: f64,
    /// Manipulability below which a pose counts as near-singular, i.e. not
    /// reached. Default 0.005: ≈ 8 % of the TM5-700's best (0.061 over
    /// 10⁵ random in-limit configurations, of which about a third fall
    /// below it).
    pub min_manipulability: f64,
    /// Random IK seeds per node besides the neighbours' solutions, for a
    /// chain the closed form does not solve. Default 4.
    pub seeds: usize,
}

impl Default for ReachSettings {
    fn default() -> Self {
        ReachSettings {
            cell_m: 0.05,
            direction_step_deg: 15.0,
            min_manipulability: 0.005,
            seeds: 4,
        }
    }
}

/// What the map says about a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ReachAnswer {
    /// Every surrounding node is reached, well-conditioned.
    Reachable,
    /// No surrounding node is.
    Unreachable,
    /// Some are: the pose is near the edge of the reachable set.
    Edge,
}

/// Why a map could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ReachMapError {
    /// Bad settings.
    #[error("reach map settings: {0}")]
    Settings(String),
    /// The cache could not be written.
    #[error("reach map cache {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// The map. See the module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReachMap {
    /// How it was built.
    pub settings: ReachSettings,
    /// Key of the chain it was built for ([`chain_key`]).
    pub chain_key: u64,
    /// Nodes in `r` (from 0).
    pub nr: usize,
    /// Nodes in `z`.
    pub nz: usize,
    /// Lowest `z` node, m.
    pub z_min_m: f64,
    /// Nodes in θ (0 to π).
    pub ntheta: usize,
    /// Nodes in φ (periodic).
    pub nphi: usize,
    /// Best manipulability per node, `((ir·nz + iz)·nθ + iθ)·nφ + iφ`.
    pub values: Vec<f32>,
}

/// Version of the map's build and layout: bump it when either changes, so
/// caches written by an older uvbot are rebuilt, not trusted.
pub const MAP_FORMAT: u32 = 2;

/// A stable key of what the map depends on: the joints, the tool and the
/// settings (FNV-1a over their serialized form; the mount does not matter,
/// the map is in the arm's base frame).
pub fn chain_key(chain: &Chain, settings: &ReachSettings) -> u64 {
    let text = format!(
        "v{MAP_FORMAT}|{}|{}|{}",
        serde_json::to_string(&chain.joints).unwrap_or_default(),
        serde_json::to_string(&chain.flange_from_head).unwrap_or_default(),
        serde_json::to_string(settings).unwrap_or_default()
    );
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A bound on the head's distance from joint 2's origin: the sum of every
/// offset after it.
fn reach_bound_m(chain: &Chain) -> f64 {
    chain.joints[1..]
        .iter()
        .map(|j| Vector3::from(j.xyz_m).norm())
        .sum::<f64>()
        + chain.flange_from_head.translation.vector.norm()
}

/// The local cylindrical frame (radial, tangential, up) at a position.
fn local_frame(p: &Vector3) -> (Vector3, Vector3) {
    let r = p.x.hypot(p.y);
    if r < 1e-12 {
        (Vector3::x(), Vector3::y())
    } else {
        let er = Vector3::new(p.x / r, p.y / r, 0.0);
        (er, Vector3::new(-er.y, er.x, 0.0))
    }
}

impl ReachMap {
    fn theta_step(&self) -> f64 {
        PI / (self.ntheta - 1) as f64
    }

    fn phi_step(&self) -> f64 {
        TAU / self.nphi as f64
    }

    fn index(&self, ir: usize, iz: usize, it: usize, ip: usize) -> usize {
        ((ir * self.nz + iz) * self.ntheta + it) * self.nphi + ip
    }

    /// Builds the map for `chain` (in its base frame), on every core.
    pub fn build(chain: &Chain, settings: &ReachSettings) -> Result<ReachMap, ReachMapError> {
        let s = settings;
        let ok = s.cell_m.is_finite()
            && s.cell_m >= 0.005
            && s.direction_step_deg.is_finite()
            && s.direction_step_deg >= 1.0
            && s.direction_step_deg <= 90.0
            && s.min_manipulability.is_finite()
            && s.min_manipulability >= 0.0;
        if !ok {
            return Err(ReachMapError::Settings(format!(
                "cell {} m (≥ 0.005), direction step {}° (1–90), threshold {} (≥ 0) expected",
                s.cell_m, s.direction_step_deg, s.min_manipulability
            )));
        }
        chain
            .validate()
            .map_err(|e| ReachMapError::Settings(e.to_string()))?;
        let bound = reach_bound_m(chain);
        let shoulder_z = chain.joints[0].xyz_m[2];
        let nr = (bound / s.cell_m).ceil() as usize + 2;
        let z_min_m = ((shoulder_z - bound) / s.cell_m).floor() * s.cell_m;
        let nz = ((shoulder_z + bound - z_min_m) / s.cell_m).ceil() as usize + 2;
        let ntheta = (180.0 / s.direction_step_deg).round() as usize + 1;
        let nphi = (360.0 / s.direction_step_deg).round() as usize;
        let mut map = ReachMap {
            settings: *s,
            chain_key: chain_key(chain, s),
            nr,
            nz,
            z_min_m,
            ntheta,
            nphi,
            values: Vec::new(),
        };
        let nodes: Vec<Vec<f32>> = (0..nr * nz)
            .into_par_iter()
            .map(|node| map.node_values(chain, node, bound))
            .collect();
        map.values = nodes.into_iter().flatten().collect();
        Ok(map)
    }

    /// The manipulability at every facing of node `node` (of the
    /// `(r, z)` grid; zero outside the reach `bound_m` and where no IK
    /// solution is found). Each facing's IK starts from the last
    /// solutions found at the node.
    fn node_values(&self, chain: &Chain, node: usize, bound_m: f64) -> Vec<f32> {
        let s = &self.settings;
        let (ntheta, nphi) = (self.ntheta, self.nphi);
        let per_node = ntheta * nphi;
        let shoulder_z = chain.joints[0].xyz_m[2];
        let (dt, dp) = (self.theta_step(), self.phi_step());
        let (ir, iz) = (node / self.nz, node % self.nz);
        let p = Vector3::new(
            ir as f64 * s.cell_m,
            0.0,
            self.z_min_m + iz as f64 * s.cell_m,
        );
        let mut out = vec![0.0f32; per_node];
        if (p - Vector3::new(0.0, 0.0, shoulder_z)).norm() > bound_m + 1e-9 {
            return out;
        }
        let closed = chain.has_closed_form();
        let mut previous: Vec<[f64; 6]> = Vec::new();
        for it in 0..ntheta {
            for ip in 0..nphi {
                let (t, f) = (it as f64 * dt, ip as f64 * dp);
                let target = Facing {
                    position_m: p,
                    facing: Vector3::new(t.sin() * f.cos(), t.sin() * f.sin(), t.cos()),
                };
                let ik = IkSettings {
                    seeds: s.seeds,
                    max_solutions: 4,
                    seed: (node * per_node + it * nphi + ip) as u64,
                    ..IkSettings::default()
                };
                let sols = if closed {
                    chain.ik_facing_all(&target)
                } else {
                    chain.ik_facing(&target, &previous, &ik)
                };
                let sols = sols.unwrap_or_default();
                if let Some(best) = sols.first() {
                    out[it * nphi + ip] = chain.manipulability(best).unwrap_or(0.0) as f32;
                }
                if !sols.is_empty() {
                    previous = sols;
                }
            }
        }
        out
    }

    /// Loads the map for `chain` from `dir` if one built with the same
    /// chain and settings is there, else builds it and writes it there.
    /// Returns the map and whether it came from the cache. A cache file
    /// that cannot be read or is stale is rebuilt.
    pub fn load_or_build(
        chain: &Chain,
        settings: &ReachSettings,
        dir: &Path,
    ) -> Result<(ReachMap, bool), ReachMapError> {
        let key = chain_key(chain, settings);
        let path = dir.join(format!("reach-{key:016x}.json"));
        if let Ok(text) = std::fs::read_to_string(&path) {
            if let Ok(map) = serde_json::from_str::<ReachMap>(&text) {
                if map.chain_key == key
                    && map.values.len() == map.nr * map.nz * map.ntheta * map.nphi
                {
                    tracing::info!("reach map loaded from {}", path.display());
                    return Ok((map, true));
                }
            }
        }
        tracing::info!("reach map: none cached at {}; building it", path.display());
        let clock = std::time::Instant::now();
        let map = ReachMap::build(chain, settings)?;
        let io = |source| ReachMapError::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let text = serde_json::to_string(&map).map_err(|e| io(std::io::Error::other(e)))?;
        // write then rename, so a crash never leaves half a cache
        let tmp = path.with_extension(format!("{}.tmp", std::process::id()));
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, &path).map_err(io)?;
        tracing::info!(
            "reach map built in {:.1} s, cached at {}",
            clock.elapsed().as_secs_f64(),
            path.display()
        );
        Ok((map, false))
    }

    /// The interpolated manipulability at a pose (base frame) and what the
    /// 16 surrounding nodes say. Outside the grid: 0, unreachable.
    pub fn lookup(&self, f: &Facing) -> (f64, ReachAnswer) {
        let c = self.settings.cell_m;
        let p = f.position_m;
        let r = p.x.hypot(p.y);
        let (fr, fz) = (r / c, (p.z - self.z_min_m) / c);
        if !(fr >= 0.0 && fz >= 0.0) || fr >= (self.nr - 1) as f64 || fz >= (self.nz - 1) as f64 {
            return (0.0, ReachAnswer::Unreachable);
        }
        let (er, et) = local_frame(&p);
        let d = f.facing.normalize();
        let theta = d.z.clamp(-1.0, 1.0).acos();
        let phi = d.dot(&et).atan2(d.dot(&er)).rem_euclid(TAU);
        let ft = (theta / self.theta_step()).min((self.ntheta - 1) as f64 - 1e-12);
        let fp = phi / self.phi_step();
        let (ir, iz, it, ip) = (
            fr.floor() as usize,
            fz.floor() as usize,
            ft.floor() as usize,
            fp.floor() as usize,
        );
        let (wr, wz, wt, wp) = (
            fr - ir as f64,
            fz - iz as f64,
            ft - it as f64,
            fp - ip as f64,
        );
        let thr = self.settings.min_manipulability;
        let (mut value, mut above, mut below) = (0.0, 0, 0);
        for corner in 0..16 {
            let b = |k: usize| (corner >> k) & 1;
            let w = [
                (1.0 - wr, wr),
                (1.0 - wz, wz),
                (1.0 - wt, wt),
                (1.0 - wp, wp),
            ];
            let weight = (0..4)
                .map(|k| if b(k) == 1 { w[k].1 } else { w[k].0 })
                .product::<f64>();
            let v = self.values
                [self.index(ir + b(0), iz + b(1), it + b(2), (ip + b(3)) % self.nphi)]
                as f64;
            value += weight * v;
            if v >= thr {
                above += 1;
            } else {
                below += 1;
            }
        }
        let answer = match (above, below) {
            (_, 0) => ReachAnswer::Reachable,
            (0, _) => ReachAnswer::Unreachable,
            _ => ReachAnswer::Edge,
        };
        (value, answer)
    }

    /// Whether the arm reaches the pose with manipulability at least the
    /// threshold: the map's answer, settled by direct IK at an edge.
    pub fn reachable(&self, chain: &Chain, f: &Facing) -> bool {
        match self.lookup(f).1 {
            ReachAnswer::Reachable => true,
            ReachAnswer::Unreachable => false,
            ReachAnswer::Edge => direct_best(chain, f) >= self.settings.min_manipulability,
        }
    }

    /// The extent of the reached nodes in the base frame: the largest `r`
    /// and the lowest and highest `z`, m (each widened by one cell, the
    /// grid's resolution).
    pub fn reached_extent(&self) -> (f64, f64, f64) {
        let c = self.settings.cell_m;
        let per_node = self.ntheta * self.nphi;
        let (mut r, mut lo, mut hi) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for (node, vals) in self.values.chunks(per_node).enumerate() {
            if vals
                .iter()
                .any(|v| *v as f64 >= self.settings.min_manipulability)
            {
                let (ir, iz) = (node / self.nz, node % self.nz);
                let z = self.z_min_m + iz as f64 * c;
                r = r.max(ir as f64 * c);
                lo = lo.min(z);
                hi = hi.max(z);
            }
        }
        (r + c, lo - c, hi + c)
    }

    /// Nodes in the map.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether the map has no nodes.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// The best manipulability direct IK ([`Chain::ik_facing_all`]) finds at a
/// pose; 0 if none.
pub fn direct_best(chain: &Chain, f: &Facing) -> f64 {
    chain
        .ik_facing_all(f)
        .ok()
        .and_then(|s| s.first().map(|q| chain.manipulability(q).unwrap_or(0.0)))
        .unwrap_or(0.0)
}
