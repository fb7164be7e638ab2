//! The collision monitor: the last line between the chassis and what it
//! would hit, on the scanners' readings alone (after nav2's
//! `collision_monitor` in its "stop" mode). The planner and the tracking
//! controller work on the robot's *estimate* of its pose, which is a few
//! centimetres off the truth; the scanners measure what is around the
//! chassis directly, whatever the estimate says. A control step whose
//! footprint (at its end, and halfway, so a turn's corners are swept) would
//! hold [`MonitorSettings::min_points`] readings is not driven: the robot
//! halts, and its leg ends there.
//!
//! The readings are filtered first (a median over each run of
//! [`MonitorSettings::median_beams`] neighbouring beams, as `laser_filters`
//! does: it halves the range noise and drops a lone spurious return) and
//! kept in the odometry frame until the chassis has moved on from where they were taken:
//! the front scanner sits 5 cm inside the chassis' front edge and reads
//! nothing nearer than 10 cm, so a wall straight ahead leaves its view
//! before it reaches the bumper, and is remembered.
//!
//! What it cannot see, it cannot stop for: objects that do not reach the
//! scan plane (a chair seat over thin legs, a table top), and an 8 cm gap
//! on each side of the chassis' middle between the two scanners' fields.
//! Those stay with the planner's clearance.

use std::collections::VecDeque;

use uvbot_core::Pose2;
use uvbot_map::Footprint;
use uvbot_sense::{LidarSpec, Scan};

/// The monitor's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorSettings {
    /// Readings inside a step's footprint (grown by `margin_m`) that halt
    /// it. Default 2.
    pub min_points: usize,
    /// How much the footprint is grown for the test, m. Default 0.01: the
    /// scanners' 1 cm range noise (0.56 cm after the median) would hide a
    /// corner a few millimetres into a wall among readings just outside.
    pub margin_m: f64,
    /// Beams per median window (odd). Default 5.
    pub median_beams: usize,
    /// A scan is forgotten once the chassis has moved this far from where
    /// it was taken, m. Default 0.25 (the blind zone ahead of the front
    /// scanner is 5 cm deep; odometry drifts well under 1 cm over it).
    pub memory_m: f64,
    /// … or turned this far, rad. Default 30°.
    pub memory_rad: f64,
    /// … and at most this many scans are kept. Default 60.
    pub memory_scans: usize,
    /// Readings farther than this from the chassis centre are dropped
    /// (nothing so far can be reached in one step), m. Default 1.5.
    pub range_m: f64,
}

impl Default for MonitorSettings {
    fn default() -> Self {
        MonitorSettings {
            min_points: 2,
            margin_m: 0.01,
            median_beams: 5,
            memory_m: 0.25,
            memory_rad: 30f64.to_radians(),
            memory_scans: 60,
            range_m: 1.5,
        }
    }
}

/// How much deeper a step may take the footprint among readings already
/// inside it, m (their noise from scan to scan, not an approach).
const DEPTH_SLACK_M: f64 = 0.002;

/// The monitor of one robot.
pub struct CollisionMonitor {
    footprint: Footprint,
    settings: MonitorSettings,
    /// Recent readings, in the odometry frame, newest last, each scan's
    /// with the odometry pose it was taken at.
    recent: VecDeque<(Pose2, Vec<[f64; 2]>)>,
    halts: usize,
}

impl CollisionMonitor {
    /// A monitor for a chassis of `footprint`.
    pub fn new(footprint: Footprint, settings: MonitorSettings) -> Self {
        CollisionMonitor {
            footprint,
            settings,
            recent: VecDeque::new(),
            halts: 0,
        }
    }

