//! Navigation in the loop, its core: the relative-state sensors (their measurement functions and
//! Jacobians) and an extended Kalman filter of the Hill state, with two more states for the angles'
//! Gauss–Markov biases where a sensor measures angles with a bias. Everything is fixed-size and on the
//! stack: a run makes hundreds of updates, none allocates.
//!
//! Angles are of the relative position ρ = (x, y, z) in Hill axes: azimuth atan2(y, x) in the orbit plane
//! from the radial axis, elevation atan2(z, √(x² + y²)) out of it. Units are the crate's: km, km/s, rad.

// Matrix arithmetic reads best by its indices.
#![allow(clippy::needless_range_loop)]

use crate::Vec3;
use crate::cw::HillStm;

/// The filter's states: the relative position and velocity (Hill axes), then the azimuth and
/// elevation biases (rad; held at zero with zero covariance where the sensor has none).
pub const STATES: usize = 8;

/// A square matrix of the filter's size.
pub type Cov = [[f64; STATES]; STATES];

/// What a sensor measures, and how well.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sensor {
    /// The relative position per Hill axis, with noise σ per axis (km): linear, the check case.
    Position {
        /// Noise per axis (km).
        sigma_km: f64,
    },
    /// Range (noise σ₀ + k·range) and azimuth and elevation (noise σ each, rad), as a LIDAR.
    RangeAngles {
        /// The range noise's fixed part (km).
        range_sigma_km: f64,
        /// Its part proportional to the range.
        range_sigma_frac: f64,
        /// The angles' noise (rad).
        angle_sigma_rad: f64,
    },
    /// Azimuth and elevation alone (noise σ each, rad), as a camera.
    Angles {
        /// The angles' noise (rad).
        angle_sigma_rad: f64,
    },
}

/// At most three measured quantities.
pub const MAX_MEASURED: usize = 3;

/// One measurement, or its prediction: `len` quantities in order (position x, y, z; or range,
/// azimuth, elevation; or azimuth, elevation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// How many of `values` count.
    pub len: usize,
    /// The values (km, rad).
    pub values: [f64; MAX_MEASURED],
}

impl Sensor {
    /// Whether which of the quantities are angles (an innovation of an angle is wrapped).
    #[inline]
    fn angles_from(self) -> usize {
        match self {
            Sensor::Position { .. } => MAX_MEASURED,
            Sensor::RangeAngles { .. } => 1,
            Sensor::Angles { .. } => 0,
        }
    }

    /// How many quantities the sensor measures.
    #[inline]
    pub fn measured(self) -> usize {
        match self {
            Sensor::Position { .. } | Sensor::RangeAngles { .. } => 3,
            Sensor::Angles { .. } => 2,
        }
    }

    /// The quantities a sensor at the chaser reads of `rho_km`, with the angle biases `bias_rad`
    /// (azimuth, elevation) added; no noise.
    #[inline]
    pub fn measure(self, rho_km: Vec3, bias_rad: [f64; 2]) -> Measured {
        let (x, y, z) = (rho_km.x, rho_km.y, rho_km.z);
        let az = y.atan2(x) + bias_rad[0];
        let el = z.atan2(x.hypot(y)) + bias_rad[1];
        match self {
            Sensor::Position { .. } => Measured {
                len: 3,
                values: [x, y, z],
            },
            Sensor::RangeAngles { .. } => Measured {
                len: 3,
                values: [rho_km.norm(), az, el],
            },
            Sensor::Angles { .. } => Measured {
                len: 2,
                values: [az, el, 0.0],
            },
        }
    }

    /// Each quantity's noise σ at range `range_km` (km, rad).
    #[inline]
    pub fn sigmas(self, range_km: f64) -> [f64; MAX_MEASURED] {
        match self {
            Sensor::Position { sigma_km } => [sigma_km; 3],
            Sensor::RangeAngles {
                range_sigma_km,
                range_sigma_frac,
                angle_sigma_rad,
            } => [
                range_sigma_km + range_sigma_frac * range_km,
                angle_sigma_rad,
                angle_sigma_rad,
            ],
            Sensor::Angles { angle_sigma_rad } => [angle_sigma_rad, angle_sigma_rad, 0.0],
        }
    }

