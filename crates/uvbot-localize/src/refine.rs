//! Scan-to-map refinement: one scan fitted to the LiDAR map by Gauss–Newton
//! on the map's distance field (bilinear between cell centres), from a pose
//! guess a few centimetres off (the point-to-distance-field matcher of
//! Hector SLAM and of Cartographer's Ceres scan matcher, on our grid). AMCL
//! tracks well to within its 60 beams' and 10 cm likelihood's spread, a few
//! centimetres; a robot that must pass furniture closer than that (the
//! collision monitor has halted it) fits all its near beams to the map
//! before it tries again. Written here: it is sixty lines on our grid and
//! distance field.

use nalgebra::{Matrix3, Vector3};
use uvbot_core::Pose2;
use uvbot_map::{DistanceField, GridMap};
use uvbot_sense::{LidarSpec, Scan};

/// Beams farther than this are left out of the fit, m (near ones fix the
/// pose best against what the chassis is close to).
const NEAR_M: f64 = 4.0;
/// A beam end farther than this from the map's nearest occupied cell at the
/// current iterate is an outlier (an object not in the map, a person), m.
const INLIER_M: f64 = 0.12;
/// Fewest inliers for a fit to count.
const MIN_INLIERS: usize = 80;

/// The map as the matcher sees it: distance to the nearest occupied cell
/// centre.
pub struct ScanMatcher {
    field: DistanceField,
    origin_m: [f64; 2],
}

/// A fitted pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// The chassis pose.
    pub pose: Pose2,
    /// Inlier residual RMS, m.
    pub rms_m: f64,
    /// Inlier beams.
    pub inliers: usize,
}

impl ScanMatcher {
    /// The matcher on `map`.
    pub fn new(map: &GridMap) -> Self {
        ScanMatcher {
            field: DistanceField::to_occupied(map),
            origin_m: map.origin_m,
        }
    }

    /// The distance at `p` and its gradient, bilinear between cell centres
    /// (`None` off the map).
    fn distance(&self, p: [f64; 2]) -> Option<(f64, [f64; 2])> {
        let r = self.field.resolution_m;
        let fx = (p[0] - self.origin_m[0]) / r - 0.5;
        let fy = (p[1] - self.origin_m[1]) / r - 0.5;
        let (i, j) = (fx.floor(), fy.floor());
        if i < 0.0
            || j < 0.0
            || i + 1.0 >= self.field.width as f64
            || j + 1.0 >= self.field.height as f64
        {
            return None;
        }
        let (u, v) = (fx - i, fy - j);
        let (i, j) = (i as usize, j as usize);
        let d = |a, b| self.field.at(i + a, j + b);
        let (d00, d10, d01, d11) = (d(0, 0), d(1, 0), d(0, 1), d(1, 1));
        let value =
            d00 * (1.0 - u) * (1.0 - v) + d10 * u * (1.0 - v) + d01 * (1.0 - u) * v + d11 * u * v;
        let gx = ((d10 - d00) * (1.0 - v) + (d11 - d01) * v) / r;
        let gy = ((d01 - d00) * (1.0 - u) + (d11 - d10) * u) / r;
        Some((value, [gx, gy]))
    }