    /// Takes in one scan of a scanner mounted as `spec` says, taken with
    /// the chassis at `odom` (its odometry pose).
    pub fn observe(&mut self, odom: Pose2, spec: &LidarSpec, scan: &Scan) {
        let sensor = spec.sensor_pose(Pose2::new(0.0, 0.0, 0.0));
        let ranges = median(&scan.ranges_m, self.settings.median_beams);
        let (so, co) = odom.yaw_rad.sin_cos();
        let points = ranges
            .iter()
            .enumerate()
            .filter(|(_, &r)| r > spec.min_range_m && r < spec.max_range_m)
            .filter_map(|(k, &r)| {
                let a = sensor.yaw_rad + scan.angle_min_rad + k as f64 * scan.angle_step_rad;
                let (x, y) = (sensor.x_m + r * a.cos(), sensor.y_m + r * a.sin());
                (x.hypot(y) <= self.settings.range_m)
                    .then_some([odom.x_m + co * x - so * y, odom.y_m + so * x + co * y])
            })
            .collect();
        let m = &self.settings;
        self.recent.retain(|(at, _)| {
            let d = at.between(&odom);
            d.x_m.hypot(d.y_m) <= m.memory_m && d.yaw_rad.abs() <= m.memory_rad
        });
        self.recent.push_back((odom, points));
        while self.recent.len() > m.memory_scans.max(1) {
            self.recent.pop_front();
        }
    }

    /// Whether the step `motion` (in the chassis frame) from `odom` may be
    /// driven: it may not take the footprint (grown by the margin) deeper
    /// into the readings than it is now, halfway or at its end, once
    /// `min_points` of them are inside (a step away from what is near is
    /// always allowed). Counts a halt when it may not.
    pub fn allows(&mut self, odom: Pose2, motion: &Pose2) -> bool {
        let end = odom.compose(motion);
        let half = odom.compose(&Pose2::new(
            0.5 * motion.x_m,
            0.5 * motion.y_m,
            0.5 * motion.yaw_rad,
        ));
        // nothing farther than the half diagonal and the step can be inside
        let (hl, hw) = self.half_sides();
        let reach = hl.hypot(hw) + motion.x_m.hypot(motion.y_m);
        let near: Vec<[f64; 2]> = self
            .recent
            .iter()
            .flat_map(|(_, points)| points)
            .filter(|q| (q[0] - odom.x_m).powi(2) + (q[1] - odom.y_m).powi(2) <= reach * reach)
            .copied()
            .collect();
        let now = self.depth_m(odom, &near);
        let ok = [half, end]
            .iter()
            .all(|p| self.depth_m(*p, &near) <= now + DEPTH_SLACK_M);
        self.halts += usize::from(!ok);
        ok
    }

    /// Half the grown footprint's length and width, m.
    fn half_sides(&self) -> (f64, f64) {
        let g = self.settings.margin_m.max(0.0);
        (
            0.5 * self.footprint.length_m + g,
            0.5 * self.footprint.width_m + g,
        )
    }

    /// How deep the `min_points`-th deepest of `points` lies inside the
    /// grown footprint at `pose`, m (0: fewer are inside).
    fn depth_m(&self, pose: Pose2, points: &[[f64; 2]]) -> f64 {
        let (hl, hw) = self.half_sides();
        let (s, c) = pose.yaw_rad.sin_cos();
        let mut depths: Vec<f64> = points
            .iter()
            .map(|q| {
                let (dx, dy) = (q[0] - pose.x_m, q[1] - pose.y_m);
                (hl - (c * dx + s * dy).abs()).min(hw - (-s * dx + c * dy).abs())
            })
            .filter(|d| *d > 0.0)
            .collect();
        let k = self.settings.min_points.max(1);
        if depths.len() < k {
            return 0.0;
        }
        depths.select_nth_unstable_by(k - 1, |a, b| b.total_cmp(a));
        depths[k - 1]
    }

    /// How far from the chassis centre readings matter, m (a scanner need
    /// read no farther than this and its mounting offset).
    pub fn range_m(&self) -> f64 {
        self.settings.range_m
    }

    /// Forgets what it saw (the robot is far from everything: the next
    /// readings it needs will be fresh).
    pub fn forget(&mut self) {
        self.recent.clear();
    }

    /// Steps refused so far.
    pub fn halts(&self) -> usize {
        self.halts
    }
}

