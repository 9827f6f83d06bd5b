//! Kepler coasts of [`LANES`] chasers side by side: the elliptic fast path lane by lane, each lane's
//! arithmetic beside the others' so that the core overlaps them.

use super::*;

/// Runs flown side by side: [`coast_lanes`] propagates this many chasers at once.
pub const LANES: usize = 8;
/// One number of each lane.
pub type Lanes = [f64; LANES];

/// Inertial states of [`LANES`] spacecraft, component by component (each lane's arithmetic beside
/// the others', which the core overlaps).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateLanes {
    /// Positions, component by component (km).
    pub r_km: [Lanes; 3],
    /// Velocities, component by component (km/s).
    pub v_kmps: [Lanes; 3],
}

impl StateLanes {
    /// Lane `l`'s state.
    #[inline(always)]
    pub fn get(&self, l: usize) -> InertialState {
        let (r, v) = (&self.r_km, &self.v_kmps);
        InertialState {
            r_km: Vec3::new(r[0][l], r[1][l], r[2][l]),
            v_kmps: Vec3::new(v[0][l], v[1][l], v[2][l]),
        }
    }
    /// Adds `dv_kmps` to lane `l`'s velocity (an impulsive burn, inertial axes).
    #[inline(always)]
    pub fn add_velocity(&mut self, l: usize, dv_kmps: Vec3) {
        let dv = dv_kmps.to_array();
        for (k, d) in dv.iter().enumerate() {
            self.v_kmps[k][l] += d;
        }
    }
    /// Sets lane `l`'s state.
    #[inline(always)]
    pub fn set(&mut self, l: usize, s: &InertialState) {
        for (k, (r, v)) in s
            .r_km
            .to_array()
            .into_iter()
            .zip(s.v_kmps.to_array())
            .enumerate()
        {
            self.r_km[k][l] = r;
            self.v_kmps[k][l] = v;
        }
    }
}

/// [`near_sincos`] of every lane, as `(sin, cos, in range)`; out of range (where `near_sincos` gives
/// `None`) the sine and cosine are zero.
#[inline(always)]
fn near_sincos_lanes(d: &Lanes) -> (Lanes, Lanes, [bool; LANES]) {
    let (mut s, mut c, mut ok) = ([0.0; LANES], [0.0; LANES], [false; LANES]);
    for l in 0..LANES {
        if let Some((sl, cl)) = near_sincos(d[l]) {
            (s[l], c[l], ok[l]) = (sl, cl, true);
        }
    }
    (s, c, ok)
}

/// sin and cos of `next` from those of `x` for every lane, as [`step_sincos`] gives them where the step
/// is short; `false` where it is not (there [`step_sincos`] would call libm).
#[inline(always)]
fn step_sincos_lanes(
    x: &Lanes,
    next: &Lanes,
    sx: &Lanes,
    cx: &Lanes,
) -> (Lanes, Lanes, [bool; LANES]) {
    let mut d = [0.0; LANES];
    for l in 0..LANES {
        d[l] = next[l] - x[l];
    }
    let (sd, cd, ok) = near_sincos_lanes(&d);
    let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        s[l] = sx[l] * cd[l] + cx[l] * sd[l];
        c[l] = cx[l] * cd[l] - sx[l] * sd[l];
    }
    (s, c, ok)
}

