//! Earth constants (WGS-84 / EGM-96 as in Vallado), as fixed by the interface.

/// Earth's gravitational parameter, km^3/s^2.
pub const MU_EARTH_KM3_S2: f64 = 398_600.441_8;
/// Earth's equatorial radius, km.
pub const R_EARTH_KM: f64 = 6_378.137;
/// Earth's second zonal harmonic.
pub const J2_EARTH: f64 = 1.082_626_68e-3;

/// Radius of a circular orbit at `altitude_km`.
pub fn orbit_radius_km(altitude_km: f64) -> f64 {
    R_EARTH_KM + altitude_km
}

/// Mean motion (rad/s) of a circular orbit of radius `r_km`: sqrt(mu / r^3).
pub fn mean_motion_rad_s(r_km: f64) -> f64 {
    (MU_EARTH_KM3_S2 / (r_km * r_km * r_km)).sqrt()
}