/// Each range replaced by the median of the `window` beams centred on it
/// (fewer at the scan's ends); no-return readings take part as they are.
fn median(ranges: &[f64], window: usize) -> Vec<f64> {
    let h = window / 2;
    let mut buf = Vec::with_capacity(window);
    (0..ranges.len())
        .map(|k| {
            buf.clear();
            buf.extend_from_slice(&ranges[k.saturating_sub(h)..(k + h + 1).min(ranges.len())]);
            buf.sort_by(f64::total_cmp);
            buf[buf.len() / 2]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn median_drops_a_lone_spike_and_keeps_an_edge() {
        let r = [1.0, 1.0, 0.2, 1.0, 1.0, 2.0, 2.0, 2.0];
        let m = median(&r, 3);
        assert_eq!(m[2], 1.0);
        assert_eq!(m[5], 2.0);
        assert_eq!(m[4], 1.0);
    }

    /// A test world: wall segments and poles, sampled every 2 mm for the
    /// independent contact check.
    struct World {
        walls: Vec<[[f64; 2]; 2]>,
        poles: Vec<([f64; 2], f64)>,
    }

    impl World {
        /// The exact range of a ray (no return: `None`).
        fn cast(&self, o: [f64; 2], a: f64) -> Option<f64> {
            let d = [a.cos(), a.sin()];
            let mut best: Option<f64> = None;
            let mut keep = |t: f64| {
                if t > 0.0 && best.is_none_or(|b| t < b) {
                    best = Some(t);
                }
            };
            for [p, q] in &self.walls {
                let e = [q[0] - p[0], q[1] - p[1]];
                let den = d[0] * e[1] - d[1] * e[0];
                if den.abs() < 1e-12 {
                    continue;
                }
                let w = [p[0] - o[0], p[1] - o[1]];
                let (t, u) = (
                    (w[0] * e[1] - w[1] * e[0]) / den,
                    (w[0] * d[1] - w[1] * d[0]) / den,
                );
                if (0.0..=1.0).contains(&u) {
                    keep(t);
                }
            }
            for &(c, r) in &self.poles {
                let w = [o[0] - c[0], o[1] - c[1]];
                let b = w[0] * d[0] + w[1] * d[1];
                let disc = b * b - (w[0] * w[0] + w[1] * w[1] - r * r);
                if disc >= 0.0 {
                    keep(-b - disc.sqrt());
                }
            }
            best
        }

        /// A noisy scan (σ 1 cm, a spurious reading in 500) of `spec` on a chassis at `p`.
        fn scan(&self, spec: &LidarSpec, p: Pose2, rng: &mut ChaCha8Rng) -> Scan {
            let s = spec.sensor_pose(p);
            let ranges_m = (0..spec.beams())
                .map(|k| {
                    let a = s.yaw_rad - 0.5 * spec.fov_rad + k as f64 * spec.step_rad;
                    let noise: f64 = rng.sample(rand_distr::StandardNormal);
                    match self.cast([s.x_m, s.y_m], a) {
                        _ if rng.random::<f64>() < 0.002 => rng.random_range(0.1..3.0),
                        Some(r) if r >= spec.min_range_m => {
                            (r + 0.01 * noise).max(spec.min_range_m)
                        }
                        _ => spec.max_range_m,
                    }
                })
                .collect();
            Scan {
                angle_min_rad: -0.5 * spec.fov_rad,
                angle_step_rad: spec.step_rad,
                ranges_m,
            }
        }

        /// The samples of every obstacle's outline.
        fn samples(&self) -> Vec<[f64; 2]> {
            let mut out = Vec::new();
            for [p, q] in &self.walls {
                let n = ((q[0] - p[0]).hypot(q[1] - p[1]) / 0.002).ceil() as usize;
                out.extend((0..=n).map(|k| {
                    let u = k as f64 / n as f64;
                    [p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1])]
                }));
            }
            for &(c, r) in &self.poles {
                out.extend((0..64).map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / 64.0;
                    [c[0] + r * a.cos(), c[1] + r * a.sin()]
                }));
            }
            out
        }
    }

    /// How far the chassis at `p` is from the nearest sample (negative:
    /// a sample inside it, by how much).
    fn gap(f: &Footprint, p: Pose2, samples: &[[f64; 2]]) -> f64 {
        let (s, c) = p.yaw_rad.sin_cos();
        let (hl, hw) = (0.5 * f.length_m, 0.5 * f.width_m);
        samples
            .iter()
            .map(|q| {
                let (dx, dy) = (q[0] - p.x_m, q[1] - p.y_m);
                let (u, v) = ((c * dx + s * dy).abs() - hl, (-s * dx + c * dy).abs() - hw);
                if u < 0.0 && v < 0.0 {
                    u.max(v)
                } else {
                    u.max(0.0).hypot(v.max(0.0))
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_chassis_driven_or_turned_at_an_obstacle_halts_before_it_over_many_seeded_cases() {
        let f = Footprint {
            length_m: 0.8,
            width_m: 0.6,
        };
        let (front, rear) = (LidarSpec::default(), LidarSpec::rear());
        let (mut halted_gaps, mut hits) = (Vec::new(), 0);
        for case in 0..120u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(case);
            // a wall along y = 0 with a corner post, and a thin pole
            let world = World {
                walls: vec![[[-3.0, 0.0], [3.0, 0.0]], [[0.6, 0.0], [0.6, 0.12]]],
                poles: vec![([rng.random_range(-1.0..1.0), 0.9], 0.015)],
            };
            let samples = world.samples();
            let turning = case % 3 == 0;
            let mut p = if turning {
                // near enough the wall that turning on the spot swings a corner into it
                Pose2::new(
                    rng.random_range(-1.5..-0.5),
                    rng.random_range(0.38..0.49),
                    rng.random_range(-3.0..3.0),
                )
            } else {
                let yaw = rng.random_range(-2.6..-0.5);
                Pose2::new(rng.random_range(-1.0..1.0), rng.random_range(0.5..0.9), yaw)
            };
            if gap(&f, p, &samples) <= 0.0 {
                continue;
            }
            let motion = if turning {
                Pose2::new(0.0, 0.0, 0.08 * if case % 2 == 0 { 1.0 } else { -1.0 })
            } else {
                let (v, w): (f64, f64) =
                    (rng.random_range(0.05..0.35), rng.random_range(-0.3..0.3));
                let (d, th) = (0.1 * v, 0.1 * w);
                Pose2::new(d * th.cos(), d * th.sin(), th)
            };
            // backwards too: the rear scanner watches then
            let motion = if case % 4 == 1 {
                motion.inverse()
            } else {
                motion
            };
            // unwatched, how near the path comes (its first 200 steps, to a hit)
            let mut q = p;
            let mut nearest = f64::INFINITY;
            for _ in 0..200 {
                q = q.compose(&motion);
                nearest = nearest.min(gap(&f, q, &samples));
                if nearest <= 0.0 {
                    break;
                }
            }
            let mut m = CollisionMonitor::new(f, MonitorSettings::default());
            let mut halted = false;
            for _ in 0..200 {
                m.observe(p, &front, &world.scan(&front, p, &mut rng));
                m.observe(p, &rear, &world.scan(&rear, p, &mut rng));
                if !m.allows(p, &motion) {
                    halted = true;
                    break;
                }
                p = p.compose(&motion);
                let g = gap(&f, p, &samples);
                assert!(
                    g > 0.0,
                    "case {case}: the chassis at {p:?} is {:.1} mm into an obstacle",
                    -1e3 * g
                );
            }
            if halted && !turning {
                // the way back is never refused
                assert!(
                    m.allows(p, &motion.inverse()),
                    "case {case}: cannot back away"
                );
            }
            if nearest <= 0.0 {
                hits += 1;
                assert!(halted, "case {case}: a path into an obstacle not halted");
                halted_gaps.push(gap(&f, p, &samples));
            } else {
                // a path that keeps 3 cm clear is not stopped
                assert!(
                    !halted || nearest < 0.03,
                    "case {case}: halted on a path {:.0} mm clear",
                    1e3 * nearest
                );
            }
        }
        // it stops near what it would hit, not far short of it
        halted_gaps.sort_by(f64::total_cmp);
        let median = halted_gaps[halted_gaps.len() / 2];
        assert!(hits >= 60, "{hits} paths into an obstacle");
        assert!(median < 0.035, "median gap at a halt {median:.3} m");
    }
}
