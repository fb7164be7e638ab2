//! The head's sweep over one object: rows on each face at a constant
//! standoff along the face normal, the head facing the face, split into
//! segments (paper III.B).

use serde::Serialize;
use uvbot_core::{Isometry3, Point3, UnitQuaternion, Vector3};
use uvbot_scene::{Object, Scene, Shape};

/// A planar patch to sweep, in world coordinates.
#[derive(Debug, Clone, Copy)]
pub struct Patch {
    /// Centre of the patch on the surface.
    pub center: Point3,
    /// Outward normal (unit).
    pub normal: Vector3,
    /// Row direction (unit), along the longer extent.
    pub u: Vector3,
    /// Across-row direction (unit).
    pub v: Vector3,
    /// Extent along `u`, m.
    pub len_u_m: f64,
    /// Extent along `v`, m.
    pub len_v_m: f64,
}

/// One waypoint of the head: where it is and which way it faces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Waypoint {
    /// Pose of the head: its +z axis faces the surface, its x axis is the tubes' axis.
    pub world_from_head: Isometry3,
    /// Whether the head is clear of every object, wall, floor and ceiling there.
    pub clear: bool,
}

/// A row of waypoints over one patch.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Index of the patch on its object.
    pub patch: u32,
    /// Waypoints in travel order.
    pub waypoints: Vec<Waypoint>,
}

/// Spacing of the samples a mesh's patches are grown from, m.
pub const MESH_SAMPLE_SPACING_M: f64 = 0.02;

/// The planar patches of an object's sweep: a box's six faces, a cylinder's
/// caps and side strips, a mesh's near-planar regions
/// ([`crate::patches::surface_patches`]).
pub fn patches(scene: &Scene, obj: &Object) -> Vec<Patch> {
    let settings = crate::patches::PatchSettings::default();
    match &obj.shape {
        Shape::Box { size_m } => box_patches(&obj.world_from_object, *size_m),
        Shape::Mesh { .. } => {
            // the mesh's own surface, grown into near-planar patches
            // only its exposed surface: no rows over internal layers
            let exposed = crate::patches::exposed_triangles(scene, obj);
            let samples = crate::patches::mesh_samples(&exposed, MESH_SAMPLE_SPACING_M);
            crate::patches::surface_patches(&samples, &settings)
        }
        Shape::Cloud { samples, .. } => {
            // the cloud's own samples (their PCA normals), grown into patches
            let samples: Vec<_> = samples
                .iter()
                .map(|s| crate::patches::SurfaceSample {
                    position_m: s.position_m,
                    normal: s.normal.into_inner(),
                    area_m2: s.area_m2,
                })
                .collect();
            crate::patches::surface_patches(&samples, &settings)
        }
        Shape::Cylinder { radius_m, height_m } => {
            cylinder_patches(scene, &obj.world_from_object, *radius_m, *height_m)
        }
    }
}

/// A box's six faces at `pose` (its base centre), each with its longer
/// side as `u`.
fn box_patches(pose: &Isometry3, size: Vector3) -> Vec<Patch> {
    let mut out = Vec::new();
    for k in 0..3 {
        for sign in [1.0, -1.0] {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            let mut c = Vector3::new(0.0, 0.0, 0.5 * size.z);
            c[k] += sign * 0.5 * size[k];
            let mut n = Vector3::zeros();
            n[k] = sign;
            let (mut ea, mut eb) = (Vector3::zeros(), Vector3::zeros());
            ea[a] = 1.0;
            eb[b] = 1.0;
            let (u, v, lu, lv) = if size[a] >= size[b] {
                (ea, eb, size[a], size[b])
            } else {
                (eb, ea, size[b], size[a])
            };
            out.push(Patch {
                center: pose * Point3::from(c),
                normal: pose.rotation * n,
                u: pose.rotation * u,
                v: pose.rotation * v,
                len_u_m: lu,
                len_v_m: lv,
            });
        }
    }
    out
}

