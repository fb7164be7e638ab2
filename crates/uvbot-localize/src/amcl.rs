//! Adaptive Monte Carlo localization on a grid map, after nav2_amcl: the
//! "diff" motion model, the likelihood-field sensor model on the map's exact
//! distance field, KLD-sampling, low-variance resampling and the
//! α_slow / α_fast recovery by random particles. Every parameter carries
//! nav2's name and default.
//!
//! **Sensor model** (nav2's `LikelihoodFieldModel`): for each of `max_beams`
//! beams spread over the scan, skipping readings at or beyond the maximum
//! range, the end point's distance `d` to the nearest obstacle gives
//! `pz = z_hit · exp(−d² / 2σ_hit²) + z_rand / range_max`, and the particle's
//! weight is multiplied by `1 + Σ pz³` (nav2's sum of cubes).
//!
//! **KLD-sampling** (Fox 2003): after resampling, `n = (k − 1)/(2ε) ·
//! (1 − 2/(9(k − 1)) + √(2/(9(k − 1))) · z)³` particles for `k` occupied
//! histogram bins (0.5 m × 0.5 m × 10°), within `[min_particles,
//! max_particles]`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use uvbot_core::{wrap_angle as wrap, Pose2};
use uvbot_map::{DistanceField, GridMap};
use uvbot_sense::{normal as gauss, normal_pair as gauss2};

/// nav2_amcl's parameters used here, with its defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AmclSettings {
    /// `min_particles`. Default 500.
    pub min_particles: usize,
    /// `max_particles`. Default 2000.
    pub max_particles: usize,
    /// `pf_err`: KLD's ε. Default 0.05.
    pub pf_err: f64,
    /// `pf_z`: the standard normal quantile of KLD's 1 − δ. Default 0.99 → 2.326.
    pub pf_z: f64,
    /// `alpha1`…`alpha4` of the diff motion model. Default 0.2 each.
    pub alpha: [f64; 4],
    /// `max_beams`. Default 60.
    pub max_beams: usize,
    /// `z_hit`. Default 0.5.
    pub z_hit: f64,
    /// `z_rand`. Default 0.5.
    pub z_rand: f64,
    /// `sigma_hit`, m. Default 0.2.
    pub sigma_hit: f64,
    /// `laser_max_range`, m. Default 30 (the scanner's).
    pub laser_max_range: f64,
    /// `recovery_alpha_slow`. Default 0 (nav2's: recovery off; 0.001 is the
    /// value ROS suggests to turn it on).
    pub recovery_alpha_slow: f64,
    /// `recovery_alpha_fast`. Default 0 (nav2's; 0.1 to turn it on).
    pub recovery_alpha_fast: f64,
    /// `update_min_d`, m. Default 0.25.
    pub update_min_d: f64,
    /// `update_min_a`, rad. Default 0.2.
    pub update_min_a: f64,
    /// Standard deviation of the position above which the filter calls
    /// itself lost, m. Default 0.5 (uvbot's choice).
    pub lost_sigma_m: f64,
}

impl Default for AmclSettings {
    fn default() -> Self {
        AmclSettings {
            min_particles: 500,
            max_particles: 2000,
            pf_err: 0.05,
            pf_z: 0.99,
            alpha: [0.2; 4],
            max_beams: 60,
            z_hit: 0.5,
            z_rand: 0.5,
            sigma_hit: 0.2,
            laser_max_range: 30.0,
            recovery_alpha_slow: 0.0,
            recovery_alpha_fast: 0.0,
            update_min_d: 0.25,
            update_min_a: 0.2,
            lost_sigma_m: 0.5,
        }
    }
}

