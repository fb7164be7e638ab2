//! Rays against the room as a camera sees it: the objects and walls (the scene's BVH), the floor
//! and the ceiling (planes), and which of them each ray meets first.

use parry3d_f64::query::{Ray, RayCast};
use uvbot_core::{Point3, Vector3};

use crate::Scene;

/// What a ray met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// An object, by its index in `Scene::objects`.
    Object(usize),
    /// A wall.
    Wall,
    /// The floor (z = 0).
    Floor,
    /// The ceiling.
    Ceiling,
}

/// A ray's first hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) direction, m.
    pub distance_m: f64,
    /// What it hit.
    pub surface: Surface,
}

impl Scene {
    /// The first surface the ray from `from` along the unit `dir` meets within `max_m`.
    pub fn cast(&self, from: &Point3, dir: &Vector3, max_m: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut keep = |h: Hit| {
            if h.distance_m <= max_m && best.is_none_or(|b| h.distance_m < b.distance_m) {
                best = Some(h);
            }
        };
        if dir.z < 0.0 && from.z > 0.0 {
            keep(Hit {
                distance_m: -from.z / dir.z,
                surface: Surface::Floor,
            });
        }
        if dir.z > 0.0 && from.z < self.height_m {
            keep(Hit {
                distance_m: (self.height_m - from.z) / dir.z,
                surface: Surface::Ceiling,
            });
        }
        if let Some(bvh) = &self.bvh {
            let ray = Ray::new(
                parry3d_f64::math::Vector::new(from.x, from.y, from.z),
                parry3d_f64::math::Vector::new(dir.x, dir.y, dir.z),
            );
            if let Some(hit) = bvh.cast_local_ray_and_get_normal(&ray, max_m, true) {
                let surface = self.surface_of_triangle(hit.subshape as usize);
                keep(Hit {
                    distance_m: hit.time_of_impact,
                    surface,
                });
            }
        }
        best
    }

    /// Which object (or wall) the BVH's triangle `t` belongs to: the objects' triangles come
    /// first, in order, then the walls'.
    fn surface_of_triangle(&self, mut t: usize) -> Surface {
        for (i, o) in self.objects.iter().enumerate() {
            if t < o.triangles.len() {
                return Surface::Object(i);
            }
            t -= o.triangles.len();
        }
        Surface::Wall
    }
}
