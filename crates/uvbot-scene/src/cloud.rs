//! Objects given as point clouds with normals (`geometry = { type = "cloud", file = "x.ply",
//! voxel_m = 0.02 }`), as `uvbot perceive` writes them: the PLY's points, normals and areas are
//! the object's surface samples; its solid is the set of `voxel_m` cubes holding a point, whose
//! boundary faces are its triangles (shadows, the arm's collisions, the LiDAR, sweep patches).

use std::collections::HashSet;
use std::path::Path;

use uvbot_core::{Point3, UnitVector3, Vector3};

/// One surface sample of a cloud.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudSample {
    /// Where the dose is read, m: the PLY's point moved along its normal out of the voxel solid.
    pub position_m: Point3,
    /// Outward normal.
    pub normal: UnitVector3,
    /// Area it stands for, m².
    pub area_m2: f64,
}

/// The cubes of edge `edge_m` that hold at least one of the cloud's points.
#[derive(Debug, Clone, PartialEq)]
pub struct Voxels {
    /// Cube edge, m.
    pub edge_m: f64,
    keys: HashSet<[i64; 3]>,
}

impl Voxels {
    /// The cubes holding `points`.
    pub fn of(points: &[Point3], edge_m: f64) -> Voxels {
        let keys = points.iter().map(|p| key(p, edge_m)).collect();
        Voxels { edge_m, keys }
    }

    /// Number of cubes.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The cubes' centres, in no particular order.
    pub fn centres(&self) -> impl Iterator<Item = Point3> + '_ {
        let e = self.edge_m;
        self.keys.iter().map(move |k| {
            Point3::new(
                (k[0] as f64 + 0.5) * e,
                (k[1] as f64 + 0.5) * e,
                (k[2] as f64 + 0.5) * e,
            )
        })
    }

    /// Whether a point lies in a cube of the set.
    pub fn contains(&self, p: &Point3) -> bool {
        self.keys.contains(&key(p, self.edge_m))
    }

    /// The solid's boundary: each cube face with no cube behind it, as two triangles wound
    /// counter-clockwise seen from outside; sorted, so the same on every run.
    pub fn boundary_triangles(&self) -> Vec<[Point3; 3]> {
        let mut keys: Vec<_> = self.keys.iter().copied().collect();
        keys.sort_unstable();
        let e = self.edge_m;
        let mut out = Vec::new();
        for k in keys {
            let lo = Vector3::new(k[0] as f64, k[1] as f64, k[2] as f64) * e;
            for axis in 0..3 {
                for side in [0i64, 1] {
                    let mut n = k;
                    n[axis] += 2 * side - 1;
                    if self.keys.contains(&n) {
                        continue;
                    }
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    let corner = |a: f64, b: f64| {
                        let mut c = lo;
                        c[axis] += side as f64 * e;
                        c[u] += a * e;
                        c[v] += b * e;
                        Point3::from(c)
                    };
                    let (p00, p10, p11, p01) = (
                        corner(0.0, 0.0),
                        corner(1.0, 0.0),
                        corner(1.0, 1.0),
                        corner(0.0, 1.0),
                    );
                    // u × v = +axis: counter-clockwise seen from +axis for the far side
                    if side == 1 {
                        out.push([p00, p10, p11]);
                        out.push([p00, p11, p01]);
                    } else {
                        out.push([p00, p11, p10]);
                        out.push([p00, p01, p11]);
                    }
                }
            }
        }
        out
    }

    /// Moves `p` along `n` to just outside the solid (1 mm past its boundary, searched in
    /// eighth-cube steps over up to three cube diagonals); `None` if it does not get out.
    pub fn step_out(&self, p: &Point3, n: &UnitVector3) -> Option<Point3> {
        let step = self.edge_m / 8.0;
        let reach = 3.0 * 3f64.sqrt() * self.edge_m;
        let mut t = 0.0;
        while t <= reach {
            let q = p + n.into_inner() * t;
            if !self.contains(&q) {
                // back to the boundary crossing, within one step, by bisection
                let (mut a, mut b) = ((t - step).max(0.0), t);
                for _ in 0..20 {
                    let m = 0.5 * (a + b);
                    if self.contains(&(p + n.into_inner() * m)) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                return Some(p + n.into_inner() * (b + 1e-3));
            }
            t += step;
        }
        None
    }
}

fn key(p: &Point3, e: f64) -> [i64; 3] {
    [
        (p.x / e).floor() as i64,
        (p.y / e).floor() as i64,
        (p.z / e).floor() as i64,
    ]
}

/// A cloud read from a PLY: `x y z nx ny nz area` per vertex (any numeric types).
pub fn load_cloud(path: &Path) -> Result<Vec<(Point3, Vector3, f64)>, String> {
    use ply_rs_bw::parser::Parser;
    let bytes = uvbot_core::read_regular_file(path, crate::mesh::MAX_MESH_BYTES)
        .map_err(|e| crate::io_message(&e))?;
    let parser = Parser::<ply_rs_bw::ply::DefaultElement>::new();
    let ply = parser
        .read_ply(&mut std::io::Cursor::new(bytes))
        .map_err(|e| format!("not a PLY file: {e}"))?;
    let num = crate::mesh::ply_number;
    let mut out = Vec::new();
    for (i, v) in ply.payload.get("vertex").into_iter().flatten().enumerate() {
        let field = |name: &str| {
            num(v.get(name)).filter(|x| x.is_finite()).ok_or_else(|| {
                format!("vertex {i} has no finite `{name}` (a cloud needs x y z nx ny nz area)")
            })
        };
        let p = Point3::new(field("x")?, field("y")?, field("z")?);
        let n = Vector3::new(field("nx")?, field("ny")?, field("nz")?);
        let area = field("area")?;
        if n.norm() < 0.5 || area < 0.0 {
            return Err(format!("vertex {i}: the normal must be a unit vector and the area ≥ 0 (normal length {:.3}, area {area})", n.norm()));
        }
        out.push((p, n.normalize(), area));
    }
    if out.is_empty() {
        return Err("no vertices".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slab_s_boundary_is_closed_and_wound_outward() {
        let pts: Vec<Point3> = (0..4)
            .flat_map(|i| {
                (0..3)
                    .map(move |j| Point3::new(0.01 + 0.02 * i as f64, 0.01 + 0.02 * j as f64, 0.01))
            })
            .collect();
        let v = Voxels::of(&pts, 0.02);
        assert_eq!(v.len(), 12);
        let tris = v.boundary_triangles();
        // 4 × 3 × 1 cubes: 2 (4·3) + 2 (4·1) + 2 (3·1) faces = 38, two triangles each
        assert_eq!(tris.len(), 76);
        let centre = Point3::new(0.04, 0.03, 0.01);
        let mut volume = 0.0;
        for t in &tris {
            let [a, b, c] = *t;
            let n = (b - a).cross(&(c - a));
            assert!(n.dot(&(a - centre)) > 0.0, "a face turned inward");
            volume += a.coords.dot(&b.coords.cross(&c.coords)) / 6.0;
        }
        assert!(
            (volume - 12.0 * 0.02f64.powi(3)).abs() < 1e-12,
            "divergence volume {volume}"
        );
    }

    #[test]
    fn points_step_out_along_their_normal() {
        let v = Voxels::of(&[Point3::new(0.01, 0.01, 0.01)], 0.02);
        let up = UnitVector3::new_normalize(Vector3::z());
        let q = v
            .step_out(&Point3::new(0.01, 0.01, 0.013), &up)
            .expect("out");
        assert!((q.z - 0.021).abs() < 1e-6, "{q}");
        assert!(!v.contains(&q));
    }
}
