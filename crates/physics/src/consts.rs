//! Earth constants (WGS-84 / EGM-96 as in Vallado), as docs/conventions.md fixes them.

/// Earth's gravitational parameter, km^3/s^2.
pub const MU_EARTH_KM3_S2: f64 = 398_600.441_8;
/// Earth's equatorial radius, km.
pub const R_EARTH_KM: f64 = 6_378.137;
/// Earth's second zonal harmonic (unnormalized).
pub const J2_EARTH: f64 = 1.082_626_68e-3;
/// Earth's zonal harmonics J2 … J6 (unnormalized), indexed by degree (0 and 1 unused).
pub const ZONAL_EARTH: [f64; 7] = [
    0.0,
    0.0,
    J2_EARTH,
    -2.532_656_49e-6,
    -1.619_621_59e-6,
    -2.272_960_83e-7,
    5.406_812_39e-7,
];
/// Earth's rotation rate about its z axis, rad/s.
pub const OMEGA_EARTH_RAD_S: f64 = 7.292_115e-5;

/// Radius of a circular orbit at `altitude_km`.
#[inline]
pub fn orbit_radius_km(altitude_km: f64) -> f64 {
    R_EARTH_KM + altitude_km
}

/// Mean motion (rad/s) of a circular orbit of radius `r_km`: sqrt(mu / r^3).
#[inline]
pub fn mean_motion_rad_s(r_km: f64) -> f64 {
    (MU_EARTH_KM3_S2 / (r_km * r_km * r_km)).sqrt()
}
