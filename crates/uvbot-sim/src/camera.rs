//! A simulated RGB-D camera (an Intel RealSense D435's depth stream: 848 × 480 px over 87° × 58°,
//! 0.2–6 m): each pixel's ray cast against the room ([`uvbot_scene::Scene::cast`]), its depth
//! along the optical axis perturbed by Gaussian noise growing with the square of range
//! (σ = `noise_per_m` · z², 5 mm at 1 m), a share of pixels with no reading; and, for the
//! simulated detector only, which surface each pixel sees. Seeded: same seed, same frame.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use uvbot_core::{Isometry3, Point3, Vector3};
use uvbot_scene::raycast::Surface;
use uvbot_scene::Scene;

/// The camera's fixed properties.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DepthCameraSpec {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// Vertical field of view, degrees.
    pub vfov_deg: f64,
    /// Nearest reading, m.
    pub min_m: f64,
    /// Farthest reading, m.
    pub max_m: f64,
    /// Depth noise σ per m² of depth: σ(z) = this · z², m⁻¹.
    pub noise_per_m: f64,
    /// Share of pixels with no reading (0 = none), uniformly at random.
    pub dropout: f64,
}

impl Default for DepthCameraSpec {
    fn default() -> Self {
        DepthCameraSpec {
            width: 848,
            height: 480,
            hfov_deg: 87.0,
            vfov_deg: 58.0,
            min_m: 0.2,
            max_m: 6.0,
            noise_per_m: 0.005,
            dropout: 0.02,
        }
    }
}

impl DepthCameraSpec {
    /// The pinhole intrinsics `(fx, fy, cx, cy)` the fields of view give, px.
    pub fn intrinsics(&self) -> (f64, f64, f64, f64) {
        let (w, h) = (self.width as f64, self.height as f64);
        let fx = 0.5 * w / (0.5 * self.hfov_deg.to_radians()).tan();
        let fy = 0.5 * h / (0.5 * self.vfov_deg.to_radians()).tan();
        (fx, fy, 0.5 * w - 0.5, 0.5 * h - 0.5)
    }

    /// The pixel stride that renders at most `max_pixels` rays (1 = every pixel).
    pub fn stride_for(&self, max_pixels: usize) -> u32 {
        let mut s = 1;
        while ((self.width / s) * (self.height / s)) as usize > max_pixels {
            s += 1;
        }
        s
    }
}

/// One rendered frame.
#[derive(Debug, Clone)]
pub struct DepthFrame {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Depth along the optical axis per pixel (row-major), m; 0 = no reading.
    pub depth_m: Vec<f32>,
    /// The surface each pixel's ray met (truth; only the simulated detector may read it).
    pub surface: Vec<Option<Surface>>,
    /// Camera to world (optical frame: x right, y down, z forward).
    pub world_from_camera: Isometry3,
}

