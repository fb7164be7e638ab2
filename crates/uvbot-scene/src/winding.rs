//! Repairing a mesh's winding: neighbouring faces made consistent (a shared
//! edge is traversed in opposite directions by its two faces), then every
//! closed component turned outward (positive enclosed volume). Scans and
//! CAD exports are often wound inconsistently; every later step (normals,
//! inside tests, sweep patches) relies on outward faces.
//!
//! An open component (a sheet) is made consistent with its first face; it
//! has no inside, so which side is out is left to the sampler's visibility
//! test (`uvbot_surface::exposed`, which turns normals toward free space).

use std::collections::HashMap;

use uvbot_core::Point3;

/// Welded vertex key at 1 µm.
fn key(p: &Point3) -> [i64; 3] {
    [p.x, p.y, p.z].map(|c| (c * 1e6).round() as i64)
}

/// Repairs the winding in place; returns how many faces were turned.
pub fn repair(triangles: &mut [[Point3; 3]]) -> usize {
    let m = Welded::new(triangles);
    let mut turned = vec![false; m.faces.len()];
    let mut seen = vec![false; m.faces.len()];
    for seed in 0..m.faces.len() {
        if seen[seed] {
            continue;
        }
        let (component, closed) = m.orient_from(seed, &mut turned, &mut seen);
        if closed && signed_volume(triangles, &component, &turned) < 0.0 {
            for &f in &component {
                turned[f] = !turned[f];
            }
        }
    }
    let mut count = 0;
    for (t, &flip) in triangles.iter_mut().zip(&turned) {
        if flip {
            t.swap(1, 2);
            count += 1;
        }
    }
    count
}

/// Triangles welded at shared vertices, with the faces using each edge.
struct Welded {
    faces: Vec<[u32; 3]>,
    /// Each undirected edge (of two distinct vertices): the faces that use it.
    edges: HashMap<(u32, u32), Vec<usize>>,
}

impl Welded {
    fn new(triangles: &[[Point3; 3]]) -> Welded {
        let mut index: HashMap<[i64; 3], u32> = HashMap::new();
        let faces: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| {
                t.map(|v| {
                    let n = index.len() as u32;
                    *index.entry(key(&v)).or_insert(n)
                })
            })
            .collect();
        let mut edges: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (f, t) in faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a != b {
                    edges.entry((a.min(b), a.max(b))).or_default().push(f);
                }
            }
        }
        Welded { faces, edges }
    }

    /// Does face `f`, turned or not, traverse `a → b`?
    fn runs(&self, f: usize, turned: bool, a: u32, b: u32) -> bool {
        let t = self.faces[f];
        (0..3).any(|k| {
            let (x, y) = (t[k], t[(k + 1) % 3]);
            if turned {
                (y, x) == (a, b)
            } else {
                (x, y) == (a, b)
            }
        })
    }

    /// The faces reached from `seed` across edges shared by exactly two
    /// faces, each turned to agree with the face it was reached from;
    /// returns them and whether the component is closed (every edge shared
    /// by two faces).
    fn orient_from(
        &self,
        seed: usize,
        turned: &mut [bool],
        seen: &mut [bool],
    ) -> (Vec<usize>, bool) {
        seen[seed] = true;
        let mut component = vec![seed];
        let mut closed = true;
        let mut next = 0;
        while next < component.len() {
            let f = component[next];
            next += 1;
            let t = self.faces[f];
            for k in 0..3 {
                let (mut a, mut b) = (t[k], t[(k + 1) % 3]);
                if turned[f] {
                    std::mem::swap(&mut a, &mut b);
                }
                // a collapsed edge (two welded vertices) joins nothing
                let users = self.edges.get(&(a.min(b), a.max(b)));
                let Some(users) = users.filter(|u| u.len() == 2) else {
                    closed = false;
                    continue;
                };
                let g = if users[0] == f { users[1] } else { users[0] };
                if g == f || seen[g] {
                    continue;
                }
                seen[g] = true;
                // consistent: g runs the shared edge b → a
                turned[g] = self.runs(g, false, a, b);
                component.push(g);
            }
        }
        (component, closed)
    }
}

/// Six times the signed volume the faces of `component` enclose, each
/// turned where `turned` says.
fn signed_volume(triangles: &[[Point3; 3]], component: &[usize], turned: &[bool]) -> f64 {
    component
        .iter()
        .map(|&f| {
            let t = &triangles[f];
            let v = t[0].coords.dot(&t[1].coords.cross(&t[2].coords));
            if turned[f] {
                -v
            } else {
                v
            }
        })
        .sum()
}
