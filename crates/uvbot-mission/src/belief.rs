//! The closed loop of belief and truth on a mission: the controller's
//! poses (a leg's trajectory, backing out, a retrace) are what it makes its
//! *estimate* follow; each control step it commands the motion from its
//! current estimate towards the next pose (Kanayama's tracking law, a
//! twist), the true robot ([`TrueRobot`], the simulator's) makes that
//! motion and its sensors read it, and the onboard stack ([`Onboard`]:
//! EKF, AMCL) fuses the readings into the estimate. The true pose drifts from the believed one by the
//! localization error.

use uvbot_localize::{AmclStatus, Onboard, OnboardSettings};
use uvbot_nav::monitor::{CollisionMonitor, MonitorSettings};
use uvbot_sim::{SensorSpecs, TrueRobot};

use super::*;

/// The robot in the simulated room: its true body ([`TrueRobot`], the
/// simulator's) and its onboard stack, which sees the body's readings only.
pub(super) struct SimulatedRobot {
    body: TrueRobot,
    onboard: Onboard,
    /// The robot's LiDAR map (belief).
    pub(super) map: GridMap,
    /// Its scanner.
    pub(super) lidar: uvbot_sense::LidarSpec,
    /// The collision monitor and the rear scanner it watches with, if any.
    monitor: Option<(CollisionMonitor, Option<uvbot_sense::LidarSpec>)>,
    /// The distance field of `map`: the monitor watches only where the
    /// estimate is within [`WATCH_WITHIN_M`] of the chassis' reach.
    near: DistanceField,
    dt_s: f64,
    lost_steps: usize,
}

impl SimulatedRobot {
    /// The robot of a mission in `world`, on its dock, when the mission
    /// simulates localization (`None`: belief is truth).
    pub(super) fn on_mission(
        scene: &Scene,
        world: &Room,
        settings: &MissionSettings,
    ) -> Option<Self> {
        settings.localization.map(|l| {
            let dt = 1.0 / settings.dwa.control_rate_hz;
            let rear = settings.interlock.rear_lidar;
            let monitor = settings.monitor.map(|m| (world.footprint, m, rear));
            SimulatedRobot::new(
                scene,
                TruePose::new(world.start),
                &l,
                settings.localization_seed,
                dt,
                monitor,
            )
        })
    }

    fn new(
        scene: &Scene,
        start: TruePose,
        s: &OnboardSettings,
        seed: u64,
        dt_s: f64,
        monitor: Option<(Footprint, MonitorSettings, Option<uvbot_sense::LidarSpec>)>,
    ) -> Self {
        let map = onboard_map(scene, s);
        let specs = SensorSpecs {
            lidar: s.lidar,
            rear_lidar: monitor.and_then(|(_, _, rear)| rear),
            odometry: s.dead_reckoning.odometry_spec(),
            gyro: s.dead_reckoning.gyro,
        };
        let mut body = TrueRobot::new(scene, start, &specs, seed);
        // the robot knows its dock: it starts believing it is there
        let dock = start.as_perfect_estimate();
        let first_scan = body.scan();
        let mut robot = SimulatedRobot {
            onboard: Onboard::new(&map, dock.pose(), &first_scan, s, seed),
            body,
            lidar: s.lidar,
            monitor: monitor.map(|(f, m, rear)| (CollisionMonitor::new(f, m), rear)),
            near: DistanceField::new(&map),
            map,
            dt_s,
            lost_steps: 0,
        };
        // the monitor sees round the dock before the first step
        robot.watch();
        robot
    }

    /// Where the robot truly is (the simulator's; for scoring).
    pub(super) fn true_pose(&self) -> TruePose {
        self.body.pose()
    }