/// An optical-frame pose from a position and a viewing direction (the image's x axis kept
/// horizontal).
pub fn look_at(eye: Point3, forward: Vector3) -> Isometry3 {
    let z = forward.normalize();
    let x = {
        let h = z.cross(&Vector3::z());
        if h.norm() < 1e-9 {
            Vector3::x()
        } else {
            h.normalize()
        }
    };
    let y = z.cross(&x);
    let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
    Isometry3::from_parts(
        eye.coords.into(),
        nalgebra::UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// Renders a frame from `world_from_camera`; `stride` renders every `stride`-th pixel (the rest
/// read 0). Row `v` draws from its own generator, seeded by `seed` and `v`.
pub fn render(
    scene: &Scene,
    spec: &DepthCameraSpec,
    world_from_camera: &Isometry3,
    stride: u32,
    seed: u64,
) -> DepthFrame {
    use rayon::prelude::*;
    let (fx, fy, cx, cy) = spec.intrinsics();
    let (w, h) = (spec.width, spec.height);
    let origin = Point3::from(world_from_camera.translation.vector);
    let rows: Vec<(Vec<f32>, Vec<Option<Surface>>)> = (0..h)
        .into_par_iter()
        .map(|v| {
            let mut depth = vec![0.0f32; w as usize];
            let mut surf = vec![None; w as usize];
            if v % stride != 0 {
                return (depth, surf);
            }
            let mut rng = ChaCha8Rng::seed_from_u64(
                seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(v as u64 + 1)),
            );
            for u in (0..w).step_by(stride as usize) {
                let ray_c = Vector3::new((u as f64 - cx) / fx, (v as f64 - cy) / fy, 1.0);
                let dir = world_from_camera.rotation * ray_c.normalize();
                let Some(hit) = scene.cast(&origin, &dir, spec.max_m / ray_c.normalize().z) else {
                    continue;
                };
                let z = hit.distance_m * ray_c.normalize().z;
                surf[u as usize] = Some(hit.surface);
                let dropped = spec.dropout > 0.0 && rng.random::<f64>() < spec.dropout;
                if z < spec.min_m || z > spec.max_m || dropped {
                    continue;
                }
                let sigma = spec.noise_per_m * z * z;
                let noisy = z + Normal::new(0.0, sigma).map_or(0.0, |n| n.sample(&mut rng));
                depth[u as usize] = noisy.max(0.0) as f32;
            }
            (depth, surf)
        })
        .collect();
    let mut frame = DepthFrame {
        width: w,
        height: h,
        depth_m: Vec::with_capacity((w * h) as usize),
        surface: Vec::with_capacity((w * h) as usize),
        world_from_camera: *world_from_camera,
    };
    for (d, s) in rows {
        frame.depth_m.extend(d);
        frame.surface.extend(s);
    }
    frame
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> Scene {
        let src =
            "name = \"cam\"\n[room]\nfloor_polygon_m = [[0,0],[4,0],[4,3],[0,3]]\nheight_m = 2.5\n\
                   [[objects]]\nid = \"box\"\nclass = \"table\"\nposition_m = [3.0, 1.5, 0]\n\
                   geometry = { type = \"box\", size_m = [0.4, 0.8, 1.0] }\n";
        uvbot_scene::parse_scene(src, "<cam>", std::path::Path::new(".")).expect("scene")
    }

    #[test]
    fn intrinsics_of_the_d435_fields_of_view() {
        let (fx, fy, cx, cy) = DepthCameraSpec::default().intrinsics();
        assert!((fx - 424.0 / (43.5f64).to_radians().tan()).abs() < 1e-9);
        assert!((fy - 240.0 / (29.0f64).to_radians().tan()).abs() < 1e-9);
        assert_eq!((cx, cy), (423.5, 239.5));
    }

    #[test]
    fn depth_is_the_exact_distance_to_the_face_ahead_with_noise_as_specified() {
        let scene = room();
        // at 1.6 m from the box's −x face (x = 2.8), looking along +x
        let pose = look_at(Point3::new(1.2, 1.5, 0.5), Vector3::x());
        let exact = DepthCameraSpec {
            noise_per_m: 0.0,
            dropout: 0.0,
            ..DepthCameraSpec::default()
        };
        let f = render(&scene, &exact, &pose, 1, 1);
        let centre = (240 * f.width + 424) as usize;
        assert!(
            (f.depth_m[centre] as f64 - 1.6).abs() < 1e-5,
            "{}",
            f.depth_m[centre]
        );
        assert_eq!(f.surface[centre], Some(Surface::Object(0)));
        // a pixel far down sees the floor, up the ceiling or the far wall
        assert_eq!(
            f.surface[(470 * f.width + 424) as usize],
            Some(Surface::Floor)
        );
        // the box face is a plane: every pixel on it reads 1.6 m along the axis
        let on_face: Vec<f32> = (0..f.depth_m.len())
            .filter(|&k| f.surface[k] == Some(Surface::Object(0)))
            .map(|k| f.depth_m[k])
            .collect();
        assert!(on_face.len() > 10_000 && on_face.iter().all(|z| (*z as f64 - 1.6).abs() < 1e-5));
        // noise: σ = 0.005 · 1.6² = 12.8 mm on that face
        let noisy = render(
            &scene,
            &DepthCameraSpec {
                dropout: 0.0,
                ..DepthCameraSpec::default()
            },
            &pose,
            1,
            7,
        );
        let errs: Vec<f64> = (0..noisy.depth_m.len())
            .filter(|&k| noisy.surface[k] == Some(Surface::Object(0)))
            .map(|k| noisy.depth_m[k] as f64 - 1.6)
            .collect();
        let n = errs.len() as f64;
        let mean = errs.iter().sum::<f64>() / n;
        let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(
            mean.abs() < 0.001 && (sd - 0.0128).abs() < 0.0008,
            "mean {mean}, σ {sd}"
        );
        let again = render(&scene, &DepthCameraSpec::default(), &pose, 1, 7);
        assert_eq!(
            again.depth_m,
            render(&scene, &DepthCameraSpec::default(), &pose, 1, 7).depth_m,
            "seeded"
        );
    }
}
