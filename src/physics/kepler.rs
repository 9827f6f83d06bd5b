//! Exact two-body propagation: Kepler's problem solved by the universal variable (any conic) and, for
//! ellipses, by a safeguarded Halley iteration on the change of eccentric anomaly (the fast path).
//! Both reduce the span modulo the period, so many revolutions cost no accuracy.

use super::frames::InertialState;
use super::vec3::Vec3;
use std::f64::consts::TAU;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeplerError {
    /// The iteration did not converge within its budget.
    NoConvergence,
    /// The state or the result is not finite (a collision with the centre, say).
    NonFinite,
}

impl std::fmt::Display for KeplerError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KeplerError::NoConvergence => write!(f, "Kepler solver did not converge"),
            KeplerError::NonFinite => write!(f, "Kepler propagation produced a non-finite state"),
        }
    }
}

/// Eccentricity above which the fast elliptic path hands over to the universal variable.
const FAST_PATH_MAX_ECC: f64 = 0.95;

/// An angle with its sine and cosine: a nearby orbit's mean-anomaly change over the same span (the
/// target's, for a chaser close to it), from which the solver's first sine and cosine follow by a short
/// series instead of a libm call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleHint {
    pub angle: f64,
    pub sin: f64,
    pub cos: f64,
}

impl AngleHint {
    pub fn new(angle: f64) -> Self {
        let (sin, cos) = libm::sincos(angle);
        AngleHint { angle, sin, cos }
    }
}

/// Propagates `s` by `dt_s` seconds under point-mass gravity `mu` (km^3/s^2). Any conic, any span.
pub fn propagate(mu: f64, s: &InertialState, dt_s: f64) -> Result<InertialState, KeplerError> {
    propagate_hinted(mu, s, dt_s, None)
}

/// [`propagate`], with a hint for the first sine and cosine (same result to rounding).
pub fn propagate_hinted(
    mu: f64,
    s: &InertialState,
    dt_s: f64,
    hint: Option<&AngleHint>,
) -> Result<InertialState, KeplerError> {
    if dt_s == 0.0 {
        return Ok(*s);
    }
    let r0 = s.r_km.norm();
    let inv_r0 = 1.0 / r0;
    // The same expression as the universal-variable path: over many revolutions of an eccentric orbit
    // one ulp of energy moves the phase by 1e-12, and the two paths should agree to rounding.
    let alpha = 2.0 / r0 - s.v_kmps.norm2() / mu;
    if alpha > 0.0 {
        let q = (alpha / mu).sqrt(); // sqrt(alpha / mu) = 1 / sqrt(mu a)
        let ecos = 1.0 - r0 * alpha;
        let esin = s.r_km.dot(s.v_kmps) * q;
        if ecos * ecos + esin * esin < FAST_PATH_MAX_ECC * FAST_PATH_MAX_ECC {
            let e = Elements {
                mu,
                inv_r0,
                alpha,
                q,
                ecos,
                esin,
            };
            return propagate_elliptic(&e, s, dt_s, hint);
        }
    }
    propagate_universal(mu, s, dt_s)
}

/// What the elliptic solver needs of the starting state.
struct Elements {
    mu: f64,
    inv_r0: f64,
    /// 1 / a.
    alpha: f64,
    /// sqrt(alpha / mu).
    q: f64,
    /// e cos E0 and e sin E0.
    ecos: f64,
    esin: f64,
}

