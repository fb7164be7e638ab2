//! The 2D laser scanner ([`LidarSpec`]) simulated: cast exactly against
//! the true room's cross-section at the scanner's height, with the
//! datasheet's kind of noise.
//!
//! **Noise model** (per beam, seeded): with probability `p_max_reading` the
//! beam returns nothing (a dark or specular surface) and reads `max_range_m`;
//! else with probability `p_random_reading` it reads a uniform value in
//! `[min_range_m, max_range_m]` (dust, a reflection); else it reads the true
//! range plus Gaussian noise of σ = `sigma_near_m` up to `near_limit_m` and
//! `sigma_far_m` beyond, clamped to the range limits. A beam with no surface
//! within `max_range_m`, or one nearer than `min_range_m`, reads
//! `max_range_m` (no return: consumers treat it as AMCL does).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_core::Pose2;
use uvbot_scene::Scene;
use uvbot_sense::{LidarSpec, Scan};

use crate::Section;

/// The simulated scanner in one room.
pub struct Lidar {
    /// Its figures.
    pub spec: LidarSpec,
    /// The room at its height.
    pub section: Section,
    rng: ChaCha8Rng,
}

impl Lidar {
    /// The scanner in `scene`, its noise drawn from `seed`.
    pub fn new(scene: &Scene, spec: LidarSpec, seed: u64) -> Lidar {
        Lidar {
            section: Section::of(scene, spec.mount_height_m),
            spec,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The scanner's pose for a chassis at `chassis`.
    pub fn sensor_pose(&self, chassis: Pose2) -> Pose2 {
        self.spec.sensor_pose(chassis)
    }

    /// The true range of every beam (no noise, `max_range_m` for none).
    pub fn true_ranges(&self, chassis: Pose2) -> Vec<f64> {
        self.true_ranges_among(chassis, &[])
    }

    /// The true ranges with `people` in the room (their legs' circles at
    /// the scan height, [`legs`]).
    pub fn true_ranges_among(&self, chassis: Pose2, people: &[([f64; 2], f64)]) -> Vec<f64> {
        let static_ranges = self.static_ranges(chassis);
        self.with_people(chassis, &static_ranges, people)
    }

    /// The room's own ranges from a chassis pose (cache them where the
    /// robot stands still).
    pub fn static_ranges(&self, chassis: Pose2) -> Vec<f64> {
        self.ranges_on(&self.section, chassis, self.spec.max_range_m)
    }

    /// The true range of every beam from `chassis` against `section`, no
    /// farther than `reach_m` (`max_range_m` for no return).
    fn ranges_on(&self, section: &Section, chassis: Pose2, reach_m: f64) -> Vec<f64> {
        let p = self.sensor_pose(chassis);
        let s = &self.spec;
        let a0 = -0.5 * s.fov_rad;
        (0..s.beams())
            .map(|k| {
                let a = p.yaw_rad + a0 + k as f64 * s.step_rad;
                match section.cast([p.x_m, p.y_m], a, reach_m) {
                    Some(r) if r >= s.min_range_m => r,
                    _ => s.max_range_m,
                }
            })
            .collect()
    }

    /// `static_ranges` (of this chassis pose) cut short by the people's legs.
    pub fn with_people(
        &self,
        chassis: Pose2,
        static_ranges: &[f64],
        people: &[([f64; 2], f64)],
    ) -> Vec<f64> {
        if people.is_empty() {
            return static_ranges.to_vec();
        }
        let p = self.sensor_pose(chassis);
        let s = &self.spec;
        let a0 = -0.5 * s.fov_rad;
        static_ranges
            .iter()
            .enumerate()
            .map(|(k, &r)| {
                let a = p.yaw_rad + a0 + k as f64 * s.step_rad;
                let d = [a.cos(), a.sin()];
                people
                    .iter()
                    .filter_map(|&(c, rad)| crate::section::cast_circle([p.x_m, p.y_m], d, c, rad))
                    .filter(|t| *t >= s.min_range_m)
                    .fold(r, f64::min)
            })
            .collect()
    }

    /// One noisy scan from a chassis at `chassis`.
    pub fn scan(&mut self, chassis: Pose2) -> Scan {
        let truth = self.true_ranges(chassis);
        self.noisy(&truth)
    }

    /// One noisy scan from `chassis` that reads only what lies within
    /// `reach_m` of the scanner (farther beams read no return): what a
    /// collision monitor needs, cast against the nearby part of the room.
    pub fn scan_near(&mut self, chassis: Pose2, reach_m: f64) -> Scan {
        let p = self.sensor_pose(chassis);
        let near = self.section.near([p.x_m, p.y_m], reach_m);
        let truth = self.ranges_on(&near, chassis, reach_m);
        self.noisy(&truth)
    }

    /// One noisy scan of given true ranges.
    pub fn noisy(&mut self, truth: &[f64]) -> Scan {
        let s = self.spec;
        // one uniform and one normal (Ziggurat, rand_distr) per beam; the
        // spurious reading's range drawn only when there is one
        let ranges_m = truth
            .iter()
            .map(|&r| {
                let u: f64 = self.rng.random();
                let g: f64 = self.rng.sample(rand_distr::StandardNormal);
                if u < s.p_max_reading || r >= s.max_range_m {
                    s.max_range_m
                } else if u < s.p_max_reading + s.p_random_reading {
                    let v: f64 = self.rng.random();
                    s.min_range_m + v * (s.max_range_m - s.min_range_m)
                } else {
                    let sigma = if r <= s.near_limit_m {
                        s.sigma_near_m
                    } else {
                        s.sigma_far_m
                    };
                    (r + sigma * g).clamp(s.min_range_m, s.max_range_m)
                }
            })
            .collect();
        Scan {
            angle_min_rad: -0.5 * s.fov_rad,
            angle_step_rad: s.step_rad,
            ranges_m,
        }
    }
}

/// A person's legs at the scan height: two circles of radius 6 cm, 20 cm
/// apart across the walking direction `heading_rad` (a standing adult's
/// shins, as leg detectors on 2D scanners model them).
pub fn legs(position_m: [f64; 2], heading_rad: f64) -> [([f64; 2], f64); 2] {
    let (s, c) = heading_rad.sin_cos();
    let (ox, oy) = (-0.1 * s, 0.1 * c);
    [
        ([position_m[0] + ox, position_m[1] + oy], 0.06),
        ([position_m[0] - ox, position_m[1] - oy], 0.06),
    ]
}
