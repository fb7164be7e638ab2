//! One map's obstacles laid over another's cells: the robot's belief of the
//! floor from two sources (the LiDAR map it localizes on, the floor map its
//! perception made), on one grid.

use crate::{GridMap, Occupancy};

impl GridMap {
    /// This map with every cell that overlaps an occupied cell of `other`
    /// marked occupied (cells are closed squares; touching counts). The
    /// rest of this map, unknown cells included, is kept as it is; `other`
    /// may have any resolution and origin.
    pub fn with_obstacles_of(&self, other: &GridMap) -> GridMap {
        let mut out = self.clone();
        let r = self.resolution_m;
        for j in 0..self.height {
            for i in 0..self.width {
                let x0 = self.origin_m[0] + i as f64 * r;
                let y0 = self.origin_m[1] + j as f64 * r;
                if other.any_occupied_in([x0, y0], [x0 + r, y0 + r]) {
                    out.cells[j * self.width + i] = Occupancy::Occupied;
                }
            }
        }
        out
    }

    /// This map on a grid of `resolution_m` from `lo` over at least to `hi`
    /// (whole cells): each cell takes the value of the cell of this map its
    /// centre falls in, unknown off this map.
    pub fn resampled(&self, resolution_m: f64, lo: [f64; 2], hi: [f64; 2]) -> GridMap {
        let w = ((hi[0] - lo[0]) / resolution_m).ceil().max(1.0) as usize;
        let h = ((hi[1] - lo[1]) / resolution_m).ceil().max(1.0) as usize;
        let mut out = GridMap::new(resolution_m, lo, w, h, Occupancy::Unknown);
        for j in 0..h {
            for i in 0..w {
                let [x, y] = out.center(i, j);
                if let Some((p, q)) = self.cell_of(x, y) {
                    out.cells[j * w + i] = self.get(p, q);
                }
            }
        }
        out
    }

    /// The map's extent, `(lo, hi)` corners, m.
    pub fn extent_m(&self) -> ([f64; 2], [f64; 2]) {
        let r = self.resolution_m;
        (
            self.origin_m,
            [
                self.origin_m[0] + self.width as f64 * r,
                self.origin_m[1] + self.height as f64 * r,
            ],
        )
    }

    /// Whether an occupied cell meets the closed box `[lo, hi]`.
    fn any_occupied_in(&self, lo: [f64; 2], hi: [f64; 2]) -> bool {
        let r = self.resolution_m;
        let index = |v: f64, o: f64, n: usize| ((v - o) / r).floor().clamp(-1.0, n as f64) as i64;
        let (i0, i1) = (
            index(lo[0], self.origin_m[0], self.width).max(0),
            index(hi[0], self.origin_m[0], self.width).min(self.width as i64 - 1),
        );
        let (j0, j1) = (
            index(lo[1], self.origin_m[1], self.height).max(0),
            index(hi[1], self.origin_m[1], self.height).min(self.height as i64 - 1),
        );
        (j0..=j1).any(|j| {
            (i0..=i1)
                .any(|i| self.cells[j as usize * self.width + i as usize] == Occupancy::Occupied)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_map(rng: &mut impl Rng) -> GridMap {
        let r = rng.random_range(0.02..0.1);
        let (w, h) = (rng.random_range(3..25), rng.random_range(3..25));
        let mut m = GridMap::new(
            r,
            [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)],
            w,
            h,
            Occupancy::Free,
        );
        for c in &mut m.cells {
            *c = match rng.random_range(0..10) {
                0 => Occupancy::Occupied,
                1 => Occupancy::Unknown,
                _ => Occupancy::Free,
            };
        }
        m
    }

    /// Against a brute force over every pair of cells (closed squares
    /// meeting), on 300 random pairs of maps of other resolutions and origins.
    #[test]
    fn marks_exactly_the_cells_that_meet_an_occupied_one() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let square = |m: &GridMap, i: usize, j: usize| {
            let x = m.origin_m[0] + i as f64 * m.resolution_m;
            let y = m.origin_m[1] + j as f64 * m.resolution_m;
            [x, y, x + m.resolution_m, y + m.resolution_m]
        };
        let (mut marked, mut cases) = (0, 0);
        while cases < 300 {
            let (base, other) = (random_map(&mut rng), random_map(&mut rng));
            let got = base.with_obstacles_of(&other);
            // cells that meet by more than 1e-9 m must be marked, cells that
            // are more than 1e-9 m apart must not: between, rounding decides
            let meets = |i: usize, j: usize, tol: f64| {
                let a = square(&base, i, j);
                (0..other.height).any(|q| {
                    (0..other.width).any(|p| {
                        let b = square(&other, p, q);
                        other.get(p, q) == Occupancy::Occupied
                            && a[0] <= b[2] + tol
                            && b[0] <= a[2] + tol
                            && a[1] <= b[3] + tol
                            && b[1] <= a[3] + tol
                    })
                })
            };
            for j in 0..base.height {
                for i in 0..base.width {
                    if meets(i, j, -1e-9) {
                        assert_eq!(
                            got.get(i, j),
                            Occupancy::Occupied,
                            "case {cases} ({i}, {j})"
                        );
                        marked += usize::from(base.get(i, j) != Occupancy::Occupied);
                    } else if !meets(i, j, 1e-9) {
                        assert_eq!(got.get(i, j), base.get(i, j), "case {cases} ({i}, {j})");
                    }
                }
            }
            cases += 1;
        }
        assert!(marked > 1000, "only {marked} cells were newly marked");
    }
}