    /// The measurement's Jacobian in the filter's states at `rho_km` (rows as [`Sensor::measure`]'s
    /// quantities; the biases enter the angles with unit weight).
    #[inline]
    pub fn jacobian(self, rho_km: Vec3) -> [[f64; STATES]; MAX_MEASURED] {
        let (x, y, z) = (rho_km.x, rho_km.y, rho_km.z);
        let p2 = x * x + y * y;
        let p = p2.sqrt();
        let r2 = p2 + z * z;
        let r = r2.sqrt();
        let range = [x / r, y / r, z / r];
        let az = [-y / p2, x / p2, 0.0];
        let el = [-x * z / (r2 * p), -y * z / (r2 * p), p / r2];
        let mut h = [[0.0; STATES]; MAX_MEASURED];
        let mut put = |row: usize, pos: [f64; 3], bias: Option<usize>| {
            h[row][..3].copy_from_slice(&pos);
            if let Some(b) = bias {
                h[row][6 + b] = 1.0;
            }
        };
        match self {
            Sensor::Position { .. } => {
                put(0, [1.0, 0.0, 0.0], None);
                put(1, [0.0, 1.0, 0.0], None);
                put(2, [0.0, 0.0, 1.0], None);
            }
            Sensor::RangeAngles { .. } => {
                put(0, range, None);
                put(1, az, Some(0));
                put(2, el, Some(1));
            }
            Sensor::Angles { .. } => {
                put(0, az, Some(0));
                put(1, el, Some(1));
            }
        }
        h
    }
}

/// An angle's difference wrapped into (−π, π].
#[inline]
fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > PI {
        a - TAU * ((a + PI) / TAU).floor()
    } else if a <= -PI {
        a + TAU * ((PI - a) / TAU).floor()
    } else {
        a
    }
}

/// The extended Kalman filter: the estimate and its covariance (km, km/s, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ekf {
    /// The estimated state: ρ, ρ̇, then the azimuth and elevation biases.
    pub x: [f64; STATES],
    /// Its covariance.
    pub p: Cov,
    /// The states in play: the six of the relative state, or eight where the biases are
    /// estimated (the biases' rows and columns are otherwise zero, and left out of the products).
    n: usize,
}

/// One measurement update's linearization: its gain, Jacobian and noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gain {
    /// How many quantities the sensor measures (the rows that count).
    pub len: usize,
    /// The Kalman gain K (states × measured).
    pub k: [[f64; MAX_MEASURED]; STATES],
    /// The measurement's Jacobian H by the state.
    pub h: [[f64; STATES]; MAX_MEASURED],
    /// The noise variances, R's diagonal.
    pub r: [f64; MAX_MEASURED],
    /// S⁻¹, the innovation's inverse covariance.
    pub s_inv: [[f64; MAX_MEASURED]; MAX_MEASURED],
}

/// The 6×6 CW state-transition matrix's blocks as the filter's (the biases' rows and columns left
/// to [`Ekf::predict`]).
#[inline]
pub fn stm_of(m: &HillStm) -> [[f64; 6]; 6] {
    let mut phi = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            phi[i][j] = m.rr.0[i][j];
            phi[i][j + 3] = m.rv.0[i][j];
            phi[i + 3][j] = m.vr.0[i][j];
            phi[i + 3][j + 3] = m.vv.0[i][j];
        }
    }
    phi
}

