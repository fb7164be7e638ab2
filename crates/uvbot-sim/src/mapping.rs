//! The LiDAR map a robot localizes on, as mapping the room with known
//! poses gives it: the true room's cross-section at the scanner's height
//! rasterized (5 cm on a mission). The planning map, which blocks
//! everything below the chassis top, is not what the scanner sees.

use uvbot_map::{GridMap, LogOddsGrid, LogOddsSettings, Occupancy};

use crate::Section;

/// The room's cross-section as an occupancy grid: cells the walls, box and
/// mesh outlines and cylinder circles pass through are occupied, the rest
/// free.
pub fn lidar_map(section: &Section, resolution_m: f64) -> GridMap {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut grow = |p: [f64; 2], r: f64| {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k] - r);
            hi[k] = hi[k].max(p[k] + r);
        }
    };
    for s in &section.segments {
        grow(s[0], 0.0);
        grow(s[1], 0.0);
    }
    for (c, r) in &section.circles {
        grow(*c, *r);
    }
    let margin = 4.0 * resolution_m;
    let grid = LogOddsGrid::covering(
        lo.map(|v| v - margin),
        hi.map(|v| v + margin),
        resolution_m,
        LogOddsSettings::default(),
    );
    let mut map = GridMap::new(
        resolution_m,
        grid.origin_m,
        grid.width,
        grid.height,
        Occupancy::Free,
    );
    let mut mark =
        |a: [f64; 2], b: [f64; 2]| grid.walk(a, b, |k| map.cells[k] = Occupancy::Occupied);
    for s in &section.segments {
        mark(s[0], s[1]);
    }
    for (c, r) in &section.circles {
        let n = ((std::f64::consts::TAU * r / (0.5 * resolution_m)).ceil() as usize).max(8);
        let at = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        };
        for k in 0..n {
            mark(at(k), at(k + 1));
        }
    }
    map
}
