//! One conic's states at many times from one start, stepped from each to the next: what a watch
//! samples a coast with.

use super::{
    AngleHint, Elliptic, FAST_PATH_MAX_ECC, KeplerError, finish, inv, near_sincos,
    propagate_universal,
};
use crate::frames::InertialState;

impl AngleHint {
    /// The hint of `angle`, by angle addition from this one where the two are near (no libm call),
    /// else computed.
    #[inline(always)]
    pub fn toward(&self, angle: f64) -> Self {
        match near_sincos(angle - self.angle) {
            Some((sd, cd)) => AngleHint {
                angle,
                sin: self.sin * cd + self.cos * sd,
                cos: self.cos * cd - self.sin * sd,
            },
            None => AngleHint::new(angle),
        }
    }
}

/// One conic's states at many times from one start: what every propagation from that state derives
/// from it alone is derived once, and each solve's converged change of eccentric anomaly is offered
/// as the first guess of the next (a watch samples a coast at short, even steps).
#[derive(Clone, Copy, Debug)]
pub struct Track {
    mu: f64,
    start: InertialState,
    /// 1 / r0, alpha, q, e cos E0, e sin E0, e² where the elliptic fast path applies.
    fast: Option<[f64; 6]>,
}

impl Track {
    /// The conic through `start` about a body of `mu`.
    #[inline]
    pub fn new(mu: f64, start: &InertialState) -> Self {
        // begin()'s expressions, so that a solve here is propagate()'s to the bit.
        let s = start;
        let r0 = s.r_km.norm();
        let inv_r0 = 1.0 / r0;
        let alpha = 2.0 * inv_r0 - s.v_kmps.norm2() * inv(mu);
        let mut fast = None;
        if alpha > 0.0 {
            let q = (alpha * inv(mu)).sqrt();
            let ecos = 1.0 - r0 * alpha;
            let esin = s.r_km.dot(s.v_kmps) * q;
            let e2 = ecos * ecos + esin * esin;
            if e2 < FAST_PATH_MAX_ECC * FAST_PATH_MAX_ECC {
                fast = Some([inv_r0, alpha, q, ecos, esin, e2]);
            }
        }
        Track {
            mu,
            start: *start,
            fast,
        }
    }

    /// Where [`Track::step`] starts: the start itself.
    #[inline]
    pub fn first_step(&self) -> TrackStep {
        let ecos = self.fast.map_or(0.0, |f| f[3]);
        TrackStep {
            dt_s: 0.0,
            x: 0.0,
            sx: 0.0,
            cx: 1.0,
            a_over_r: 1.0 / (1.0 - ecos),
        }
    }

    /// The state at the start.
    #[inline]
    pub fn start(&self) -> &InertialState {
        &self.start
    }

    /// The state `dt_s` after the start, as [`propagate`] gives it, and where [`Track::step`] may
    /// go on from it (`None` off the fast path).
    #[inline]
    pub fn at(&self, dt_s: f64) -> Result<(InertialState, Option<TrackStep>), KeplerError> {
        if dt_s == 0.0 {
            return Ok((self.start, self.fast.map(|_| self.first_step())));
        }
        match self.fast {
            Some([inv_r0, alpha, q, ecos, esin, e2]) => {
                let mut e = Elliptic::start(self.mu, inv_r0, alpha, q, ecos, esin, e2, dt_s, None);
                e.iterate();
                let out = e.finish(&self.start)?;
                let m_full = alpha * self.mu * q * dt_s;
                let step = TrackStep {
                    dt_s,
                    x: e.x + (m_full - e.m),
                    sx: e.sx,
                    cx: e.cx,
                    a_over_r: 1.0 / (1.0 + esin * e.sx - ecos * e.cx),
                };
                Ok((out, Some(step)))
            }
            None => propagate_universal(self.mu, &self.start, dt_s).map(|o| (o, None)),
        }
    }

    /// The state `dt_s` after the start, stepped from a solve a little earlier (`prev`, at
    /// `prev.dt_s`): Kepler's equation solved by Halley's method from the earlier change of
    /// eccentric anomaly advanced at the earlier rate, its sine and cosine by angle addition. `None`
    /// off the fast path, where the step is long, or where it does not settle (then [`Track::at`]).
    #[inline]
    pub fn step(&self, dt_s: f64, prev: &TrackStep) -> Option<(InertialState, TrackStep)> {
        let [inv_r0, alpha, q, ecos, esin, _] = self.fast?;
        let n = alpha * self.mu * q;
        let a = 1.0 / alpha;
        let m = n * dt_s;
        // Unreduced, the mean anomaly's rounding grows with the turns: past ten, solve afresh.
        if m.abs() > 64.0 {
            return None;
        }
        let mut x = prev.x + (m - n * prev.dt_s) * prev.a_over_r;
        let (mut sx, mut cx) = {
            let (sd, cd) = near_sincos(x - prev.x)?;
            (prev.sx * cd + prev.cx * sd, prev.cx * cd - prev.sx * sd)
        };
        let enough = if ecos.abs() + esin.abs() < 0.01 {
            1e-5
        } else {
            1e-9
        };
        let mut done = false;
        for _ in 0..6 {
            let f = x + esin * (1.0 - cx) - ecos * sx - m;
            let fp = 1.0 + esin * sx - ecos * cx;
            let fpp = esin * cx + ecos * sx;
            let next = x - 2.0 * f * fp / (2.0 * fp * fp - f * fpp);
            let (sd, cd) = near_sincos(next - x)?;
            (sx, cx) = (sx * cd + cx * sd, cx * cd - sx * sd);
            let delta = next - x;
            x = next;
            if delta.abs() < enough * (1.0 + x.abs()) {
                done = true;
                break;
            }
        }
        if !done {
            return None;
        }
        let one_minus_c = 1.0 - cx;
        let a_over_r = 1.0 / (1.0 + esin * sx - ecos * cx);
        let f = 1.0 - a * inv_r0 * one_minus_c;
        let g = (m - (x - sx)) / n;
        let fdot = -self.mu * q * inv_r0 * sx * a_over_r;
        let gdot = 1.0 - one_minus_c * a_over_r;
        let out = finish(&self.start, f, g, fdot, gdot).ok()?;
        Some((
            out,
            TrackStep {
                dt_s,
                x,
                sx,
                cx,
                a_over_r,
            },
        ))
    }
}