/// White acceleration noise of spectral density `q` (km²/s³) over `dt_s`, per Hill axis: the
/// covariance it adds to position and velocity, [[q t³/3, q t²/2], [q t²/2, q t]] (the
/// double integrator's; CW's coupling over a measurement interval is a small fraction of it).
#[inline]
pub fn white_acceleration(q: f64, dt_s: f64) -> [[f64; 6]; 6] {
    let (pp, pv, vv) = (q * dt_s.powi(3) / 3.0, q * dt_s * dt_s / 2.0, q * dt_s);
    let mut out = [[0.0; 6]; 6];
    for i in 0..3 {
        out[i][i] = pp;
        out[i][i + 3] = pv;
        out[i + 3][i] = pv;
        out[i + 3][i + 3] = vv;
    }
    out
}

impl Ekf {
    /// A filter at `x` with covariance `p`.
    pub fn new(x: [f64; STATES], p: Cov) -> Self {
        let n = if p[6][6] > 0.0 || p[7][7] > 0.0 {
            STATES
        } else {
            6
        };
        Ekf { x, p, n }
    }

    /// Moves the estimate on by `phi` (the relative state's transition), adding `q` to the relative
    /// state's covariance; each bias decays by `bias_decay` (e^(−dt/τ)) and gains `bias_q` of
    /// variance (its Gauss–Markov process over the interval).
    pub fn predict(
        &mut self,
        phi: &[[f64; 6]; 6],
        q: &[[f64; 6]; 6],
        bias_decay: f64,
        bias_q: f64,
    ) {
        let mut f = [[0.0; STATES]; STATES];
        for i in 0..6 {
            f[i][..6].copy_from_slice(&phi[i]);
        }
        f[6][6] = bias_decay;
        f[7][7] = bias_decay;
        let n = self.n;
        let mut x = [0.0; STATES];
        for (i, xi) in x.iter_mut().enumerate().take(n) {
            *xi = (0..n).map(|j| f[i][j] * self.x[j]).sum();
        }
        self.x = x;
        let fp = mul(&f, &self.p, n);
        let mut p = mul_t(&fp, &f, n);
        for i in 0..6 {
            for j in 0..6 {
                p[i][j] += q[i][j];
            }
        }
        if bias_q > 0.0 && n == STATES {
            p[6][6] += bias_q;
            p[7][7] += bias_q;
        }
        self.p = symmetric(p, n);
    }

    /// A commanded burn `dv_kmps` (Hill axes) applied to the estimate, and its execution error's
    /// covariance `exec` (km²/s²) added to the velocity's.
    pub fn burn(&mut self, dv_kmps: Vec3, exec: &[[f64; 3]; 3]) {
        self.x[3] += dv_kmps.x;
        self.x[4] += dv_kmps.y;
        self.x[5] += dv_kmps.z;
        for i in 0..3 {
            for j in 0..3 {
                self.p[3 + i][3 + j] += exec[i][j];
            }
        }
    }

    /// The estimated relative position (km).
    #[inline]
    pub fn position_km(&self) -> Vec3 {
        Vec3::new(self.x[0], self.x[1], self.x[2])
    }

    /// The estimated relative velocity (km/s).
    #[inline]
    pub fn velocity_kmps(&self) -> Vec3 {
        Vec3::new(self.x[3], self.x[4], self.x[5])
    }

    /// Updates with measurement `z` of `sensor` (its noise σ taken at the estimated range), by the
    /// Joseph form. Gives the normalized innovation squared, or `None` where the innovation's
    /// covariance is not positive definite (the update is then skipped).
    pub fn update(&mut self, sensor: Sensor, z: &Measured) -> Option<f64> {
        let rho = self.position_km();
        let predicted = sensor.measure(rho, [self.x[6], self.x[7]]);
        let g = self.gain(sensor, rho)?;
        let m = g.len;
        let first_angle = sensor.angles_from();
        let mut nu = [0.0; MAX_MEASURED];
        for k in 0..m {
            let d = z.values[k] - predicted.values[k];
            nu[k] = if k >= first_angle { wrap(d) } else { d };
        }
        let mut nis = 0.0;
        for a in 0..m {
            for b in 0..m {
                nis += nu[a] * g.s_inv[a][b] * nu[b];
            }
        }
        for (i, xi) in self.x.iter_mut().enumerate() {
            *xi += (0..m).map(|b| g.k[i][b] * nu[b]).sum::<f64>();
        }
        self.correct(&g);
        Some(nis)
    }

