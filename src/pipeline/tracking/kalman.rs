//! The constant-velocity Kalman filter of §3 (nalgebra).
//!
//! State [x, y, vx, vy]ᵀ (the centre of the bounding box and its velocity, in px and px/frame),
//! measurement [x, y]ᵀ, frame period T = 1:
//!
//! ```text
//! A = [[1,0,T,0],[0,1,0,T],[0,0,1,0],[0,0,0,1]]     H = [[1,0,0,0],[0,1,0,0]]
//! ```
//!
//! The paper gives no noise covariances. Q is the discrete white-noise-acceleration model
//! (Bar-Shalom, *Estimation with Applications to Tracking and Navigation*, §6.3.3) with spectral
//! density q = `process_noise`: per axis [[T⁴/4, T³/2], [T³/2, T²]]·q; R = r·I₂ with
//! r = `measurement_noise`. A new object starts at its measured centre with zero velocity,
//! covariance diag(r, r, v0, v0), v0 = `initial_velocity_variance`.
//!
//! The model (A, H, Q, R) is separate from the estimate, which is a value passed in and returned.

use nalgebra::{Matrix2, Matrix2x4, Matrix4, Matrix4x2, Vector2, Vector4};

/// The filter's fixed matrices.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct KalmanModel {
    pub A: Matrix4<f64>,
    pub H: Matrix2x4<f64>,
    pub Q: Matrix4<f64>,
    pub R: Matrix2<f64>,
    /// Initial velocity variance of a new estimate.
    pub initial_velocity_variance: f64,
}

/// A state estimate and its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub state: Vector4<f64>,
    pub covariance: Matrix4<f64>,
}

impl Estimate {
    /// The estimated centre.
    pub fn position(&self) -> (f64, f64) {
        (self.state[0], self.state[1])
    }

    /// The estimated velocity in px/frame.
    pub fn velocity(&self) -> (f64, f64) {
        (self.state[2], self.state[3])
    }
}

impl KalmanModel {
    /// The model for a frame period `t` (frames), process noise q, measurement noise r.
    #[rustfmt::skip]
    pub fn new(t: f64, q: f64, r: f64, initial_velocity_variance: f64) -> Self {
        let a = Matrix4::new(
            1.0, 0.0, t,   0.0,
            0.0, 1.0, 0.0, t,
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
        );
        let h = Matrix2x4::new(
            1.0, 0.0, 0.0, 0.0,
            0.0, 1.0, 0.0, 0.0,
        );
        let (t2, t3, t4) = (t * t, t * t * t, t * t * t * t);
        let qm = Matrix4::new(
            t4 / 4.0, 0.0,      t3 / 2.0, 0.0,
            0.0,      t4 / 4.0, 0.0,      t3 / 2.0,
            t3 / 2.0, 0.0,      t2,       0.0,
            0.0,      t3 / 2.0, 0.0,      t2,
        ) * q;
        Self { A: a, H: h, Q: qm, R: Matrix2::identity() * r, initial_velocity_variance }
    }

    /// The model of a parameter set (T = 1 frame).
    pub fn from_params(p: &crate::Params) -> Self {
        Self::new(
            1.0,
            p.process_noise,
            p.measurement_noise,
            p.initial_velocity_variance,
        )
    }

    /// A new estimate at a measured centre, at rest.
    pub fn initial(&self, x: f64, y: f64) -> Estimate {
        let r = self.R[(0, 0)];
        let v0 = self.initial_velocity_variance;
        Estimate {
            state: Vector4::new(x, y, 0.0, 0.0),
            covariance: Matrix4::from_diagonal(&Vector4::new(r, self.R[(1, 1)], v0, v0)),
        }
    }

    /// Prediction: state⁻ = A·state, P⁻ = A·P·Aᵀ + Q.
    pub fn predict(&self, e: &Estimate) -> Estimate {
        Estimate {
            state: self.A * e.state,
            covariance: self.A * e.covariance * self.A.transpose() + self.Q,
        }
    }

