//! Exact two-body propagation: Kepler's problem solved by the universal variable (any conic) and, for
//! ellipses, by a safeguarded Halley iteration on the change of eccentric anomaly (the fast path).
//! Both reduce the span modulo the period, so many revolutions cost no accuracy.

use super::frames::InertialState;
use super::vec3::Vec3;
use std::f64::consts::TAU;

mod lanes;
mod track;

pub use lanes::{LANES, Lanes, StateLanes, coast_lanes};
pub use track::{Track, TrackStep, step_beside};

/// Why a Kepler propagation failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum KeplerError {
    /// The iteration did not converge within its budget.
    #[error("Kepler solver did not converge")]
    NoConvergence,
    /// The state or the result is not finite (a collision with the centre, say).
    #[error("Kepler propagation produced a non-finite state")]
    NonFinite,
}

/// Eccentricity above which the fast elliptic path hands over to the universal variable.
const FAST_PATH_MAX_ECC: f64 = 0.95;

/// An angle with its sine and cosine: a nearby orbit's mean-anomaly change over the same span (the
/// target's, for a chaser close to it), from which the solver's first sine and cosine follow by a short
/// series instead of a libm call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleHint {
    /// The angle (rad).
    pub angle: f64,
    /// Its sine.
    pub sin: f64,
    /// Its cosine.
    pub cos: f64,
}

impl AngleHint {
    /// The hint of angle zero.
    pub const ZERO: AngleHint = AngleHint {
        angle: 0.0,
        sin: 0.0,
        cos: 1.0,
    };
    /// The hint of `angle`, its sine and cosine computed.
    #[inline]
    pub fn new(angle: f64) -> Self {
        let (sin, cos) = libm::sincos(angle);
        AngleHint { angle, sin, cos }
    }

    /// The hint of `angle` reduced to within pi (as the solver reduces a span's mean-anomaly change).
    #[inline]
    pub fn reduced(angle: f64) -> Self {
        AngleHint::new(within_pi(angle))
    }

    /// The hint of this angle plus `other`'s, by angle addition; the angle is reduced to within pi as
    /// the solver reduces a span's mean-anomaly change, so that the two stay comparable.
    #[inline(always)]
    pub fn plus(&self, other: &AngleHint) -> Self {
        AngleHint {
            angle: within_pi(self.angle + other.angle),
            sin: self.sin * other.cos + self.cos * other.sin,
            cos: self.cos * other.cos - self.sin * other.sin,
        }
    }
}

/// `angle` less the whole turns that bring it within pi; spans of up to half a revolution (the common
/// case: one leg) are left as they are.
#[inline(always)]
fn within_pi(angle: f64) -> f64 {
    if angle.abs() <= std::f64::consts::PI {
        angle
    } else {
        angle - TAU * (angle / TAU).round()
    }
}

/// Propagates `s` by `dt_s` seconds under point-mass gravity `mu` (km^3/s^2). Any conic, any span.
#[inline]
pub fn propagate(mu: f64, s: &InertialState, dt_s: f64) -> Result<InertialState, KeplerError> {
    propagate_hinted(mu, s, dt_s, None)
}

/// [`propagate`] with the first sine and cosine from `hint` (a nearby orbit's mean-anomaly change over
/// the span): the same result to rounding, without a libm call.
#[inline(always)]
pub fn propagate_hinted(
    mu: f64,
    s: &InertialState,
    dt_s: f64,
    hint: Option<AngleHint>,
) -> Result<InertialState, KeplerError> {
    match begin(mu, s, dt_s, hint) {
        Begin::Same => Ok(*s),
        Begin::Fast(mut e) => {
            e.iterate();
            e.finish(s)
        }
        Begin::Universal => propagate_universal(mu, s, dt_s),
    }
}