    /// The covariance update alone of a measurement of `sensor` linearized at `rho_km` (its noise
    /// σ taken at that range), as linear covariance analysis makes it about a nominal path; gives
    /// the update's gain, Jacobian and noise, or `None` as [`Ekf::update`].
    pub fn update_covariance(&mut self, sensor: Sensor, rho_km: Vec3) -> Option<Gain> {
        let g = self.gain(sensor, rho_km)?;
        self.correct(&g);
        Some(g)
    }

    /// The Kalman gain of a measurement of `sensor` linearized at `rho_km`: K = P Hᵀ S⁻¹ with
    /// S = H P Hᵀ + R.
    fn gain(&self, sensor: Sensor, rho_km: Vec3) -> Option<Gain> {
        let hj = sensor.jacobian(rho_km);
        let sig = sensor.sigmas(rho_km.norm());
        let m = sensor.measured();
        let n = self.n;
        let mut pht = [[0.0; MAX_MEASURED]; STATES];
        for (i, row) in pht.iter_mut().enumerate().take(n) {
            for (k, v) in row.iter_mut().enumerate().take(m) {
                *v = (0..n).map(|j| self.p[i][j] * hj[k][j]).sum();
            }
        }
        let mut s = [[0.0; MAX_MEASURED]; MAX_MEASURED];
        for a in 0..m {
            for b in 0..m {
                s[a][b] = (0..n).map(|j| hj[a][j] * pht[j][b]).sum();
            }
            s[a][a] += sig[a] * sig[a];
        }
        let s_inv = invert_spd(&s, m)?;
        let mut k = [[0.0; MAX_MEASURED]; STATES];
        for i in 0..n {
            for b in 0..m {
                k[i][b] = (0..m).map(|a| pht[i][a] * s_inv[a][b]).sum();
            }
        }
        Some(Gain {
            len: m,
            k,
            h: hj,
            r: std::array::from_fn(|a| sig[a] * sig[a]),
            s_inv,
        })
    }

    /// Joseph's form: (I − K H) P (I − K H)ᵀ + K R Kᵀ, which stays symmetric and positive.
    fn correct(&mut self, g: &Gain) {
        let (m, n) = (g.len, self.n);
        let mut a = [[0.0; STATES]; STATES];
        for i in 0..n {
            for j in 0..n {
                let kh: f64 = (0..m).map(|b| g.k[i][b] * g.h[b][j]).sum();
                a[i][j] = if i == j { 1.0 } else { 0.0 } - kh;
            }
        }
        let mut p = mul_t(&mul(&a, &self.p, n), &a, n);
        for i in 0..n {
            for j in 0..n {
                p[i][j] += (0..m).map(|b| g.k[i][b] * g.r[b] * g.k[j][b]).sum::<f64>();
            }
        }
        self.p = symmetric(p, n);
    }

    /// The normalized estimation error squared of the relative state against the truth (ρ, ρ̇):
    /// eᵀ P⁻¹ e over the six components, or `None` where their covariance is singular.
    pub fn nees(&self, rho_km: Vec3, rhodot_kmps: Vec3) -> Option<f64> {
        let truth = [
            rho_km.x,
            rho_km.y,
            rho_km.z,
            rhodot_kmps.x,
            rhodot_kmps.y,
            rhodot_kmps.z,
        ];
        let mut p6 = [[0.0; 6]; 6];
        for i in 0..6 {
            p6[i].copy_from_slice(&self.p[i][..6]);
        }
        let e: [f64; 6] = std::array::from_fn(|i| self.x[i] - truth[i]);
        let l = cholesky(&p6)?;
        // Solve L y = e; NEES = |y|².
        let mut y = [0.0; 6];
        for i in 0..6 {
            let s: f64 = (0..i).map(|j| l[i][j] * y[j]).sum();
            y[i] = (e[i] - s) / l[i][i];
        }
        Some(y.iter().map(|v| v * v).sum())
    }
}