    /// Update with a measured centre z (Eqs. 8–11): Gain = P⁻Hᵀ(HP⁻Hᵀ + R)⁻¹,
    /// state = state⁻ + Gain·(z − H·state⁻), P = (I − Gain·H)·P⁻.
    /// `None` when the innovation covariance cannot be inverted.
    pub fn update(&self, predicted: &Estimate, z: (f64, f64)) -> Option<Estimate> {
        let p = predicted.covariance;
        let s = self.H * p * self.H.transpose() + self.R;
        let s_inv = s.try_inverse()?;
        let gain: Matrix4x2<f64> = p * self.H.transpose() * s_inv;
        let innovation = Vector2::new(z.0, z.1) - self.H * predicted.state;
        Some(Estimate {
            state: predicted.state + gain * innovation,
            covariance: (Matrix4::identity() - gain * self.H) * p,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predict_moves_by_velocity_and_grows_covariance() {
        let m = KalmanModel::new(1.0, 1.0, 4.0, 25.0);
        let e = Estimate {
            state: Vector4::new(10.0, 20.0, 2.0, -1.0),
            covariance: Matrix4::identity(),
        };
        let p = m.predict(&e);
        assert_eq!(p.state, Vector4::new(12.0, 19.0, 2.0, -1.0));
        // P⁻ = A I Aᵀ + Q: [0,0] = 1 + T² + T⁴/4·q = 2.25; [0,2] = T + T³/2 = 1.5; [2,2] = 1 + 1 = 2.
        assert!((p.covariance[(0, 0)] - 2.25).abs() < 1e-12);
        assert!((p.covariance[(0, 2)] - 1.5).abs() < 1e-12);
        assert!((p.covariance[(2, 2)] - 2.0).abs() < 1e-12);
        assert_eq!(p.covariance[(0, 1)], 0.0);
    }

    #[test]
    fn update_against_hand_computed_numbers() {
        // From the initial estimate at (0, 0): P = diag(4, 4, 25, 25), q = 1, r = 4.
        let m = KalmanModel::new(1.0, 1.0, 4.0, 25.0);
        let e0 = m.initial(0.0, 0.0);
        let p = m.predict(&e0);
        // Per axis: P⁻ = [[4 + 25 + 0.25, 25 + 0.5], [25.5, 25 + 1]] = [[29.25, 25.5], [25.5, 26]].
        assert!((p.covariance[(0, 0)] - 29.25).abs() < 1e-12);
        assert!((p.covariance[(0, 2)] - 25.5).abs() < 1e-12);
        assert!((p.covariance[(2, 2)] - 26.0).abs() < 1e-12);
        // Measure x = 6: S = 29.25 + 4 = 33.25; K = [29.25, 25.5]/33.25.
        let u = m.update(&p, (6.0, 0.0)).unwrap();
        let s = 33.25;
        assert!((u.state[0] - 6.0 * 29.25 / s).abs() < 1e-12);
        assert!((u.state[2] - 6.0 * 25.5 / s).abs() < 1e-12);
        assert_eq!(u.state[1], 0.0);
        // P = (I − K H) P⁻: [0,0] = 29.25 − 29.25²/S; [2,2] = 26 − 25.5²/S.
        assert!((u.covariance[(0, 0)] - (29.25 - 29.25 * 29.25 / s)).abs() < 1e-12);
        assert!((u.covariance[(2, 2)] - (26.0 - 25.5 * 25.5 / s)).abs() < 1e-12);
    }

    #[test]
    fn tracks_constant_velocity() {
        let m = KalmanModel::new(1.0, 0.01, 1.0, 25.0);
        let mut e = m.initial(0.0, 100.0);
        for k in 1..=30 {
            e = m
                .update(&m.predict(&e), (3.0 * f64::from(k), 100.0))
                .unwrap();
        }
        let (vx, vy) = e.velocity();
        assert!((vx - 3.0).abs() < 0.05, "{vx}");
        assert!(vy.abs() < 0.05);
        let next = m.predict(&e);
        assert!((next.state[0] - 93.0).abs() < 0.2);
    }
}