impl AmclSettings {
    /// What uvbot runs AMCL with, on real logs and on its simulated robot
    /// alike: nav2's defaults but for the motion model's `alpha1`…`alpha4`,
    /// 0.002 each, and the beam model's `z_hit` 0.8, `z_rand` 0.2,
    /// `sigma_hit` 0.1 m. The α state the odometry's error: nav2's 0.2
    /// describe a worn base between updates 0.25 m apart; the logs' scans are
    /// up to 1.5 m and 0.9 rad apart (0.2 would mean a 26° heading σ per
    /// metre, and the filter diverges), and the odometry has known figures
    /// (≈ 1 cm and 0.6° per metre). Chosen on three of the six real logs of
    /// `data/lidar/` (aces, csail, freiburg-101: the worst ATE over seeds 1–3
    /// on a grid of `z_hit` 0.8–0.95, 60 or 120 beams, `sigma_hit` 0.1 or
    /// 0.2, α 0.002 or 0.005) and checked on the other three, never tuned on
    /// (BENCHMARKS.md).
    pub fn tuned() -> Self {
        AmclSettings {
            alpha: [0.002; 4],
            z_hit: 0.8,
            z_rand: 0.2,
            sigma_hit: 0.1,
            ..AmclSettings::default()
        }
    }
}

/// The standard normal quantile at probability `p` (Acklam's rational
/// approximation, relative error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// KLD-sampling's particle count for `k` occupied bins (before the
/// `[min, max]` clamp).
pub fn kld_limit(k: usize, pf_err: f64, pf_z: f64) -> f64 {
    if k <= 1 {
        return 0.0;
    }
    let km1 = (k - 1) as f64;
    let a = 2.0 / (9.0 * km1);
    let z = normal_quantile(pf_z);
    km1 / (2.0 * pf_err) * (1.0 - a + a.sqrt() * z).powi(3)
}

/// Low-variance (systematic) resampling: `n` indices drawn with one random
/// offset, in proportion to `weights` (which need not be normalised).
pub fn low_variance_resample(weights: &[f64], n: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let total: f64 = weights.iter().sum();
    let step = total / n as f64;
    let mut u = rng.random::<f64>() * step;
    let (mut i, mut acc) = (0usize, weights.first().copied().unwrap_or(0.0));
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        while u > acc && i + 1 < weights.len() {
            i += 1;
            acc += weights[i];
        }
        out.push(i);
        u += step;
    }
    out
}

/// The likelihood-field weight factor of one scan for a sensor at
/// `[x, y, yaw]`: `1 + Σ pz³` over the used beams.
pub fn scan_likelihood(
    s: &AmclSettings,
    map: &GridMap,
    field: &DistanceField,
    sensor: Pose2,
    angle_min: f64,
    angle_step: f64,
    ranges: &[f64],
) -> f64 {
    let denom = 2.0 * s.sigma_hit * s.sigma_hit;
    let stride = (ranges.len() / s.max_beams.max(1)).max(1);
    let mut p = 1.0;
    for k in (0..ranges.len()).step_by(stride) {
        let r = ranges[k];
        if r >= s.laser_max_range || !r.is_finite() {
            continue;
        }
        let a = sensor.yaw_rad + angle_min + k as f64 * angle_step;
        let (x, y) = (sensor.x_m + r * a.cos(), sensor.y_m + r * a.sin());
        let d = match map.cell_of(x, y) {
            Some((i, j)) => field.at(i, j),
            None => s.laser_max_range,
        };
        let pz = s.z_hit * (-(d * d) / denom).exp() + s.z_rand / s.laser_max_range;
        p += pz * pz * pz;
    }
    p
}

/// Whether the filter trusts its estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum AmclStatus {
    /// The particles agree within `lost_sigma_m`.
    Tracking,
    /// They are spread wider: the pose is not known.
    Lost,
}

/// The particle filter.
pub struct Amcl {
    /// Its parameters.
    pub settings: AmclSettings,
    /// Particles: pose `[x, y, θ]` of the chassis and weight (normalised).
    pub particles: Vec<(Pose2, f64)>,
    /// The sensor ahead of the chassis centre, m.
    pub sensor_forward_m: f64,
    map: GridMap,
    /// `pz³` of every cell (the likelihood field, precomputed).
    cubes: Vec<f32>,
    /// `pz³` of an end point off the map (at `laser_max_range` from anything).
    far_cube: f64,
    free: Vec<[f64; 2]>,
    last_odom: Option<Pose2>,
    w_slow: f64,
    w_fast: f64,
    rng: ChaCha8Rng,
}

