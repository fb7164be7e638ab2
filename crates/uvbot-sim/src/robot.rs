//! The true robot: where it is, the sensors riding on it, and the true
//! room it may touch. The robot's stack commands a motion; the true robot
//! makes it, counts a contact where its true chassis meets furniture or a
//! wall ([`Body`]: the objects themselves, not a raster), and gives back
//! what its encoders, gyro and LiDAR read. How far the stack's estimate is from the truth is scored here
//! too, since only here is the truth known.

use uvbot_core::{EstimatedPose, Pose2, TruePose};
use uvbot_scene::Scene;
use uvbot_sense::{GyroSpec, LidarSpec, MotionReading, OdometrySpec, Scan};

use crate::body::{Body, Touch};
use crate::{Lidar, MotionSensors};

/// The figures of the sensors the robot carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpecs {
    /// The LiDAR.
    pub lidar: LidarSpec,
    /// A second, rear scanner, if the robot has one.
    pub rear_lidar: Option<LidarSpec>,
    /// The wheel odometry (its noise as simulated).
    pub odometry: OdometrySpec,
    /// The gyro.
    pub gyro: GyroSpec,
}

/// The true robot in a simulated room.
pub struct TrueRobot {
    pose: TruePose,
    lidar: Lidar,
    rear_lidar: Option<Lidar>,
    motion: MotionSensors,
    body: Body,
    contacts: usize,
    touched: Vec<Touch>,
    errors_m: Vec<f64>,
    heading_errors_rad: Vec<f64>,
}

impl TrueRobot {
    /// The robot at `start` in `scene` (what its LiDAR sees and its
    /// chassis touches), its sensors' noise drawn from `seed`.
    pub fn new(scene: &Scene, start: TruePose, specs: &SensorSpecs, seed: u64) -> TrueRobot {
        TrueRobot {
            pose: start,
            lidar: Lidar::new(scene, specs.lidar, seed ^ 0x11da),
            rear_lidar: specs
                .rear_lidar
                .map(|spec| Lidar::new(scene, spec, seed ^ 0x4ea4)),
            motion: MotionSensors::new(specs.odometry, specs.gyro, start.pose(), seed),
            body: Body::new(scene),
            contacts: 0,
            touched: Vec::new(),
            errors_m: Vec::new(),
            heading_errors_rad: Vec::new(),
        }
    }

    /// Where the robot truly is.
    pub fn pose(&self) -> TruePose {
        self.pose
    }

    /// The robot drives `motion` (in its own frame, one control step of
    /// `dt_s`): the wheels and the gyro read it; a contact is counted where
    /// the true chassis ends on furniture or a wall.
    pub fn drive(&mut self, motion: &Pose2, dt_s: f64) -> Vec<MotionReading> {
        let now = self.pose.pose();
        let next = now.compose(motion);
        let readings = self.motion.leg(now, next, dt_s);
        self.pose = TruePose::new(next);
        if let Some(t) = self.body.touches(next) {
            self.contacts += 1;
            if !self.touched.contains(&t) {
                self.touched.push(t);
            }
        }
        readings
    }

    /// One LiDAR scan from where the robot truly is.
    pub fn scan(&mut self) -> Scan {
        self.lidar.scan(self.pose.pose())
    }

    /// Scans of both scanners (the rear one if there is one) that read
    /// only what lies within `reach_m` of each ([`Lidar::scan_near`]).
    pub fn scan_near(&mut self, reach_m: f64) -> (Scan, Option<Scan>) {
        let pose = self.pose.pose();
        let front = self.lidar.scan_near(pose, reach_m);
        let rear = self.rear_lidar.as_mut().map(|l| l.scan_near(pose, reach_m));
        (front, rear)
    }

    /// Scores the stack's `estimate` now against the truth.
    pub fn judge(&mut self, estimate: EstimatedPose) {
        let (est, truth) = (estimate.pose(), self.pose.pose());
        self.errors_m
            .push((est.x_m - truth.x_m).hypot(est.y_m - truth.y_m));
        self.heading_errors_rad
            .push(uvbot_core::wrap_angle(est.yaw_rad - truth.yaw_rad).abs());
    }

    /// The estimate's scores so far.
    pub fn errors(&self) -> TrackingErrors {
        let q = |v: &[f64], f: f64| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v.get(((v.len() as f64 * f) as usize).min(v.len().saturating_sub(1)))
                .copied()
                .unwrap_or(0.0)
        };
        let n = self.errors_m.len().max(1) as f64;
        TrackingErrors {
            error_mean_m: self.errors_m.iter().sum::<f64>() / n,
            error_p95_m: q(&self.errors_m, 0.95),
            error_max_m: q(&self.errors_m, 1.0),
            heading_error_p95_rad: q(&self.heading_errors_rad, 0.95),
            judged: self.errors_m.len(),
            contacts: self.contacts,
            touched: self
                .touched
                .iter()
                .map(|t| self.body.name(*t).to_string())
                .collect(),
        }
    }
}

/// How far the estimate was from the truth, over the poses judged.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingErrors {
    /// Position error, mean, m.
    pub error_mean_m: f64,
    /// … its 95th percentile, m.
    pub error_p95_m: f64,
    /// … its largest, m.
    pub error_max_m: f64,
    /// Heading error, 95th percentile, rad.
    pub heading_error_p95_rad: f64,
    /// Poses judged.
    pub judged: usize,
    /// Control steps at which the true chassis met furniture or a wall.
    pub contacts: usize,
    /// What it met (object ids, `wall`), each once, in the order first met.
    pub touched: Vec<String>,
}
