//! A* on the 8-connected grid with the octile heuristic.
//!
//! A cell is traversable when the chassis' inscribed circle centred on it
//! is clear of blocked cells (distance field ≥ inscribed radius); the real
//! rectangle is checked by the controller. A step costs its length times
//! `1 + penalty_weight · p`, where `p` rises from 0 at
//! `penalty_distance_m` from obstacles to 1 at the inscribed radius (as
//! nav2's inflation layer), so that paths keep off walls. The octile
//! distance stays admissible and consistent (every factor ≥ 1), so the path
//! is optimal for that cost; [`dijkstra`] is the reference the tests hold
//! it to.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use serde::Serialize;
use uvbot_map::{DistanceField, GridMap};

/// A cell `(column, row)`.
pub type Cell = (usize, usize);

/// The grid as the planner sees it.
#[derive(Debug, Clone)]
pub struct NavGrid<'a> {
    /// The map.
    pub map: &'a GridMap,
    /// Its distance field.
    pub field: &'a DistanceField,
    /// Cells closer than this to a blocked cell are not traversable, m.
    pub robot_radius_m: f64,
    /// Weight of the clearance penalty (0: pure shortest path). Default 2.
    pub penalty_weight: f64,
    /// Distance from obstacles where the penalty starts, m. Default 0.6.
    pub penalty_distance_m: f64,
}

/// Why no path was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PathFailure {
    /// The start is off the map or not traversable.
    StartOccupied,
    /// The goal is off the map or not traversable.
    GoalOccupied,
    /// Start and goal are not connected.
    NoPath,
}

/// A grid path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridPath {
    /// Cells from start to goal.
    pub cells: Vec<(usize, usize)>,
    /// Their centres, m.
    pub points_m: Vec<[f64; 2]>,
    /// Geometric length, m.
    pub length_m: f64,
    /// The planner's cost (length weighted by the clearance penalty), m.
    pub cost: f64,
    /// Cells expanded.
    pub expanded: usize,
}

impl NavGrid<'_> {
    /// Whether a cell can hold the robot's centre.
    pub fn traversable(&self, i: usize, j: usize) -> bool {
        self.map.is_free(i, j) && self.field.at(i, j) >= self.robot_radius_m
    }

    /// Cost factor of entering a cell (≥ 1).
    pub fn factor(&self, i: usize, j: usize) -> f64 {
        let d = self.field.at(i, j);
        let span = self.penalty_distance_m - self.robot_radius_m;
        if self.penalty_weight <= 0.0 || span <= 0.0 || d >= self.penalty_distance_m {
            return 1.0;
        }
        let p = ((self.penalty_distance_m - d) / span).clamp(0.0, 1.0);
        1.0 + self.penalty_weight * p
    }

    fn neighbours(&self, i: usize, j: usize) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        const STEPS: [(isize, isize); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        let r = self.map.resolution_m;
        STEPS.iter().filter_map(move |&(di, dj)| {
            let ni = i.checked_add_signed(di)?;
            let nj = j.checked_add_signed(dj)?;
            if ni >= self.map.width || nj >= self.map.height || !self.traversable(ni, nj) {
                return None;
            }
            let len = if di != 0 && dj != 0 {
                r * std::f64::consts::SQRT_2
            } else {
                r
            };
            Some((ni, nj, len))
        })
    }

    fn endpoints(&self, start: [f64; 2], goal: [f64; 2]) -> Result<(Cell, Cell), PathFailure> {
        let s = self
            .map
            .cell_of(start[0], start[1])
            .filter(|&(i, j)| self.traversable(i, j))
            .ok_or(PathFailure::StartOccupied)?;
        let g = self
            .map
            .cell_of(goal[0], goal[1])
            .filter(|&(i, j)| self.traversable(i, j))
            .ok_or(PathFailure::GoalOccupied)?;
        Ok((s, g))
    }
}