/// [`coast`] of the lanes marked `active`, side by side, each with its own span and hint: lane for lane
/// the same bits as [`coast`]. The common case (an ellipse of e < 0.95, a span under half a revolution,
/// short sine steps, a periapsis well above the floor) is computed for all lanes at once; a lane off
/// it is handed to [`coast`] itself. Inactive lanes are left as they are and reported `Ok`.
#[inline(always)]
pub fn coast_lanes(
    mu: f64,
    s: &mut StateLanes,
    dt_s: &Lanes,
    hint: &[AngleHint; LANES],
    floor_km: f64,
    active: [bool; LANES],
) -> [Result<(), CoastError>; LANES] {
    let (r, v) = (s.r_km, s.v_kmps);
    let mut common = active;
    let [mut inv_r0, mut alpha, mut q, mut ecos, mut esin, mut e2] = [[0.0; LANES]; 6];
    let [mut n, mut m, mut lo, mut hi, mut e_bound, mut d] = [[0.0; LANES]; 6];
    for l in 0..LANES {
        // `begin`, `Elliptic::start`: the same expressions in the same order.
        let r0 = (r[0][l] * r[0][l] + r[1][l] * r[1][l] + r[2][l] * r[2][l]).sqrt();
        inv_r0[l] = 1.0 / r0;
        let v2 = v[0][l] * v[0][l] + v[1][l] * v[1][l] + v[2][l] * v[2][l];
        alpha[l] = 2.0 * inv_r0[l] - v2 * inv(mu);
        q[l] = (alpha[l] * inv(mu)).sqrt();
        ecos[l] = 1.0 - r0 * alpha[l];
        let rv = r[0][l] * v[0][l] + r[1][l] * v[1][l] + r[2][l] * v[2][l];
        esin[l] = rv * q[l];
        e2[l] = ecos[l] * ecos[l] + esin[l] * esin[l];
        n[l] = alpha[l] * mu * q[l];
        m[l] = n[l] * dt_s[l];
        e_bound[l] = ecos[l].abs() + esin[l].abs();
        lo[l] = m[l] - 2.0 * e_bound[l] - 1e-12;
        hi[l] = m[l] + 2.0 * e_bound[l] + 1e-12;
        d[l] = m[l] - hint[l].angle;
        let fast = dt_s[l] != 0.0
            && alpha[l] > 0.0
            && e2[l] < FAST_PATH_MAX_ECC * FAST_PATH_MAX_ECC
            && m[l].abs() <= std::f64::consts::PI;
        common[l] &= fast;
    }
    let (sd, cd, ok) = near_sincos_lanes(&d);
    let (mut sx, mut cx, mut x) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        common[l] &= ok[l];
        let h = &hint[l];
        sx[l] = h.sin * cd[l] + h.cos * sd[l];
        cx[l] = h.cos * cd[l] - h.sin * sd[l];
        // `clamp`, as selects (`clamp` asserts an order that lanes off the fast path may not have).
        let x1 = m[l] - (esin[l] * (1.0 - cx[l]) - ecos[l] * sx[l]);
        let x1 = if x1 < lo[l] { lo[l] } else { x1 };
        x[l] = if x1 > hi[l] { hi[l] } else { x1 };
    }
    let (s1, c1, ok) = step_sincos_lanes(&m, &x, &sx, &cx);
    let (mut sx, mut cx) = (s1, c1);
    let mut enough = [0.0; LANES];
    let mut done = [false; LANES];
    for l in 0..LANES {
        common[l] &= ok[l];
        enough[l] = if e_bound[l] < 0.01 { 1e-5 } else { 1e-9 };
        // Lanes not computed here count as done.
        done[l] = !common[l];
    }
    // `Elliptic::step` for every lane not yet done, with selects for its branches.
    for _ in 0..MAX_ITERATIONS {
        if done.iter().all(|d| *d) {
            break;
        }
        let mut next = [0.0; LANES];
        let mut moving = [false; LANES];
        for l in 0..LANES {
            let f = x[l] + esin[l] * (1.0 - cx[l]) - ecos[l] * sx[l] - m[l];
            moving[l] = !done[l] && f != 0.0;
            done[l] |= f == 0.0;
            let above = f > 0.0;
            let h = hi[l].min(x[l]);
            let lw = lo[l].max(x[l]);
            hi[l] = if moving[l] && above { h } else { hi[l] };
            lo[l] = if moving[l] && !above { lw } else { lo[l] };
            let fp = 1.0 + esin[l] * sx[l] - ecos[l] * cx[l];
            let fpp = esin[l] * cx[l] + ecos[l] * sx[l];
            let nx = x[l] - 2.0 * f * fp / (2.0 * fp * fp - f * fpp);
            next[l] = if nx >= lo[l] && nx <= hi[l] {
                nx
            } else {
                0.5 * (lo[l] + hi[l])
            };
        }
        let (ns, nc, ok) = step_sincos_lanes(&x, &next, &sx, &cx);
        for l in 0..LANES {
            if moving[l] && !ok[l] {
                common[l] = false;
            }
            let delta = next[l] - x[l];
            let scale = 1.0 + next[l].abs();
            let settled =
                delta.abs() < enough[l] * scale || hi[l] - lo[l] <= 4.0 * f64::EPSILON * scale;
            sx[l] = if moving[l] { ns[l] } else { sx[l] };
            cx[l] = if moving[l] { nc[l] } else { cx[l] };
            x[l] = if moving[l] { next[l] } else { x[l] };
            done[l] = if moving[l] {
                settled || !ok[l]
            } else {
                done[l]
            };
        }
    }
    let mut out = [Ok(()); LANES];
    let mut end = *s;
    for l in 0..LANES {
        common[l] &= done[l];
        // `Elliptic::finish` and `periapsis_clears`.
        let one_minus_c = 1.0 - cx[l];
        let inv_rho = 1.0 / (1.0 + esin[l] * sx[l] - ecos[l] * cx[l]);
        let a = 1.0 / alpha[l];
        let f = 1.0 - a * inv_r0[l] * one_minus_c;
        let g = (m[l] - (x[l] - sx[l])) * (1.0 / n[l]);
        let fdot = -mu * q[l] * inv_r0[l] * sx[l] * inv_rho;
        let gdot = 1.0 - one_minus_c * inv_rho;
        let mut finite = true;
        for k in 0..3 {
            let (rk, vk) = (r[k][l], v[k][l]);
            end.r_km[k][l] = rk * f + vk * g;
            end.v_kmps[k][l] = rk * fdot + vk * gdot;
            finite &= end.r_km[k][l].is_finite() && end.v_kmps[k][l].is_finite();
        }
        let k = 1.0 - floor_km * alpha[l];
        let clears = k > 0.0 && e2[l] <= k * k * (1.0 - 1e-12);
        common[l] &= finite && clears;
    }
    let fallback = Fallback {
        mu,
        dt_s,
        hint,
        floor_km,
    };
    fallback.settle(s, &end, common, active, &mut out);
    out
}

/// What a lane off the common path is coasted with by [`coast`].
struct Fallback<'a> {
    mu: f64,
    dt_s: &'a Lanes,
    hint: &'a [AngleHint; LANES],
    floor_km: f64,
}

impl Fallback<'_> {
    /// The lanes computed in common take their `end`; the other active lanes are coasted alone.
    #[inline(always)]
    fn settle(
        &self,
        s: &mut StateLanes,
        end: &StateLanes,
        common: [bool; LANES],
        active: [bool; LANES],
        out: &mut [Result<(), CoastError>; LANES],
    ) {
        for l in 0..LANES {
            if common[l] {
                for k in 0..3 {
                    s.r_km[k][l] = end.r_km[k][l];
                    s.v_kmps[k][l] = end.v_kmps[k][l];
                }
            } else if active[l] {
                let e = coast(
                    self.mu,
                    &s.get(l),
                    self.dt_s[l],
                    Some(self.hint[l]),
                    self.floor_km,
                );
                out[l] = e.map(|e| s.set(l, &e));
            }
        }
    }
}