/// How a two-body propagation's end position moves with its start velocity, the start position and
/// the span held: ∂r/∂v0 = g I + r0 w1ᵀ + v0 w2ᵀ (g Lagrange's coefficient; w1 and w2 the gradients
/// of f and g in v0, through the semi-major axis, r0 · v0 and Kepler's equation).
#[derive(Clone, Copy, Debug)]
pub struct PositionFromVelocity {
    g: f64,
    r0: Vec3,
    v0: Vec3,
    w1: Vec3,
    w2: Vec3,
}

impl PositionFromVelocity {
    /// The end position's change (km) for a start velocity change `dv` (km/s), to first order.
    #[inline]
    pub fn apply(&self, dv: Vec3) -> Vec3 {
        dv * self.g + self.r0 * self.w1.dot(dv) + self.v0 * self.w2.dot(dv)
    }

    /// The start velocity change that moves the end position by `dr_km`, to first order: the
    /// matrix is g I plus a rank-two part, so its inverse needs a 2x2 solve (Woodbury). `None` where
    /// it is singular (a span of whole revolutions).
    #[inline]
    pub fn solve(&self, dr_km: Vec3) -> Option<Vec3> {
        let g = self.g;
        // With c1 = w1 · dv and c2 = w2 · dv: g dv = dr - r0 c1 - v0 c2.
        let (a11, a12) = (g + self.w1.dot(self.r0), self.w1.dot(self.v0));
        let (a21, a22) = (self.w2.dot(self.r0), g + self.w2.dot(self.v0));
        let (b1, b2) = (self.w1.dot(dr_km), self.w2.dot(dr_km));
        let det = a11 * a22 - a12 * a21;
        let scale = (a11.abs() + a12.abs()) * (a21.abs() + a22.abs());
        if !(det.abs() > 1e-12 * scale && g.abs() > 0.0) {
            return None;
        }
        let c1 = (b1 * a22 - b2 * a12) / det;
        let c2 = (a11 * b2 - a21 * b1) / det;
        let dv = (dr_km - self.r0 * c1 - self.v0 * c2) * (1.0 / g);
        dv.is_finite().then_some(dv)
    }
}

/// [`propagate_hinted`] and, where `wanted` says so of the end state, how the end position moves
/// with the start velocity ([`PositionFromVelocity`]; on the elliptic fast path only, else `None`).
#[inline]
pub fn propagate_with_jacobian(
    mu: f64,
    s: &InertialState,
    dt_s: f64,
    hint: Option<AngleHint>,
    wanted: impl FnOnce(&InertialState) -> bool,
) -> Result<(InertialState, Option<PositionFromVelocity>), KeplerError> {
    match begin(mu, s, dt_s, hint) {
        Begin::Same => Ok((*s, None)),
        Begin::Fast(mut e) => {
            e.iterate();
            let end = e.finish(s)?;
            let jacobian = wanted(&end).then(|| e.position_from_velocity(mu, s, dt_s));
            Ok((end, jacobian))
        }
        Begin::Universal => Ok((propagate_universal(mu, s, dt_s)?, None)),
    }
}

/// Why a coast has no end state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CoastError {
    /// The solver failed.
    Kepler(KeplerError),
    /// The conic passes below the floor during the coast, down to this radius (km).
    BelowFloor {
        /// The lowest radius reached.
        min_radius_km: f64,
    },
}

/// Propagates `s` by `dt_s` as [`propagate`] does (`hint`: the first sine and cosine, the same result
/// to rounding), and checks the coast against passing below
/// `floor_km` as [`leg_dips_below`] does; the elliptic fast path settles the common case (a periapsis
/// well above the floor) from the elements it already has, with no square root or division.
#[inline(always)]
pub fn coast(
    mu: f64,
    s: &InertialState,
    dt_s: f64,
    hint: Option<AngleHint>,
    floor_km: f64,
) -> Result<InertialState, CoastError> {
    let end = match begin(mu, s, dt_s, hint) {
        Begin::Same => return Ok(*s),
        Begin::Fast(mut e) => {
            e.iterate();
            let end = e.finish(s).map_err(CoastError::Kepler)?;
            if e.periapsis_clears(floor_km) {
                return Ok(end);
            }
            end
        }
        Begin::Universal => propagate_universal(mu, s, dt_s).map_err(CoastError::Kepler)?,
    };
    match leg_dips_below(mu, s, dt_s, &end, floor_km) {
        Some(min_radius_km) => Err(CoastError::BelowFloor { min_radius_km }),
        None => Ok(end),
    }
}

