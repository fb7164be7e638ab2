//! A probabilistic occupancy octree with OctoMap's semantics (Hornung et al., 2013), so that its
//! `.bt` files ([`crate::bt`]) are OctoMap's byte for byte: 16 levels, keys `⌊c / res⌋ + 2¹⁵`,
//! log-odds in `f32` clamped to [logit 0.1192, logit 0.971], hits +logit 0.7, misses
//! +logit 0.4, occupied at ≥ logit 0.5; rays walked by OctoMap's own 3-D DDA on `f32` points;
//! nodes pruned as soon as their eight children are equal leaves, inner nodes holding their
//! children's maximum. Unknown space has no node: a query says `Unknown`, apart from `Free`.

mod scan;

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

pub(crate) fn pack(k: Key) -> u64 {
    (k[0] as u64) | (k[1] as u64) << 16 | (k[2] as u64) << 32
}

pub(crate) fn unpack(k: u64) -> Key {
    [k as u16, (k >> 16) as u16, (k >> 32) as u16]
}