/// A cylinder of radius `r` and height `h` at `pose`: its caps as their
/// inscribed squares (the rim is lit from 30 cm anyway), its side as
/// vertical strips, one row each.
fn cylinder_patches(scene: &Scene, pose: &Isometry3, r: f64, h: f64) -> Vec<Patch> {
    let robot = &scene.robot;
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        let z = if sign > 0.0 { h } else { 0.0 };
        out.push(Patch {
            center: pose * Point3::new(0.0, 0.0, z),
            normal: pose.rotation * Vector3::new(0.0, 0.0, sign),
            u: pose.rotation * Vector3::x(),
            v: pose.rotation * Vector3::y(),
            len_u_m: std::f64::consts::SQRT_2 * r,
            len_v_m: std::f64::consts::SQRT_2 * r,
        });
    }
    let strips = ((std::f64::consts::TAU * (r + robot.standoff_m) / robot.row_spacing_m).ceil()
        as usize)
        .clamp(3, 64);
    let width = std::f64::consts::TAU * r / strips as f64;
    for s in 0..strips {
        let a = std::f64::consts::TAU * s as f64 / strips as f64;
        let n = Vector3::new(a.cos(), a.sin(), 0.0);
        out.push(Patch {
            center: pose * Point3::new(r * a.cos(), r * a.sin(), 0.5 * h),
            normal: pose.rotation * n,
            u: pose.rotation * Vector3::z(),
            v: pose.rotation * Vector3::new(-a.sin(), a.cos(), 0.0),
            len_u_m: h,
            len_v_m: width.min(robot.row_spacing_m),
        });
    }
    out
}

/// Head pose facing `normal` (head +z = −normal) with its tubes along `v`.
pub fn head_pose(position: Point3, normal: &Vector3, v: &Vector3) -> Isometry3 {
    let z = -normal.normalize();
    let x = (v - z * v.dot(&z)).normalize();
    let y = z.cross(&x);
    let rot =
        nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        position.coords.into(),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

/// Where the head is held over the surface: how far from it, and how far
/// its facing leans off the surface normal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Aim {
    /// Distance from the surface point aimed at to the head, m.
    pub standoff_m: f64,
    /// Lean of the facing toward the patch's row direction `u`, rad.
    pub lean_u_rad: f64,
    /// Lean of the facing toward the patch's across-row direction `v`, rad.
    pub lean_v_rad: f64,
}

impl Aim {
    /// Straight over the surface at `standoff_m` (the paper's sweep).
    pub fn straight(standoff_m: f64) -> Aim {
        Aim {
            standoff_m,
            lean_u_rad: 0.0,
            lean_v_rad: 0.0,
        }
    }

    /// The direction from the surface to the head (unit) over `patch`.
    pub fn direction(&self, patch: &Patch) -> Vector3 {
        (patch.normal + patch.u * self.lean_u_rad.tan() + patch.v * self.lean_v_rad.tan())
            .normalize()
    }
}

/// Standoffs tried, in turn, where the paper's is blocked or out of reach, m.
pub const FALLBACK_STANDOFFS_M: [f64; 4] = [0.20, 0.40, 0.15, 0.45];
/// Leans off the normal tried (each way, toward `u` and toward `v`) at the
/// robot's standoff and at the shorter fallback, rad.
pub const FALLBACK_LEANS_RAD: [f64; 2] = [std::f64::consts::FRAC_PI_6, std::f64::consts::FRAC_PI_4];

