//! The chassis as its real rectangle, tested against the grid.

use crate::{DistanceField, GridMap, Occupancy};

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

    /// The footprint grown by `margin_m` on every side.
    pub fn grown(&self, margin_m: f64) -> Footprint {
        Footprint {
            length_m: self.length_m + 2.0 * margin_m,
            width_m: self.width_m + 2.0 * margin_m,
        }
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
        self.turnable_keeping(map, field, x, y, 0.0)
    }

    /// As [`Footprint::turnable`], the swept disc grown by `clearance_m`:
    /// turning on the spot keeps that much room around the chassis (what a
    /// localization error of that size still leaves clear).
    pub fn turnable_keeping(
        &self,
        map: &GridMap,
        field: &DistanceField,
        x: f64,
        y: f64,
        clearance_m: f64,
    ) -> bool {
        let r = self.circumscribed_radius_m() + clearance_m.max(0.0);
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
        let sat = Sat::new(self, yaw, map.resolution_m);
        let Some(mut cells) = self.cells_near(
            map,
            field,
            [x, y],
            self.inscribed_radius_m(),
            [sat.ex, sat.ey],
        ) else {
            return true;
        };
        cells.any(|[dx, dy]| sat.meets(dx, dy))
    }

    /// Marks known free every cell the footprint at `(x, y, yaw)` meets (by
    /// the test of [`Footprint::collides`]): where the robot stands, nothing
    /// solid is (a map's belief of the robot's own dock). Cells off the map
    /// are left out.
    pub fn clear_under(&self, map: &mut GridMap, x: f64, y: f64, yaw: f64) {
        let sat = Sat::new(self, yaw, map.resolution_m);
        let (ex, ey, h) = (sat.ex, sat.ey, sat.h);
        let clamp = |v: f64, o: f64, n: usize| {
            ((v - o) / map.resolution_m)
                .floor()
                .clamp(0.0, n as f64 - 1.0) as usize
        };
        let (i0, i1) = (
            clamp(x - ex - h, map.origin_m[0], map.width),
            clamp(x + ex + h, map.origin_m[0], map.width),
        );
        let (j0, j1) = (
            clamp(y - ey - h, map.origin_m[1], map.height),
            clamp(y + ey + h, map.origin_m[1], map.height),
        );
        for j in j0..=j1 {
            for i in i0..=i1 {
                let [px, py] = map.center(i, j);
                if sat.meets(px - x, py - y) {
                    map.cells[j * map.width + i] = Occupancy::Free;
                }
            }
        }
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

/// The separating-axis test of a chassis at one heading against the cells
/// of one map, as squares: a cell whose centre is `(dx, dy)` from the
/// chassis centre meets the chassis when it is within reach on the map's
/// axes and on the chassis' own.
struct Sat {
    /// Half length and half width of the chassis, m.
    hl: f64,
    hw: f64,
    /// sin and cos of the heading.
    s: f64,
    c: f64,
    /// The chassis' half extents along the map's axes, m.
    ex: f64,
    ey: f64,
    /// Half a cell, m.
    h: f64,
    /// A cell's square's reach along the chassis' axes, h (|cos| + |sin|), m.
    reach: f64,
}

impl Sat {
    fn new(fp: &Footprint, yaw: f64, resolution_m: f64) -> Sat {
        let (hl, hw) = (0.5 * fp.length_m, 0.5 * fp.width_m);
        let (s, c) = yaw.sin_cos();
        let h = 0.5 * resolution_m;
        Sat {
            hl,
            hw,
            s,
            c,
            ex: (c * hl).abs() + (s * hw).abs(),
            ey: (s * hl).abs() + (c * hw).abs(),
            h,
            reach: h * (c.abs() + s.abs()),
        }
    }

    fn meets(&self, dx: f64, dy: f64) -> bool {
        let (lx, ly) = (self.c * dx + self.s * dy, -self.s * dx + self.c * dy);
        dx.abs() <= self.ex + self.h
            && dy.abs() <= self.ey + self.h
            && lx.abs() <= self.hl + self.reach
            && ly.abs() <= self.hw + self.reach
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Over 300 random maps and poses: after clearing, the footprint meets
    /// nothing there, and every cell cleared was one it met (blocking that
    /// cell alone again makes it collide), so nothing else was touched.
    #[test]
    fn clear_under_frees_exactly_the_cells_the_footprint_meets() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let fp = Footprint {
            length_m: 0.8,
            width_m: 0.6,
        };
        for case in 0..300 {
            let mut map = GridMap::new(0.05, [0.0, 0.0], 60, 60, Occupancy::Free);
            for c in &mut map.cells {
                if rng.random_bool(0.3) {
                    *c = if rng.random_bool(0.5) {
                        Occupancy::Occupied
                    } else {
                        Occupancy::Unknown
                    };
                }
            }
            let (x, y, yaw) = (
                rng.random_range(1.0..2.0),
                rng.random_range(1.0..2.0),
                rng.random_range(-3.2..3.2),
            );
            let before = map.clone();
            fp.clear_under(&mut map, x, y, yaw);
            assert!(
                !fp.collides(&map, &DistanceField::new(&map), x, y, yaw),
                "case {case}"
            );
            let mut cleared = 0;
            for k in 0..map.cells.len() {
                if map.cells[k] == before.cells[k] {
                    continue;
                }
                cleared += 1;
                let mut one = map.clone();
                one.cells[k] = Occupancy::Occupied;
                assert!(
                    fp.collides(&one, &DistanceField::new(&one), x, y, yaw),
                    "case {case}: cell {k} cleared but not under the footprint"
                );
            }
            assert!(cleared > 0, "case {case}");
        }
    }
}
