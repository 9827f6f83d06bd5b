//! Linear relative-motion models beside CW, each as a state-transition matrix in closed form:
//! Schweighart–Sedwick's J2-linearized motion about a circular orbit ([`Ss`]) and Yamanaka–Ankersen's
//! motion about an eccentric Keplerian target ([`Ya`]); and the targeting solve any of them shares
//! ([`target_velocity`]). All work in the Hill frame (x radial, y along-track, z cross-track).

use super::consts::{J2_EARTH, MU_EARTH_KM3_S2, R_EARTH_KM};
use super::cw::{GuidanceError, HillStm};
use super::vec3::{Mat3, Vec3};

/// A linear model of relative motion: the matrix that moves a Hill state from `t0_s` over `dt_s`.
pub trait LinearModel: Copy + 'static {
    /// Whether the matrix depends on `dt_s` alone (then legs of equal length share one).
    const TIME_INVARIANT: bool;
    /// What one matrix leaves for the next one to start from (YA: the target's anomaly at the end).
    type Memo: Copy + Default + PartialEq;
    /// [`LinearModel::stm`], starting from what the last matrix left in `memo` and leaving its own.
    #[inline]
    fn stm_memo(&self, t0_s: f64, dt_s: f64, memo: &mut Self::Memo) -> HillStm {
        let _ = memo;
        self.stm(t0_s, dt_s)
    }
    /// The mean motion the model's singularity test scales by (rad/s).
    fn mean_motion_rad_s(&self) -> f64;
    /// The state-transition matrix from `t0_s` over `dt_s`.
    fn stm(&self, t0_s: f64, dt_s: f64) -> HillStm;
    /// The velocity needed at `rho0_km` at `t0_s` to reach `rhof_km` after `dt_s`.
    #[inline]
    fn target_velocity(
        &self,
        t0_s: f64,
        dt_s: f64,
        rho0_km: Vec3,
        rhof_km: Vec3,
    ) -> Result<Vec3, GuidanceError> {
        let stm = self.stm(t0_s, dt_s);
        target_velocity(&stm, self.mean_motion_rad_s(), dt_s, rho0_km, rhof_km)
    }
}

/// CW dynamics of mean motion `n_rad_s`, as a [`LinearModel`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cw {
    /// The mean motion.
    pub n_rad_s: f64,
}

impl LinearModel for Cw {
    const TIME_INVARIANT: bool = true;
    type Memo = ();
    #[inline]
    fn mean_motion_rad_s(&self) -> f64 {
        self.n_rad_s
    }
    #[inline]
    fn stm(&self, _t0_s: f64, dt_s: f64) -> HillStm {
        HillStm::new(self.n_rad_s, dt_s)
    }
    /// CW guidance's own solve, bit for bit.
    #[inline]
    fn target_velocity(
        &self,
        _t0_s: f64,
        dt_s: f64,
        rho0_km: Vec3,
        rhof_km: Vec3,
    ) -> Result<Vec3, GuidanceError> {
        super::cw::CwTransfer::new(self.n_rad_s, dt_s)?.departure_velocity(rho0_km, rhof_km)
    }
}

/// Schweighart–Sedwick's linearized J2 relative motion about a circular orbit of radius a and
/// inclination i, with s = 3 J2 R² / (8 a²) (1 + 3 cos 2i) and c = sqrt(1 + s):
/// x'' = 2 n c y' + (5c² − 2) n² x, y'' = −2 n c x', z'' = −(n c)² z.
///
/// The cross-track equation keeps SS's frequency n c but not its forcing term (the part that comes
/// from the chaser's own inclination and node differing from the target's): it is exact only for
/// chasers near the target's plane, which is where this project's maneuvers fly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ss {
    /// The mean motion n.
    pub n_rad_s: f64,
    /// c = sqrt(1 + s).
    pub c: f64,
}

