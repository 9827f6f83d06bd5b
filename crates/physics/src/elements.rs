//! Osculating Keplerian elements and the inertial state they give.

use super::{InertialState, Vec3};

/// Osculating elements of an orbit (angles in radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elements {
    /// Semi-major axis (km).
    pub a_km: f64,
    /// Eccentricity, 0 ≤ e < 1.
    pub e: f64,
    /// Inclination.
    pub i_rad: f64,
    /// Right ascension of the ascending node.
    pub raan_rad: f64,
    /// Argument of periapsis.
    pub arg_periapsis_rad: f64,
    /// True anomaly.
    pub true_anomaly_rad: f64,
}

impl Elements {
    /// The inertial state on the orbit, about a body of gravitational parameter `mu`.
    #[inline]
    pub fn state(&self, mu: f64) -> InertialState {
        let p = self.a_km * (1.0 - self.e * self.e);
        let (sn, cn) = self.true_anomaly_rad.sin_cos();
        let r = p / (1.0 + self.e * cn);
        let k = (mu / p).sqrt();
        let r_pf = Vec3::new(r * cn, r * sn, 0.0);
        let v_pf = Vec3::new(-k * sn, k * (self.e + cn), 0.0);
        let (so, co) = self.raan_rad.sin_cos();
        let (si, ci) = self.i_rad.sin_cos();
        let (sw, cw) = self.arg_periapsis_rad.sin_cos();
        // The perifocal axes P (to periapsis) and Q (90° ahead in the orbit) in inertial coordinates.
        let pa = Vec3::new(co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si);
        let qa = Vec3::new(-co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si);
        InertialState::new(pa * r_pf.x + qa * r_pf.y, pa * v_pf.x + qa * v_pf.y)
    }
}
