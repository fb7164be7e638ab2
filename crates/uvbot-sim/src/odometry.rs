//! Wheel odometry of a differential drive and a yaw-rate gyro, simulated
//! from the true motion (their models: `uvbot_sense::odometry`).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uvbot_core::{wrap_angle as wrap, Pose2};
use uvbot_sense::normal as gaussian;
use uvbot_sense::{GyroSpec, OdometrySpec};

/// Odometry integrating the encoder counts into a pose estimate.
pub struct Odometry {
    /// Its figures.
    pub spec: OdometrySpec,
    /// The odometry pose (starts at the true start).
    pub pose: Pose2,
    wheel_rad: [f64; 2],
    ticks: [f64; 2],
    rng: ChaCha8Rng,
}

impl Odometry {
    /// Odometry from `start`, its noise drawn from `seed`.
    pub fn new(spec: OdometrySpec, start: Pose2, seed: u64) -> Odometry {
        Odometry {
            spec,
            pose: start,
            wheel_rad: [0.0; 2],
            ticks: [0.0; 2],
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The robot moved (truly) from `from` to `to`: count the ticks, update
    /// and return the odometry pose. The motion is taken as one arc.
    pub fn step(&mut self, from: Pose2, to: Pose2) -> Pose2 {
        let s = self.spec;
        let (dx, dy) = (to.x_m - from.x_m, to.y_m - from.y_m);
        let dth = wrap(to.yaw_rad - from.yaw_rad);
        // signed arc length along the mean heading
        let mid = from.yaw_rad + 0.5 * dth;
        let ds = dx * mid.cos() + dy * mid.sin();
        // the wheels' true rotations, then whole ticks
        let half_b = 0.5 * s.wheel_base_m;
        let arcs = [ds - dth * half_b, ds + dth * half_b];
        let mut d = [0.0; 2];
        let believed_r = s.wheel_radius_m * (1.0 + s.radius_error);
        for k in 0..2 {
            self.wheel_rad[k] += arcs[k] / s.wheel_radius_m;
            let ticks = (self.wheel_rad[k] / std::f64::consts::TAU * s.ticks_per_rev).floor();
            let counted = ticks - self.ticks[k];
            self.ticks[k] = ticks;
            d[k] = counted / s.ticks_per_rev * std::f64::consts::TAU * believed_r;
        }
        let trans = 0.5 * (d[0] + d[1]);
        let rot = (d[1] - d[0]) / (s.wheel_base_m * (1.0 + s.base_error));
        // the diff motion noise on rot1, trans, rot2
        let [a1, a2, a3, a4] = s.alpha;
        let (r1, r2) = (0.5 * rot, 0.5 * rot);
        let g = [
            gaussian(&mut self.rng),
            gaussian(&mut self.rng),
            gaussian(&mut self.rng),
        ];
        let (t, q1, q2) = (trans.abs(), r1.abs(), r2.abs());
        let r1n = r1 + g[0] * (a1 * q1 + a2 * t).sqrt();
        let tn = trans + g[1] * (a3 * t + a4 * (q1 + q2)).sqrt();
        let r2n = r2 + g[2] * (a1 * q2 + a2 * t).sqrt();
        let th = self.pose.yaw_rad + r1n;
        self.pose = Pose2::new(
            self.pose.x_m + tn * th.cos(),
            self.pose.y_m + tn * th.sin(),
            wrap(th + r2n),
        );
        self.pose
    }
}

/// A yaw-rate gyro.
pub struct Gyro {
    /// Its figures.
    pub spec: GyroSpec,
    /// The bias now, rad/s.
    pub bias: f64,
    rng: ChaCha8Rng,
}

impl Gyro {
    /// A gyro, its noise drawn from `seed`.
    pub fn new(spec: GyroSpec, seed: u64) -> Gyro {
        Gyro {
            spec,
            bias: spec.initial_bias,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One sample for the true yaw rate `omega` (rad/s); the bias walks one
    /// sample period.
    pub fn sample(&mut self, omega: f64) -> f64 {
        let s = self.spec;
        let dt = 1.0 / s.rate_hz;
        self.bias += s.bias_walk * dt.sqrt() * gaussian(&mut self.rng);
        omega + self.bias + s.noise_density * s.rate_hz.sqrt() * gaussian(&mut self.rng)
    }
}
