//! The forces of the truth models, each a small term: point-mass gravity, the zonal harmonics J2 … J6
//! of an axisymmetric Earth, and drag in an exponential atmosphere that co-rotates with the Earth.
//! [`ForceModel`] sums the terms a truth asks for, with the far world's (the Sun, the Moon, solar
//! radiation pressure: [`crate::far`]) where it has them; the propagator sees only it.
//!
//! Inertial frame: Earth-centred, z along the Earth's rotation axis. km, s, km/s.

use super::Vec3;
use super::consts::{MU_EARTH_KM3_S2, OMEGA_EARTH_RAD_S, R_EARTH_KM, ZONAL_EARTH};

/// What the forces need to know of the body they act on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Body {
    /// Ballistic coefficient B = Cd A / m (m²/kg).
    pub ballistic_m2_kg: f64,
    /// Radiation pressure coefficient times area over mass, Cr A / m (m²/kg).
    pub srp_m2_kg: f64,
}

/// One force term: an acceleration at a position and velocity.
pub trait ForceTerm {
    /// The acceleration (km/s²) of `body` at position `r_km` and inertial velocity `v_kmps`.
    fn acceleration(&self, r_km: Vec3, v_kmps: Vec3, body: &Body) -> Vec3;
}

/// Point-mass gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointMass {
    /// Gravitational parameter (km³/s²).
    pub mu: f64,
}

impl ForceTerm for PointMass {
    #[inline(always)]
    fn acceleration(&self, r: Vec3, _v: Vec3, _body: &Body) -> Vec3 {
        let r2 = r.norm2();
        r * (-self.mu / (r2 * r2.sqrt()))
    }
}

/// The zonal harmonics J2 … J`degree` of the potential U = (μ / r) [1 − Σ J_k (R / r)^k P_k(z / r)]:
/// the term gives the acceleration of the sum, without the point mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zonal {
    /// Gravitational parameter (km³/s²).
    pub mu: f64,
    /// The reference (equatorial) radius R (km).
    pub radius_km: f64,
    /// J_k by degree k (0 and 1 unused).
    pub j: [f64; 7],
    /// The highest degree included (2 … 6).
    pub degree: usize,
}

impl Zonal {
    /// The Earth's J2 alone.
    #[inline]
    pub fn earth_j2() -> Zonal {
        Zonal {
            mu: MU_EARTH_KM3_S2,
            radius_km: R_EARTH_KM,
            j: ZONAL_EARTH,
            degree: 2,
        }
    }

    /// The Earth's J2 … J6.
    #[inline]
    pub fn earth_j2_j6() -> Zonal {
        Zonal {
            degree: 6,
            ..Zonal::earth_j2()
        }
    }

    /// The zonal part of the potential, −μ Σ J_k R^k P_k(z / r) / r^(k+1) (km²/s²): the potential of
    /// the whole field is μ / r plus this.
    #[inline]
    pub fn potential(&self, r: Vec3) -> f64 {
        let rn = r.norm();
        let (p, _) = legendre(r.z / rn, self.degree);
        let q = self.radius_km / rn;
        let mut qk = q;
        let mut sum = 0.0;
        for (j, pk) in self.j.iter().zip(&p).take(self.degree + 1).skip(2) {
            qk *= q;
            sum += j * qk * pk;
        }
        -self.mu / rn * sum
    }
}

/// Legendre polynomials P_0 … P_degree at `s` and their derivatives.
#[inline(always)]
fn legendre(s: f64, degree: usize) -> ([f64; 7], [f64; 7]) {
    let (mut p, mut dp) = ([0.0; 7], [0.0; 7]);
    p[0] = 1.0;
    p[1] = s;
    dp[1] = 1.0;
    // 1 / (n + 1), so that the recurrence takes no division.
    const INV: [f64; 7] = [1.0, 0.5, 1.0 / 3.0, 0.25, 0.2, 1.0 / 6.0, 1.0 / 7.0];
    for n in 1..degree {
        let nf = n as f64;
        p[n + 1] = ((2.0 * nf + 1.0) * s * p[n] - nf * p[n - 1]) * INV[n];
        dp[n + 1] = dp[n - 1] + (2.0 * nf + 1.0) * p[n];
    }
    (p, dp)
}

