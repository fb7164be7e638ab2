//! The room cut by a horizontal plane: walls and the objects that reach
//! through the plane, as line segments and circles, and exact ray casts
//! against them.

use uvbot_scene::{Scene, Shape};

/// The room's cross-section at one height.
#[derive(Debug, Clone, Default)]
pub struct Section {
    /// Height of the plane, m.
    pub height_m: f64,
    /// Wall edges and box / mesh outlines, `[[x0, y0], [x1, y1]]`.
    pub segments: Vec<[[f64; 2]; 2]>,
    /// Cylinders cut: `([x, y], radius)`.
    pub circles: Vec<([f64; 2], f64)>,
}

impl Section {
    /// The scene cut at `height_m`: every wall edge; every box whose height
    /// range holds the plane as its rotated rectangle; every cylinder as its
    /// circle; every mesh triangle that crosses the plane as the segment it
    /// cuts (objects that are not targets occlude the laser too).
    pub fn of(scene: &Scene, height_m: f64) -> Section {
        let mut s = Section {
            height_m,
            ..Section::default()
        };
        let f = &scene.floor_polygon_m;
        for i in 0..f.len() {
            s.segments.push([f[i], f[(i + 1) % f.len()]]);
        }
        for o in &scene.objects {
            let pose = o.world_from_object;
            let z0 = pose.translation.vector.z;
            match &o.shape {
                Shape::Box { size_m } => {
                    if height_m < z0 || height_m > z0 + size_m.z {
                        continue;
                    }
                    let (hx, hy) = (0.5 * size_m.x, 0.5 * size_m.y);
                    let c: Vec<[f64; 2]> = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
                        .iter()
                        .map(|&(x, y)| {
                            let p = pose * uvbot_core::Point3::new(x, y, 0.0);
                            [p.x, p.y]
                        })
                        .collect();
                    for k in 0..4 {
                        s.segments.push([c[k], c[(k + 1) % 4]]);
                    }
                }
                Shape::Cylinder {
                    radius_m,
                    height_m: h,
                } => {
                    if height_m >= z0 && height_m <= z0 + h {
                        let t = pose.translation.vector;
                        s.circles.push(([t.x, t.y], *radius_m));
                    }
                }
                Shape::Mesh { .. } | Shape::Cloud { .. } => {
                    for t in &o.triangles {
                        if let Some(seg) = cut(t, height_m) {
                            s.segments.push(seg);
                        }
                    }
                }
            }
        }
        s
    }

    /// The part of the section within `radius_m` of `origin` (what a cast
    /// from there no longer than that can meet).
    pub fn near(&self, origin: [f64; 2], radius_m: f64) -> Section {
        let dist = |[a, b]: &[[f64; 2]; 2]| {
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let (wx, wy) = (origin[0] - a[0], origin[1] - a[1]);
            let l2 = ex * ex + ey * ey;
            let u = if l2 > 0.0 {
                ((wx * ex + wy * ey) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (wx - u * ex).hypot(wy - u * ey)
        };
        Section {
            height_m: self.height_m,
            segments: self
                .segments
                .iter()
                .filter(|s| dist(s) <= radius_m)
                .copied()
                .collect(),
            circles: self
                .circles
                .iter()
                .filter(|(c, r)| (c[0] - origin[0]).hypot(c[1] - origin[1]) - r <= radius_m)
                .copied()
                .collect(),
        }
    }

    /// Distance along the unit direction `(cos a, sin a)` from `origin` to
    /// the first segment or circle, if one lies within `max_m`.
    pub fn cast(&self, origin: [f64; 2], angle_rad: f64, max_m: f64) -> Option<f64> {
        let (dx, dy) = (angle_rad.cos(), angle_rad.sin());
        let mut best = max_m;
        let mut hit = false;
        for [a, b] in &self.segments {
            // origin + t·d = a + u·(b − a)
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let den = dx * ey - dy * ex;
            if den.abs() < 1e-15 {
                continue;
            }
            let (wx, wy) = (a[0] - origin[0], a[1] - origin[1]);
            let t = (wx * ey - wy * ex) / den;
            let u = (wx * dy - wy * dx) / den;
            if t > 0.0 && (0.0..=1.0).contains(&u) && t < best {
                best = t;
                hit = true;
            }
        }
        for &(c, r) in &self.circles {
            if let Some(t) = cast_circle(origin, [dx, dy], c, r).filter(|t| *t < best) {
                best = t;
                hit = true;
            }
        }
        hit.then_some(best)
    }
}

/// Distance along the unit direction `d` from `origin` to the circle
/// `(c, r)`, if the ray meets it (from inside: where it leaves).
pub fn cast_circle(origin: [f64; 2], d: [f64; 2], c: [f64; 2], r: f64) -> Option<f64> {
    let (wx, wy) = (origin[0] - c[0], origin[1] - c[1]);
    let b = wx * d[0] + wy * d[1];
    let disc = b * b - (wx * wx + wy * wy - r * r);
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    [-b - sq, -b + sq].into_iter().find(|t| *t > 0.0)
}

/// The segment a triangle cuts from the plane `z = h`, if it crosses it.
fn cut(t: &[uvbot_core::Point3; 3], h: f64) -> Option<[[f64; 2]; 2]> {
    let mut pts = Vec::with_capacity(2);
    for k in 0..3 {
        let (p, q) = (t[k], t[(k + 1) % 3]);
        if (p.z - h) * (q.z - h) < 0.0 {
            let s = (h - p.z) / (q.z - p.z);
            pts.push([p.x + s * (q.x - p.x), p.y + s * (q.y - p.y)]);
        }
    }
    (pts.len() == 2).then(|| [pts[0], pts[1]])
}