impl Ss {
    /// SS about an orbit of semi-major axis `a_km`, inclination `inclination_deg`, mean motion `n_rad_s`.
    #[inline]
    pub fn new(n_rad_s: f64, a_km: f64, inclination_deg: f64) -> Ss {
        let s = Self::s(a_km, inclination_deg);
        Ss {
            n_rad_s,
            c: (1.0 + s).sqrt(),
        }
    }

    /// s = 3 J2 R² / (8 a²) (1 + 3 cos 2i).
    #[inline]
    pub fn s(a_km: f64, inclination_deg: f64) -> f64 {
        let ratio = R_EARTH_KM / a_km;
        3.0 * J2_EARTH * ratio * ratio / 8.0
            * (1.0 + 3.0 * (2.0 * inclination_deg.to_radians()).cos())
    }
}

impl LinearModel for Ss {
    const TIME_INVARIANT: bool = true;
    type Memo = ();
    #[inline]
    fn mean_motion_rad_s(&self) -> f64 {
        self.n_rad_s
    }

    /// In closed form: y' + B x = C is kept (B = 2 n c), so x'' = B C − ω² x with
    /// ω² = B² − (5c² − 2) n² = (2 − c²) n², a harmonic oscillator about x_p = B C / ω²; y follows
    /// by integrating y' = C − B x. With c = 1 these are CW's blocks.
    #[inline]
    fn stm(&self, _t0_s: f64, t: f64) -> HillStm {
        let n = self.n_rad_s;
        let b = 2.0 * n * self.c;
        let w = n * (2.0 - self.c * self.c).sqrt();
        let g = b / (w * w);
        let (sn, co) = libm::sincos(w * t);
        let gb = g * b;
        // In-plane partials of (x, y, x', y') by (x0, y0, x0', y0').
        let x_x0 = gb * (1.0 - co) + co;
        let x_vx = sn / w;
        let x_vy = g * (1.0 - co);
        let vx_x0 = (gb - 1.0) * w * sn;
        let vx_vy = g * w * sn;
        let y_x0 = b * t - b * (gb * t + (1.0 - gb) * sn / w);
        let y_vx = -b * (1.0 - co) / (w * w);
        let y_vy = t - gb * (t - sn / w);
        let vy_x0 = b - b * x_x0;
        let vy_vx = -b * sn / w;
        let vy_vy = 1.0 - gb * (1.0 - co);
        let wz = n * self.c;
        let (sz, cz) = libm::sincos(wz * t);
        HillStm {
            rr: Mat3([[x_x0, 0.0, 0.0], [y_x0, 1.0, 0.0], [0.0, 0.0, cz]]),
            rv: Mat3([[x_vx, x_vy, 0.0], [y_vx, y_vy, 0.0], [0.0, 0.0, sz / wz]]),
            vr: Mat3([[vx_x0, 0.0, 0.0], [vy_x0, 0.0, 0.0], [0.0, 0.0, -wz * sz]]),
            vv: Mat3([[co, vx_vy, 0.0], [vy_vx, vy_vy, 0.0], [0.0, 0.0, cz]]),
        }
    }
}

/// The eccentric anomaly at mean anomaly `m_rad` (reduced to [−π, π)) on an orbit of eccentricity
/// `e`, by Newton's method from `guess` (in the same range), to 1e-14 rad; with its sine and cosine.
#[inline]
fn eccentric_anomaly(e: f64, m_rad: f64, guess: f64) -> (f64, f64, f64) {
    let mut big_e = guess;
    let (mut s, mut c) = libm::sincos(big_e);
    for _ in 0..50 {
        let step = (big_e - e * s - m_rad) / (1.0 - e * c);
        big_e -= step;
        (s, c) = libm::sincos(big_e);
        if step.abs() < 1e-14 {
            break;
        }
    }
    (big_e, s, c)
}

/// `m` reduced to [−π, π).
#[inline]
fn reduce(m: f64) -> f64 {
    m - std::f64::consts::TAU * ((m + std::f64::consts::PI) / std::f64::consts::TAU).floor()
}

