//! Whole-scene checks beyond single fields: the floor polygon is simple,
//! every object stands inside the room, cards sit on their own object, and
//! the work a scene asks for (surface points, sweep segments) is bounded
//! before anything is allocated.

use uvbot_core::Point3;

use crate::locate::FieldPath;
use crate::parse::Checker;
use crate::scene::{point_in_polygon, Object, Shape};
use crate::SceneError;

/// How far geometry may stick through a wall, the floor or the ceiling, m
/// (rounding in a hand-written scene; a mesh's vertices on the wall plane).
pub const ROOM_TOLERANCE_M: f64 = 0.01;
/// Largest distance of a card from its object's surface, m.
pub const CARD_TOLERANCE_M: f64 = 0.02;
/// Most surface points a scene may ask for (all objects, at the sampling density).
pub const MAX_SURFACE_POINTS: f64 = 2e7;
/// Most sweep segments a scene may ask for (every target object's faces at
/// the row spacing and segment length).
pub const MAX_SWEEP_SEGMENTS: f64 = 2e5;
/// Most corners of the floor polygon.
pub const MAX_FLOOR_CORNERS: usize = 1000;
/// Largest extent of the room along x or y, m.
pub const MAX_ROOM_EXTENT_M: f64 = 100.0;

/// Distance from `(x, y)` to the polygon's boundary, m.
pub fn distance_to_boundary(poly: &[[f64; 2]], x: f64, y: f64) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let [ax, ay] = poly[i];
            let [bx, by] = poly[(i + 1) % n];
            let (dx, dy) = (bx - ax, by - ay);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((x - ax) * dx + (y - ay) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (x - ax - t * dx).hypot(y - ay - t * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

pub(crate) fn segments_cross(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let (d1, d2) = (cross(r, s, p), cross(r, s, q));
    let (d3, d4) = (cross(p, q, r), cross(p, q, s));
    let straddle = |a: f64, b: f64| (a > 0.0 && b < 0.0) || (a < 0.0 && b > 0.0);
    let on = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: f64| {
        d == 0.0
            && c[0] >= a[0].min(b[0])
            && c[0] <= a[0].max(b[0])
            && c[1] >= a[1].min(b[1])
            && c[1] <= a[1].max(b[1])
    };
    (straddle(d1, d2) && straddle(d3, d4))
        || on(r, s, p, d1)
        || on(r, s, q, d2)
        || on(p, q, r, d3)
        || on(p, q, s, d4)
}

/// The first pair of non-adjacent edges that touch or cross, if any (edge
/// `i` runs from corner `i` to corner `i + 1`); also repeated corners.
pub fn self_intersection(poly: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = poly.len();
    for i in 0..n {
        if poly[i] == poly[(i + 1) % n] {
            return Some((i, (i + 1) % n));
        }
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                continue;
            }
            if segments_cross(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Checks the floor polygon: simple, and no larger than [`MAX_ROOM_EXTENT_M`].
pub(crate) fn floor(c: &Checker, path: FieldPath, poly: &[[f64; 2]]) -> Result<(), SceneError> {
    if poly.len() > MAX_FLOOR_CORNERS {
        return Err(c.invalid(
            path,
            &format!("at most {MAX_FLOOR_CORNERS} corners"),
            poly.len(),
        ));
    }
    for k in 0..2 {
        let lo = poly.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let hi = poly.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
        if hi - lo > MAX_ROOM_EXTENT_M {
            return Err(c.invalid(
                path,
                &format!("a room at most {MAX_ROOM_EXTENT_M} m across"),
                format!("{:.4e} m along {}", hi - lo, ["x", "y"][k]),
            ));
        }
    }
    if let Some((i, j)) = self_intersection(poly) {
        return Err(c.invalid(
            path,
            "a simple polygon (no edge touching or crossing another)",
            format!(
                "edge {i} ({:?} → {:?}) meets edge {j} ({:?} → {:?})",
                poly[i],
                poly[(i + 1) % poly.len()],
                poly[j],
                poly[(j + 1) % poly.len()]
            ),
        ));
    }
    Ok(())
}

/// A mesh object (a scan's) cut to the room where it reaches more than
/// [`ROOM_TOLERANCE_M`] out of it ([`crate::clip`]; the cut pushed on
/// `clipped`), refused where more than half its surface lies outside; any
/// other object must lie inside ([`inside_room`]): its numbers were typed.
pub(crate) fn fit_to_room(
    c: &Checker,
    path: FieldPath,
    obj: Object,
    floor: &[[f64; 2]],
    height_m: f64,
    clipped: &mut Vec<crate::clip::Clipping>,
) -> Result<Object, SceneError> {
    if !matches!(obj.shape, Shape::Mesh { .. }) {
        inside_room(c, path, &obj, floor, height_m)?;
        return Ok(obj);
    }
    let Some((triangles, mut cut)) =
        crate::clip::clip_to_room(&obj.triangles, floor, height_m, ROOM_TOLERANCE_M)
    else {
        return Ok(obj);
    };
    cut.object = obj.id.clone();
    if cut.share > crate::clip::MAX_SHARE_OUTSIDE || triangles.is_empty() {
        return Err(c.invalid(
            path.key("geometry"),
            "a mesh object mostly inside the room (what lies outside, up to half its surface, is clipped)",
            format!(
                "{:.0} % of `{}`'s surface outside the walls, floor and ceiling",
                100.0 * cut.share,
                obj.id
            ),
        ));
    }
    clipped.push(cut);
    Ok(Object::new(
        obj.id,
        obj.class,
        obj.hotspot,
        obj.target,
        obj.world_from_object,
        obj.shape,
        triangles,
    ))
}

/// Checks that an object lies inside the room: every vertex of its surface
/// on the floor polygon (within [`ROOM_TOLERANCE_M`] of it) and between the
/// floor and the ceiling.
pub(crate) fn inside_room(
    c: &Checker,
    path: FieldPath,
    obj: &Object,
    floor: &[[f64; 2]],
    height_m: f64,
) -> Result<(), SceneError> {
    let tol = ROOM_TOLERANCE_M;
    let mut worst: Option<(f64, Point3, &str)> = None;
    for v in obj.triangles.iter().flatten() {
        let (out, what) = if v.z < -tol {
            (-v.z, "below the floor")
        } else if v.z > height_m + tol {
            (v.z - height_m, "above the ceiling")
        } else if !point_in_polygon(floor, v.x, v.y) {
            (distance_to_boundary(floor, v.x, v.y), "outside the walls")
        } else {
            continue;
        };
        if out > tol && worst.as_ref().is_none_or(|w| out > w.0) {
            worst = Some((out, *v, what));
        }
    }
    match worst {
        None => Ok(()),
        Some((out, v, what)) => {
            let field = match obj.shape {
                Shape::Mesh { .. } | Shape::Cloud { .. } => path.key("geometry"),
                _ => path.key("position_m"),
            };
            Err(c.invalid(
                field,
                &format!("an object inside the room (within {tol} m of its walls, floor and ceiling at {height_m} m)"),
                format!(
                    "`{}` reaches {out:.3} m {what} (at [{:.3}, {:.3}, {:.3}])",
                    obj.id, v.x, v.y, v.z
                ),
            ))
        }
    }
}

/// Distance from a point to a triangle, m.
pub fn point_triangle_distance(p: &Point3, t: &[Point3; 3]) -> f64 {
    let [a, b, cc] = *t;
    let (ab, ac, ap) = (b - a, cc - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (p - a).norm();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (p - b).norm();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (a + ab * v)).norm();
    }
    let cp = p - cc;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (p - cc).norm();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (a + ac * w)).norm();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (cc - b) * w)).norm();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (a + ab * v + ac * w)).norm()
}

