//! A probabilistic occupancy octree with OctoMap's semantics (Hornung et al., 2013), so that its
//! `.bt` files ([`crate::bt`]) are OctoMap's byte for byte: 16 levels, keys `⌊c / res⌋ + 2¹⁵`,
//! log-odds in `f32` clamped to [logit 0.1192, logit 0.971], hits +logit 0.7, misses
//! +logit 0.4, occupied at ≥ logit 0.5; rays walked by OctoMap's own 3-D DDA on `f32` points;
//! nodes pruned as soon as their eight children are equal leaves, inner nodes holding their
//! children's maximum. Unknown space has no node: a query says `Unknown`, apart from `Free`.

use rayon::prelude::*;
use rustc_hash::FxHashSet as HashSet;

/// Levels below the root.
pub const DEPTH: u32 = 16;
const MAX_KEY: i64 = 1 << (DEPTH - 1);
const NONE: u32 = u32::MAX;

/// A voxel's key at the finest level: `⌊c / res⌋ + 2¹⁵` per axis.
pub type Key = [u16; 3];

/// The sensor model, as probabilities (OctoMap's defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// Probability of occupancy given a hit (0.7).
    pub prob_hit: f64,
    /// Probability of occupancy given a pass-through (0.4).
    pub prob_miss: f64,
    /// Lower clamping bound (0.1192).
    pub clamp_min: f64,
    /// Upper clamping bound (0.971).
    pub clamp_max: f64,
    /// Occupied at or above this (0.5).
    pub occupancy: f64,
}

impl Default for SensorModel {
    fn default() -> Self {
        SensorModel {
            prob_hit: 0.7,
            prob_miss: 0.4,
            clamp_min: 0.1192,
            clamp_max: 0.971,
            occupancy: 0.5,
        }
    }
}

/// OctoMap's `logodds`: computed in `f64`, stored as `f32`.
pub fn logodds(p: f64) -> f32 {
    (p / (1.0 - p)).ln() as f32
}

/// The model in log-odds, as the tree uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LogOdds {
    hit: f32,
    miss: f32,
    min: f32,
    max: f32,
    occupied: f32,
}

impl From<SensorModel> for LogOdds {
    fn from(m: SensorModel) -> Self {
        LogOdds {
            hit: logodds(m.prob_hit),
            miss: logodds(m.prob_miss),
            min: logodds(m.clamp_min),
            max: logodds(m.clamp_max),
            occupied: logodds(m.occupancy),
        }
    }
}

/// What the tree knows about a place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// Never observed (no node covers it), or outside the tree.
    Unknown,
    /// Observed, below the occupancy threshold.
    Free,
    /// Observed, at or above the occupancy threshold.
    Occupied,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    log_odds: f32,
    /// Index of this node's block of eight child slots, or `NONE`.
    block: u32,
}

/// What one scan changed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ScanUpdate {
    /// Voxels updated as passed through.
    pub free: usize,
    /// Voxels updated as hit.
    pub occupied: usize,
    /// Points (or their rays) that left the tree's ±2¹⁵-voxel cube.
    pub out_of_bounds: usize,
}

/// The octree.
#[derive(Debug, Clone)]
pub struct Octree {
    resolution_m: f64,
    resolution_factor: f64,
    model: SensorModel,
    lo: LogOdds,
    nodes: Vec<Node>,
    free_nodes: Vec<u32>,
    blocks: Vec<[u32; 8]>,
    free_blocks: Vec<u32>,
    root: u32,
    size: usize,
}

/// Which of a node's eight children holds `key` at `level` (0 = finest): bit 0 x, 1 y, 2 z.
fn child_index(key: Key, level: u32) -> usize {
    (0..3)
        .map(|a| (((key[a] >> level) & 1) as usize) << a)
        .sum()
}

/// OctoMap's vector norm: squares summed in `f32`, the root in `f64`.
fn norm(v: [f32; 3]) -> f64 {
    ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) as f64).sqrt()
}