/// The true anomaly at mean anomaly `m_rad` on an orbit of eccentricity `e` (Kepler's equation by
/// Newton's method), in [−π, π].
#[inline]
pub fn true_anomaly(e: f64, m_rad: f64) -> f64 {
    let m = reduce(m_rad);
    let (big_e, _, _) = eccentric_anomaly(e, m, m + e * m.sin());
    let (s, c) = libm::sincos(big_e / 2.0);
    2.0 * ((1.0 + e).sqrt() * s).atan2((1.0 - e).sqrt() * c)
}

/// The mean anomaly at true anomaly `nu_rad` on an orbit of eccentricity `e`.
#[inline]
pub fn mean_anomaly(e: f64, nu_rad: f64) -> f64 {
    let (s, c) = libm::sincos(nu_rad / 2.0);
    let big_e = 2.0 * ((1.0 - e).sqrt() * s).atan2((1.0 + e).sqrt() * c);
    big_e - e * big_e.sin()
}

/// Yamanaka–Ankersen's relative motion about a Keplerian target of eccentricity e: the
/// Tschauner–Hempel equations with the true anomaly θ as the independent variable, solved in the
/// transformed coordinates x̃ = ρ x (ρ = 1 + e cos θ), x̃' = −e sin θ x + ẋ / (k² ρ), k² = h / p².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ya {
    /// Eccentricity.
    pub e: f64,
    /// Mean motion (rad/s).
    pub n_rad_s: f64,
    /// k² = h / p² (rad/s): θ̇ = k² ρ².
    pub k2: f64,
    /// The mean anomaly at t = 0.
    pub m0_rad: f64,
}

impl Ya {
    /// YA about a target of semi-major axis `a_km`, eccentricity `e`, true anomaly `nu0_rad` at t = 0.
    #[inline]
    pub fn new(a_km: f64, e: f64, nu0_rad: f64) -> Ya {
        let p = a_km * (1.0 - e * e);
        let h = (MU_EARTH_KM3_S2 * p).sqrt();
        Ya {
            e,
            n_rad_s: (MU_EARTH_KM3_S2 / (a_km * a_km * a_km)).sqrt(),
            k2: h / (p * p),
            m0_rad: mean_anomaly(e, nu0_rad),
        }
    }

    /// The target's true anomaly at `t_s`.
    #[inline]
    pub fn anomaly_at(&self, t_s: f64) -> f64 {
        true_anomaly(self.e, self.m0_rad + self.n_rad_s * t_s)
    }

    /// The sine and cosine of the target's true anomaly at `t_s`, and its eccentric anomaly there
    /// (with its mean anomaly reduced to [−π, π)), Newton's method started from `from`: the
    /// eccentric anomaly at an earlier time `t_from` (or, without one, the usual first guess).
    #[inline]
    fn anomaly_trig(&self, t_s: f64, from: Option<(f64, f64)>) -> ((f64, f64), f64) {
        let e = self.e;
        let m = reduce(self.m0_rad + self.n_rad_s * t_s);
        let guess = match from {
            // Near enough for the predictor to beat the usual guess (and keep Newton's method
            // in its basin at high eccentricity).
            Some((t0, e0)) if (self.n_rad_s * (t_s - t0)).abs() < 0.5 => {
                let m0 = reduce(self.m0_rad + self.n_rad_s * t0);
                // A step of Newton's method from E0 along dM, kept on m's branch.
                let dm = self.n_rad_s * (t_s - t0);
                e0 + dm / (1.0 - e * e0.cos()) + (m - m0 - dm)
            }
            _ => m + e * m.sin(),
        };
        let (big_e, se, ce) = eccentric_anomaly(e, m, guess);
        let den = 1.0 - e * ce;
        (((1.0 - e * e).sqrt() * se / den, (ce - e) / den), big_e)
    }

