//! The validated scene: every number checked, units converted to SI,
//! shapes turned into world-space triangles, plus the ray-cast BVH.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use parry3d_f64::query::{PointQuery, Ray, RayCast};
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use uvbot_core::{Isometry3, Point3, Pose2, UnitVector3, Vector3};

/// Sides of the polygon that stands in for a cylinder in the ray-cast mesh.
pub const CYLINDER_SIDES: usize = 48;

/// A shape in its object's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A box standing on the origin, `[x, y, z]` edge lengths, m.
    Box {
        /// Edge lengths, m.
        size_m: Vector3,
    },
    /// A vertical cylinder standing on the origin.
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Height, m.
        height_m: f64,
    },
    /// A triangle mesh (vertices already scaled, in the object frame).
    Mesh {
        /// Where it was read from.
        file: PathBuf,
    },
    /// A point cloud with normals ([`crate::cloud`]), in world coordinates (the file's shifted by
    /// the object's position): its samples are its surface, its voxels its solid (whose boundary
    /// faces are the object's triangles).
    Cloud {
        /// Where it was read from.
        file: PathBuf,
        /// The surface samples, moved out of the voxel solid along their normals.
        samples: Arc<Vec<crate::cloud::CloudSample>>,
        /// The solid.
        voxels: Arc<crate::cloud::Voxels>,
    },
}

/// A validated object.
#[derive(Debug, Clone)]
pub struct Object {
    /// Unique id.
    pub id: String,
    /// Class name.
    pub class: String,
    /// Hotspot (high-touch) or not, after the risk table and overrides.
    pub hotspot: bool,
    /// Whether its surfaces are disinfection targets.
    pub target: bool,
    /// Pose of the object in the room.
    pub world_from_object: Isometry3,
    /// Its shape.
    pub shape: Shape,
    /// Its surface as world-space triangles, outward-facing (counter-clockwise seen from outside).
    pub triangles: Vec<[Point3; 3]>,
    /// Axis-aligned world bounds of the triangles, computed once.
    bounds_m: (Point3, Point3),
    /// A mesh object's own BVH, built once at load.
    mesh: Option<Arc<MeshGeometry>>,
    /// Faces of a mesh turned by the winding repair.
    faces_turned: usize,
}

/// A mesh object's geometry for point queries: its BVH (parry's `TriMesh`,
/// world coordinates) and whether it is closed.
#[derive(Debug)]
pub struct MeshGeometry {
    /// The BVH.
    pub trimesh: TriMesh,
    /// Every edge is shared by exactly two triangles (vertices welded at
    /// 1 µm): the mesh bounds a solid and "inside" means something.
    pub closed: bool,
}

impl MeshGeometry {
    /// Distance from a world point to the nearest triangle, m.
    pub fn distance_m(&self, p: &Point3) -> f64 {
        self.trimesh
            .distance_to_local_point(parry3d_f64::math::Vector::new(p.x, p.y, p.z), false)
    }