/// The aims a sweep tries, best first (at most 64, one bit each in a mask):
/// the robot's own standoff straight over the surface (the paper's), then
/// [`FALLBACK_STANDOFFS_M`] straight, then [`FALLBACK_LEANS_RAD`] each way
/// at the robot's standoff and at 20 cm; then, for faces those leave (a
/// rail's top beside a cabinet, a face in a narrow aisle, seen only from
/// beside and above it), 45° leans toward the four diagonals of `u`, `v`
/// at the robot's standoff and at 40 cm, the leans each way at 40 cm, and
/// 60° each way at the robot's standoff.
pub fn aims(standoff_m: f64) -> Vec<Aim> {
    let axial = [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)];
    let lean = |d: f64, rad: f64, (su, sv): (f64, f64)| Aim {
        standoff_m: d,
        lean_u_rad: su * rad,
        lean_v_rad: sv * rad,
    };
    let mut out = vec![Aim::straight(standoff_m)];
    out.extend(FALLBACK_STANDOFFS_M.map(Aim::straight));
    for d in [standoff_m, FALLBACK_STANDOFFS_M[0]] {
        for rad in FALLBACK_LEANS_RAD {
            out.extend(axial.map(|s| lean(d, rad, s)));
        }
    }
    // a diagonal lean of θ off the normal: tan θ split evenly on u and v
    let diag = (std::f64::consts::FRAC_PI_4.tan() / 2f64.sqrt()).atan();
    for d in [standoff_m, FALLBACK_STANDOFFS_M[1]] {
        out.extend([(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].map(|s| lean(d, diag, s)));
    }
    for rad in FALLBACK_LEANS_RAD {
        out.extend(axial.map(|s| lean(FALLBACK_STANDOFFS_M[1], rad, s)));
    }
    out.extend(axial.map(|s| lean(standoff_m, std::f64::consts::FRAC_PI_3, s)));
    out
}

/// One segment of a sweep, as each aim would hold the head over it.
#[derive(Debug, Clone)]
pub struct Slot {
    /// Index of the patch on its object.
    pub patch: u32,
    /// For each aim (in the order given): the head's start and end poses,
    /// or `None` where the head would not be clear at either end.
    pub ends: Vec<Option<(Isometry3, Isometry3)>>,
}

/// The segments of the sweep over one object (serpentine rows over each
/// patch, in travel order), each as every aim in `aims` would hold it.
pub fn sweep_slots(scene: &Scene, obj: &Object, aims: &[Aim]) -> Vec<Slot> {
    let per_aim: Vec<Vec<Row>> = aims.iter().map(|a| sweep_rows_at(scene, obj, a)).collect();
    let mut slots = Vec::new();
    for (r, row) in per_aim[0].iter().enumerate() {
        for i in 0..row.waypoints.len().saturating_sub(1) {
            let ends = per_aim
                .iter()
                .map(|rows| {
                    let w = &rows[r].waypoints[i..i + 2];
                    (w[0].clear && w[1].clear)
                        .then_some((w[0].world_from_head, w[1].world_from_head))
                })
                .collect();
            slots.push(Slot {
                patch: row.patch,
                ends,
            });
        }
    }
    slots
}

/// The rows of the sweep over one object, serpentine over each patch, at
/// the robot's standoff straight over the surface.
pub fn sweep_rows(scene: &Scene, obj: &Object) -> Vec<Row> {
    sweep_rows_at(scene, obj, &Aim::straight(scene.robot.standoff_m))
}

/// The rows of the sweep over one object, serpentine over each patch, the
/// head held by `aim`. The rows of every aim have the same shape: row `r`'s
/// waypoint `i` aims at the same surface point.
pub fn sweep_rows_at(scene: &Scene, obj: &Object, aim: &Aim) -> Vec<Row> {
    let robot = &scene.robot;
    let mut rows = Vec::new();
    for (pi, patch) in patches(scene, obj).iter().enumerate() {
        let n_rows = ((patch.len_v_m / robot.row_spacing_m).ceil() as usize).max(1);
        let n_seg = ((patch.len_u_m / robot.segment_length_m).ceil() as usize).max(1);
        let out = aim.direction(patch);
        for r in 0..n_rows {
            let v_off = -0.5 * patch.len_v_m + (r as f64 + 0.5) * patch.len_v_m / n_rows as f64;
            let mut waypoints: Vec<Waypoint> = (0..=n_seg)
                .map(|i| {
                    let u_off = -0.5 * patch.len_u_m + i as f64 * patch.len_u_m / n_seg as f64;
                    let p = patch.center + out * aim.standoff_m + patch.u * u_off + patch.v * v_off;
                    Waypoint {
                        world_from_head: head_pose(p, &out, &patch.v),
                        clear: scene.is_clear_of_everything(&p, robot.clearance_m),
                    }
                })
                .collect();
            if r % 2 == 1 {
                waypoints.reverse();
            }
            rows.push(Row {
                patch: pi as u32,
                waypoints,
            });
        }
    }
    rows
}