    /// The controller drives its estimate along `believed` (its first pose
    /// is where it thinks it is now) with Kanayama's tracking law, a twist
    /// per control step (a differential drive cannot move sideways); the
    /// body makes each motion and the stack fuses what its sensors read.
    /// Returns the index of the pose at which the collision monitor halted
    /// the robot (the step from it was not driven), or `None`.
    pub(super) fn follow(&mut self, believed: &[Pose2]) -> Option<usize> {
        for (k, w) in believed.windows(2).enumerate() {
            let motion = track(self.onboard.estimate(), w[0], w[1], self.dt_s);
            if let Some((m, _)) = &mut self.monitor {
                if !m.allows(self.onboard.odometry(), &motion) {
                    // halted: fit a scan to the map before trying again
                    let scan = self.body.scan();
                    self.onboard.relocalize(&scan);
                    return Some(k);
                }
            }
            let readings = self.body.drive(&motion, self.dt_s);
            self.onboard.fuse_motion(&readings);
            self.watch();
            if self.onboard.wants_scan() {
                let scan = self.body.scan();
                self.onboard.fuse_scan(&scan);
            }
            self.body.judge(self.estimate());
            self.lost_steps += usize::from(self.onboard.confidence().1 == AmclStatus::Lost);
        }
        None
    }

    /// With a monitor, near something: both scanners read what lies
    /// within the monitor's range, and it takes the readings in. Far from
    /// everything, the monitor forgets and nothing is read.
    fn watch(&mut self) {
        let est = self.onboard.estimate();
        let clear_m = self
            .map
            .cell_of(est.x_m, est.y_m)
            .map_or(0.0, |(i, j)| self.near.at(i, j));
        let Some((monitor, rear)) = self.monitor.as_mut() else {
            return;
        };
        if clear_m > WATCH_WITHIN_M {
            monitor.forget();
            return;
        }
        let odom = self.onboard.odometry();
        let (front, back) = self.body.scan_near(monitor.range_m());
        monitor.observe(odom, &self.lidar, &front);
        if let (Some(spec), Some(scan)) = (rear.as_ref(), back) {
            monitor.observe(odom, spec, &scan);
        }
    }

    /// The robot's estimate now.
    pub(super) fn estimate(&self) -> EstimatedPose {
        EstimatedPose::new(self.onboard.estimate())
    }

    /// AMCL's position covariance now `[σ_xx, σ_xy, σ_yy]` and heading variance.
    pub(super) fn covariance(&self) -> ([f64; 3], f64) {
        let (c, _) = self.onboard.confidence();
        ([c[0], c[1], c[4]], c[8])
    }

    pub(super) fn summary(&self) -> LocalizationStats {
        let e = self.body.errors();
        LocalizationStats {
            error_mean_m: e.error_mean_m,
            error_p95_m: e.error_p95_m,
            error_max_m: e.error_max_m,
            heading_error_p95_rad: e.heading_error_p95_rad,
            control_steps: e.judged,
            lost_steps: self.lost_steps,
            contacts: e.contacts,
            touched: e.touched,
            monitor_halts: self.monitor.as_ref().map_or(0, |(m, _)| m.halts()),
            amcl_updates: self.onboard.updates(),
        }
    }
}

/// How near (estimate to the nearest obstacle of its LiDAR map) the
/// collision monitor watches, m: the chassis' half diagonal (0.5 m) and
/// 0.4 m more, a second's drive at the cruising speed and any estimate error.
const WATCH_WITHIN_M: f64 = 0.9;

/// The LiDAR map a robot with `s` localizes on in `scene`, as a mapping
/// run with known poses gives it (the simulator's: the room's
/// cross-section at the scanner's height).
pub(super) fn onboard_map(scene: &Scene, s: &OnboardSettings) -> GridMap {
    let section = uvbot_sim::Section::of(scene, s.lidar.mount_height_m);
    uvbot_sim::lidar_map(&section, s.map_resolution_m)
}

/// Tracking gains of [`track`] (after Kanayama et al. 1990): `k_x` 1/s,
/// `k_y` 1/m², `k_θ` 1/m, and `k_w` 1/s for turning on the spot.
const GAINS: [f64; 4] = [5.0, 25.0, 10.0, 2.0];