/// How a propagation proceeds: nothing to do, the elliptic fast path (mid-iteration), or the universal
/// variable.
#[derive(Clone, Copy, Debug)]
enum Begin {
    Same,
    Fast(Elliptic),
    Universal,
}

/// 1/mu without a division where `mu` is a constant (the division folds).
#[inline(always)]
fn inv(mu: f64) -> f64 {
    1.0 / mu
}

#[inline(always)]
fn begin(mu: f64, s: &InertialState, dt_s: f64, hint: Option<AngleHint>) -> Begin {
    if dt_s == 0.0 {
        return Begin::Same;
    }
    let r0 = s.r_km.norm();
    let inv_r0 = 1.0 / r0;
    // The same expression as the universal-variable path: over many revolutions of an eccentric orbit
    // one ulp of energy moves the phase by 1e-12, and the two paths should agree to rounding.
    let alpha = 2.0 * inv_r0 - s.v_kmps.norm2() * inv(mu);
    if alpha > 0.0 {
        let q = (alpha * inv(mu)).sqrt(); // sqrt(alpha / mu) = 1 / sqrt(mu a)
        let ecos = 1.0 - r0 * alpha;
        let esin = s.r_km.dot(s.v_kmps) * q;
        let e2 = ecos * ecos + esin * esin;
        if e2 < FAST_PATH_MAX_ECC * FAST_PATH_MAX_ECC {
            return Begin::Fast(Elliptic::start(
                mu, inv_r0, alpha, q, ecos, esin, e2, dt_s, hint,
            ));
        }
    }
    Begin::Universal
}

/// The elliptic fast path between iterations. The unknown x is the change of eccentric anomaly; with
/// F(x) = x + esin (1 - cos x) - ecos sin x - m increasing (F' = r / a > 0), the root lies in m ± 2e.
#[derive(Clone, Copy, Debug)]
struct Elliptic {
    inv_r0: f64,
    /// 1 / a.
    alpha: f64,
    /// e cos E0 and e sin E0, and e^2.
    ecos: f64,
    esin: f64,
    e2: f64,
    /// a, 1 / n (n the mean motion), and -mu q / r0: the end's coefficients need no division but one.
    a: f64,
    inv_n: f64,
    fdot_scale: f64,
    /// sqrt(1 / (mu a)).
    q: f64,
    /// The mean-anomaly change (reduced to within pi).
    m: f64,
    x: f64,
    sx: f64,
    cx: f64,
    lo: f64,
    hi: f64,
    enough: f64,
    iterations: u32,
    done: bool,
}

/// Halley iterations allowed (the bracket halves at least every other one).
const MAX_ITERATIONS: u32 = 60;