    /// The in-plane matrix over [θ0, θ] (given as their sines and cosines) in YA's own axes
    /// (x along-track, z = −radial), state [x, z, ẋ, ż], and the cross-track one over the same span,
    /// state [y, ẏ].
    #[inline]
    fn blocks(
        &self,
        (s0n, c0n): (f64, f64),
        (sn, cn): (f64, f64),
        dt_s: f64,
    ) -> ([[f64; 4]; 4], [[f64; 2]; 2]) {
        let e = self.e;
        let k2 = self.k2;
        let rho0 = 1.0 + e * c0n;
        let (s0, c0) = (rho0 * s0n, rho0 * c0n);
        let rho = 1.0 + e * cn;
        let (s, c) = (rho * sn, rho * cn);
        let (s2, c2) = (2.0 * sn * cn, cn * cn - sn * sn);
        let s_pr = cn + e * c2;
        let c_pr = -(sn + e * s2);
        let j = k2 * dt_s;
        let ee = 1.0 - e * e;
        // The pseudo-initial values from [x̃0, z̃0, x̃0', z̃0'].
        let p = [
            [
                ee,
                3.0 * e * s0 * (1.0 / rho0 + 1.0 / (rho0 * rho0)),
                -e * s0 * (1.0 + 1.0 / rho0),
                -e * c0 + 2.0,
            ],
            [
                0.0,
                -3.0 * s0 * (1.0 / rho0 + e * e / (rho0 * rho0)),
                s0 * (1.0 + 1.0 / rho0),
                c0 - 2.0 * e,
            ],
            [
                0.0,
                -3.0 * (c0 / rho0 + e),
                c0 * (1.0 + 1.0 / rho0) + e,
                -s0,
            ],
            [0.0, 3.0 * rho0 + e * e - 1.0, -rho0 * rho0, e * s0],
        ];
        // The transformed state at θ from the pseudo-initial values.
        let m = [
            [
                1.0,
                -c * (1.0 + 1.0 / rho),
                s * (1.0 + 1.0 / rho),
                3.0 * rho * rho * j,
            ],
            [0.0, s, c, 2.0 - 3.0 * e * s * j],
            [0.0, 2.0 * s, 2.0 * c - e, 3.0 * (1.0 - 2.0 * e * s * j)],
            [0.0, s_pr, c_pr, -3.0 * e * (s_pr * j + s / (rho * rho))],
        ];
        // To the transformed coordinates at θ0, and back from them at θ.
        let to = [
            [rho0, 0.0, 0.0, 0.0],
            [0.0, rho0, 0.0, 0.0],
            [-e * s0n, 0.0, 1.0 / (k2 * rho0), 0.0],
            [0.0, -e * s0n, 0.0, 1.0 / (k2 * rho0)],
        ];
        let back = [
            [1.0 / rho, 0.0, 0.0, 0.0],
            [0.0, 1.0 / rho, 0.0, 0.0],
            [k2 * e * sn, 0.0, k2 * rho, 0.0],
            [0.0, k2 * e * sn, 0.0, k2 * rho],
        ];
        let mut pm = mul4(&m, &mul4(&p, &to));
        for row in pm.iter_mut() {
            for v in row.iter_mut() {
                *v /= ee;
            }
        }
        let inplane = mul4(&back, &pm);
        // Cross-track: ỹ'' + ỹ = 0 in the transformed coordinates.
        let (sd, cd) = (sn * c0n - cn * s0n, cn * c0n + sn * s0n);
        let to_z = [[rho0, 0.0], [-e * s0n, 1.0 / (k2 * rho0)]];
        let rot = [[cd, sd], [-sd, cd]];
        let back_z = [[1.0 / rho, 0.0], [k2 * e * sn, k2 * rho]];
        let cross = mul2(&back_z, &mul2(&rot, &to_z));
        (inplane, cross)
    }
}

