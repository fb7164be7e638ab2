//! An extended Kalman filter on the state `s = [x, y, θ, v, ω]`:
//!
//! ```text
//! predict:  x += v cos θ · dt,  y += v sin θ · dt,  θ += ω · dt,  v, ω kept;
//!           P = F P Fᵀ + Q dt,  Q = diag(q_xy, q_xy, q_θ, q_v, q_ω)
//! update:   a measurement z = H s + noise (R): the odometry's twist
//!           [v, ω] or the gyro's ω; K = P Hᵀ (H P Hᵀ + R)⁻¹,
//!           s += K (z − H s),  P = (I − K H) P (I − K H)ᵀ + K R Kᵀ (Joseph form)
//! ```
//!
//! `q_v` and `q_ω` are the spectral densities of the white accelerations
//! the model allows (m²/s³, rad²/s³); `q_xy` and `q_θ` the slip it allows
//! on the pose. Covariances stay symmetric (the Joseph form and an explicit
//! symmetrisation).

use nalgebra::{Matrix5, SMatrix, SVector, Vector5};
use serde::Serialize;
use uvbot_core::Pose2;

/// Process noise of the EKF; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EkfSettings {
    /// Pose slip density, m²/s. Default 1e-6.
    pub q_xy: f64,
    /// Heading slip density, rad²/s. Default 1e-6.
    pub q_theta: f64,
    /// Linear acceleration density, m²/s³. Default 0.05 (a base that
    /// changes speed by ≈ 0.2 m/s within a second).
    pub q_v: f64,
    /// Angular acceleration density, rad²/s³. Default 0.2.
    pub q_omega: f64,
}

impl Default for EkfSettings {
    fn default() -> Self {
        EkfSettings {
            q_xy: 1e-6,
            q_theta: 1e-6,
            q_v: 0.05,
            q_omega: 0.2,
        }
    }
}

/// The filter: state and covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct Ekf {
    /// Its process noise.
    pub settings: EkfSettings,
    /// `[x, y, θ, v, ω]`.
    pub state: Vector5<f64>,
    /// Covariance of the state.
    pub cov: Matrix5<f64>,
}

impl Ekf {
    /// A filter at `state` with covariance `cov`.
    pub fn new(settings: EkfSettings, state: Vector5<f64>, cov: Matrix5<f64>) -> Ekf {
        Ekf {
            settings,
            state,
            cov,
        }
    }

    /// Moves the state `dt` seconds ahead.
    pub fn predict(&mut self, dt: f64) {
        let [x, y, th, v, w] = [
            self.state[0],
            self.state[1],
            self.state[2],
            self.state[3],
            self.state[4],
        ];
        let (s, c) = th.sin_cos();
        self.state = Vector5::new(x + v * c * dt, y + v * s * dt, th + w * dt, v, w);
        let mut f = Matrix5::identity();
        f[(0, 2)] = -v * s * dt;
        f[(0, 3)] = c * dt;
        f[(1, 2)] = v * c * dt;
        f[(1, 3)] = s * dt;
        f[(2, 4)] = dt;
        let q = &self.settings;
        let qd =
            Matrix5::from_diagonal(&Vector5::new(q.q_xy, q.q_xy, q.q_theta, q.q_v, q.q_omega)) * dt;
        self.cov = f * self.cov * f.transpose() + qd;
        self.symmetrise();
    }

    /// Fuses a measurement `z = H s + noise(R)` of `M` components.
    pub fn update<const M: usize>(
        &mut self,
        z: &SVector<f64, M>,
        h: &SMatrix<f64, M, 5>,
        r: &SMatrix<f64, M, M>,
    ) {
        let s = h * self.cov * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else { return };
        let k = self.cov * h.transpose() * s_inv;
        self.state += k * (z - h * self.state);
        let i_kh = Matrix5::identity() - k * h;
        self.cov = i_kh * self.cov * i_kh.transpose() + k * r * k.transpose();
        self.symmetrise();
    }

    /// Fuses the odometry's twist `[v, ω]` with variances `[σ_v², σ_ω²]`.
    pub fn update_twist(&mut self, v: f64, w: f64, var: [f64; 2]) {
        let mut h = SMatrix::<f64, 2, 5>::zeros();
        h[(0, 3)] = 1.0;
        h[(1, 4)] = 1.0;
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&nalgebra::Vector2::new(var[0], var[1]));
        self.update(&nalgebra::Vector2::new(v, w), &h, &r);
    }

    /// Fuses the gyro's yaw rate with variance `var`.
    pub fn update_gyro(&mut self, w: f64, var: f64) {
        let mut h = SMatrix::<f64, 1, 5>::zeros();
        h[(0, 4)] = 1.0;
        self.update(
            &SVector::<f64, 1>::new(w),
            &h,
            &SMatrix::<f64, 1, 1>::new(var),
        );
    }

    /// The pose (the first three of the state).
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.state[0], self.state[1], self.state[2])
    }

    fn symmetrise(&mut self) {
        self.cov = 0.5 * (self.cov + self.cov.transpose());
    }
}