    /// The BVH of world-space triangles; `None` if parry refuses them.
    pub fn new(triangles: &[[Point3; 3]]) -> Option<Self> {
        // weld vertices at 1 µm so that shared edges are seen as shared
        let key = |p: &Point3| {
            [
                (p.x * 1e6).round() as i64,
                (p.y * 1e6).round() as i64,
                (p.z * 1e6).round() as i64,
            ]
        };
        let mut index: HashMap<[i64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut faces = Vec::with_capacity(triangles.len());
        for t in triangles {
            let f = t.map(|v| {
                *index.entry(key(&v)).or_insert_with(|| {
                    vertices.push(parry3d_f64::math::Vector::new(v.x, v.y, v.z));
                    (vertices.len() - 1) as u32
                })
            });
            if f[0] != f[1] && f[1] != f[2] && f[0] != f[2] {
                faces.push(f);
            }
        }
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for f in &faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let closed = !faces.is_empty() && edges.values().all(|&n| n == 2);
        let trimesh = TriMesh::with_flags(vertices, faces, TriMeshFlags::empty()).ok()?;
        Some(Self { trimesh, closed })
    }

    /// Whether a world point is inside the closed surface: its winding
    /// number along a ray (each face crossed counts +1 when left through,
    /// along its outward normal, −1 when entered) is positive, on two of
    /// three rays (up, and tilted two ways). Robust to internal layers
    /// (nested shells), which crossing parity and the nearest face are
    /// not; an open mesh encloses nothing.
    pub fn encloses(&self, p: &Point3) -> bool {
        if !self.closed {
            return false;
        }
        let votes = [(0.001_3, 0.002_1), (0.5, 0.2), (-0.3, -0.45)]
            .iter()
            .filter(|(x, y)| {
                let dir = parry3d_f64::math::Vector::new(*x, *y, 1.0).normalize();
                let mut from = parry3d_f64::math::Vector::new(p.x, p.y, p.z);
                let mut winding = 0i64;
                for _ in 0..10_000 {
                    let Some(hit) = self.trimesh.cast_local_ray_and_get_normal(
                        &Ray::new(from, dir),
                        1e3,
                        false,
                    ) else {
                        break;
                    };
                    winding += if hit.feature == parry3d_f64::shape::FeatureId::Face(1) {
                        1
                    } else {
                        -1
                    };
                    from += dir * (hit.time_of_impact + 1e-7);
                }
                winding > 0
            })
            .count();
        votes >= 2
    }

    /// Whether a world point lies within `margin_m` of the surface, or
    /// inside it when the mesh is closed ([`MeshGeometry::encloses`]).
    pub fn within(&self, p: &Point3, margin_m: f64) -> bool {
        let q = parry3d_f64::math::Vector::new(p.x, p.y, p.z);
        (margin_m > 0.0 && self.trimesh.distance_to_local_point(q, false) < margin_m)
            || self.encloses(p)
    }
}

impl Object {
    /// An object from its parts; its bounds and (for a mesh) its repaired
    /// winding ([`crate::winding`]) and BVH are computed here, once.
    pub fn new(
        id: String,
        class: String,
        hotspot: bool,
        target: bool,
        world_from_object: Isometry3,
        shape: Shape,
        triangles: Vec<[Point3; 3]>,
    ) -> Self {
        let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        for t in &triangles {
            for v in t {
                lo = lo.inf(v);
                hi = hi.sup(v);
            }
        }
        let mut triangles = triangles;
        let (mesh, faces_turned) = match shape {
            Shape::Mesh { .. } => {
                let turned = crate::winding::repair(&mut triangles);
                (MeshGeometry::new(&triangles).map(Arc::new), turned)
            }
            // outward by construction
            Shape::Cloud { .. } => (MeshGeometry::new(&triangles).map(Arc::new), 0),
            _ => (None, 0),
        };
        Self {
            id,
            class,
            hotspot,
            target,
            world_from_object,
            shape,
            triangles,
            bounds_m: (lo, hi),
            mesh,
            faces_turned,
        }
    }

    /// The point of its surface nearest `p` (parry's projection on its
    /// triangles).
    pub fn closest_surface_point(&self, p: &Point3) -> Point3 {
        let q = parry3d_f64::math::Vector::new(p.x, p.y, p.z);
        let proj = match (&self.mesh, build_bvh(&self.triangles)) {
            (Some(g), _) => g.trimesh.project_local_point(q, false),
            (None, Ok(Some(bvh))) => bvh.project_local_point(q, false),
            _ => return *p,
        };
        Point3::new(proj.point.x, proj.point.y, proj.point.z)
    }

    /// Faces of a mesh whose winding was repaired at load (made consistent
    /// with their neighbours, closed parts turned outward).
    pub fn faces_turned(&self) -> usize {
        self.faces_turned
    }

    /// A mesh object's BVH and closedness; `None` for boxes and cylinders.
    pub fn mesh_geometry(&self) -> Option<&MeshGeometry> {
        self.mesh.as_deref()
    }

    /// Whether a world point lies strictly inside the solid (boxes,
    /// cylinders and closed meshes; an open mesh bounds no solid and
    /// answers `false`).
    pub fn contains(&self, point_in_world: &Point3) -> bool {
        self.contains_inflated(point_in_world, 0.0)
    }

