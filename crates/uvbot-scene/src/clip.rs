//! Scanned objects cut to the room: what a scan puts below the floor or
//! through a wall (scan noise, a fixture modelled into the wall) is no
//! surface to disinfect, so a mesh object that reaches more than
//! [`crate::checks::ROOM_TOLERANCE_M`] out of the room is clipped to it —
//! the room's prism, floor polygon × [0, height] — and the cut said per
//! object ([`Clipping`]). An object with more than half its surface outside
//! is refused: that is a misplaced object, not noise.
//!
//! The floor polygon may be non-convex: it is cut into vertical slabs at
//! its corners' x, each slab's inside into trapezoids (convex), and a
//! triangle crossing a wall is clipped against each trapezoid in turn
//! (Sutherland–Hodgman), the pieces fanned back into triangles. Triangles
//! wholly inside are kept as they are.

use uvbot_core::Point3;

use crate::scene::triangle_area;

/// Share of an object's surface that may lie outside the room before the
/// object is refused rather than clipped.
pub const MAX_SHARE_OUTSIDE: f64 = 0.5;

/// What was cut from one object.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Clipping {
    /// The object's id.
    pub object: String,
    /// Surface cut away, m².
    pub area_m2: f64,
    /// … as a share of the object's surface.
    pub share: f64,
    /// How far it reached below the floor, m (0 if not).
    pub below_floor_m: f64,
    /// How far it reached through the walls, m (0 if not).
    pub through_walls_m: f64,
    /// How far it reached above the ceiling, m (0 if not).
    pub above_ceiling_m: f64,
}

impl std::fmt::Display for Clipping {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let mut parts = Vec::new();
        for (d, what) in [
            (self.below_floor_m, "below the floor"),
            (self.through_walls_m, "through the walls"),
            (self.above_ceiling_m, "above the ceiling"),
        ] {
            if d > 0.0 {
                parts.push(format!("{:.1} cm {what}", 100.0 * d));
            }
        }
        write!(
            f,
            "`{}` clipped to the room: it reached {}; {:.4} m² ({:.1} % of its surface) cut away",
            self.object,
            parts.join(", "),
            self.area_m2,
            100.0 * self.share
        )
    }
}

/// A convex piece of the floor: points with `a·x + b·y + c ≥ 0` for each.
type Piece = Vec<[f64; 3]>;

/// The floor polygon cut into convex trapezoids (vertical slabs at its
/// corners' x, each slab's inside split between the edges crossing it).
fn convex_pieces(floor: &[[f64; 2]]) -> Vec<Piece> {
    let mut xs: Vec<f64> = floor.iter().map(|p| p[0]).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let n = floor.len();
    let mut pieces = Vec::new();
    for w in xs.windows(2) {
        let (xa, xb) = (w[0], w[1]);
        let xm = 0.5 * (xa + xb);
        // edges crossing the slab (none has a corner inside it), by their y at its middle
        let mut crossing: Vec<(f64, [f64; 2], [f64; 2])> = (0..n)
            .map(|k| (floor[k], floor[(k + 1) % n]))
            .filter(|(p, q)| p[0].min(q[0]) <= xa && p[0].max(q[0]) >= xb)
            .map(|(p, q)| (p[1] + (xm - p[0]) * (q[1] - p[1]) / (q[0] - p[0]), p, q))
            .collect();
        crossing.sort_by(|a, b| a.0.total_cmp(&b.0));
        for pair in crossing.chunks_exact(2) {
            let (lo, hi) = (&pair[0], &pair[1]);
            pieces.push(vec![
                [1.0, 0.0, -xa],
                [-1.0, 0.0, xb],
                above(lo.1, lo.2),
                below(hi.1, hi.2),
            ]);
        }
    }
    pieces
}

/// The half-plane above the line through `p`, `q` (not vertical).
fn above(p: [f64; 2], q: [f64; 2]) -> [f64; 3] {
    let s = (q[1] - p[1]) / (q[0] - p[0]);
    [-s, 1.0, s * p[0] - p[1]]
}

fn below(p: [f64; 2], q: [f64; 2]) -> [f64; 3] {
    let [a, b, c] = above(p, q);
    [-a, -b, -c]
}

