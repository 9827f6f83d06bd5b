//! Clohessy–Wiltshire relative motion: the closed-form state-transition matrix and the targeting solve
//! v0 = Phi_rv(dt)^-1 (rho_f - Phi_rr(dt) rho0), in 3-D (in-plane 2x2 block and cross-track scalar).

use super::frames::HillState;
use super::vec3::{Mat3, Vec3};

/// Why CW targeting has no answer.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum GuidanceError {
    /// Phi_rv is singular for this transfer time (a whole revolution in-plane, half a one cross-track).
    #[error("targeting is singular for this transfer time")]
    Singular,
    /// The transfer time is zero, negative or not finite.
    #[error("targeting needs a positive transfer time")]
    BadTransferTime,
    /// Exact guidance's shooting did not reach the aim within its tolerance.
    #[error("exact guidance did not converge: {:.3e} m from the aim", miss_km * 1e3)]
    NoConvergence {
        /// The distance left to the aim (km).
        miss_km: f64,
    },
    /// Lambert's problem has no solution here (a transfer of 0 or 180 degrees, or no convergence).
    #[error("exact guidance: Lambert's problem has no solution (a transfer of 0 or 180 degrees)")]
    Lambert,
}

/// The four 3x3 blocks of the CW state-transition matrix over `t_s` at mean motion `n_rad_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HillStm {
    /// Position from position.
    pub rr: Mat3,
    /// Position from velocity.
    pub rv: Mat3,
    /// Velocity from position.
    pub vr: Mat3,
    /// Velocity from velocity.
    pub vv: Mat3,
}

impl HillStm {
    /// The matrix over `t_s` at mean motion `n_rad_s`.
    #[inline]
    pub fn new(n_rad_s: f64, t_s: f64) -> Self {
        let (s, c) = libm::sincos(n_rad_s * t_s);
        Self::with_sincos(n_rad_s, t_s, s, c)
    }

    /// The blocks given sin(nt) and cos(nt) already.
    #[inline(always)]
    fn with_sincos(n_rad_s: f64, t_s: f64, s: f64, c: f64) -> Self {
        let n = n_rad_s;
        let nt = n * t_s;
        HillStm {
            rr: Mat3([
                [4.0 - 3.0 * c, 0.0, 0.0],
                [6.0 * (s - nt), 1.0, 0.0],
                [0.0, 0.0, c],
            ]),
            rv: Mat3([
                [s / n, 2.0 * (1.0 - c) / n, 0.0],
                [2.0 * (c - 1.0) / n, (4.0 * s - 3.0 * nt) / n, 0.0],
                [0.0, 0.0, s / n],
            ]),
            vr: Mat3([
                [3.0 * n * s, 0.0, 0.0],
                [6.0 * n * (c - 1.0), 0.0, 0.0],
                [0.0, 0.0, -n * s],
            ]),
            vv: Mat3([
                [c, 2.0 * s, 0.0],
                [-2.0 * s, 4.0 * c - 3.0, 0.0],
                [0.0, 0.0, c],
            ]),
        }
    }

    /// The state after the matrix's time.
    #[inline]
    pub fn propagate(&self, s: &HillState) -> HillState {
        HillState {
            rho_km: self.rr.mul_vec(s.rho_km) + self.rv.mul_vec(s.rhodot_kmps),
            rhodot_kmps: self.vr.mul_vec(s.rho_km) + self.vv.mul_vec(s.rhodot_kmps),
        }
    }
}

/// CW propagation of a Hill state over `t_s`.
#[inline]
pub fn propagate(n_rad_s: f64, s: &HillState, t_s: f64) -> HillState {
    HillStm::new(n_rad_s, t_s).propagate(s)
}