fn propagate_elliptic(
    el: &Elements,
    s: &InertialState,
    dt_s: f64,
    hint: Option<&AngleHint>,
) -> Result<InertialState, KeplerError> {
    let Elements {
        mu,
        inv_r0,
        alpha,
        q,
        ecos,
        esin,
    } = *el;
    let a = 1.0 / alpha;
    let n = alpha * mu * q; // sqrt(mu / a^3)
    let m_full = n * dt_s;
    // Spans of up to half a revolution need no reduction (the common case: one leg).
    let m = if m_full.abs() <= std::f64::consts::PI {
        m_full
    } else {
        m_full - TAU * (m_full / TAU).round()
    };
    // F(x) = x + esin (1 - cos x) - ecos sin x - m, increasing (F' = r / a > 0), root within m ± 2e.
    let e_bound = ecos.abs() + esin.abs();
    let (mut lo, mut hi) = (m - 2.0 * e_bound - 1e-12, m + 2.0 * e_bound + 1e-12);
    // The first sine and cosine from the hint (or one libm call); the iterates' follow by angle
    // addition with a short series.
    let (mut sx, mut cx) = match hint {
        Some(h) if (m - h.angle).abs() < 1e-2 => {
            let (sd, cd) = small_sincos(m - h.angle);
            (h.sin * cd + h.cos * sd, h.cos * cd - h.sin * sd)
        }
        _ => libm::sincos(m),
    };
    let step_to = |x: f64, next: f64, sx: f64, cx: f64| {
        let d = next - x;
        if d.abs() < 1e-2 {
            let (sd, cd) = small_sincos(d);
            (sx * cd + cx * sd, cx * cd - sx * sd)
        } else {
            libm::sincos(next)
        }
    };
    // A first Newton step with F' taken as 1 leaves an error of order e^2, no division needed.
    let x1 = (m - (esin * (1.0 - cx) - ecos * sx)).clamp(lo, hi);
    (sx, cx) = step_to(m, x1, sx, cx);
    let mut x = x1;
    // Halley converges cubically with a constant of order e: below e = 0.01 a step under 1e-5 leaves
    // an error under 1e-17; above, a step under 1e-7 does.
    let enough = if e_bound < 0.01 { 1e-5 } else { 1e-9 };
    let mut converged = false;
    for _ in 0..60 {
        let f = x + esin * (1.0 - cx) - ecos * sx - m;
        if f == 0.0 {
            converged = true;
            break;
        }
        if f > 0.0 {
            hi = hi.min(x);
        } else {
            lo = lo.max(x);
        }
        let fp = 1.0 + esin * sx - ecos * cx;
        let fpp = esin * cx + ecos * sx;
        // Halley's step f / (fp - f fpp / (2 fp)), with one division.
        let mut next = x - 2.0 * f * fp / (2.0 * fp * fp - f * fpp);
        if !(next >= lo && next <= hi) {
            next = 0.5 * (lo + hi);
        }
        (sx, cx) = step_to(x, next, sx, cx);
        let delta = next - x;
        x = next;
        if delta.abs() < enough * (1.0 + x.abs()) || hi - lo <= 4.0 * f64::EPSILON * (1.0 + x.abs())
        {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(KeplerError::NoConvergence);
    }
    let one_minus_c = 1.0 - cx;
    let inv_rho = 1.0 / (1.0 + esin * sx - ecos * cx); // a / r
    let f = 1.0 - a * inv_r0 * one_minus_c;
    let g = (m - (x - sx)) / n;
    let fdot = -mu * q * sx * inv_r0 * inv_rho;
    let gdot = 1.0 - one_minus_c * inv_rho;
    finish(s, f, g, fdot, gdot)
}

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

/// sin and cos of |d| < 1e-2 by their series, exact to rounding (the next terms are below 1e-20).
#[inline]
fn small_sincos(d: f64) -> (f64, f64) {
    // Taylor coefficients 1/3!, 1/5!, ... multiplied in: a division by a constant is not folded.
    const S: [f64; 5] = [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0];
    const C: [f64; 5] = [1.0, -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0];
    let d2 = d * d;
    let s = d * (S[0] + d2 * (S[1] + d2 * (S[2] + d2 * (S[3] + d2 * S[4]))));
    let c = C[0] + d2 * (C[1] + d2 * (C[2] + d2 * (C[3] + d2 * C[4])));
    (s, c)
}

/// Stumpff functions C(z) and S(z).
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
pub fn propagate_universal(
    mu: f64,
    s: &InertialState,
    dt_s: f64,
) -> Result<InertialState, KeplerError> {
    let sqmu = mu.sqrt();
    let r0 = s.r_km.norm();
    let sigma0 = s.r_km.dot(s.v_kmps) / sqmu;
    let alpha = 2.0 / r0 - s.v_kmps.norm2() / mu;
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
pub fn circular_state(mu: f64, r_km: f64, theta: f64) -> InertialState {
    let v = (mu / r_km).sqrt();
    let (s, c) = theta.sin_cos();
    InertialState::new(
        Vec3::new(r_km * c, r_km * s, 0.0),
        Vec3::new(-v * s, v * c, 0.0),
    )
}