impl Octree {
    /// An empty tree with OctoMap's default sensor model.
    pub fn new(resolution_m: f64) -> Octree {
        Octree::with_model(resolution_m, SensorModel::default())
    }

    /// An empty tree with a given sensor model.
    pub fn with_model(resolution_m: f64, model: SensorModel) -> Octree {
        Octree {
            resolution_m,
            resolution_factor: 1.0 / resolution_m,
            model,
            lo: model.into(),
            nodes: Vec::new(),
            free_nodes: Vec::new(),
            blocks: Vec::new(),
            free_blocks: Vec::new(),
            root: NONE,
            size: 0,
        }
    }

    /// Edge of the finest voxels, m.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The sensor model.
    pub fn model(&self) -> SensorModel {
        self.model
    }

    /// Nodes in the tree, inner and leaves (OctoMap's `size()`).
    pub fn size(&self) -> usize {
        self.size
    }

    /// The key of a coordinate on one axis, if inside the tree.
    pub fn coord_to_key(&self, c: f64) -> Option<u16> {
        let scaled = (self.resolution_factor * c).floor();
        let k = scaled as i64 + MAX_KEY;
        (scaled.is_finite() && (0..2 * MAX_KEY).contains(&k)).then_some(k as u16)
    }

    /// The key of a point, if inside the tree.
    pub fn key_of(&self, p: [f32; 3]) -> Option<Key> {
        Some([
            self.coord_to_key(p[0] as f64)?,
            self.coord_to_key(p[1] as f64)?,
            self.coord_to_key(p[2] as f64)?,
        ])
    }

    /// Centre of a finest-level voxel on one axis, m.
    pub fn key_to_coord(&self, k: u16) -> f64 {
        ((k as i64 - MAX_KEY) as f64 + 0.5) * self.resolution_m
    }

    // ---- nodes -------------------------------------------------------------

    fn alloc_node(&mut self, log_odds: f32) -> u32 {
        self.size += 1;
        let node = Node {
            log_odds,
            block: NONE,
        };
        match self.free_nodes.pop() {
            Some(i) => {
                self.nodes[i as usize] = node;
                i
            }
            None => {
                self.nodes.push(node);
                (self.nodes.len() - 1) as u32
            }
        }
    }

    fn child(&self, node: u32, i: usize) -> u32 {
        match self.nodes[node as usize].block {
            NONE => NONE,
            b => self.blocks[b as usize][i],
        }
    }

    /// Whether any child exists (OctoMap's `nodeHasChildren`).
    fn has_children(&self, node: u32) -> bool {
        (0..8).any(|i| self.child(node, i) != NONE)
    }

    fn create_child(&mut self, node: u32, i: usize, log_odds: f32) -> u32 {
        if self.nodes[node as usize].block == NONE {
            let b = match self.free_blocks.pop() {
                Some(b) => {
                    self.blocks[b as usize] = [NONE; 8];
                    b
                }
                None => {
                    self.blocks.push([NONE; 8]);
                    (self.blocks.len() - 1) as u32
                }
            };
            self.nodes[node as usize].block = b;
        }
        let child = self.alloc_node(log_odds);
        let b = self.nodes[node as usize].block as usize;
        self.blocks[b][i] = child;
        child
    }

    fn expand(&mut self, node: u32) {
        let v = self.nodes[node as usize].log_odds;
        for i in 0..8 {
            self.create_child(node, i, v);
        }
    }

    /// Eight existing children, all leaves of one value (OctoMap's `isNodeCollapsible`).
    fn collapsible(&self, node: u32) -> Option<f32> {
        let first = self.child(node, 0);
        if first == NONE || self.has_children(first) {
            return None;
        }
        let v = self.nodes[first as usize].log_odds;
        (1..8)
            .all(|i| {
                let c = self.child(node, i);
                c != NONE && !self.has_children(c) && self.nodes[c as usize].log_odds == v
            })
            .then_some(v)
    }