impl Elliptic {
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn start(
        mu: f64,
        inv_r0: f64,
        alpha: f64,
        q: f64,
        ecos: f64,
        esin: f64,
        e2: f64,
        dt_s: f64,
        hint: Option<AngleHint>,
    ) -> Self {
        let n = alpha * mu * q; // sqrt(mu / a^3)
        let m_full = n * dt_s;
        let m = within_pi(m_full);
        let e_bound = ecos.abs() + esin.abs();
        let (lo, hi) = (m - 2.0 * e_bound - 1e-12, m + 2.0 * e_bound + 1e-12);
        // The first sine and cosine from the hint (or one libm call); the iterates' follow by angle
        // addition with a short series.
        let (sx, cx) = match hint.and_then(|h| near_sincos(m - h.angle).map(|d| (h, d))) {
            Some((h, (sd, cd))) => (h.sin * cd + h.cos * sd, h.cos * cd - h.sin * sd),
            None => libm::sincos(m),
        };
        // A first Newton step with F' taken as 1 leaves an error of order e^2, no division needed.
        let x1 = (m - (esin * (1.0 - cx) - ecos * sx)).clamp(lo, hi);
        let (sx, cx) = step_sincos(m, x1, sx, cx);
        Elliptic {
            inv_r0,
            alpha,
            ecos,
            esin,
            e2,
            a: 1.0 / alpha,
            inv_n: 1.0 / n,
            fdot_scale: -mu * q * inv_r0,
            q,
            m,
            x: x1,
            sx,
            cx,
            lo,
            hi,
            // Halley converges cubically with a constant of order e: below e = 0.01 a step under 1e-5
            // leaves an error under 1e-17; above, a step under 1e-7 does.
            enough: if e_bound < 0.01 { 1e-5 } else { 1e-9 },
            iterations: 0,
            done: false,
        }
    }

    /// One Halley iteration (none once converged).
    #[inline(always)]
    fn step(&mut self) {
        if self.done || self.iterations >= MAX_ITERATIONS {
            return;
        }
        self.iterations += 1;
        let (esin, ecos, x) = (self.esin, self.ecos, self.x);
        let f = x + esin * (1.0 - self.cx) - ecos * self.sx - self.m;
        if f == 0.0 {
            self.done = true;
            return;
        }
        if f > 0.0 {
            self.hi = self.hi.min(x);
        } else {
            self.lo = self.lo.max(x);
        }
        let fp = 1.0 + esin * self.sx - ecos * self.cx;
        let fpp = esin * self.cx + ecos * self.sx;
        // Halley's step f / (fp - f fpp / (2 fp)), with one division.
        let mut next = x - 2.0 * f * fp / (2.0 * fp * fp - f * fpp);
        if !(next >= self.lo && next <= self.hi) {
            next = 0.5 * (self.lo + self.hi);
        }
        (self.sx, self.cx) = step_sincos(x, next, self.sx, self.cx);
        let delta = next - x;
        self.x = next;
        let scale = 1.0 + next.abs();
        self.done =
            delta.abs() < self.enough * scale || self.hi - self.lo <= 4.0 * f64::EPSILON * scale;
    }

    #[inline(always)]
    fn iterate(&mut self) {
        while !self.done && self.iterations < MAX_ITERATIONS {
            self.step();
        }
    }

    #[inline(always)]
    fn finish(&self, s: &InertialState) -> Result<InertialState, KeplerError> {
        if !self.done {
            return Err(KeplerError::NoConvergence);
        }
        let (sx, cx) = (self.sx, self.cx);
        let one_minus_c = 1.0 - cx;
        let inv_rho = 1.0 / (1.0 + self.esin * sx - self.ecos * cx); // a / r
        let f = 1.0 - self.a * self.inv_r0 * one_minus_c;
        let g = (self.m - (self.x - sx)) * self.inv_n;
        let fdot = self.fdot_scale * sx * inv_rho;
        let gdot = 1.0 - one_minus_c * inv_rho;
        finish(s, f, g, fdot, gdot)
    }

