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

    /// Whether the chassis can turn on the spot at `(x, y)`: free, in the
    /// sense of [`Footprint::collides`], at every heading. Exact, not
    /// sampled: the rectangle turning about its centre sweeps the disc of
    /// its half diagonal, so the question is whether a cell that is not
    /// known free meets that disc. (Checking headings in steps misses
    /// cells in the notches between the sampled corners: 2.6 cm deep at 64
    /// headings, 10 cm at 16.)
    pub fn turnable(&self, map: &GridMap, field: &DistanceField, x: f64, y: f64) -> bool {
        let r = self.circumscribed_radius_m();
        self.cells_near(map, field, [x, y], r, [r, r])
            .is_some_and(|mut cells| {
                !cells.any(|[dx, dy]| {
                    let h = 0.5 * map.resolution_m;
                    (dx.abs() - h).max(0.0).hypot((dy.abs() - h).max(0.0)) <= r
                })
            })
    }

    /// Whether the footprint at `(x, y, yaw)` meets a cell that is not known
    /// free (or leaves the map). Exact against the cells as squares (the
    /// separating axis test on the four axes of the two rectangles). The
    /// distance field decides most poses at once; the rest are checked cell
    /// by cell.
    pub fn collides(&self, map: &GridMap, field: &DistanceField, x: f64, y: f64, yaw: f64) -> bool {
        let (hl, hw) = (0.5 * self.length_m, 0.5 * self.width_m);
        let (s, c) = yaw.sin_cos();
        let ex = (c * hl).abs() + (s * hw).abs();
        let ey = (s * hl).abs() + (c * hw).abs();
        let h = 0.5 * map.resolution_m;
        // a cell's square reaches h (|cos| + |sin|) along the chassis' axes
        let reach = h * (c.abs() + s.abs());
        let Some(mut cells) =
            self.cells_near(map, field, [x, y], self.inscribed_radius_m(), [ex, ey])
        else {
            return true;
        };
        cells.any(|[dx, dy]| {
            let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
            dx.abs() <= ex + h
                && dy.abs() <= ey + h
                && lx.abs() <= hl + reach
                && ly.abs() <= hw + reach
        })
    }

    /// The offsets from `(x, y)` of the centres of the cells not known free
    /// whose squares come within `ex`, `ey` of it along the axes; `None` if
    /// that window leaves the map or a blocked cell surely lies within
    /// `inner_m` (a cell's square is then certain to meet a disc of that
    /// radius). Empty when the distance field shows that nothing blocked is
    /// within reach of the disc of radius √(ex² + ey²).
    fn cells_near<'a>(
        &self,
        map: &'a GridMap,
        field: &DistanceField,
        [x, y]: [f64; 2],
        inner_m: f64,
        [ex, ey]: [f64; 2],
    ) -> Option<Box<dyn Iterator<Item = [f64; 2]> + 'a>> {
        let (ci, cj) = map.cell_of(x, y)?;
        let hd = 0.5 * map.resolution_m * std::f64::consts::SQRT_2;
        // the nearest blocked cell's centre is within d ± hd of (x, y), its
        // square within a further hd
        let d = field.at(ci, cj);
        if d + hd <= inner_m {
            return None;
        }
        let h = 0.5 * map.resolution_m;
        let (Some((i0, j0)), Some((i1, j1))) = (
            map.cell_of(x - ex - h, y - ey - h),
            map.cell_of(x + ex + h, y + ey + h),
        ) else {
            return None;
        };
        if d - 2.0 * hd > ex.hypot(ey) {
            return Some(Box::new(std::iter::empty()));
        }
        Some(Box::new((j0..=j1).flat_map(move |j| {
            (i0..=i1)
                .filter(move |&i| !map.is_free(i, j))
                .map(move |i| {
                    let [px, py] = map.center(i, j);
                    [px - x, py - y]
                })
        })))
    }
}