/// A CW transfer of fixed duration with its targeting inverse precomputed: legs of equal length
/// share one, so a run pays the trigonometry once.
#[derive(Clone, Copy, Debug)]
pub struct CwTransfer {
    /// The transfer time.
    pub dt_s: f64,
    /// Its state-transition matrix.
    pub stm: HillStm,
    inv_inplane: [[f64; 2]; 2],
    /// `None` at a half revolution, where cross-track motion cannot be steered (z(dt) = -z0 whatever vz).
    inv_z: Option<f64>,
}

impl CwTransfer {
    /// The transfer over `dt_s`, refused where Φrv is singular.
    #[inline(always)]
    pub fn new(n_rad_s: f64, dt_s: f64) -> Result<Self, GuidanceError> {
        let (s, c) = libm::sincos(n_rad_s * dt_s);
        Self::with_sincos(n_rad_s, dt_s, s, c)
    }

    /// [`CwTransfer::new`] given sin(n dt) and cos(n dt) already.
    #[inline(always)]
    pub fn with_sincos(n_rad_s: f64, dt_s: f64, s: f64, c: f64) -> Result<Self, GuidanceError> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(GuidanceError::BadTransferTime);
        }
        let nt = n_rad_s * dt_s;
        let stm = HillStm::with_sincos(n_rad_s, dt_s, s, c);
        // det(Phi_rv in-plane) n^2 = 8 - 8c - 3 nt s, which behaves as nt^2 for short transfers.
        let det_scaled = 8.0 - 8.0 * c - 3.0 * nt * s;
        if det_scaled.abs() < 1e-10 * nt.powi(2).max(1.0) {
            return Err(GuidanceError::Singular);
        }
        let m = &stm.rv.0;
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        Ok(CwTransfer {
            dt_s,
            stm,
            inv_inplane: [
                [m[1][1] / det, -m[0][1] / det],
                [-m[1][0] / det, m[0][0] / det],
            ],
            inv_z: if s.abs() < 1e-10 {
                None
            } else {
                Some(1.0 / m[2][2])
            },
        })
    }

    /// The velocity needed at `rho0_km` to reach `rhof_km` after this transfer's duration. Over half a
    /// revolution the cross-track velocity is free when the goal is the mirror point (then zero), and
    /// the transfer is singular otherwise.
    #[inline(always)]
    pub fn departure_velocity(&self, rho0_km: Vec3, rhof_km: Vec3) -> Result<Vec3, GuidanceError> {
        // Phi_rr = [[4 - 3c, 0, 0], [6 (s - nt), 1, 0], [0, 0, c]]: its product without the zeros.
        let rr = &self.stm.rr.0;
        let d = rhof_km
            - Vec3::new(
                rr[0][0] * rho0_km.x,
                rr[1][0] * rho0_km.x + rho0_km.y,
                rr[2][2] * rho0_km.z,
            );
        let i = &self.inv_inplane;
        let vz = match self.inv_z {
            Some(k) => k * d.z,
            None if d.z.abs() <= 1e-12 * (1.0 + rho0_km.z.abs() + rhof_km.z.abs()) => 0.0,
            None => return Err(GuidanceError::Singular),
        };
        Ok(Vec3::new(
            i[0][0] * d.x + i[0][1] * d.y,
            i[1][0] * d.x + i[1][1] * d.y,
            vz,
        ))
    }

    /// The CW velocity on arrival for a departure from `rho0_km` with `v0_kmps`.
    #[inline]
    pub fn arrival_velocity(&self, rho0_km: Vec3, v0_kmps: Vec3) -> Vec3 {
        self.stm.vr.mul_vec(rho0_km) + self.stm.vv.mul_vec(v0_kmps)
    }
}

/// The velocity needed at `rho0_km` to reach `rhof_km` after `dt_s` in CW dynamics.
#[inline]
pub fn target_velocity(
    n_rad_s: f64,
    rho0_km: Vec3,
    rhof_km: Vec3,
    dt_s: f64,
) -> Result<Vec3, GuidanceError> {
    CwTransfer::new(n_rad_s, dt_s)?.departure_velocity(rho0_km, rhof_km)
}
