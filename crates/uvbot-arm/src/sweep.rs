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
    let robot = &scene.robot;
    let pose = obj.world_from_object;
    let mut out = Vec::new();
    let mut push_box = |size: Vector3, offset: Vector3| {
        for k in 0..3 {
            for sign in [1.0, -1.0] {
                let (a, b) = ((k + 1) % 3, (k + 2) % 3);
                let mut c = offset + Vector3::new(0.0, 0.0, 0.5 * size.z);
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
    };
    match &obj.shape {
        Shape::Box { size_m } => push_box(*size_m, Vector3::zeros()),
        Shape::Mesh { .. } => {
            // the mesh's own surface, grown into near-planar patches
            // only its exposed surface: no rows over internal layers
            let exposed = crate::patches::exposed_triangles(scene, obj);
            let samples = crate::patches::mesh_samples(&exposed, MESH_SAMPLE_SPACING_M);
            out.extend(crate::patches::surface_patches(
                &samples,
                &crate::patches::PatchSettings::default(),
            ));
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
            out.extend(crate::patches::surface_patches(
                &samples,
                &crate::patches::PatchSettings::default(),
            ));
        }
        Shape::Cylinder { radius_m, height_m } => {
            let (r, h) = (*radius_m, *height_m);
            // caps as their inscribed squares (the rim is lit from 30 cm anyway)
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
            // the side as vertical strips, one row each
            let strips = ((std::f64::consts::TAU * (r + robot.standoff_m) / robot.row_spacing_m)
                .ceil() as usize)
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
        }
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

/// The rows of the sweep over one object, serpentine over each patch.
pub fn sweep_rows(scene: &Scene, obj: &Object) -> Vec<Row> {
    let robot = &scene.robot;
    let mut rows = Vec::new();
    for (pi, patch) in patches(scene, obj).iter().enumerate() {
        let n_rows = ((patch.len_v_m / robot.row_spacing_m).ceil() as usize).max(1);
        let n_seg = ((patch.len_u_m / robot.segment_length_m).ceil() as usize).max(1);
        for r in 0..n_rows {
            let v_off = -0.5 * patch.len_v_m + (r as f64 + 0.5) * patch.len_v_m / n_rows as f64;
            let mut waypoints: Vec<Waypoint> = (0..=n_seg)
                .map(|i| {
                    let u_off = -0.5 * patch.len_u_m + i as f64 * patch.len_u_m / n_seg as f64;
                    let p = patch.center
                        + patch.normal * robot.standoff_m
                        + patch.u * u_off
                        + patch.v * v_off;
                    Waypoint {
                        world_from_head: head_pose(p, &patch.normal, &patch.v),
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
