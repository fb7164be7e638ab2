//! Point clouds from depth: back-projection, voxel downsampling, statistical outlier removal
//! (Open3D's `remove_statistical_outlier`), PCA normals over k nearest neighbours oriented toward
//! the viewpoints, an area per point, and the binary PLY they are written as.

use std::collections::BTreeMap;
use std::path::Path;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

use crate::tum::{Camera, DepthImage};

/// The world points of a depth image, every `stride`-th pixel in both directions, with depth in
/// (0, `max_depth_m`]; and the camera centre.
pub fn backproject(
    depth: &DepthImage,
    cam: &Camera,
    world_from_camera: &Isometry3<f64>,
    stride: u32,
    max_depth_m: f64,
) -> (Vec<[f32; 3]>, [f32; 3]) {
    let mut pts = Vec::new();
    for v in (0..depth.height).step_by(stride as usize) {
        for u in (0..depth.width).step_by(stride as usize) {
            let z = depth.at(u, v) as f64;
            if z > 0.0 && z <= max_depth_m {
                let p = Point3::new(
                    (u as f64 - cam.cx) * z / cam.fx,
                    (v as f64 - cam.cy) * z / cam.fy,
                    z,
                );
                let w = world_from_camera * p;
                pts.push([w.x as f32, w.y as f32, w.z as f32]);
            }
        }
    }
    let o = world_from_camera.translation.vector;
    (pts, [o.x as f32, o.y as f32, o.z as f32])
}

/// The centroid of the points in each `voxel_m` cube, in the cubes' key order.
pub fn voxel_downsample(points: &[Vector3<f64>], voxel_m: f64) -> Vec<Vector3<f64>> {
    let mut cells: BTreeMap<[i64; 3], (Vector3<f64>, usize)> = BTreeMap::new();
    for p in points {
        let k = [0, 1, 2].map(|a| (p[a] / voxel_m).floor() as i64);
        let e = cells.entry(k).or_insert((Vector3::zeros(), 0));
        e.0 += p;
        e.1 += 1;
    }
    cells.into_values().map(|(s, n)| s / n as f64).collect()
}

fn kd(points: &[Vector3<f64>]) -> ImmutableKdTree<f64, 3> {
    let arr: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
    ImmutableKdTree::new_from_slice(&arr)
}

/// The `k` nearest other points of each point: `(index, distance)`, nearest first.
fn neighbours(points: &[Vector3<f64>], k: usize) -> Vec<Vec<(usize, f64)>> {
    let tree = kd(points);
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let near = tree.nearest_n::<SquaredEuclidean>(
                &[p.x, p.y, p.z],
                std::num::NonZero::new(k + 1).unwrap_or(std::num::NonZero::<usize>::MIN),
            );
            near.into_iter()
                .filter(|n| n.item as usize != i)
                .take(k)
                .map(|n| (n.item as usize, n.distance.sqrt()))
                .collect()
        })
        .collect()
}

