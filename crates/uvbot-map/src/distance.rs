//! Exact Euclidean distance transform (Felzenszwalb & Huttenlocher's
//! lower-envelope algorithm, two 1-D passes), written here because it is
//! forty lines and no kept crate works on our grid type.

use crate::{GridMap, Occupancy};

/// Distance of every cell centre to the nearest obstacle cell centre, m (0
/// on such cells): for planning ([`DistanceField::new`]) every cell not
/// known free, the world beyond the map's edge blocked (the first cell
/// centre past the edge); for a sensor model
/// ([`DistanceField::to_occupied`]) occupied cells only.
#[derive(Debug, Clone)]
pub struct DistanceField {
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Cell edge, m.
    pub resolution_m: f64,
    /// Row-major like the map.
    pub dist_m: Vec<f64>,
}

impl DistanceField {
    /// The transform of a map for planning: distance to the nearest cell
    /// that is not known free, the map's edge counting as blocked.
    pub fn new(map: &GridMap) -> Self {
        Self::compute(map, |c| c != Occupancy::Free, true)
    }

    /// The transform for a sensor model (nav2_amcl's likelihood field):
    /// distance to the nearest *occupied* cell; unknown cells and the
    /// world past the edge are no obstacle (a map without an occupied cell
    /// gives 10¹⁰ m everywhere).
    pub fn to_occupied(map: &GridMap) -> Self {
        Self::compute(map, |c| c == Occupancy::Occupied, false)
    }

    fn compute(map: &GridMap, is_obstacle: impl Fn(Occupancy) -> bool, edge: bool) -> Self {
        let (w, h) = (map.width, map.height);
        const INF: f64 = 1e20;
        // squared distances in cells²
        let mut d: Vec<f64> = map
            .cells
            .iter()
            .map(|&c| if is_obstacle(c) { 0.0 } else { INF })
            .collect();
        let mut f = vec![0.0; w.max(h)];
        let mut out = vec![0.0; w.max(h)];
        // columns
        for i in 0..w {
            for j in 0..h {
                f[j] = d[j * w + i];
            }
            edt_1d(&f[..h], &mut out[..h]);
            for j in 0..h {
                d[j * w + i] = out[j];
            }
        }
        // rows
        for j in 0..h {
            f[..w].copy_from_slice(&d[j * w..(j + 1) * w]);
            edt_1d(&f[..w], &mut out[..w]);
            d[j * w..(j + 1) * w].copy_from_slice(&out[..w]);
        }
        let r = map.resolution_m;
        let mut dist_m: Vec<f64> = d.into_iter().map(|v| v.sqrt() * r).collect();
        if !edge {
            dist_m.iter_mut().for_each(|v| *v = v.min(1e10));
        }
        for j in (0..h).filter(|_| edge) {
            for i in 0..w {
                let edge = (i + 1).min(w - i).min(j + 1).min(h - j) as f64 * r;
                let v = &mut dist_m[j * w + i];
                *v = v.min(edge);
            }
        }
        DistanceField {
            width: w,
            height: h,
            resolution_m: r,
            dist_m,
        }
    }

    /// Distance at a cell, m.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.dist_m[j * self.width + i]
    }
}

/// 1-D squared distance transform of sampled function `f` into `out`.
fn edt_1d(f: &[f64], out: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let mut k = 0usize;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let sq = |q: usize| (q * q) as f64;
    for q in 1..n {
        loop {
            let p = v[k];
            let s = ((f[q] + sq(q)) - (f[p] + sq(p))) / (2.0 * q as f64 - 2.0 * p as f64);
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola dominates everywhere
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
            } else {
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f64::INFINITY;
            }
            break;
        }
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *o = dq * dq + f[p];
    }
}