/// Distance from a point to an object's surface, m (its triangles; a
/// cylinder's prism is within 0.22 % of its radius of the true surface).
pub fn distance_to_surface(obj: &Object, p: &Point3) -> f64 {
    obj.triangles
        .iter()
        .map(|t| point_triangle_distance(p, t))
        .fold(f64::INFINITY, f64::min)
}

/// Checks that a card sits on its object: within [`CARD_TOLERANCE_M`] of
/// its surface, and no nearer any other object.
pub(crate) fn card_on_object(
    c: &Checker,
    path: FieldPath,
    card_id: &str,
    position: &Point3,
    own: usize,
    objects: &[Object],
) -> Result<(), SceneError> {
    let d_own = distance_to_surface(&objects[own], position);
    let nearest = objects
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != own)
        .map(|(k, o)| (k, distance_to_surface(o, position)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let wrong_object = |(k, d): (usize, f64)| {
        c.invalid(
            path.clone().key("object"),
            "the object the card lies on (the nearest surface)",
            format!(
                "`{}`, but card `{card_id}` is {d:.3} m from `{}` and {d_own:.3} m from `{}`",
                objects[own].id, objects[k].id, objects[own].id
            ),
        )
    };
    let nearer = nearest.filter(|(_, d)| *d + 1e-9 < d_own);
    if let Some(other) = nearer.filter(|(_, d)| *d <= CARD_TOLERANCE_M) {
        return Err(wrong_object(other));
    }
    if d_own > CARD_TOLERANCE_M {
        return Err(c.invalid(
            path.key("position_m"),
            &format!(
                "a card within {} cm of the surface of `{}`",
                CARD_TOLERANCE_M * 100.0,
                objects[own].id
            ),
            format!("card `{card_id}` {:.3} m from it", d_own),
        ));
    }
    match nearer {
        Some(other) => Err(wrong_object(other)),
        None => Ok(()),
    }
}

/// Estimated sweep segments of one object: every face of its bounding box
/// in its own frame, in rows `row_m` apart and segments `seg_m` long.
pub fn estimated_segments(obj: &Object, row_m: f64, seg_m: f64) -> f64 {
    let inv = obj.world_from_object.inverse();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in obj.triangles.iter().flatten() {
        let l = inv * v;
        for k in 0..3 {
            lo[k] = lo[k].min(l[k]);
            hi[k] = hi[k].max(l[k]);
        }
    }
    let s: Vec<f64> = (0..3).map(|k| (hi[k] - lo[k]).max(0.0)).collect();
    let face = |a: f64, b: f64| {
        let (u, v) = (a.max(b), a.min(b));
        ((u / seg_m).ceil() + 1.0) * ((v / row_m).ceil() + 1.0)
    };
    2.0 * (face(s[0], s[1]) + face(s[1], s[2]) + face(s[0], s[2]))
}