    fn prune_node(&mut self, node: u32) -> bool {
        let Some(v) = self.collapsible(node) else {
            return false;
        };
        let b = self.nodes[node as usize].block;
        for i in 0..8 {
            self.free_nodes.push(self.blocks[b as usize][i]);
        }
        self.size -= 8;
        self.free_blocks.push(b);
        self.nodes[node as usize] = Node {
            log_odds: v,
            block: NONE,
        };
        true
    }

    fn max_child(&self, node: u32) -> f32 {
        (0..8)
            .map(|i| self.child(node, i))
            .filter(|&c| c != NONE)
            .map(|c| self.nodes[c as usize].log_odds)
            .fold(-f32::MAX, f32::max)
    }

    // ---- updates -----------------------------------------------------------

    /// Adds `update` to the log-odds of the voxel at `key` (OctoMap's `updateNode`), creating
    /// it (and expanding pruned nodes) as needed, clamping, then pruning on the way up.
    pub fn update(&mut self, key: Key, update: f32) {
        if let Some(v) = self.search(key) {
            if (update >= 0.0 && v >= self.lo.max) || (update <= 0.0 && v <= self.lo.min) {
                return; // already at the bound: nothing would change
            }
        }
        let mut created_root = false;
        if self.root == NONE {
            self.root = self.alloc_node(0.0);
            created_root = true;
        }
        self.update_recurs(self.root, created_root, key, 0, update);
    }

    fn update_recurs(&mut self, node: u32, just_created: bool, key: Key, depth: u32, update: f32) {
        if depth == DEPTH {
            let lo = self.lo;
            let n = &mut self.nodes[node as usize];
            n.log_odds += update;
            n.log_odds = if n.log_odds < lo.min {
                lo.min
            } else {
                n.log_odds.min(lo.max)
            };
            return;
        }
        let i = child_index(key, DEPTH - 1 - depth);
        let mut created = false;
        if self.child(node, i) == NONE {
            if !self.has_children(node) && !just_created {
                self.expand(node); // a pruned leaf: its children take its value
            } else {
                self.create_child(node, i, 0.0);
                created = true;
            }
        }
        self.update_recurs(self.child(node, i), created, key, depth + 1, update);
        if !self.prune_node(node) {
            self.nodes[node as usize].log_odds = self.max_child(node);
        }
    }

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

    // ---- queries -----------------------------------------------------------

    /// The log-odds of the deepest node covering `key` (OctoMap's `search`); `None` if unknown.
    pub fn search(&self, key: Key) -> Option<f32> {
        let mut node = self.root;
        if node == NONE {
            return None;
        }
        for level in (0..DEPTH).rev() {
            let c = self.child(node, child_index(key, level));
            if c == NONE {
                return (!self.has_children(node)).then(|| self.nodes[node as usize].log_odds);
            }
            node = c;
        }
        Some(self.nodes[node as usize].log_odds)
    }

    /// What the tree knows about a point.
    pub fn cell(&self, p: [f32; 3]) -> Cell {
        match self.key_of(p).and_then(|k| self.search(k)) {
            None => Cell::Unknown,
            Some(v) if v >= self.lo.occupied => Cell::Occupied,
            Some(_) => Cell::Free,
        }
    }

    /// Every leaf: `(centre, edge, log-odds)`, in depth-first child order.
    pub fn leaves(&self) -> Vec<([f64; 3], f64, f32)> {
        let mut out = Vec::new();
        if self.root != NONE {
            self.collect_leaves(self.root, [0; 3], 0, &mut out);
        }
        out
    }

