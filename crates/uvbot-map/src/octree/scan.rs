//! Scans into the octree: OctoMap's `insertPointCloud` (per point and discretized) and its
//! `computeRayKeys`, with OctoMap's float arithmetic.

use rayon::prelude::*;
use rustc_hash::FxHashSet as HashSet;

use super::{pack, unpack, Key, Octree, ScanUpdate};

/// OctoMap's vector norm: squares summed in `f32`, the root in `f64`.
fn norm(v: [f32; 3]) -> f64 {
    ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) as f64).sqrt()
}

impl Octree {
    /// Integrates one scan taken from `origin` (OctoMap's `insertPointCloud`): every voxel a ray
    /// passes through is updated once as free, every end point once as occupied (occupied
    /// wins where both), points beyond `max_range_m` (when `Some`) clear their ray up to the
    /// range and mark nothing. Points and origin are `f32`, as OctoMap's.
    pub fn insert_scan(
        &mut self,
        points: &[[f32; 3]],
        origin: [f32; 3],
        max_range_m: Option<f64>,
    ) -> ScanUpdate {
        let (free, occupied, out_of_bounds) = self.scan_cells(points, origin, max_range_m);
        self.apply(free, occupied, out_of_bounds)
    }

    /// [`Octree::insert_scan`] of the scan's voxel centres, each voxel once in order of first
    /// appearance (OctoMap's `insertPointCloud` with `discretize`): one ray per hit voxel, not
    /// per point, so dense scans insert many times faster.
    pub fn insert_scan_discrete(
        &mut self,
        points: &[[f32; 3]],
        origin: [f32; 3],
        max_range_m: Option<f64>,
    ) -> ScanUpdate {
        let mut seen = HashSet::default();
        let mut out = 0;
        let centres: Vec<[f32; 3]> = points
            .iter()
            .filter_map(|&p| match self.key_of(p) {
                Some(k) => seen
                    .insert(pack(k))
                    .then(|| k.map(|c| self.key_to_coord(c) as f32)),
                None => {
                    out += 1;
                    None
                }
            })
            .collect();
        let (free, occupied, out_of_bounds) = self.scan_cells(&centres, origin, max_range_m);
        self.apply(free, occupied, out_of_bounds + out)
    }

    fn apply(
        &mut self,
        free: HashSet<u64>,
        occupied: HashSet<u64>,
        out_of_bounds: usize,
    ) -> ScanUpdate {
        let mut free: Vec<u64> = free.into_iter().filter(|k| !occupied.contains(k)).collect();
        let mut occupied: Vec<u64> = occupied.into_iter().collect();
        // The final tree does not depend on the order; sorted, it is the same run to run.
        free.sort_unstable();
        occupied.sort_unstable();
        let (miss, hit) = (self.lo.miss, self.lo.hit);
        for &k in &free {
            self.update(unpack(k), miss);
        }
        for &k in &occupied {
            self.update(unpack(k), hit);
        }
        ScanUpdate {
            free: free.len(),
            occupied: occupied.len(),
            out_of_bounds,
        }
    }

    /// The voxels a scan clears and hits, as packed keys, computed in parallel.
    fn scan_cells(
        &self,
        points: &[[f32; 3]],
        origin: [f32; 3],
        max_range_m: Option<f64>,
    ) -> (HashSet<u64>, HashSet<u64>, usize) {
        type Sets = (HashSet<u64>, HashSet<u64>, usize);
        points
            .par_chunks(2048)
            .map(|chunk| {
                let (mut free, mut occ, mut out) = (HashSet::default(), HashSet::default(), 0);
                let mut ray = Vec::new();
                for &p in chunk {
                    let d = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
                    let within = max_range_m.is_none_or(|r| norm(d) <= r);
                    let end = match max_range_m {
                        Some(r) if !within => {
                            let len = norm(d) as f32;
                            let u = [d[0] / len, d[1] / len, d[2] / len];
                            let r = r as f32;
                            [
                                origin[0] + u[0] * r,
                                origin[1] + u[1] * r,
                                origin[2] + u[2] * r,
                            ]
                        }
                        _ => p,
                    };
                    if self.ray_keys(origin, end, &mut ray) {
                        free.extend(ray.iter().map(|&k| pack(k)));
                    } else {
                        out += 1;
                    }
                    if within {
                        match self.key_of(p) {
                            Some(k) => drop(occ.insert(pack(k))),
                            None => out += 1,
                        }
                    }
                }
                (free, occ, out)
            })
            .reduce(
                || (HashSet::default(), HashSet::default(), 0),
                |mut a: Sets, b: Sets| {
                    a.0.extend(b.0);
                    a.1.extend(b.1);
                    (a.0, a.1, a.2 + b.2)
                },
            )
    }

    /// The voxels from `origin`'s to just before `end`'s (OctoMap's `computeRayKeys`, Amanatides
    /// & Woo's walk with its float arithmetic). `false` when either end is outside the tree.
    pub fn ray_keys(&self, origin: [f32; 3], end: [f32; 3], ray: &mut Vec<Key>) -> bool {
        ray.clear();
        let (Some(k0), Some(k1)) = (self.key_of(origin), self.key_of(end)) else {
            return false;
        };
        if k0 == k1 {
            return true;
        }
        ray.push(k0);
        let d = [end[0] - origin[0], end[1] - origin[1], end[2] - origin[2]];
        let length = norm(d) as f32;
        let dir = [d[0] / length, d[1] / length, d[2] / length];
        let mut step = [0i32; 3];
        let mut t_max = [f64::MAX; 3];
        let mut t_delta = [f64::MAX; 3];
        for i in 0..3 {
            step[i] = if dir[i] > 0.0 {
                1
            } else if dir[i] < 0.0 {
                -1
            } else {
                0
            };
            if step[i] != 0 {
                let border = self.key_to_coord(k0[i])
                    + (step[i] as f64 * self.resolution_m * 0.5) as f32 as f64;
                t_max[i] = (border - origin[i] as f64) / dir[i] as f64;
                t_delta[i] = self.resolution_m / (dir[i] as f64).abs();
            }
        }
        let mut k = k0;
        loop {
            let dim = if t_max[0] < t_max[1] {
                if t_max[0] < t_max[2] {
                    0
                } else {
                    2
                }
            } else if t_max[1] < t_max[2] {
                1
            } else {
                2
            };
            k[dim] = k[dim].wrapping_add_signed(step[dim] as i16);
            t_max[dim] += t_delta[dim];
            if k == k1 {
                return true;
            }
            let reached = t_max[0].min(t_max[1]).min(t_max[2]);
            if reached > length as f64 {
                return true;
            }
            ray.push(k);
        }
    }
}
