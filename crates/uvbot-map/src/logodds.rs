//! Mapping with known poses: a log-odds occupancy grid (Moravec & Elfes;
//! Thrun, Burgard & Fox, *Probabilistic Robotics*, table 9.1). Each range
//! reading lowers the log-odds of every cell its ray crosses (a miss) and
//! raises the cell of its end point (a hit); the values are clamped, as
//! OctoMap does, so that a map stays able to change.
//!
//! The ray walk is Amanatides & Woo's exact grid traversal: every cell the
//! segment passes through, in order (written here: a dozen lines, no kept
//! crate walks our grid).

use crate::{GridMap, Occupancy};

/// The sensor model of the mapping, as probabilities; defaults are
/// OctoMap's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOddsSettings {
    /// P(occupied | hit). Default 0.7.
    pub p_hit: f64,
    /// P(occupied | the ray passed). Default 0.4.
    pub p_miss: f64,
    /// Clamping of the probability, below / above. Default 0.1192 / 0.971.
    pub clamp: [f64; 2],
    /// A cell is written occupied above this probability. Default 0.65
    /// (ROS `map_saver`'s `occupied_thresh`).
    pub occupied_thresh: f64,
    /// … and free below this one. Default 0.196 (`free_thresh`); between
    /// the two, and where no ray went, unknown.
    pub free_thresh: f64,
}

impl Default for LogOddsSettings {
    fn default() -> Self {
        LogOddsSettings {
            p_hit: 0.7,
            p_miss: 0.4,
            clamp: [0.1192, 0.971],
            occupied_thresh: 0.65,
            free_thresh: 0.196,
        }
    }
}

fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// The grid of log-odds `ln(p / (1 − p))`, 0 (p = ½) where nothing was seen.
#[derive(Debug, Clone)]
pub struct LogOddsGrid {
    /// The sensor model.
    pub settings: LogOddsSettings,
    /// Cell edge, m.
    pub resolution_m: f64,
    /// Lower-left corner of cell (0, 0), m.
    pub origin_m: [f64; 2],
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Row-major, row 0 at the lowest y.
    pub log_odds: Vec<f32>,
    /// Cells some ray touched (hit or passed).
    pub observed: Vec<bool>,
    scratch: Vec<usize>,
}

impl LogOddsGrid {
    /// An unobserved grid covering `[lo, hi]` (m) at `resolution_m`.
    pub fn covering(
        lo: [f64; 2],
        hi: [f64; 2],
        resolution_m: f64,
        settings: LogOddsSettings,
    ) -> Self {
        let width = (((hi[0] - lo[0]) / resolution_m).ceil() as usize).max(1);
        let height = (((hi[1] - lo[1]) / resolution_m).ceil() as usize).max(1);
        LogOddsGrid {
            settings,
            resolution_m,
            origin_m: lo,
            width,
            height,
            log_odds: vec![0.0; width * height],
            observed: vec![false; width * height],
            scratch: Vec::new(),
        }
    }

    fn add(&mut self, k: usize, l: f64, [lo, hi]: [f64; 2]) {
        let v = &mut self.log_odds[k];
        *v = (f64::from(*v) + l).clamp(lo, hi) as f32;
        self.observed[k] = true;
    }

    /// One reading from `from` to `to` (m): the cells crossed get a miss;
    /// the end cell a hit when `hit`, else (a reading that returned
    /// nothing, cut short) a miss too. Parts off the grid are ignored.
    pub fn insert_ray(&mut self, from: [f64; 2], to: [f64; 2], hit: bool) {
        let s = self.settings;
        let (l_hit, l_miss, clamp) = (logit(s.p_hit), logit(s.p_miss), s.clamp.map(logit));
        let mut cells = std::mem::take(&mut self.scratch);
        cells.clear();
        self.walk(from, to, |k| cells.push(k));
        let end = self.index_of(to);
        for &k in &cells {
            if Some(k) != end {
                self.add(k, l_miss, clamp);
            }
        }
        if let Some(k) = end {
            self.add(k, if hit { l_hit } else { l_miss }, clamp);
        }
        self.scratch = cells;
    }

    fn index_of(&self, p: [f64; 2]) -> Option<usize> {
        let r = self.resolution_m;
        let (fx, fy) = ((p[0] - self.origin_m[0]) / r, (p[1] - self.origin_m[1]) / r);
        (fx >= 0.0 && fy >= 0.0 && (fx as usize) < self.width && (fy as usize) < self.height)
            .then(|| fy as usize * self.width + fx as usize)
    }

    /// Every on-grid cell the segment passes through, in order
    /// (Amanatides & Woo), as row-major indices.
    pub fn walk(&self, from: [f64; 2], to: [f64; 2], mut visit: impl FnMut(usize)) {
        let r = self.resolution_m;
        let a = [
            (from[0] - self.origin_m[0]) / r,
            (from[1] - self.origin_m[1]) / r,
        ];
        let b = [
            (to[0] - self.origin_m[0]) / r,
            (to[1] - self.origin_m[1]) / r,
        ];
        let d = [b[0] - a[0], b[1] - a[1]];
        let mut cell = [a[0].floor() as i64, a[1].floor() as i64];
        let last = [b[0].floor() as i64, b[1].floor() as i64];
        let step = d.map(|v| if v > 0.0 { 1 } else { -1 });
        let t_delta = d.map(|v| {
            if v == 0.0 {
                f64::INFINITY
            } else {
                1.0 / v.abs()
            }
        });
        let mut t_max = [0, 1].map(|k| {
            if d[k] == 0.0 {
                f64::INFINITY
            } else if d[k] > 0.0 {
                (cell[k] as f64 + 1.0 - a[k]) / d[k]
            } else {
                (a[k] - cell[k] as f64) / -d[k]
            }
        });
        let (w, h) = (self.width as i64, self.height as i64);
        let steps = (last[0] - cell[0]).abs() + (last[1] - cell[1]).abs();
        for _ in 0..=steps {
            if (0..w).contains(&cell[0]) && (0..h).contains(&cell[1]) {
                visit((cell[1] * w + cell[0]) as usize);
            }
            if cell == last {
                break;
            }
            let k = usize::from(t_max[1] < t_max[0]);
            cell[k] += step[k];
            t_max[k] += t_delta[k];
        }
    }

    /// The probability of a cell.
    pub fn probability(&self, i: usize, j: usize) -> f64 {
        let l = f64::from(self.log_odds[j * self.width + i]);
        1.0 - 1.0 / (1.0 + l.exp())
    }

    /// The trinary map, by the thresholds (never-observed cells unknown).
    pub fn to_map(&self) -> GridMap {
        let s = self.settings;
        let mut map = GridMap::new(
            self.resolution_m,
            self.origin_m,
            self.width,
            self.height,
            Occupancy::Unknown,
        );
        for j in 0..self.height {
            for i in 0..self.width {
                let k = j * self.width + i;
                if !self.observed[k] {
                    continue;
                }
                let p = self.probability(i, j);
                map.cells[k] = if p > s.occupied_thresh {
                    Occupancy::Occupied
                } else if p < s.free_thresh {
                    Occupancy::Free
                } else {
                    Occupancy::Unknown
                };
            }
        }
        map
    }
}
