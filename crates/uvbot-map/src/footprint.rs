//! The chassis as its real rectangle, tested against the grid.

use crate::{DistanceField, GridMap};

/// A rectangular footprint centred on the robot's origin, long side along
/// its heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Along the heading, m.
    pub length_m: f64,
    /// Across, m.
    pub width_m: f64,
}

impl Footprint {
    /// Radius of the largest circle inside, m.
    pub fn inscribed_radius_m(&self) -> f64 {
        0.5 * self.length_m.min(self.width_m)
    }

    /// Radius of the smallest circle around, m.
    pub fn circumscribed_radius_m(&self) -> f64 {
        0.5 * self.length_m.hypot(self.width_m)
    }

    /// Whether the footprint at `(x, y, yaw)` meets a cell that is not known
    /// free (or leaves the map). Conservative by at most half a cell
    /// diagonal: a cell counts when its circumscribed circle meets the
    /// rectangle grown by that much. The distance field decides most poses
    /// at once; the rest are checked cell by cell.
    pub fn collides(&self, map: &GridMap, field: &DistanceField, x: f64, y: f64, yaw: f64) -> bool {
        let Some((ci, cj)) = map.cell_of(x, y) else {
            return true;
        };
        let hd = 0.5 * map.resolution_m * std::f64::consts::SQRT_2;
        let (hl, hw) = (0.5 * self.length_m + hd, 0.5 * self.width_m + hd);
        // the nearest blocked cell centre is within d ± hd of (x, y)
        let d = field.at(ci, cj);
        if d - hd > hl.hypot(hw) {
            return false;
        }
        if d + hd <= self.inscribed_radius_m() {
            return true;
        }
        let (s, c) = yaw.sin_cos();
        let ex = (c * hl).abs() + (s * hw).abs();
        let ey = (s * hl).abs() + (c * hw).abs();
        let (Some((i0, j0)), Some((i1, j1))) =
            (map.cell_of(x - ex, y - ey), map.cell_of(x + ex, y + ey))
        else {
            return true;
        };
        for j in j0..=j1 {
            for i in i0..=i1 {
                if map.is_free(i, j) {
                    continue;
                }
                let [px, py] = map.center(i, j);
                let (dx, dy) = (px - x, py - y);
                let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                if lx.abs() <= hl && ly.abs() <= hw {
                    return true;
                }
            }
        }
        false
    }
}