/// Sutherland–Hodgman: the part of `poly` where `f(v) ≥ 0`.
fn clip_by(poly: Vec<Point3>, f: impl Fn(&Point3) -> f64) -> Vec<Point3> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let (fa, fb) = (f(&a), f(&b));
        if fa >= 0.0 {
            out.push(a);
        }
        if (fa >= 0.0) != (fb >= 0.0) {
            out.push(a + (b - a) * (fa / (fa - fb)));
        }
    }
    out
}

/// Whether `t` lies wholly inside the room (within `tol_m`).
fn wholly_inside(t: &[Point3; 3], floor: &[[f64; 2]], height_m: f64, tol_m: f64) -> bool {
    let in_z = t.iter().all(|v| v.z >= -tol_m && v.z <= height_m + tol_m);
    let in_floor = t.iter().all(|v| {
        crate::point_in_polygon(floor, v.x, v.y) || boundary_distance(floor, v.x, v.y) <= tol_m
    });
    // no wall corner pokes into it from outside
    let (x0, x1) = (
        t.iter().map(|v| v.x).fold(f64::INFINITY, f64::min),
        t.iter().map(|v| v.x).fold(f64::NEG_INFINITY, f64::max),
    );
    let (y0, y1) = (
        t.iter().map(|v| v.y).fold(f64::INFINITY, f64::min),
        t.iter().map(|v| v.y).fold(f64::NEG_INFINITY, f64::max),
    );
    let corner_inside = floor
        .iter()
        .any(|c| c[0] > x0 + tol_m && c[0] < x1 - tol_m && c[1] > y0 + tol_m && c[1] < y1 - tol_m);
    in_z && in_floor && !corner_inside
}

fn boundary_distance(floor: &[[f64; 2]], x: f64, y: f64) -> f64 {
    crate::checks::distance_to_boundary(floor, x, y)
}

/// How far `v` lies outside the room along each way out: below the floor,
/// through the walls, above the ceiling, m.
fn reach_out(v: &Point3, floor: &[[f64; 2]], height_m: f64) -> [f64; 3] {
    let wall = if crate::point_in_polygon(floor, v.x, v.y) {
        0.0
    } else {
        boundary_distance(floor, v.x, v.y)
    };
    [(-v.z).max(0.0), wall, (v.z - height_m).max(0.0)]
}