/// Which points survive statistical outlier removal: a point whose mean distance to its `k`
/// nearest neighbours exceeds the mean of those distances over the cloud by more than
/// `std_ratio` standard deviations is dropped (Open3D's rule).
pub fn inliers(points: &[Vector3<f64>], k: usize, std_ratio: f64) -> Vec<bool> {
    if points.len() <= k {
        return vec![true; points.len()];
    }
    let mean_d: Vec<f64> = neighbours(points, k)
        .iter()
        .map(|n| n.iter().map(|x| x.1).sum::<f64>() / n.len().max(1) as f64)
        .collect();
    let n = mean_d.len() as f64;
    let mu = mean_d.iter().sum::<f64>() / n;
    let sd = (mean_d.iter().map(|d| (d - mu).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    mean_d.iter().map(|d| *d <= mu + std_ratio * sd).collect()
}

/// A normal and an area per point: the normal is the covariance's least eigenvector over the
/// point and its `k` nearest neighbours, turned to face the mean direction toward the
/// `viewpoints`; the area is `π r² / k` with `r` the distance to the `k`-th neighbour (the
/// local sampling density's inverse).
pub fn normals_and_areas(
    points: &[Vector3<f64>],
    k: usize,
    viewpoints: &[Vector3<f64>],
) -> Vec<(Vector3<f64>, f64)> {
    let near = neighbours(points, k);
    points
        .iter()
        .zip(&near)
        .map(|(p, n)| {
            let mut group: Vec<Vector3<f64>> = n.iter().map(|x| points[x.0]).collect();
            group.push(*p);
            let mean = group.iter().sum::<Vector3<f64>>() / group.len() as f64;
            let cov = group
                .iter()
                .map(|q| (q - mean) * (q - mean).transpose())
                .sum::<Matrix3<f64>>();
            let eig = cov.symmetric_eigen();
            let i = eig.eigenvalues.imin();
            let mut normal: Vector3<f64> = eig.eigenvectors.column(i).into_owned();
            let toward: Vector3<f64> = viewpoints.iter().map(|v| (v - p).normalize()).sum();
            if normal.dot(&toward) < 0.0 {
                normal = -normal;
            }
            let r = n.last().map_or(0.0, |x| x.1);
            (normal, std::f64::consts::PI * r * r / k as f64)
        })
        .collect()
}

/// One point of a written cloud.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudPoint {
    /// Position, m.
    pub position_m: Vector3<f64>,
    /// Unit outward normal.
    pub normal: Vector3<f64>,
    /// Surface area it stands for, m².
    pub area_m2: f64,
}

/// Writes a cloud as binary little-endian PLY: `x y z nx ny nz area` (float; m, m²),
/// `hotspot` (uchar) and `instance` (int), one comment line.
pub fn write_ply(
    path: &Path,
    points: &[CloudPoint],
    hotspot: bool,
    instance: i32,
    comment: &str,
) -> std::io::Result<()> {
    use uvbot_scene::ply_out::{write_vertices, Kind, Value};
    let mut columns: Vec<(&str, Kind)> = ["x", "y", "z", "nx", "ny", "nz", "area"]
        .map(|n| (n, Kind::Float))
        .to_vec();
    columns.extend([("hotspot", Kind::UChar), ("instance", Kind::Int)]);
    let rows = points.iter().map(|p| {
        let mut r: Vec<Value> = [
            p.position_m.x,
            p.position_m.y,
            p.position_m.z,
            p.normal.x,
            p.normal.y,
            p.normal.z,
            p.area_m2,
        ]
        .map(Value::Float)
        .to_vec();
        r.extend([Value::UChar(u8::from(hotspot)), Value::Int(instance)]);
        r
    });
    write_vertices(path, comment, &columns, rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A 1 × 0.6 m plane at z = 0.73 sampled every 1 cm with 2 mm noise, and 20 far outliers.
    fn desk(seed: u64) -> Vec<Vector3<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts = Vec::new();
        for i in 0..100 {
            for j in 0..60 {
                let z = 0.73 + rng.random_range(-0.002..0.002);
                pts.push(Vector3::new(
                    i as f64 * 0.01 + 0.005,
                    j as f64 * 0.01 + 0.005,
                    z,
                ));
            }
        }
        for _ in 0..20 {
            pts.push(Vector3::new(
                rng.random_range(0.0..1.0),
                rng.random_range(0.0..0.6),
                rng.random_range(0.9..1.2),
            ));
        }
        pts
    }

    #[test]
    fn outliers_off_a_plane_are_dropped_and_the_plane_kept() {
        for seed in 0..5 {
            let pts = desk(seed);
            let keep = inliers(&pts, 16, 2.0);
            assert!(
                keep[6000..].iter().all(|k| !k),
                "seed {seed}: an outlier kept"
            );
            let lost = keep[..6000].iter().filter(|k| !**k).count();
            assert!(lost < 60, "seed {seed}: {lost} plane points dropped");
        }
    }

    #[test]
    fn plane_normals_face_the_viewpoint_and_areas_sum_to_the_plane_s() {
        let pts: Vec<_> = desk(1).into_iter().take(6000).collect();
        let view = [Vector3::new(0.5, -1.0, 1.5)];
        let na = normals_and_areas(&pts, 16, &view);
        let vertical = na
            .iter()
            .filter(|(n, _)| n.z > (5f64).to_radians().cos())
            .count();
        assert!(
            vertical as f64 > 0.97 * pts.len() as f64,
            "{vertical} of 6000 within 5° of up"
        );
        let area: f64 = na.iter().map(|x| x.1).sum();
        // 0.6 m²; the edge points' sparser neighbourhoods overstate theirs
        assert!((area - 0.6).abs() < 0.06, "total area {area} m²");
        let down = normals_and_areas(&pts, 16, &[Vector3::new(0.5, 0.3, -1.0)]);
        assert!(
            down.iter().all(|(n, _)| n.z < 0.0),
            "turned toward a camera below"
        );
    }

    #[test]
    fn voxel_centroids() {
        let pts = vec![
            Vector3::new(0.01, 0.01, 0.0),
            Vector3::new(0.03, 0.01, 0.0),
            Vector3::new(0.11, 0.0, 0.0),
        ];
        let d = voxel_downsample(&pts, 0.05);
        assert_eq!(d.len(), 2);
        assert!((d[0] - Vector3::new(0.02, 0.01, 0.0)).norm() < 1e-12);
    }
}