impl ForceTerm for Zonal {
    #[inline(always)]
    fn acceleration(&self, r: Vec3, _v: Vec3, _body: &Body) -> Vec3 {
        self.acceleration_at(r, 1.0 / r.norm())
    }
}

impl Zonal {
    /// a = Σ μ J_k R^k / r^(k+2) [((k+1) P_k + s P_k') r̂ − P_k' ẑ], s = z / r, given 1 / |r|.
    #[inline(always)]
    pub fn acceleration_at(&self, r: Vec3, inv_r: f64) -> Vec3 {
        match self.degree {
            2 => self.j2_acceleration_at(r, inv_r),
            // The Earth's J2 … J6, unrolled: the same operations in the same order.
            6 => self.sum_at::<6>(r, inv_r),
            d => self.sum_at_degree(r, inv_r, d),
        }
    }

    #[inline(always)]
    fn sum_at<const D: usize>(&self, r: Vec3, inv_r: f64) -> Vec3 {
        self.sum_at_degree(r, inv_r, D)
    }

    #[inline(always)]
    fn sum_at_degree(&self, r: Vec3, inv_r: f64, degree: usize) -> Vec3 {
        let s = r.z * inv_r;
        let (p, dp) = legendre(s, degree);
        let q = self.radius_km * inv_r;
        let mut qk = q;
        let (mut radial, mut axial) = (0.0, 0.0);
        for k in 2..=degree {
            qk *= q;
            let c = self.j[k] * qk;
            radial += c * ((k as f64 + 1.0) * p[k] + s * dp[k]);
            axial += c * dp[k];
        }
        let scale = self.mu * inv_r * inv_r;
        let mut a = r * (scale * radial * inv_r);
        a.z -= scale * axial;
        a
    }
}

impl Zonal {
    /// J2 alone in closed form: a = −(3/2) J2 μ R² / r⁵ [x (1 − 5s²), y (1 − 5s²), z (3 − 5s²)], the
    /// general sum's k = 2 term (tested against it).
    #[inline(always)]
    pub fn j2_acceleration_at(&self, r: Vec3, inv_r: f64) -> Vec3 {
        let inv_r2 = inv_r * inv_r;
        let s2 = r.z * r.z * inv_r2;
        let q = self.radius_km * self.radius_km * inv_r2;
        let k = -1.5 * self.j[2] * self.mu * q * inv_r2 * inv_r;
        let w = 5.0 * s2;
        Vec3::new(
            k * r.x * (1.0 - w),
            k * r.y * (1.0 - w),
            k * r.z * (3.0 - w),
        )
    }
}

/// Vallado's exponential atmosphere (Table 8-4): base altitude (km), density there (kg/m³) and scale
/// height (km), for the layers from the surface to 1000 km; the 1000 km layer goes on above it.
const ATMOSPHERE: [(f64, f64, f64); 28] = [
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
];

/// The layer of each 10 km band of altitude from 0 to 1000 km (the bands' edges are the table's).
const LAYER_OF_BAND: [u8; 100] = {
    let mut bands = [0u8; 100];
    let mut b = 0;
    while b < 100 {
        let h = (b * 10) as f64;
        let mut i = 0;
        while i + 1 < ATMOSPHERE.len() && ATMOSPHERE[i + 1].0 <= h {
            i += 1;
        }
        bands[b] = i as u8;
        b += 1;
    }
    bands
};

/// The layer an altitude (km, not negative) lies in: its 10 km band's, the 1000 km layer's above.
#[inline(always)]
fn layer_of(h_km: f64) -> usize {
    match (h_km * 0.1) as usize {
        band if band < LAYER_OF_BAND.len() => LAYER_OF_BAND[band] as usize,
        _ => ATMOSPHERE.len() - 1,
    }
}

/// The exponential atmosphere's density (kg/m³) at altitude `h_km` (the surface's below it, the
/// 1000 km layer's above it).
#[inline(always)]
pub fn density_kg_m3(h_km: f64) -> f64 {
    let h = h_km.max(0.0);
    let i = layer_of(h);
    let (h0, rho0, _) = ATMOSPHERE[i];
    rho0 * ((h0 - h) * INV_SCALE_HEIGHT[i]).exp()
}