/// `triangles` cut to the room; `None` when no vertex reaches more than
/// `tol_m` out (the object is kept as it is). The cut object's triangles and
/// what was cut (its `object` field left empty for the caller).
pub fn clip_to_room(
    triangles: &[[Point3; 3]],
    floor: &[[f64; 2]],
    height_m: f64,
    tol_m: f64,
) -> Option<(Vec<[Point3; 3]>, Clipping)> {
    let mut reach = [0.0f64; 3];
    for v in triangles.iter().flatten() {
        let r = reach_out(v, floor, height_m);
        for k in 0..3 {
            reach[k] = reach[k].max(r[k]);
        }
    }
    if reach.iter().all(|r| *r <= tol_m) {
        return None;
    }
    let pieces = convex_pieces(floor);
    let total: f64 = triangles.iter().map(triangle_area).sum();
    let mut kept = Vec::with_capacity(triangles.len());
    for t in triangles {
        if wholly_inside(t, floor, height_m, 0.0) {
            kept.push(*t);
            continue;
        }
        let vertical = clip_by(clip_by(t.to_vec(), |v| v.z), |v| height_m - v.z);
        for piece in &pieces {
            let mut poly = vertical.clone();
            for h in piece {
                if poly.len() < 3 {
                    break;
                }
                poly = clip_by(poly, |v| h[0] * v.x + h[1] * v.y + h[2]);
            }
            for k in 1..poly.len().saturating_sub(1) {
                let tri = [poly[0], poly[k], poly[k + 1]];
                if triangle_area(&tri) > 1e-12 {
                    kept.push(tri);
                }
            }
        }
    }
    let inside: f64 = kept.iter().map(triangle_area).sum();
    let cut = (total - inside).max(0.0);
    Some((
        kept,
        Clipping {
            object: String::new(),
            area_m2: cut,
            share: if total > 0.0 { cut / total } else { 0.0 },
            below_floor_m: if reach[0] > tol_m { reach[0] } else { 0.0 },
            through_walls_m: if reach[1] > tol_m { reach[1] } else { 0.0 },
            above_ceiling_m: if reach[2] > tol_m { reach[2] } else { 0.0 },
        },
    ))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::{Rng, SeedableRng};

    /// An L-shaped floor: the 4 × 4 square less its [0, 2] × [0, 2] corner.
    fn l_floor() -> Vec<[f64; 2]> {
        vec![
            [2.0, 0.0],
            [4.0, 0.0],
            [4.0, 4.0],
            [0.0, 4.0],
            [0.0, 2.0],
            [2.0, 2.0],
        ]
    }

    #[test]
    fn the_pieces_tile_the_floor() {
        // area of the pieces = the polygon's; a point is in one piece iff in the polygon
        let floor = l_floor();
        let pieces = convex_pieces(&floor);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20_000 {
            let (x, y) = (rng.random_range(-0.5..4.5), rng.random_range(-0.5..4.5));
            let n = pieces
                .iter()
                .filter(|p| p.iter().all(|h| h[0] * x + h[1] * y + h[2] > 0.0))
                .count();
            assert_eq!(n == 1, crate::point_in_polygon(&floor, x, y), "({x}, {y})");
            assert!(n <= 1);
        }
    }

    #[test]
    fn clipped_area_matches_monte_carlo() {
        // random triangles across the L's walls, floor and ceiling: the kept
        // area against the share of uniform samples of each triangle inside
        let floor = l_floor();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..60 {
            let mut p = || {
                Point3::new(
                    rng.random_range(-0.5..4.5),
                    rng.random_range(-0.5..4.5),
                    rng.random_range(-0.3..2.8),
                )
            };
            let t = [p(), p(), p()];
            let Some((kept, c)) = clip_to_room(&[t], &floor, 2.5, 0.0) else {
                continue;
            };
            let area = triangle_area(&t);
            let mut inside = 0;
            let n = 40_000;
            let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(1);
            for _ in 0..n {
                let (mut u, mut v): (f64, f64) = (r2.random(), r2.random());
                if u + v > 1.0 {
                    (u, v) = (1.0 - u, 1.0 - v);
                }
                let q = t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v;
                inside += usize::from(
                    q.z >= 0.0 && q.z <= 2.5 && crate::point_in_polygon(&floor, q.x, q.y),
                );
            }
            let want = area * inside as f64 / n as f64;
            let got: f64 = kept.iter().map(triangle_area).sum();
            assert!(
                (got - want).abs() <= 0.02 * area + 1e-9,
                "kept {got} vs sampled {want} of {area}"
            );
            assert!((c.area_m2 - (area - got)).abs() < 1e-9);
            for k in kept.iter().flatten() {
                assert!(k.z >= -1e-9 && k.z <= 2.5 + 1e-9);
                assert!(
                    boundary_distance(&floor, k.x, k.y) < 1e-9
                        || crate::point_in_polygon(&floor, k.x, k.y)
                );
            }
        }
    }

    #[test]
    fn what_lies_within_the_tolerance_is_kept_as_it_is() {
        let floor = l_floor();
        let t = [
            Point3::new(2.5, 2.5, -0.005),
            Point3::new(3.5, 2.5, 0.0),
            Point3::new(3.0, 3.5, 1.0),
        ];
        assert!(clip_to_room(&[t], &floor, 2.5, 0.01).is_none());
        let deep = [
            Point3::new(2.5, 2.5, -0.2),
            Point3::new(3.5, 2.5, -0.2),
            Point3::new(3.0, 3.5, 1.0),
        ];
        let (_, c) = clip_to_room(&[deep], &floor, 2.5, 0.01).unwrap();
        assert!((c.below_floor_m - 0.2).abs() < 1e-12 && c.through_walls_m == 0.0);
        assert!(c.share > 0.0 && c.share < 0.5);
    }
}