#[derive(PartialEq)]
struct Entry {
    f: f64,
    g: f64,
    cell: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // min-heap on f, then larger g (deeper) first, then cell index
        o.f.total_cmp(&self.f)
            .then(self.g.total_cmp(&o.g))
            .then(o.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// The octile distance between cells, m.
fn octile(a: (usize, usize), b: (usize, usize), r: f64) -> f64 {
    let dx = a.0.abs_diff(b.0) as f64;
    let dy = a.1.abs_diff(b.1) as f64;
    r * ((dx - dy).abs() + std::f64::consts::SQRT_2 * dx.min(dy))
}

/// Costs, parents and the expansion count of a best-first search from
/// cell `s`, stopped when `goal` is closed (never, with `None`: a full
/// Dijkstra); the octile heuristic toward the goal when `heuristic`.
struct Search {
    best: Vec<f64>,
    parent: Vec<usize>,
    closed: Vec<bool>,
    expanded: usize,
}

fn expand(grid: &NavGrid, s: Cell, goal: Option<Cell>, heuristic: bool) -> Search {
    let w = grid.map.width;
    let r = grid.map.resolution_m;
    let n = w * grid.map.height;
    let mut out = Search {
        best: vec![f64::INFINITY; n],
        parent: vec![usize::MAX; n],
        closed: vec![false; n],
        expanded: 0,
    };
    let mut heap = BinaryHeap::new();
    let h = |c: Cell| match goal {
        Some(g) if heuristic => octile(c, g, r),
        _ => 0.0,
    };
    let si = s.1 * w + s.0;
    let gi = goal.map(|g| g.1 * w + g.0);
    out.best[si] = 0.0;
    heap.push(Entry {
        f: h(s),
        g: 0.0,
        cell: si,
    });
    while let Some(Entry { g: cost, cell, .. }) = heap.pop() {
        if out.closed[cell] {
            continue;
        }
        out.closed[cell] = true;
        out.expanded += 1;
        if Some(cell) == gi {
            break;
        }
        let (i, j) = (cell % w, cell / w);
        for (ni, nj, len) in grid.neighbours(i, j) {
            let k = nj * w + ni;
            if out.closed[k] {
                continue;
            }
            let c = cost + len * grid.factor(ni, nj);
            if c < out.best[k] {
                out.best[k] = c;
                out.parent[k] = cell;
                heap.push(Entry {
                    f: c + h((ni, nj)),
                    g: c,
                    cell: k,
                });
            }
        }
    }
    out
}

fn search(
    grid: &NavGrid,
    start: [f64; 2],
    goal: [f64; 2],
    heuristic: bool,
) -> Result<GridPath, PathFailure> {
    let (s, g) = grid.endpoints(start, goal)?;
    let w = grid.map.width;
    let found = expand(grid, s, Some(g), heuristic);
    let (si, gi) = (s.1 * w + s.0, g.1 * w + g.0);
    if !found.closed[gi] {
        return Err(PathFailure::NoPath);
    }
    let mut cells = vec![g];
    let mut k = gi;
    while k != si {
        k = found.parent[k];
        cells.push((k % w, k / w));
    }
    cells.reverse();
    let points_m: Vec<[f64; 2]> = cells.iter().map(|&(i, j)| grid.map.center(i, j)).collect();
    let length_m = points_m
        .windows(2)
        .map(|p| (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]))
        .sum();
    Ok(GridPath {
        cells,
        points_m,
        length_m,
        cost: found.best[gi],
        expanded: found.expanded,
    })
}

/// The cheapest path from the cell under `start` to the cell under `goal`.
pub fn astar(grid: &NavGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath, PathFailure> {
    search(grid, start, goal, true)
}

/// The same search without the heuristic: the reference for [`astar`].
pub fn dijkstra(grid: &NavGrid, start: [f64; 2], goal: [f64; 2]) -> Result<GridPath, PathFailure> {
    search(grid, start, goal, false)
}

/// Costs from the cell under `from` to every cell (∞ where unconnected):
/// one Dijkstra for a whole row of a tour's cost matrix.
pub fn cost_field(grid: &NavGrid, from: [f64; 2]) -> Result<Vec<f64>, PathFailure> {
    let s = grid
        .map
        .cell_of(from[0], from[1])
        .filter(|&(i, j)| grid.traversable(i, j))
        .ok_or(PathFailure::StartOccupied)?;
    Ok(expand(grid, s, None, false).best)
}

impl NavGrid<'_> {
    /// The nearest traversable cell centre within `radius_m` of a point
    /// (where a stop beside furniture hands over to the grid).
    pub fn nearest_traversable(&self, p: [f64; 2], radius_m: f64) -> Option<[f64; 2]> {
        let (ci, cj) = self.map.cell_of(p[0], p[1])?;
        let k = (radius_m / self.map.resolution_m).ceil() as isize;
        let mut best: Option<([f64; 2], f64)> = None;
        for dj in -k..=k {
            for di in -k..=k {
                let (Some(i), Some(j)) = (ci.checked_add_signed(di), cj.checked_add_signed(dj))
                else {
                    continue;
                };
                if i >= self.map.width || j >= self.map.height || !self.traversable(i, j) {
                    continue;
                }
                let c = self.map.center(i, j);
                let d = (c[0] - p[0]).hypot(c[1] - p[1]);
                if d <= radius_m && best.is_none_or(|(_, b)| d < b) {
                    best = Some((c, d));
                }
            }
        }
        best.map(|(c, _)| c)
    }
}