    fn collect_leaves(
        &self,
        node: u32,
        key: [u32; 3],
        depth: u32,
        out: &mut Vec<([f64; 3], f64, f32)>,
    ) {
        if !self.has_children(node) {
            let edge = self.resolution_m * (1u64 << (DEPTH - depth)) as f64;
            let centre = key.map(|k| (k as i64 - MAX_KEY) as f64 * self.resolution_m + edge / 2.0);
            out.push((centre, edge, self.nodes[node as usize].log_odds));
            return;
        }
        let half = 1u32 << (DEPTH - depth - 1);
        for i in 0..8 {
            let c = self.child(node, i);
            if c != NONE {
                let k = [0, 1, 2].map(|a| key[a] + if i >> a & 1 == 1 { half } else { 0 });
                self.collect_leaves(c, k, depth + 1, out);
            }
        }
    }

    /// Leaves at or above the occupancy threshold.
    pub fn occupied_leaves(&self) -> Vec<([f64; 3], f64)> {
        let t = self.lo.occupied;
        self.leaves()
            .into_iter()
            .filter(|l| l.2 >= t)
            .map(|l| (l.0, l.1))
            .collect()
    }

    /// Whether a log-odds value counts as occupied.
    pub fn is_occupied(&self, log_odds: f32) -> bool {
        log_odds >= self.lo.occupied
    }

    // ---- for the binary format -----------------------------------------------

    /// Every node set to the clamping bound on its side of the threshold (OctoMap's
    /// `toMaxLikelihood`).
    pub fn to_max_likelihood(&mut self) {
        let (t, lo, hi) = (self.lo.occupied, self.lo.min, self.lo.max);
        if self.root == NONE {
            return;
        }
        let live = self.live_nodes();
        for n in live {
            let v = &mut self.nodes[n as usize].log_odds;
            *v = if *v >= t { hi } else { lo };
        }
    }

    fn live_nodes(&self) -> Vec<u32> {
        let mut stack = vec![self.root];
        let mut live = Vec::new();
        while let Some(n) = stack.pop() {
            live.push(n);
            stack.extend((0..8).map(|i| self.child(n, i)).filter(|&c| c != NONE));
        }
        live
    }

    /// OctoMap's `prune`: level by level from the finest inner level up to (not including) the
    /// root, collapsing every node whose eight children are equal leaves; it stops at the first
    /// level where nothing collapsed.
    pub fn prune(&mut self) {
        if self.root == NONE {
            return;
        }
        for depth in (1..DEPTH).rev() {
            let mut at_depth = vec![self.root];
            for _ in 0..depth {
                at_depth = at_depth
                    .iter()
                    .flat_map(|&n| (0..8).map(move |i| (n, i)))
                    .map(|(n, i)| self.child(n, i))
                    .filter(|&c| c != NONE)
                    .collect();
            }
            let pruned = at_depth.into_iter().filter(|&n| self.prune_node(n)).count();
            if pruned == 0 {
                break;
            }
        }
    }

    pub(crate) fn root(&self) -> Option<u32> {
        (self.root != NONE).then_some(self.root)
    }

    pub(crate) fn child_of(&self, node: u32, i: usize) -> Option<u32> {
        let c = self.child(node, i);
        (c != NONE).then_some(c)
    }

    pub(crate) fn node_has_children(&self, node: u32) -> bool {
        self.has_children(node)
    }

    pub(crate) fn node_log_odds(&self, node: u32) -> f32 {
        self.nodes[node as usize].log_odds
    }

    pub(crate) fn set_log_odds(&mut self, node: u32, v: f32) {
        self.nodes[node as usize].log_odds = v;
    }

    pub(crate) fn new_root(&mut self) -> u32 {
        self.root = self.alloc_node(0.0);
        self.root
    }

    pub(crate) fn add_child(&mut self, node: u32, i: usize, v: f32) -> u32 {
        self.create_child(node, i, v)
    }

    pub(crate) fn bounds(&self) -> (f32, f32) {
        (self.lo.min, self.lo.max)
    }
}

fn pack(k: Key) -> u64 {
    (k[0] as u64) | (k[1] as u64) << 16 | (k[2] as u64) << 32
}

fn unpack(k: u64) -> Key {
    [k as u16, (k >> 16) as u16, (k >> 32) as u16]
}