    /// Whether a world point lies within `margin_m` of the solid (or inside
    /// it). Boxes are inflated as boxes, cylinders as cylinders; meshes by
    /// the distance to their real triangles (parry's BVH), and closed
    /// meshes also count their inside.
    pub fn contains_inflated(&self, point_in_world: &Point3, margin_m: f64) -> bool {
        let (lo, hi) = self.bounds_m;
        let m = margin_m.max(0.0);
        if (0..3).any(|k| point_in_world[k] <= lo[k] - m || point_in_world[k] >= hi[k] + m) {
            return false;
        }
        let p = self
            .world_from_object
            .inverse_transform_point(point_in_world);
        let m = margin_m;
        match &self.shape {
            Shape::Box { size_m } => {
                p.x.abs() < 0.5 * size_m.x + m
                    && p.y.abs() < 0.5 * size_m.y + m
                    && p.z > -m
                    && p.z < size_m.z + m
            }
            Shape::Cylinder { radius_m, height_m } => {
                (p.x * p.x + p.y * p.y).sqrt() < radius_m + m && p.z > -m && p.z < height_m + m
            }
            Shape::Mesh { .. } => self
                .mesh
                .as_ref()
                .is_some_and(|g| g.within(point_in_world, m)),
            Shape::Cloud { voxels, .. } => {
                voxels.contains(point_in_world)
                    || (m > 0.0
                        && self.mesh.as_ref().is_some_and(|g| {
                            let q = parry3d_f64::math::Vector::new(
                                point_in_world.x,
                                point_in_world.y,
                                point_in_world.z,
                            );
                            g.trimesh.distance_to_local_point(q, false) < m
                        }))
            }
        }
    }

    /// Axis-aligned bounds of the object in the world, `(min, max)`
    /// (computed once, at construction).
    pub fn bounds(&self) -> (Point3, Point3) {
        self.bounds_m
    }

    /// Surface area, m².
    pub fn area_m2(&self) -> f64 {
        self.triangles.iter().map(triangle_area).sum()
    }
}

/// Area of a triangle, m².
pub fn triangle_area(t: &[Point3; 3]) -> f64 {
    0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm()
}

/// A validated dosimeter card.
#[derive(Debug, Clone)]
pub struct Card {
    /// Unique id.
    pub id: String,
    /// Position of its face.
    pub position_m: Point3,
    /// Outward normal of its face.
    pub normal: UnitVector3,
    /// Index of the object it sits on.
    pub object: usize,
    /// Where its dose is read: the point of its object's surface nearest
    /// `position_m` (the card is taped on it; a scanned surface's noise may
    /// hide a given position a few mm inside the solid).
    pub reading_point_m: Point3,
}

/// A lamp type (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lamp {
    /// Emitting length, m.
    pub length_m: f64,
    /// UV-C flux, W.
    pub uvc_flux_w: f64,
}

/// The robot, validated.
#[derive(Debug, Clone)]
pub struct Robot {
    /// Head tube type.
    pub head_lamp: Lamp,
    /// Head tube spacing `d`, m.
    pub head_spacing_m: f64,
    /// Back tube type.
    pub back_lamp: Lamp,
    /// Number of back tubes.
    pub back_lamp_count: usize,
    /// Standoff, m.
    pub standoff_m: f64,
    /// Fastest head speed, m/s.
    pub max_head_speed_m_per_s: f64,
    /// Chassis `[length, width, height]`, m.
    pub chassis_size_m: Vector3,
    /// Arm base ahead of the chassis centre, on the chassis top, m.
    pub arm_mount_forward_m: f64,
    /// Back tube centre height, m.
    pub back_lamp_height_m: f64,
    /// The back tubes' axes in from the chassis' rear edge, m.
    pub back_lamp_rear_inset_m: f64,
    /// The outermost back tubes in from the chassis' sides, m.
    pub back_lamp_side_inset_m: f64,
    /// Sweep row spacing, m.
    pub row_spacing_m: f64,
    /// Path segment length, m.
    pub segment_length_m: f64,
    /// Head clearance from objects, m.
    pub clearance_m: f64,
}