/// a b over the leading n×n blocks.
fn mul(a: &Cov, b: &Cov, n: usize) -> Cov {
    let mut out = [[0.0; STATES]; STATES];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i][k];
            if aik != 0.0 {
                for j in 0..n {
                    out[i][j] += aik * b[k][j];
                }
            }
        }
    }
    out
}

/// a bᵀ over the leading n×n blocks.
fn mul_t(a: &Cov, b: &Cov, n: usize) -> Cov {
    let mut out = [[0.0; STATES]; STATES];
    for i in 0..n {
        for j in 0..n {
            out[i][j] = (0..n).map(|k| a[i][k] * b[j][k]).sum();
        }
    }
    out
}

fn symmetric(mut p: Cov, n: usize) -> Cov {
    for i in 0..n {
        for j in 0..i {
            let m = 0.5 * (p[i][j] + p[j][i]);
            p[i][j] = m;
            p[j][i] = m;
        }
    }
    p
}

/// The lower Cholesky factor of a symmetric positive definite 6×6 matrix.
fn cholesky(a: &[[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let mut l = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = a[i][i] - s;
                if !(d > 0.0) {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    Some(l)
}

/// The inverse of the leading m×m block of a symmetric positive definite matrix (m ≤ 3), by
/// Gauss–Jordan elimination without pivoting (safe: positive definite).
fn invert_spd(
    s: &[[f64; MAX_MEASURED]; MAX_MEASURED],
    m: usize,
) -> Option<[[f64; MAX_MEASURED]; MAX_MEASURED]> {
    let mut a = *s;
    let mut inv = [[0.0; MAX_MEASURED]; MAX_MEASURED];
    for (i, row) in inv.iter_mut().enumerate().take(m) {
        row[i] = 1.0;
    }
    for c in 0..m {
        let d = a[c][c];
        if !(d > 0.0) {
            return None;
        }
        for j in 0..m {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..m {
            if r != c {
                let f = a[r][c];
                for j in 0..m {
                    a[r][j] -= f * a[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    Some(inv)
}

/// The sensors a manifest names (`sensor`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SensorKind {
    /// The relative position per Hill axis.
    Position,
    /// Range, azimuth and elevation (LIDAR-like).
    RangeAngles,
    /// Azimuth and elevation alone.
    Angles,
}

impl SensorKind {
    /// Every sensor, in the manifest's order.
    pub const ALL: [SensorKind; 3] = [
        SensorKind::Position,
        SensorKind::RangeAngles,
        SensorKind::Angles,
    ];

    /// Its manifest name.
    pub const fn name(self) -> &'static str {
        match self {
            SensorKind::Position => "position",
            SensorKind::RangeAngles => "range-angles",
            SensorKind::Angles => "angles",
        }
    }

    /// The sensor of that name.
    pub fn parse(name: &str) -> Option<SensorKind> {
        SensorKind::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// The filters a manifest names (`filter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FilterKind {
    /// The extended Kalman filter of [`Ekf`].
    Ekf,
}

impl FilterKind {
    /// Every filter, in the manifest's order.
    pub const ALL: [FilterKind; 1] = [FilterKind::Ekf];

    /// Its manifest name.
    pub const fn name(self) -> &'static str {
        match self {
            FilterKind::Ekf => "ekf",
        }
    }

    /// The filter of that name.
    pub fn parse(name: &str) -> Option<FilterKind> {
        FilterKind::ALL.into_iter().find(|s| s.name() == name)
    }
}