/// The densities (kg/m³) at two altitudes at once, `h2_km` near `h1_km`: where both lie in one layer
/// and less than a tenth of its scale height apart, the second is the first times exp(Δ), Δ by a
/// Taylor series (to a part in 1e15), not a second `exp`.
#[inline(always)]
pub fn densities_kg_m3(h1_km: f64, h2_km: f64) -> (f64, f64) {
    let (h1, h2) = (h1_km.max(0.0), h2_km.max(0.0));
    let (i, j) = (layer_of(h1), layer_of(h2));
    let (h0, rho0, _) = ATMOSPHERE[i];
    let rho1 = rho0 * ((h0 - h1) * INV_SCALE_HEIGHT[i]).exp();
    let x = (h1 - h2) * INV_SCALE_HEIGHT[i];
    if i != j || x.abs() > 0.1 {
        return (rho1, density_kg_m3(h2));
    }
    // exp(x) = Σ x^k / k!, |x| ≤ 0.1: the terms past the ninth are below 3e-16 of the sum.
    let mut term = 1.0;
    let mut sum = 1.0;
    for inv_k in &INV_FACTORIAL_STEP[1..] {
        term *= x * inv_k;
        sum += term;
    }
    (rho1, rho1 * sum)
}

/// 1 / k, for the series' terms.
const INV_FACTORIAL_STEP: [f64; 10] = [
    1.0,
    1.0,
    0.5,
    1.0 / 3.0,
    0.25,
    0.2,
    1.0 / 6.0,
    1.0 / 7.0,
    0.125,
    1.0 / 9.0,
];

/// 1 / scale height of each layer, so that a density takes no division.
const INV_SCALE_HEIGHT: [f64; 28] = {
    let mut inv = [0.0; 28];
    let mut i = 0;
    while i < 28 {
        inv[i] = 1.0 / ATMOSPHERE[i].2;
        i += 1;
    }
    inv
};

/// Drag in the exponential atmosphere, which co-rotates with the Earth:
/// a = −½ ρ(h) B |v_rel| v_rel, v_rel = v − ω_E × r, h = |r| − R.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// The Earth's rotation rate about z (rad/s).
    pub omega_rad_s: f64,
    /// The radius altitude is measured from (km).
    pub radius_km: f64,
}

impl Drag {
    /// The Earth's atmosphere.
    #[inline]
    pub fn earth() -> Drag {
        Drag {
            omega_rad_s: OMEGA_EARTH_RAD_S,
            radius_km: R_EARTH_KM,
        }
    }

    /// The velocity relative to the atmosphere at `r`.
    #[inline]
    pub fn relative_velocity(&self, r: Vec3, v: Vec3) -> Vec3 {
        Vec3::new(
            v.x + self.omega_rad_s * r.y,
            v.y - self.omega_rad_s * r.x,
            v.z,
        )
    }
}

impl ForceTerm for Drag {
    #[inline(always)]
    fn acceleration(&self, r: Vec3, v: Vec3, body: &Body) -> Vec3 {
        self.acceleration_at(r, r.norm(), v, body)
    }
}

impl Drag {
    /// The acceleration, given |r|.
    #[inline(always)]
    pub fn acceleration_at(&self, r: Vec3, r_km: f64, v: Vec3, body: &Body) -> Vec3 {
        if body.ballistic_m2_kg == 0.0 {
            return Vec3::ZERO;
        }
        self.with_density(r, v, body, density_kg_m3(r_km - self.radius_km))
    }

    /// The acceleration at density `rho_kg_m3`.
    #[inline(always)]
    pub(crate) fn with_density(&self, r: Vec3, v: Vec3, body: &Body, rho_kg_m3: f64) -> Vec3 {
        let vr = self.relative_velocity(r, v);
        // ρ B is per metre; per km it is a thousand times that.
        vr * (-0.5 * rho_kg_m3 * body.ballistic_m2_kg * 1e3 * vr.norm())
    }
}