/// Dose standards, SI (J/m², s).
#[derive(Debug, Clone, Copy)]
pub struct Standards {
    /// Planning target on hotspots, J/m².
    pub hotspot_target_j_per_m2: f64,
    /// Planning target elsewhere, J/m².
    pub other_target_j_per_m2: f64,
    /// HCR threshold, J/m².
    pub hcr_threshold_j_per_m2: f64,
    /// OCR threshold, J/m².
    pub ocr_threshold_j_per_m2: f64,
    /// Shortest dwell of an arm segment, s.
    pub min_segment_dwell_s: f64,
    /// Longest dwell of an arm segment, s.
    pub max_segment_dwell_s: f64,
    /// Longest back-lamp dwell at a stop, s.
    pub max_stop_dwell_s: f64,
}

/// A validated scene, ready for sampling, planning and ray casts.
#[derive(Clone)]
pub struct Scene {
    /// Name.
    pub name: String,
    /// Where it was read from (`<built-in NAME>` for built-ins).
    pub source: String,
    /// Floor polygon (counter-clockwise), m.
    pub floor_polygon_m: Vec<[f64; 2]>,
    /// Ceiling height, m.
    pub height_m: f64,
    /// Objects, in file order.
    pub objects: Vec<Object>,
    /// Cards, in file order.
    pub cards: Vec<Card>,
    /// Robot.
    pub robot: Robot,
    /// Dose standards.
    pub standards: Standards,
    /// Sampled points per m².
    pub points_per_m2: f64,
    /// Sampling seed.
    pub seed: u64,
    /// Start pose, if the scene fixes one.
    pub start_pose: Option<Pose2>,
    /// People who walk in during the mission (truth: the robot only sees
    /// them through its LiDAR).
    pub people: Vec<crate::people::Person>,
    /// What was derived from a room mesh (`[room.mesh]`), if one was given.
    pub room_mesh: Option<crate::room_mesh::RoomMeshReport>,
    /// Mesh objects cut to the room ([`crate::clip`]): what a scan put
    /// below the floor or through a wall.
    pub clipped: Vec<crate::clip::Clipping>,
    pub(crate) bvh: Option<TriMesh>,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("name", &self.name)
            .field("objects", &self.objects.len())
            .field("cards", &self.cards.len())
            .finish()
    }
}

impl Scene {
    /// The dose card `card` is judged by: the HCR threshold on a hotspot
    /// object, the OCR threshold elsewhere, J/m².
    pub fn card_threshold_j_per_m2(&self, card: usize) -> f64 {
        if self.objects[self.cards[card].object].hotspot {
            self.standards.hcr_threshold_j_per_m2
        } else {
            self.standards.ocr_threshold_j_per_m2
        }
    }

    /// Whether a point lies inside the room's floor polygon (x, y only).
    pub fn floor_contains(&self, x: f64, y: f64) -> bool {
        point_in_polygon(&self.floor_polygon_m, x, y)
    }

    /// Whether a point is in free space: inside the room and inside no solid.
    pub fn is_free(&self, p: &Point3) -> bool {
        p.z > 0.0
            && p.z < self.height_m
            && self.floor_contains(p.x, p.y)
            && !self.objects.iter().any(|o| o.contains(p))
    }

    /// Whether a point is at least `clearance_m` from every object, the
    /// walls, the floor and the ceiling.
    pub fn is_clear_of_everything(&self, p: &Point3, clearance_m: f64) -> bool {
        let c = clearance_m;
        p.z > c
            && p.z < self.height_m - c
            && [(0.0, 0.0), (c, 0.0), (-c, 0.0), (0.0, c), (0.0, -c)]
                .iter()
                .all(|(dx, dy)| self.floor_contains(p.x + dx, p.y + dy))
            && !self.objects.iter().any(|o| o.contains_inflated(p, c))
    }

    /// Object index by id.
    pub fn object_index(&self, id: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.id == id)
    }
}