/// The motion (in the robot's frame) of one control step of Kanayama's
/// tracking law: the reference moves from `b0` to `b1` in `dt_s`; the
/// robot, at `est`, drives the arc of `v = v_r cos e_θ + k_x e_x`,
/// `ω = ω_r + v_r k_y e_y + (|v_r| k_θ + k_w) sin e_θ` for the error `e`
/// of `b0` (where it should be now) seen from `est` (`|v_r|`: the heading term keeps its sign when
/// backing up; `k_w`: heading is held while turning on the spot; limits
/// ±1 m/s, ±3 rad/s).
pub(super) fn track(est: Pose2, b0: Pose2, b1: Pose2, dt_s: f64) -> Pose2 {
    let r = b0.between(&b1);
    let (v_r, w_r) = (r.x_m / dt_s, r.yaw_rad / dt_s);
    let e = est.between(&b0);
    let [kx, ky, kt, kw] = GAINS;
    let v = (v_r * e.yaw_rad.cos() + kx * e.x_m).clamp(-1.0, 1.0);
    let w = (w_r + v_r * ky * e.y_m + (v_r.abs() * kt + kw) * e.yaw_rad.sin()).clamp(-3.0, 3.0);
    let (d, th) = (v * dt_s, w * dt_s);
    if th.abs() < 1e-9 {
        Pose2::new(d, 0.0, 0.0)
    } else {
        Pose2::new(d * th.sin() / th, d * (1.0 - th.cos()) / th, th)
    }
}

/// Localization along a mission.
#[derive(Debug, Clone, Serialize)]
pub struct LocalizationStats {
    /// Position error of the estimate, mean over control steps, m.
    pub error_mean_m: f64,
    /// … its 95th percentile, m.
    pub error_p95_m: f64,
    /// … its largest, m.
    pub error_max_m: f64,
    /// Heading error, 95th percentile, rad.
    pub heading_error_p95_rad: f64,
    /// Control steps driven.
    pub control_steps: usize,
    /// Steps at which AMCL called itself lost.
    pub lost_steps: usize,
    /// Control steps at which the true chassis met furniture or a wall
    /// (the robot believed it clear), measured against the objects themselves.
    pub contacts: usize,
    /// What it met (object ids, `wall`), each once, in the order first met.
    pub touched: Vec<String>,
    /// Control steps the collision monitor refused (each ends a leg there).
    pub monitor_halts: usize,
    /// AMCL updates.
    pub amcl_updates: usize,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A reference path: `n` steps of the arc (v, ω) from `p`.
    fn reference(p: Pose2, v: f64, w: f64, dt: f64, n: usize) -> Vec<Pose2> {
        let mut out = vec![p];
        for _ in 0..n {
            let last = out[out.len() - 1];
            let (d, th) = (v * dt, w * dt);
            let step = if th.abs() < 1e-12 {
                Pose2::new(d, 0.0, 0.0)
            } else {
                Pose2::new(d * th.sin() / th, d * (1.0 - th.cos()) / th, th)
            };
            out.push(last.compose(&step));
        }
        out
    }

    #[test]
    fn tracking_pulls_any_small_offset_onto_the_path_forward_and_backward() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let dt = 0.1;
        for case in 0..200 {
            let v = if case % 2 == 0 { 0.3 } else { -0.2 };
            let w = rng.random_range(-0.4..0.4);
            let path = reference(
                Pose2::new(0.0, 0.0, rng.random_range(-3.0..3.0)),
                v,
                w,
                dt,
                150,
            );
            let mut est = Pose2::new(
                path[0].x_m + rng.random_range(-0.05..0.05),
                path[0].y_m + rng.random_range(-0.05..0.05),
                path[0].yaw_rad + rng.random_range(-0.1..0.1),
            );
            for pair in path.windows(2) {
                est = est.compose(&track(est, pair[0], pair[1], dt));
            }
            let end = path[path.len() - 1];
            let e = end.between(&est);
            assert!(
                e.x_m.hypot(e.y_m) < 0.01 && e.yaw_rad.abs() < 0.01,
                "case {case} (v {v}, ω {w:.2}): {e:?}"
            );
        }
        // turning on the spot holds the heading too
        let path = reference(Pose2::new(1.0, 1.0, 0.0), 0.0, 0.8, dt, 60);
        let mut est = Pose2::new(1.0, 1.0, 0.1);
        for pair in path.windows(2) {
            est = est.compose(&track(est, pair[0], pair[1], dt));
        }
        assert!(uvbot_core::wrap_angle(est.yaw_rad - path[60].yaw_rad).abs() < 0.01);
    }
}