/// The gravity of a truth model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GravityModel {
    /// The point mass alone.
    PointMass,
    /// The point mass and J2.
    J2,
    /// The point mass and J2 … J6.
    Zonal,
}

/// The forces of a truth model: point-mass gravity, and the zonal, drag and far terms it includes.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceModel {
    /// Point-mass gravity.
    pub point_mass: PointMass,
    /// The zonal harmonics, where modelled.
    pub zonal: Option<Zonal>,
    /// Drag, where modelled.
    pub drag: Option<Drag>,
    /// The Sun, the Moon and radiation pressure, where modelled: the only terms that depend on time.
    pub far: Option<crate::far::FarWorld>,
}

impl ForceModel {
    /// The Earth's forces for `gravity`, with drag where `drag`.
    #[inline]
    pub fn earth(gravity: GravityModel, drag: bool) -> ForceModel {
        ForceModel {
            point_mass: PointMass {
                mu: MU_EARTH_KM3_S2,
            },
            zonal: match gravity {
                GravityModel::PointMass => None,
                GravityModel::J2 => Some(Zonal::earth_j2()),
                GravityModel::Zonal => Some(Zonal::earth_j2_j6()),
            },
            drag: drag.then(Drag::earth),
            far: None,
        }
    }

    /// These forces with the far world's `far` (none where it has no term on).
    #[inline]
    pub fn with_far(self, far: crate::far::FarWorld) -> ForceModel {
        ForceModel {
            far: far.terms.any().then_some(far),
            ..self
        }
    }

    /// The gravitational part of the acceleration (conservative: point mass and zonal terms), the
    /// terms sharing one square root and one division.
    #[inline(always)]
    pub fn gravity(&self, r: Vec3) -> Vec3 {
        self.gravity_at(r, 1.0 / r.norm())
    }

    #[inline(always)]
    fn gravity_at(&self, r: Vec3, inv_r: f64) -> Vec3 {
        let mut a = r * (-self.point_mass.mu * inv_r * inv_r * inv_r);
        if let Some(z) = &self.zonal {
            a += z.acceleration_at(r, inv_r);
        }
        a
    }
}

impl ForceModel {
    /// The accelerations of two bodies close together (a target and its chaser) at `t_s` past
    /// t = 0, their densities taken together ([`densities_kg_m3`]).
    #[inline(always)]
    pub fn pair_accelerations(
        &self,
        t_s: f64,
        (r1, v1, b1): (Vec3, Vec3, &Body),
        (r2, v2, b2): (Vec3, Vec3, &Body),
    ) -> (Vec3, Vec3) {
        let (n1, n2) = (r1.norm(), r2.norm());
        let mut a1 = self.gravity_at(r1, 1.0 / n1);
        let mut a2 = self.gravity_at(r2, 1.0 / n2);
        if let Some(d) = &self.drag {
            let (rho1, rho2) = densities_kg_m3(n1 - d.radius_km, n2 - d.radius_km);
            if b1.ballistic_m2_kg != 0.0 {
                a1 += d.with_density(r1, v1, b1, rho1);
            }
            if b2.ballistic_m2_kg != 0.0 {
                a2 += d.with_density(r2, v2, b2, rho2);
            }
        }
        if let Some(f) = &self.far {
            let [f1, f2] = f.accelerations(t_s, [r1, r2], [b1.srp_m2_kg, b2.srp_m2_kg]);
            a1 += f1;
            a2 += f2;
        }
        (a1, a2)
    }

    /// The terms' sum on `body` at `t_s` past t = 0, sharing |r| and its inverse.
    #[inline(always)]
    pub fn acceleration(&self, t_s: f64, r: Vec3, v: Vec3, body: &Body) -> Vec3 {
        let rn = r.norm();
        let mut a = self.gravity_at(r, 1.0 / rn);
        if let Some(d) = &self.drag {
            a += d.acceleration_at(r, rn, v, body);
        }
        if let Some(f) = &self.far {
            let [fa] = f.accelerations(t_s, [r], [body.srp_m2_kg]);
            a += fa;
        }
        a
    }
}