    /// ∂r/∂v0 at the converged change of eccentric anomaly x. f = 1 - (a / r0)(1 - cos x) and
    /// g = dt - (x - sin x) / n depend on v0 through alpha = 1 / a (∂alpha/∂v0 = -2 v0 / mu) and
    /// s = r0 · v0 (∂s/∂v0 = r0), directly and through x, which Kepler's equation
    /// K = x + esin (1 - cos x) - ecos sin x - n dt = 0 ties to them (esin = s q, ecos = 1 - r0 alpha).
    #[inline]
    fn position_from_velocity(
        &self,
        mu: f64,
        s: &InertialState,
        dt_s: f64,
    ) -> PositionFromVelocity {
        let (sx, cx, a, inv_r0, inv_n) = (self.sx, self.cx, self.a, self.inv_r0, self.inv_n);
        let omc = 1.0 - cx;
        let n_dt = self.alpha * mu * self.q * dt_s;
        // The whole change, revolutions included: g's derivative in alpha sees them.
        let x_full = self.x + (n_dt - self.m);
        let inv_kx = 1.0 / (1.0 + self.esin * sx - self.ecos * cx);
        let k_alpha = 0.5 * self.esin * omc * a + sx / inv_r0 - 1.5 * n_dt * a;
        let k_s = self.q * omc;
        let (x_alpha, x_s) = (-k_alpha * inv_kx, -k_s * inv_kx);
        let f_x = -sx * a * inv_r0;
        let f_alpha = omc * a * a * inv_r0 + f_x * x_alpha;
        let g_x = -omc * inv_n;
        let g_alpha = 1.5 * (x_full - sx) * inv_n * a + g_x * x_alpha;
        let (r0, v0) = (s.r_km, s.v_kmps);
        PositionFromVelocity {
            g: (self.m - (self.x - sx)) * inv_n,
            r0,
            v0,
            w1: r0 * (f_x * x_s) + v0 * (-2.0 * f_alpha / mu),
            w2: r0 * (g_x * x_s) + v0 * (-2.0 * g_alpha / mu),
        }
    }

    /// Whether the periapsis radius a (1 - e) is certainly at or above `floor_km`: e <= 1 - floor / a,
    /// squared, with a margin far above rounding (no square root, no division).
    #[inline(always)]
    fn periapsis_clears(&self, floor_km: f64) -> bool {
        let k = 1.0 - floor_km * self.alpha;
        k > 0.0 && self.e2 <= k * k * (1.0 - 1e-12)
    }
}

/// sin and cos of x_next from those of x, by angle addition when the step is short.
#[inline(always)]
fn step_sincos(x: f64, next: f64, sx: f64, cx: f64) -> (f64, f64) {
    match near_sincos(next - x) {
        Some((sd, cd)) => (sx * cd + cx * sd, cx * cd - sx * sd),
        None => libm::sincos(next),
    }
}

#[inline(always)]
fn finish(
    s: &InertialState,
    f: f64,
    g: f64,
    fdot: f64,
    gdot: f64,
) -> Result<InertialState, KeplerError> {
    let out = InertialState {
        r_km: s.r_km * f + s.v_kmps * g,
        v_kmps: s.r_km * fdot + s.v_kmps * gdot,
    };
    if out.r_km.is_finite() && out.v_kmps.is_finite() {
        Ok(out)
    } else {
        Err(KeplerError::NonFinite)
    }
}

/// sin and cos of a short angle by their series, exact to rounding (the next terms are below 1e-20
/// of the result): five terms below 1e-2, eight below 0.25, else `None` (a libm call is cheaper).
#[inline(always)]
fn near_sincos(d: f64) -> Option<(f64, f64)> {
    // Taylor coefficients 1/3!, 1/5!, ... multiplied in: a division by a constant is not folded.
    const S: [f64; 8] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362880.0,
        -1.0 / 39916800.0,
        1.0 / 6227020800.0,
        -1.0 / 1307674368000.0,
    ];
    const C: [f64; 8] = [
        1.0,
        -0.5,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40320.0,
        -1.0 / 3628800.0,
        1.0 / 479001600.0,
        -1.0 / 87178291200.0,
    ];
    let d2 = d * d;
    if d.abs() < 1e-2 {
        let s = d * (S[0] + d2 * (S[1] + d2 * (S[2] + d2 * (S[3] + d2 * S[4]))));
        let c = C[0] + d2 * (C[1] + d2 * (C[2] + d2 * (C[3] + d2 * C[4])));
        Some((s, c))
    } else if d.abs() < 0.25 {
        let s = S.iter().rev().fold(0.0, |acc, k| acc * d2 + k) * d;
        let c = C.iter().rev().fold(0.0, |acc, k| acc * d2 + k);
        Some((s, c))
    } else {
        None
    }
}