    /// Fits `scan` (of a scanner mounted as `spec` says) to the map from
    /// `guess`: at most 20 Gauss–Newton steps on the inliers' distances.
    /// `None` when too few beams fit.
    pub fn refine(&self, guess: Pose2, spec: &LidarSpec, scan: &Scan) -> Option<Fit> {
        let sensor = spec.sensor_pose(Pose2::new(0.0, 0.0, 0.0));
        let ends: Vec<[f64; 2]> = scan
            .ranges_m
            .iter()
            .enumerate()
            .filter(|(_, &r)| r > spec.min_range_m && r < NEAR_M.min(spec.max_range_m))
            .map(|(k, &r)| {
                let a = sensor.yaw_rad + scan.angle_min_rad + k as f64 * scan.angle_step_rad;
                [sensor.x_m + r * a.cos(), sensor.y_m + r * a.sin()]
            })
            .collect();
        let mut pose = guess;
        let mut fit = None;
        for _ in 0..20 {
            let (s, c) = pose.yaw_rad.sin_cos();
            let (mut h, mut g) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
            let (mut sq, mut n) = (0.0, 0usize);
            for e in &ends {
                let w = [
                    pose.x_m + c * e[0] - s * e[1],
                    pose.y_m + s * e[0] + c * e[1],
                ];
                let Some((d, grad)) = self.distance(w) else {
                    continue;
                };
                if d > INLIER_M {
                    continue;
                }
                // ∂w/∂θ
                let (wx, wy) = (-s * e[0] - c * e[1], c * e[0] - s * e[1]);
                let j = Vector3::new(grad[0], grad[1], grad[0] * wx + grad[1] * wy);
                h += j * j.transpose();
                g += j * d;
                sq += d * d;
                n += 1;
            }
            if n < MIN_INLIERS {
                return None;
            }
            fit = Some(Fit {
                pose,
                rms_m: (sq / n as f64).sqrt(),
                inliers: n,
            });
            let step = (h + Matrix3::identity() * 1e-6).lu().solve(&(-g))?;
            pose = Pose2::new(
                pose.x_m + step[0],
                pose.y_m + step[1],
                pose.yaw_rad + step[2],
            );
            if step[0].hypot(step[1]) < 1e-4 && step[2].abs() < 1e-4 {
                break;
            }
        }
        fit
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use uvbot_map::Occupancy;

    /// A 4 × 3 m room with a 0.6 × 0.4 m cabinet, as wall segments.
    fn walls() -> Vec<[[f64; 2]; 2]> {
        let mut w = Vec::new();
        let mut poly = |p: &[[f64; 2]]| {
            for k in 0..p.len() {
                w.push([p[k], p[(k + 1) % p.len()]]);
            }
        };
        poly(&[
            [0.013, 0.021],
            [4.013, 0.021],
            [4.013, 3.021],
            [0.013, 3.021],
        ]);
        poly(&[[2.5, 2.0], [3.1, 2.0], [3.1, 2.4], [2.5, 2.4]]);
        w
    }

    /// The 5 cm map of `walls` (every cell a wall passes through occupied).
    fn map_of(walls: &[[[f64; 2]; 2]]) -> GridMap {
        let r = 0.05;
        let mut map = GridMap::new(r, [-0.2, -0.2], 90, 70, Occupancy::Free);
        for [a, b] in walls {
            let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.005).ceil() as usize;
            for k in 0..=n {
                let u = k as f64 / n as f64;
                let (x, y) = (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]));
                let (i, j) = map.cell_of(x, y).unwrap();
                map.cells[j * map.width + i] = Occupancy::Occupied;
            }
        }
        map
    }

    /// A scan from `chassis` against `walls`, range noise σ 1 cm.
    fn scan(
        walls: &[[[f64; 2]; 2]],
        spec: &LidarSpec,
        chassis: Pose2,
        rng: &mut ChaCha8Rng,
    ) -> Scan {
        let s = spec.sensor_pose(chassis);
        let ranges_m = (0..spec.beams())
            .map(|k| {
                let a = s.yaw_rad - 0.5 * spec.fov_rad + k as f64 * spec.step_rad;
                let d = [a.cos(), a.sin()];
                let t = walls
                    .iter()
                    .filter_map(|[p, q]| {
                        let e = [q[0] - p[0], q[1] - p[1]];
                        let den = d[0] * e[1] - d[1] * e[0];
                        let w = [p[0] - s.x_m, p[1] - s.y_m];
                        let (t, u) = (
                            (w[0] * e[1] - w[1] * e[0]) / den,
                            (w[0] * d[1] - w[1] * d[0]) / den,
                        );
                        (den.abs() > 1e-12 && t > 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
                    })
                    .fold(spec.max_range_m, f64::min);
                let noise: f64 = rng.sample(rand_distr::StandardNormal);
                (t + 0.01 * noise).clamp(spec.min_range_m, spec.max_range_m)
            })
            .collect();
        Scan {
            angle_min_rad: -0.5 * spec.fov_rad,
            angle_step_rad: spec.step_rad,
            ranges_m,
        }
    }

    #[test]
    fn a_guess_centimetres_off_is_fitted_to_within_the_maps_cell_over_many_seeded_poses() {
        let w = walls();
        let matcher = ScanMatcher::new(&map_of(&w));
        let spec = LidarSpec::default();
        let mut errors = Vec::new();
        for case in 0..100u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(case);
            let truth = Pose2::new(
                rng.random_range(0.6..2.0),
                rng.random_range(0.6..2.4),
                rng.random_range(-3.1..3.1),
            );
            let guess = Pose2::new(
                truth.x_m + rng.random_range(-0.07..0.07),
                truth.y_m + rng.random_range(-0.07..0.07),
                truth.yaw_rad + rng.random_range(-0.05..0.05),
            );
            let fit = matcher
                .refine(guess, &spec, &scan(&w, &spec, truth, &mut rng))
                .unwrap();
            let e = (fit.pose.x_m - truth.x_m).hypot(fit.pose.y_m - truth.y_m);
            // the map's cell centres lie up to half a cell from the walls
            assert!(e < 0.025, "case {case}: {e:.3} m off after the fit");
            assert!(
                uvbot_core::wrap_angle(fit.pose.yaw_rad - truth.yaw_rad).abs() < 1f64.to_radians(),
                "case {case}: heading"
            );
            errors.push(e);
        }
        errors.sort_by(f64::total_cmp);
        assert!(errors[50] < 0.02, "median {:.3} m", errors[50]);
    }
}