/// Where a [`Track::step`] left Kepler's equation: the time, the change of eccentric anomaly (not
/// reduced), its sine and cosine, and a / r there (the rate of that change in mean anomaly).
#[derive(Clone, Copy, Debug)]
pub struct TrackStep {
    dt_s: f64,
    x: f64,
    sx: f64,
    cx: f64,
    a_over_r: f64,
}

/// [`Track::step`] of up to four tracks side by side, each with its own time and earlier solve,
/// each lane's arithmetic beside the others' so that the core overlaps their chains: lane for lane
/// the same bits. `None` for a lane off the common case (off the fast path, a long step, a sine step
/// out of the short series' range, no settling in six turns), which [`Track::step`] itself takes.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn step_beside<const N: usize>(
    tracks: [&Track; N],
    dt_s: [f64; N],
    prev: [&TrackStep; N],
) -> [Option<(InertialState, TrackStep)>; N] {
    let mut ok = [true; N];
    let [mut inv_r0, mut alpha, mut q, mut ecos, mut esin] = [[0.0; N]; 5];
    let [mut n, mut m, mut x, mut sx, mut cx, mut enough] = [[0.0; N]; 6];
    for l in 0..N {
        let Some([a0, a1, a2, a3, a4, _]) = tracks[l].fast else {
            ok[l] = false;
            continue;
        };
        (inv_r0[l], alpha[l], q[l], ecos[l], esin[l]) = (a0, a1, a2, a3, a4);
        n[l] = alpha[l] * tracks[l].mu * q[l];
        m[l] = n[l] * dt_s[l];
        ok[l] &= m[l].abs() <= 64.0;
        let p = prev[l];
        x[l] = p.x + (m[l] - n[l] * p.dt_s) * p.a_over_r;
        enough[l] = if ecos[l].abs() + esin[l].abs() < 0.01 {
            1e-5
        } else {
            1e-9
        };
    }
    let d: [f64; N] = std::array::from_fn(|l| x[l] - prev[l].x);
    let (sd, cd, short) = near_sincos_beside(&d);
    for l in 0..N {
        ok[l] &= short[l];
        let p = prev[l];
        (sx[l], cx[l]) = (p.sx * cd[l] + p.cx * sd[l], p.cx * cd[l] - p.sx * sd[l]);
    }
    let mut done = [false; N];
    for _ in 0..6 {
        let (mut next, mut step) = ([0.0; N], [0.0; N]);
        for l in 0..N {
            let f = x[l] + esin[l] * (1.0 - cx[l]) - ecos[l] * sx[l] - m[l];
            let fp = 1.0 + esin[l] * sx[l] - ecos[l] * cx[l];
            let fpp = esin[l] * cx[l] + ecos[l] * sx[l];
            next[l] = x[l] - 2.0 * f * fp / (2.0 * fp * fp - f * fpp);
            step[l] = next[l] - x[l];
        }
        let (sd, cd, short) = near_sincos_beside(&step);
        for l in 0..N {
            if done[l] || !ok[l] {
                continue;
            }
            if !short[l] {
                ok[l] = false;
                continue;
            }
            (sx[l], cx[l]) = (sx[l] * cd[l] + cx[l] * sd[l], cx[l] * cd[l] - sx[l] * sd[l]);
            x[l] = next[l];
            done[l] = step[l].abs() < enough[l] * (1.0 + x[l].abs());
        }
        let mut settled = true;
        for l in 0..N {
            settled &= done[l] || !ok[l];
        }
        if settled {
            break;
        }
    }
    let mut out = [None; N];
    for l in (0..N).filter(|l| ok[*l] && done[*l]) {
        let t = tracks[l];
        let one_minus_c = 1.0 - cx[l];
        let a_over_r = 1.0 / (1.0 + esin[l] * sx[l] - ecos[l] * cx[l]);
        let f = 1.0 - (1.0 / alpha[l]) * inv_r0[l] * one_minus_c;
        let g = (m[l] - (x[l] - sx[l])) / n[l];
        let fdot = -t.mu * q[l] * inv_r0[l] * sx[l] * a_over_r;
        let gdot = 1.0 - one_minus_c * a_over_r;
        if let Ok(state) = finish(&t.start, f, g, fdot, gdot) {
            let step = TrackStep {
                dt_s: dt_s[l],
                x: x[l],
                sx: sx[l],
                cx: cx[l],
                a_over_r,
            };
            out[l] = Some((state, step));
        }
    }
    out
}

/// [`near_sincos`] of every lane, as `(sin, cos, in range)` (zero out of range).
#[inline(always)]
fn near_sincos_beside<const N: usize>(d: &[f64; N]) -> ([f64; N], [f64; N], [bool; N]) {
    let (mut s, mut c, mut ok) = ([0.0; N], [0.0; N], [false; N]);
    for l in 0..N {
        if let Some((sl, cl)) = near_sincos(d[l]) {
            (s[l], c[l], ok[l]) = (sl, cl, true);
        }
    }
    (s, c, ok)
}