/// Stumpff functions C(z) and S(z).
#[inline]
pub fn stumpff(z: f64) -> (f64, f64) {
    if z > 1.0 {
        let sz = z.sqrt();
        let (s, c) = sz.sin_cos();
        ((1.0 - c) / z, (sz - s) / (sz * z))
    } else if z < -1.0 {
        let sz = (-z).sqrt();
        ((sz.cosh() - 1.0) / -z, (sz.sinh() - sz) / (sz * -z))
    } else {
        // Series: C = sum (-z)^k / (2k+2)!, S = sum (-z)^k / (2k+3)!; 13 terms reach 1e-27 for |z| <= 1.
        let (mut c, mut s) = (0.0, 0.0);
        let mut term_c = 0.5; // 1/2!
        let mut term_s = 1.0 / 6.0; // 1/3!
        for k in 0..13 {
            c += term_c;
            s += term_s;
            let kf = k as f64;
            term_c *= -z / ((2.0 * kf + 3.0) * (2.0 * kf + 4.0));
            term_s *= -z / ((2.0 * kf + 4.0) * (2.0 * kf + 5.0));
        }
        (c, s)
    }
}

/// Kepler's problem by the universal variable with Laguerre–Conway iteration: elliptic, parabolic
/// and hyperbolic orbits alike.
#[inline]
pub fn propagate_universal(
    mu: f64,
    s: &InertialState,
    dt_s: f64,
) -> Result<InertialState, KeplerError> {
    let sqmu = mu.sqrt();
    let r0 = s.r_km.norm();
    let sigma0 = s.r_km.dot(s.v_kmps) / sqmu;
    let alpha = 2.0 * (1.0 / r0) - s.v_kmps.norm2() * inv(mu);
    if !(r0 > 0.0 && alpha.is_finite() && sigma0.is_finite() && dt_s.is_finite()) {
        return Err(KeplerError::NonFinite);
    }
    let mut dt = dt_s;
    let mut chi;
    if alpha * r0 > 1e-9 {
        let period = TAU / (mu * alpha.powi(3)).sqrt();
        dt -= period * (dt / period).round();
        chi = sqmu * dt * alpha;
    } else if alpha * r0 < -1e-9 {
        let a = 1.0 / alpha;
        let sgn = dt.signum();
        let arg = (-2.0 * mu * alpha * dt)
            / (s.r_km.dot(s.v_kmps) + sgn * (-mu * a).sqrt() * (1.0 - r0 * alpha));
        chi = if arg > 0.0 {
            sgn * (-a).sqrt() * arg.ln()
        } else {
            sqmu * dt / r0
        };
    } else {
        chi = sqmu * dt / r0;
    }
    let beta = 1.0 - alpha * r0;
    let target = sqmu * dt;
    let mut converged = false;
    for _ in 0..200 {
        let z = alpha * chi * chi;
        let (c, sf) = stumpff(z);
        let f = sigma0 * chi * chi * c + beta * chi * chi * chi * sf + r0 * chi - target;
        let fp = sigma0 * chi * (1.0 - z * sf) + beta * chi * chi * c + r0;
        let fpp = sigma0 * (1.0 - z * c) + beta * chi * (1.0 - z * sf);
        let disc = (16.0 * fp * fp - 20.0 * f * fpp).abs().sqrt();
        let step = 5.0 * f / (fp + fp.signum() * disc);
        if !step.is_finite() {
            return Err(KeplerError::NonFinite);
        }
        chi -= step;
        if step.abs() <= 1e-15 * chi.abs().max(1e-3) {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(KeplerError::NoConvergence);
    }
    let z = alpha * chi * chi;
    let (c, sf) = stumpff(z);
    let f = 1.0 - chi * chi / r0 * c;
    let g = dt - chi * chi * chi * sf / sqmu;
    let r_new = s.r_km * f + s.v_kmps * g;
    let rn = r_new.norm();
    let fdot = sqmu / (rn * r0) * chi * (z * sf - 1.0);
    let gdot = 1.0 - chi * chi / rn * c;
    finish(s, f, g, fdot, gdot)
}

/// Periapsis radius of the conic through `s` (km).
#[inline]
pub fn periapsis_radius_km(mu: f64, s: &InertialState) -> f64 {
    let h2 = s.angular_momentum().norm2();
    let p = h2 / mu;
    let alpha = 2.0 / s.r_km.norm() - s.v_kmps.norm2() / mu;
    let e = (1.0 - p * alpha).max(0.0).sqrt();
    p / (1.0 + e)
}

/// The smallest distance from the centre reached on the leg from `s0` (at its start) to `s1`
/// (the same conic `dt_s` later, dt_s > 0): the periapsis radius when the leg passes periapsis,
/// else the smaller of the two end radii.
#[inline]
pub fn leg_min_radius_km(mu: f64, s0: &InertialState, dt_s: f64, s1: &InertialState) -> f64 {
    let ends = s0.r_km.norm().min(s1.r_km.norm());
    let rp = periapsis_radius_km(mu, s0);
    if rp >= ends {
        return ends;
    }
    min_radius_passing(mu, s0, dt_s, s1, rp, ends)
}

/// Whether the leg from `s0` to `s1` (`dt_s` later) comes closer to the centre than `floor_km`, and if so
/// how close: the cheap test first (a periapsis above the floor clears the whole conic).
#[inline]
pub fn leg_dips_below(
    mu: f64,
    s0: &InertialState,
    dt_s: f64,
    s1: &InertialState,
    floor_km: f64,
) -> Option<f64> {
    let rp = periapsis_radius_km(mu, s0);
    if rp >= floor_km {
        return None;
    }
    let ends = s0.r_km.norm().min(s1.r_km.norm());
    let min = if rp >= ends {
        ends
    } else {
        min_radius_passing(mu, s0, dt_s, s1, rp, ends)
    };
    (min < floor_km).then_some(min)
}

#[inline]
fn min_radius_passing(
    mu: f64,
    s0: &InertialState,
    dt_s: f64,
    s1: &InertialState,
    rp: f64,
    ends: f64,
) -> f64 {
    let r0 = s0.r_km.norm();
    let alpha = 2.0 / r0 - s0.v_kmps.norm2() / mu;
    let passes = if alpha > 0.0 {
        let ecos = 1.0 - r0 * alpha;
        let esin = s0.r_km.dot(s0.v_kmps) * (alpha / mu).sqrt();
        let e0 = esin.atan2(ecos);
        let m0 = (e0 - esin).rem_euclid(TAU);
        let n = (mu * alpha.powi(3)).sqrt();
        m0 == 0.0 || m0 + n * dt_s >= TAU
    } else {
        s0.r_km.dot(s0.v_kmps) < 0.0 && s1.r_km.dot(s1.v_kmps) >= 0.0
    };
    if passes { rp } else { ends }
}

/// The state of a circular orbit of radius `r_km` in the x-y plane at phase `theta` (tests, examples).
#[inline]
pub fn circular_state(mu: f64, r_km: f64, theta: f64) -> InertialState {
    let v = (mu / r_km).sqrt();
    let (s, c) = theta.sin_cos();
    InertialState::new(
        Vec3::new(r_km * c, r_km * s, 0.0),
        Vec3::new(-v * s, v * c, 0.0),
    )
}