#[inline]
fn mul4(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

#[inline]
fn mul2(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

impl LinearModel for Ya {
    const TIME_INVARIANT: bool = false;
    /// The time and eccentric anomaly the last matrix ended at.
    type Memo = Option<(f64, f64)>;
    #[inline]
    fn mean_motion_rad_s(&self) -> f64 {
        self.n_rad_s
    }

    #[inline]
    fn stm(&self, t0_s: f64, dt_s: f64) -> HillStm {
        self.stm_memo(t0_s, dt_s, &mut None)
    }

    /// Only the anomalies' sines and cosines enter (the secular part is in k² dt), so they need no
    /// unwrapping; a leg that starts where the last one ended starts from its anomaly, and each
    /// anomaly's Kepler solve from the one before it.
    #[inline]
    fn stm_memo(&self, t0_s: f64, dt_s: f64, memo: &mut Self::Memo) -> HillStm {
        let (trig0, e0) = match *memo {
            Some((t, big_e)) if t == t0_s => {
                let (se, ce) = libm::sincos(big_e);
                let den = 1.0 - self.e * ce;
                let e = self.e;
                (((1.0 - e * e).sqrt() * se / den, (ce - e) / den), big_e)
            }
            _ => self.anomaly_trig(t0_s, None),
        };
        let t1 = t0_s + dt_s;
        let (trig1, e1) = self.anomaly_trig(t1, Some((t0_s, e0)));
        *memo = Some((t1, e1));
        let (l, z) = self.blocks(trig0, trig1, dt_s);
        // YA's axes [x along, z = −radial] to Hill's [x radial, y along]: Hill x = −z_L, y = x_L.
        let (idx, sign) = ([1usize, 0usize], [-1.0, 1.0]);
        let at = |hi: usize, hj: usize| {
            // hi, hj in 0..4 over Hill [x, y, ẋ, ẏ]
            let (pi, pj) = (idx[hi % 2] + 2 * (hi / 2), idx[hj % 2] + 2 * (hj / 2));
            sign[hi % 2] * sign[hj % 2] * l[pi][pj]
        };
        let block = |ro: usize, co: usize, zz: f64| {
            Mat3([
                [at(ro, co), at(ro, co + 1), 0.0],
                [at(ro + 1, co), at(ro + 1, co + 1), 0.0],
                [0.0, 0.0, zz],
            ])
        };
        HillStm {
            rr: block(0, 0, z[0][0]),
            rv: block(0, 2, z[0][1]),
            vr: block(2, 0, z[1][0]),
            vv: block(2, 2, z[1][1]),
        }
    }
}

/// The velocity a linear model says is needed at `rho0_km` to reach `rhof_km` over the matrix's
/// span: v0 = Φrv⁻¹ (ρf − Φrr ρ0), refused where Φrv is singular (measured against (n dt)², as CW's).
#[inline]
pub fn target_velocity(
    stm: &HillStm,
    n_rad_s: f64,
    dt_s: f64,
    rho0_km: Vec3,
    rhof_km: Vec3,
) -> Result<Vec3, GuidanceError> {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return Err(GuidanceError::BadTransferTime);
    }
    let d = rhof_km - stm.rr.mul_vec(rho0_km);
    let m = &stm.rv.0;
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let nt = n_rad_s * dt_s;
    if !((det * n_rad_s * n_rad_s).abs() >= 1e-10 * (nt * nt).max(1.0)) {
        return Err(GuidanceError::Singular);
    }
    let vz = if (m[2][2] * n_rad_s).abs() < 1e-10 {
        if d.z.abs() <= 1e-12 * (1.0 + rho0_km.z.abs() + rhof_km.z.abs()) {
            0.0
        } else {
            return Err(GuidanceError::Singular);
        }
    } else {
        d.z / m[2][2]
    };
    Ok(Vec3::new(
        (m[1][1] * d.x - m[0][1] * d.y) / det,
        (-m[1][0] * d.x + m[0][0] * d.y) / det,
        vz,
    ))
}