/// Even-odd point-in-polygon test.
pub fn point_in_polygon(poly: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let [xi, yi] = poly[i];
        let [xj, yj] = poly[(i + n - 1) % n];
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
    }
    inside
}

/// The ray-cast mesh: every object plus the walls (the floor and ceiling
/// are not needed: no ray between two points in the room leaves it vertically).
pub(crate) fn ray_mesh(
    objects: &[Object],
    floor: &[[f64; 2]],
    height_m: f64,
) -> Result<Option<TriMesh>, String> {
    let mut tris: Vec<[Point3; 3]> = objects
        .iter()
        .flat_map(|o| o.triangles.iter().copied())
        .collect();
    for i in 0..floor.len() {
        let [x0, y0] = floor[i];
        let [x1, y1] = floor[(i + 1) % floor.len()];
        let a = Point3::new(x0, y0, 0.0);
        let b = Point3::new(x1, y1, 0.0);
        let cc = Point3::new(x1, y1, height_m);
        let dd = Point3::new(x0, y0, height_m);
        tris.push([a, b, cc]);
        tris.push([a, cc, dd]);
    }
    build_bvh(&tris)
}

pub(crate) fn build_bvh(tris: &[[Point3; 3]]) -> Result<Option<TriMesh>, String> {
    if tris.is_empty() {
        return Ok(None);
    }
    let mut vertices = Vec::with_capacity(tris.len() * 3);
    let mut indices = Vec::with_capacity(tris.len());
    for t in tris {
        let base = vertices.len() as u32;
        for v in t {
            vertices.push(parry3d_f64::math::Vector::new(v.x, v.y, v.z));
        }
        indices.push([base, base + 1, base + 2]);
    }
    TriMesh::new(vertices, indices)
        .map(Some)
        .map_err(|e| format!("cannot build the ray-cast mesh: {e:?}"))
}

/// The 12 outward triangles of a box standing on the origin.
pub fn box_triangles(s: &Vector3) -> Vec<[Point3; 3]> {
    let (hx, hy, h) = (0.5 * s.x, 0.5 * s.y, s.z);
    let v = |x: f64, y: f64, z: f64| Point3::new(x * hx, y * hy, z * h);
    let quads = [
        // +x, -x, +y, -y, top, bottom; corners counter-clockwise seen from outside
        [v(1., -1., 0.), v(1., 1., 0.), v(1., 1., 1.), v(1., -1., 1.)],
        [
            v(-1., 1., 0.),
            v(-1., -1., 0.),
            v(-1., -1., 1.),
            v(-1., 1., 1.),
        ],
        [v(1., 1., 0.), v(-1., 1., 0.), v(-1., 1., 1.), v(1., 1., 1.)],
        [
            v(-1., -1., 0.),
            v(1., -1., 0.),
            v(1., -1., 1.),
            v(-1., -1., 1.),
        ],
        [
            v(-1., -1., 1.),
            v(1., -1., 1.),
            v(1., 1., 1.),
            v(-1., 1., 1.),
        ],
        [
            v(-1., 1., 0.),
            v(1., 1., 0.),
            v(1., -1., 0.),
            v(-1., -1., 0.),
        ],
    ];
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

/// Outward triangles of a vertical cylinder standing on the origin, as a prism of `sides` sides.
pub fn cylinder_triangles(r: f64, h: f64, sides: usize) -> Vec<[Point3; 3]> {
    let ring = |k: usize, z: f64| {
        let a = std::f64::consts::TAU * k as f64 / sides as f64;
        Point3::new(r * a.cos(), r * a.sin(), z)
    };
    let mut out = Vec::with_capacity(sides * 4);
    let (bottom, top) = (Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 0.0, h));
    for k in 0..sides {
        let (a0, a1) = (ring(k, 0.0), ring(k + 1, 0.0));
        let (b0, b1) = (ring(k, h), ring(k + 1, h));
        out.push([a0, a1, b1]);
        out.push([a0, b1, b0]);
        out.push([top, b0, b1]);
        out.push([bottom, a1, a0]);
    }
    out
}
