//! A scene with some of its objects moved across the floor, as staff move
//! furniture before a disinfection round: the objects' poses, triangles and
//! BVHs, the cards on them, and the ray-cast mesh, all made anew.

use uvbot_core::{Point3, Vector3};

use crate::{Object, Scene, Shape};

impl Scene {
    /// The scene with object `k` moved by `[dx, dy]` m for each `(k, shift)`
    /// of `moves` (cards on it go with it). A cloud object, whose samples
    /// and voxels are the room's own coordinates, cannot be moved: an error
    /// naming it; so is an index past the objects.
    pub fn moved(&self, moves: &[(usize, [f64; 2])]) -> Result<Scene, String> {
        let mut s = self.clone();
        for &(k, [dx, dy]) in moves {
            let o = s
                .objects
                .get(k)
                .ok_or_else(|| format!("no object {k} to move"))?;
            if matches!(o.shape, Shape::Cloud { .. }) {
                return Err(format!("`{}` is a point cloud: it cannot be moved", o.id));
            }
            let d = Vector3::new(dx, dy, 0.0);
            let mut pose = o.world_from_object;
            pose.translation.vector += d;
            let triangles: Vec<[Point3; 3]> =
                o.triangles.iter().map(|t| t.map(|v| v + d)).collect();
            s.objects[k] = Object::new(
                o.id.clone(),
                o.class.clone(),
                o.hotspot,
                o.target,
                pose,
                o.shape.clone(),
                triangles,
            );
            for c in s.cards.iter_mut().filter(|c| c.object == k) {
                c.position_m += d;
                c.reading_point_m += d;
            }
        }
        s.bvh = crate::scene::ray_mesh(&s.objects, &s.floor_polygon_m, s.height_m)?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use uvbot_core::{LineOfSight, Point3};

    #[test]
    fn a_moved_chair_blocks_sight_where_it_now_stands() {
        let ward = crate::builtin("patient-ward").unwrap().unwrap();
        let k = ward.object_index("chair-seat").unwrap();
        let (lo, hi) = ward.objects[k].bounds();
        let moved = ward.moved(&[(k, [0.5, -0.3])]).unwrap();
        let (lo2, hi2) = moved.objects[k].bounds();
        assert!((lo2.x - lo.x - 0.5).abs() < 1e-12 && (hi2.y - hi.y + 0.3).abs() < 1e-12);
        for (c, c0) in moved.cards.iter().zip(&ward.cards) {
            let d = c.position_m - c0.position_m;
            let want = if c.object == k {
                0.5f64.hypot(0.3)
            } else {
                0.0
            };
            assert!((d.norm() - want).abs() < 1e-12, "card {}", c.id);
        }
        // a ray down onto the seat's old middle now reaches the floor, one
        // onto its new middle stops on the seat
        let mid =
            |lo: Point3, hi: Point3| Point3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, 0.01);
        let (old, new) = (mid(lo, hi), mid(lo2, hi2));
        let above = |p: Point3| Point3::new(p.x, p.y, 1.5);
        assert!(!ward.is_clear(&above(old), &old));
        assert!(moved.is_clear(&above(old), &old));
        assert!(!moved.is_clear(&above(new), &new));
        assert!(ward.moved(&[(999, [0.0, 0.0])]).is_err());
    }
}