impl Amcl {
    fn with(settings: AmclSettings, map: &GridMap, sensor_forward_m: f64, seed: u64) -> Amcl {
        let free = (0..map.height)
            .flat_map(|j| (0..map.width).map(move |i| (i, j)))
            .filter(|&(i, j)| map.is_free(i, j))
            .map(|(i, j)| map.center(i, j))
            .collect();
        Amcl {
            settings,
            particles: Vec::new(),
            sensor_forward_m,
            far_cube: {
                let (r, sd) = (settings.laser_max_range, settings.sigma_hit);
                let pz = settings.z_hit * (-(r * r) / (2.0 * sd * sd)).exp() + settings.z_rand / r;
                pz * pz * pz
            },
            cubes: {
                let field = DistanceField::to_occupied(map);
                let denom = 2.0 * settings.sigma_hit * settings.sigma_hit;
                (0..map.height)
                    .flat_map(|j| (0..map.width).map(move |i| (i, j)))
                    .map(|(i, j)| {
                        let d = field.at(i, j);
                        let pz = settings.z_hit * (-(d * d) / denom).exp()
                            + settings.z_rand / settings.laser_max_range;
                        (pz * pz * pz) as f32
                    })
                    .collect()
            },
            map: map.clone(),
            free,
            last_odom: None,
            w_slow: 0.0,
            w_fast: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Tracking from a known pose: `max_particles` drawn around it with
    /// standard deviations `sigma = [σ_x, σ_y, σ_θ]`.
    pub fn at_pose(
        settings: AmclSettings,
        map: &GridMap,
        sensor_forward_m: f64,
        pose: Pose2,
        sigma: [f64; 3],
        seed: u64,
    ) -> Amcl {
        let mut a = Amcl::with(settings, map, sensor_forward_m, seed);
        a.reset_at(pose, sigma);
        a
    }

    /// Starts tracking again from `pose`: every particle redrawn around it
    /// with standard deviations `sigma` (a pose fixed otherwise, e.g. by a
    /// scan fitted to the map).
    pub fn reset_at(&mut self, pose: Pose2, sigma: [f64; 3]) {
        let n = self.settings.max_particles;
        self.particles = (0..n)
            .map(|_| {
                let g = [
                    gauss(&mut self.rng),
                    gauss(&mut self.rng),
                    gauss(&mut self.rng),
                ];
                (
                    Pose2::new(
                        pose.x_m + sigma[0] * g[0],
                        pose.y_m + sigma[1] * g[1],
                        wrap(pose.yaw_rad + sigma[2] * g[2]),
                    ),
                    1.0 / n as f64,
                )
            })
            .collect();
    }

    /// Moves every particle by the rigid motion `by` of the map frame
    /// (`p ↦ by ∘ p`): the cloud keeps its spread, its mean goes where a
    /// pose fixed otherwise (a scan fitted to the map) says it is.
    pub fn shift(&mut self, by: Pose2) {
        for (p, _) in &mut self.particles {
            let q = by.compose(p);
            *p = Pose2::new(q.x_m, q.y_m, wrap(q.yaw_rad));
        }
    }

    /// Global localization: `max_particles` spread uniformly over the free
    /// cells, headings uniform.
    pub fn global(settings: AmclSettings, map: &GridMap, sensor_forward_m: f64, seed: u64) -> Amcl {
        let mut a = Amcl::with(settings, map, sensor_forward_m, seed);
        let n = settings.max_particles;
        a.particles = (0..n).map(|_| (a.random_pose(), 1.0 / n as f64)).collect();
        a
    }

    /// A pose drawn uniformly over the free cells (over the whole map when
    /// it has none: nothing is known free, so anywhere is as likely).
    fn random_pose(&mut self) -> Pose2 {
        let r = self.map.resolution_m;
        let c = if self.free.is_empty() {
            let (w, h) = (self.map.width as f64, self.map.height as f64);
            let o = self.map.origin_m;
            [
                o[0] + (self.rng.random::<f64>() * w).floor() * r + 0.5 * r,
                o[1] + (self.rng.random::<f64>() * h).floor() * r + 0.5 * r,
            ]
        } else {
            self.free[self.rng.random_range(0..self.free.len())]
        };
        Pose2::new(
            c[0] + (self.rng.random::<f64>() - 0.5) * r,
            c[1] + (self.rng.random::<f64>() - 0.5) * r,
            self.rng
                .random_range(-std::f64::consts::PI..std::f64::consts::PI),
        )
    }

    /// One filter cycle on the odometry pose and a scan (`angle_min`,
    /// `angle_step`, ranges of a sensor `sensor_forward_m` ahead): skipped,
    /// returning `false`, until the odometry has moved `update_min_d` or
    /// turned `update_min_a` since the last cycle.
    pub fn update(&mut self, odom: Pose2, angle_min: f64, angle_step: f64, ranges: &[f64]) -> bool {
        let s = self.settings;
        let Some(last) = self.last_odom else {
            self.last_odom = Some(odom);
            self.weigh_and_resample(angle_min, angle_step, ranges);
            return true;
        };
        let (dx, dy) = (odom.x_m - last.x_m, odom.y_m - last.y_m);
        let trans = dx.hypot(dy);
        let dth = wrap(odom.yaw_rad - last.yaw_rad);
        if trans < s.update_min_d && dth.abs() < s.update_min_a {
            return false;
        }
        self.last_odom = Some(odom);
        // nav2's diff model: rot1, trans, rot2 each with its noise
        let rot1 = if trans < 0.01 {
            0.0
        } else {
            wrap(dy.atan2(dx) - last.yaw_rad)
        };
        let rot2 = wrap(dth - rot1);
        // a backward step turns rot1 by π: take the smaller turn, as nav2 does
        let small = |a: f64| a.abs().min((std::f64::consts::PI - a.abs()).abs());
        let [a1, a2, a3, a4] = s.alpha;
        let (r1s, r2s) = (small(rot1), small(rot2));
        let sd_r1 = (a1 * r1s * r1s + a2 * trans * trans).sqrt();
        let sd_t = (a3 * trans * trans + a4 * (r1s * r1s + r2s * r2s)).sqrt();
        let sd_r2 = (a1 * r2s * r2s + a2 * trans * trans).sqrt();
        for k in 0..self.particles.len() {
            let (g0, g1) = gauss2(&mut self.rng);
            let g = [g0, g1, gauss2(&mut self.rng).0];
            let p = &mut self.particles[k].0;
            let r1 = rot1 - sd_r1 * g[0];
            let t = trans - sd_t * g[1];
            let r2 = rot2 - sd_r2 * g[2];
            p.x_m += t * (p.yaw_rad + r1).cos();
            p.y_m += t * (p.yaw_rad + r1).sin();
            p.yaw_rad = wrap(p.yaw_rad + r1 + r2);
        }
        self.weigh_and_resample(angle_min, angle_step, ranges);
        true
    }

    /// The scan's used beams in the sensor frame: end points `(r cos a, r sin a)`.
    fn beam_ends(&self, angle_min: f64, angle_step: f64, ranges: &[f64]) -> Vec<[f64; 2]> {
        let s = &self.settings;
        let stride = (ranges.len() / s.max_beams.max(1)).max(1);
        (0..ranges.len())
            .step_by(stride)
            .filter(|&k| ranges[k] < s.laser_max_range && ranges[k].is_finite())
            .map(|k| {
                let a = angle_min + k as f64 * angle_step;
                [ranges[k] * a.cos(), ranges[k] * a.sin()]
            })
            .collect()
    }

    /// [`scan_likelihood`] for a chassis pose, with the beams' end points
    /// precomputed and `pz³` looked up per cell (the same value).
    pub fn likelihood(&self, chassis: Pose2, ends: &[[f64; 2]]) -> f64 {
        let (sn, cs) = chassis.yaw_rad.sin_cos();
        let f = self.sensor_forward_m;
        let m = &self.map;
        let inv = 1.0 / m.resolution_m;
        // the sensor in cell units, from the map's corner
        let sx = (chassis.x_m + f * cs - m.origin_m[0]) * inv;
        let sy = (chassis.y_m + f * sn - m.origin_m[1]) * inv;
        let (cs, sn) = (cs * inv, sn * inv);
        let (w, h) = (m.width as f64, m.height as f64);
        let mut p = 1.0;
        for e in ends {
            let x = sx + cs * e[0] - sn * e[1];
            let y = sy + sn * e[0] + cs * e[1];
            // non-negative, so truncation is the floor
            p += if x >= 0.0 && y >= 0.0 && x < w && y < h {
                f64::from(self.cubes[y as usize * m.width + x as usize])
            } else {
                self.far_cube
            };
        }
        p
    }

    fn weigh_and_resample(&mut self, angle_min: f64, angle_step: f64, ranges: &[f64]) {
        let s = self.settings;
        let ends = self.beam_ends(angle_min, angle_step, ranges);
        let mut total = 0.0;
        for k in 0..self.particles.len() {
            let l = self.likelihood(self.particles[k].0, &ends);
            let w = &mut self.particles[k].1;
            *w *= l;
            total += *w;
        }
        if total.is_nan() || total <= 0.0 {
            let n = self.particles.len() as f64;
            self.particles.iter_mut().for_each(|(_, w)| *w = 1.0 / n);
            return;
        }
        let w_avg = total / self.particles.len() as f64;
        for (_, w) in &mut self.particles {
            *w /= total;
        }
        self.w_slow += if self.w_slow == 0.0 {
            w_avg
        } else {
            s.recovery_alpha_slow * (w_avg - self.w_slow)
        };
        self.w_fast += if self.w_fast == 0.0 {
            w_avg
        } else {
            s.recovery_alpha_fast * (w_avg - self.w_fast)
        };
        let w_diff = (1.0 - self.w_fast / self.w_slow).max(0.0);
        // KLD-sampling: draw until the occupied bins' bound is met
        let weights: Vec<f64> = self.particles.iter().map(|p| p.1).collect();
        let mut order = low_variance_resample(&weights, s.max_particles, &mut self.rng);
        // systematic resampling yields the indices in order: draw them in a
        // random order, or stopping at the KLD bound keeps only the first
        rand::seq::SliceRandom::shuffle(order.as_mut_slice(), &mut self.rng);
        let mut bins = std::collections::HashSet::new();
        let mut next = Vec::with_capacity(s.max_particles);
        let mut limit = s.min_particles as f64;
        for &i in &order {
            let pose = if w_diff > 0.0 && self.rng.random::<f64>() < w_diff {
                self.random_pose()
            } else {
                self.particles[i].0
            };
            let new_bin = bins.insert((
                (pose.x_m / 0.5).floor() as i64,
                (pose.y_m / 0.5).floor() as i64,
                (pose.yaw_rad / 10f64.to_radians()).floor() as i64,
            ));
            next.push(pose);
            if new_bin {
                limit = kld_limit(bins.len(), s.pf_err, s.pf_z)
                    .clamp(s.min_particles as f64, s.max_particles as f64);
            }
            if next.len() as f64 >= limit {
                break;
            }
        }
        let n = next.len() as f64;
        self.particles = next.into_iter().map(|p| (p, 1.0 / n)).collect();
    }

    /// The weighted mean pose (circular mean of the headings), its 3 × 3
    /// covariance (row-major) and the status.
    pub fn estimate(&self) -> (Pose2, [f64; 9], AmclStatus) {
        let (mut m, mut sc, mut cc) = ([0.0; 2], 0.0, 0.0);
        for (p, w) in &self.particles {
            m[0] += w * p.x_m;
            m[1] += w * p.y_m;
            sc += w * p.yaw_rad.sin();
            cc += w * p.yaw_rad.cos();
        }
        let th = sc.atan2(cc);
        let mut cov = [0.0; 9];
        for (p, w) in &self.particles {
            let e = [p.x_m - m[0], p.y_m - m[1], wrap(p.yaw_rad - th)];
            for r in 0..3 {
                for c in 0..3 {
                    cov[3 * r + c] += w * e[r] * e[c];
                }
            }
        }
        let sigma = (cov[0] + cov[4]).sqrt();
        let status = if sigma > self.settings.lost_sigma_m {
            AmclStatus::Lost
        } else {
            AmclStatus::Tracking
        };
        (Pose2::new(m[0], m[1], th), cov, status)
    }
}
