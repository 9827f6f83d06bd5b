//! Pairs under the point mass and J2 (and drag) integrated side by side: [`Pair::propagate_from`]
//! for up to [`LANES`] pairs at once, each component of the state a vector of the lanes' values, so
//! that a stage's combinations and its forces are computed for every lane in one pass. Each lane keeps its
//! own time, step and controller and does its integration's operations in the same order as alone
//! (no fused multiply-adds, the same association): the same bits. A lane that has ended or failed
//! rides along unread.

// Loops over a lane index are the form in which the compiler makes one vector operation of them.
#![allow(clippy::needless_range_loop)]

use super::{Pair, PairError, PairState};
use crate::Vec3;
use crate::ode::{OdeError, Tableau, WEIGHT_TERMS, inv_eighth_root};

/// The pairs flown side by side: the width of an AVX2 register of f64.
pub const LANES: usize = 4;

type L = [f64; LANES];
type State = [L; 12];

/// The constants of a pair's forces and tolerances, lane by lane, and each lane's pair (for drag,
/// lane by lane).
struct Consts<'a> {
    atol: L,
    rtol: L,
    mu: L,
    zonal_mu: L,
    radius_km: L,
    j2: L,
    pairs: [&'a Pair; LANES],
    drag: bool,
}

impl Pair {
    /// Whether the forces are the point mass and J2, with or without drag (what
    /// [`Pair::propagate_lanes`] flies).
    #[inline]
    pub fn flies_in_lanes(&self) -> bool {
        self.forces.far.is_none() && self.forces.zonal.is_some_and(|z| z.degree == 2)
    }

    /// [`Pair::propagate_from`] of each of `legs` (a pair, its state, the span, the first step),
    /// side by side; each pair [`Pair::flies_in_lanes`]. `None` past the legs given.
    #[inline]
    pub fn propagate_lanes(
        legs: &[(&Pair, PairState, f64, Option<f64>)],
    ) -> [Option<Result<(PairState, f64), PairError>>; LANES] {
        crate::simd::dispatch(
            #[inline(always)]
            || integrate_lanes(legs),
        )
    }
}

/// The rates of every lane's pair (J2 and drag need no time).
#[inline(always)]
fn rate(c: &Consts, y: &State) -> State {
    let mut out = [[0.0; LANES]; 12];
    out[..3].copy_from_slice(&y[3..6]);
    out[6..9].copy_from_slice(&y[9..12]);
    // The target's position, then the chaser's (the target's plus the offset).
    let mut r = [[[0.0; LANES]; 3]; 2];
    for i in 0..3 {
        for l in 0..LANES {
            r[0][i][l] = y[i][l];
            r[1][i][l] = y[i][l] + y[6 + i][l];
        }
    }
    let mut a = [[[0.0; LANES]; 3]; 2];
    let mut norms = [[0.0; LANES]; 2];
    for b in 0..2 {
        let [x, yy, z] = r[b];
        for l in 0..LANES {
            let n = (x[l] * x[l] + yy[l] * yy[l] + z[l] * z[l]).sqrt();
            norms[b][l] = n;
            let inv_r = 1.0 / n;
            let s = -c.mu[l] * inv_r * inv_r * inv_r;
            let inv_r2 = inv_r * inv_r;
            let s2 = z[l] * z[l] * inv_r2;
            let q = c.radius_km[l] * c.radius_km[l] * inv_r2;
            let k = -1.5 * c.j2[l] * c.zonal_mu[l] * q * inv_r2 * inv_r;
            let w = 5.0 * s2;
            a[b][0][l] = x[l] * s + k * x[l] * (1.0 - w);
            a[b][1][l] = yy[l] * s + k * yy[l] * (1.0 - w);
            a[b][2][l] = z[l] * s + k * z[l] * (3.0 - w);
        }
    }
    if c.drag {
        let mut v = [[[0.0; LANES]; 3]; 2];
        for i in 0..3 {
            for l in 0..LANES {
                v[0][i][l] = y[3 + i][l];
                v[1][i][l] = y[3 + i][l] + y[9 + i][l];
            }
        }
        a = add_drag(c, r, v, norms, a);
    }
    for i in 0..3 {
        for l in 0..LANES {
            out[3 + i][l] = a[0][i][l];
            out[9 + i][l] = a[1][i][l] - a[0][i][l];
        }
    }
    out
}

/// Every lane's drag added to its gravity `a`: a function of its own, taking and giving values, so
/// that the gravity's arrays stay in registers (given by reference, even a call never made kept
/// them in memory: a leg without drag took twice as long).
#[inline(never)]
fn add_drag(
    c: &Consts,
    r: [[L; 3]; 2],
    v: [[L; 3]; 2],
    norms: [L; 2],
    mut a: [[L; 3]; 2],
) -> [[L; 3]; 2] {
    for l in 0..LANES {
        drag_of(c.pairs[l], &r, &v, &norms, &mut a, l);
    }
    a
}

/// Lane `l`'s drag added to its gravity `a`, as [`crate::forces::ForceModel::pair_accelerations`]
/// adds it: the two densities taken together, a body of no ballistic coefficient left alone.
#[inline(always)]
fn drag_of(
    pair: &Pair,
    r: &[[L; 3]; 2],
    v: &[[L; 3]; 2],
    norms: &[L; 2],
    a: &mut [[L; 3]; 2],
    l: usize,
) {
    let Some(d) = &pair.forces.drag else { return };
    let (rho1, rho2) =
        crate::forces::densities_kg_m3(norms[0][l] - d.radius_km, norms[1][l] - d.radius_km);
    let vel = |b: usize| Vec3::new(v[b][0][l], v[b][1][l], v[b][2][l]);
    for (b, (body, v, rho)) in [(&pair.target, vel(0), rho1), (&pair.chaser, vel(1), rho2)]
        .into_iter()
        .enumerate()
    {
        if body.ballistic_m2_kg != 0.0 {
            let rb = Vec3::new(r[b][0][l], r[b][1][l], r[b][2][l]);
            let ab =
                Vec3::new(a[b][0][l], a[b][1][l], a[b][2][l]) + d.with_density(rb, v, body, rho);
            (a[b][0][l], a[b][1][l], a[b][2][l]) = (ab.x, ab.y, ab.z);
        }
    }
}

/// Each component against its vector's length, as [`Pair`]'s own.
#[inline(always)]
fn magnitudes(y: &State) -> State {
    let mut m = [[0.0; LANES]; 12];
    for k in (0..12).step_by(3) {
        for l in 0..LANES {
            let n =
                (y[k][l] * y[k][l] + y[k + 1][l] * y[k + 1][l] + y[k + 2][l] * y[k + 2][l]).sqrt();
            (m[k][l], m[k + 1][l], m[k + 2][l]) = (n, n, n);
        }
    }
    m
}

/// One step of every lane from `y` by `hs` (the first stage's rates in `k[0]`): the eighth-order
/// state and the squared norms of the fifth- and third-order error estimates.
#[inline(always)]
fn step(c: &Consts, y: &State, hs: &L, k: &mut [State; 12]) -> (State, L, L) {
    for s in 1..12 {
        let mut ys = *y;
        for j in 0..s {
            if Tableau::A[s][j] == 0.0 {
                continue;
            }
            let a: L = std::array::from_fn(|l| hs[l] * Tableau::A[s][j]);
            for i in 0..12 {
                for l in 0..LANES {
                    ys[i][l] += a[l] * k[j][i][l];
                }
            }
        }
        k[s] = rate(c, &ys);
    }
    let mut y_new = *y;
    let (mut d5, mut d3) = ([[0.0; LANES]; 12], [[0.0; LANES]; 12]);
    for j in WEIGHT_TERMS {
        let b: L = std::array::from_fn(|l| hs[l] * Tableau::B[j]);
        let (e5, e3) = (Tableau::E5[j], Tableau::E3[j]);
        for i in 0..12 {
            for l in 0..LANES {
                y_new[i][l] += b[l] * k[j][i][l];
                d5[i][l] += e5 * k[j][i][l];
                d3[i][l] += e3 * k[j][i][l];
            }
        }
    }
    let (size0, size1) = (magnitudes(y), magnitudes(&y_new));
    let (mut e5n, mut e3n) = ([0.0; LANES], [0.0; LANES]);
    for i in 0..12 {
        for l in 0..LANES {
            let scale = c.atol[l] + c.rtol[l] * size0[i][l].max(size1[i][l]);
            e5n[l] += (d5[i][l] / scale).powi(2);
            e3n[l] += (d3[i][l] / scale).powi(2);
        }
    }
    (y_new, e5n, e3n)
}

fn lane_of(y: &State, l: usize) -> [f64; 12] {
    std::array::from_fn(|i| y[i][l])
}

/// One lane's integration between steps.
#[derive(Clone, Copy, Default)]
struct Run {
    t: f64,
    t1: f64,
    h: f64,
    accepted: usize,
    rejected: usize,
    next_step: f64,
}

/// The lanes' constants, states and runs at the start, and the outcomes of the legs of no span.
#[allow(clippy::type_complexity)]
fn start<'a>(
    legs: &[(&'a Pair, PairState, f64, Option<f64>)],
) -> (
    Consts<'a>,
    State,
    [Run; LANES],
    [bool; LANES],
    [Option<Result<(PairState, f64), PairError>>; LANES],
) {
    let n_lanes = legs.len();
    assert!((1..=LANES).contains(&n_lanes), "1 to {LANES} lanes");
    debug_assert!(legs.iter().all(|l| l.0.flies_in_lanes()));
    let mut out: [Option<Result<(PairState, f64), PairError>>; LANES] = [None; LANES];
    // Lanes past the legs given repeat the first, so that every lane computes finite values.
    let leg = |l: usize| &legs[l.min(n_lanes - 1)];
    let zonal = |l: usize| leg(l).0.forces.zonal.expect("J2");
    let c = Consts {
        atol: std::array::from_fn(|l| leg(l).0.integrator.atol),
        rtol: std::array::from_fn(|l| leg(l).0.integrator.rtol),
        mu: std::array::from_fn(|l| leg(l).0.forces.point_mass.mu),
        zonal_mu: std::array::from_fn(|l| zonal(l).mu),
        radius_km: std::array::from_fn(|l| zonal(l).radius_km),
        j2: std::array::from_fn(|l| zonal(l).j[2]),
        pairs: std::array::from_fn(|l| leg(l).0),
        drag: legs.iter().any(|l| l.0.forces.drag.is_some()),
    };
    let mut y: State = [[0.0; LANES]; 12];
    for l in 0..LANES {
        let y0 = leg(l).1.to_array();
        for i in 0..12 {
            y[i][l] = y0[i];
        }
    }
    let mut runs = [Run::default(); LANES];
    let mut live = [false; LANES];
    for (l, (_, s, dt, first)) in legs.iter().enumerate() {
        if *dt == 0.0 {
            out[l] = Some(Ok((*s, 0.0)));
            continue;
        }
        debug_assert!(*dt > 0.0, "lanes integrate forwards");
        // A step of zero: none given, Hairer's to come.
        let h = match first {
            Some(h) if *h > 0.0 => h.min(*dt),
            _ => 0.0,
        };
        runs[l] = Run {
            t1: *dt,
            h,
            ..Run::default()
        };
        live[l] = true;
    }
    (c, y, runs, live, out)
}

#[inline(always)]
fn integrate_lanes(
    legs: &[(&Pair, PairState, f64, Option<f64>)],
) -> [Option<Result<(PairState, f64), PairError>>; LANES] {
    let n_lanes = legs.len();
    let (c, mut y, mut runs, mut live, mut out) = start(legs);
    let mut k0 = rate(&c, &y);
    for l in 0..n_lanes {
        if live[l] && runs[l].h == 0.0 {
            // No first step given: Hairer's, from the first stage's rates.
            let (pair, s, dt, _) = legs[l];
            let h =
                pair.integrator
                    .initial_step_of(pair, 0.0, &s.to_array(), &lane_of(&k0, l), 1.0);
            runs[l].h = h.min(dt);
        }
    }
    let mut k: [State; 12] = [[[0.0; LANES]; 12]; 12];
    while live.iter().any(|l| *l) {
        let mut hs = [0.0; LANES];
        let mut last = [false; LANES];
        let mut wanted = [0.0; LANES];
        for l in 0..n_lanes {
            if !live[l] {
                continue;
            }
            let r = &mut runs[l];
            if r.accepted + r.rejected >= legs[l].0.integrator.max_steps {
                out[l] = Some(Err(PairError::Integration(OdeError::StepBudgetExceeded)));
                live[l] = false;
                continue;
            }
            let remaining = (r.t1 - r.t).abs();
            wanted[l] = r.h;
            last[l] = r.h >= remaining * (1.0 - 1e-9);
            if last[l] {
                r.h = remaining;
            }
            if r.h < 1e-14 * r.t.abs().max(r.t1) {
                out[l] = Some(Err(PairError::Integration(OdeError::StepTooSmall)));
                live[l] = false;
                continue;
            }
            hs[l] = r.h;
        }
        k[0] = k0;
        let (y_new, e5n, e3n) = step(&c, &y, &hs, &mut k);
        let mut accepted_any = false;
        for l in 0..n_lanes {
            if !live[l] {
                continue;
            }
            if !(0..12).all(|i| y_new[i][l].is_finite()) {
                out[l] = Some(Err(PairError::Integration(OdeError::NonFinite)));
                live[l] = false;
                continue;
            }
            let r = &mut runs[l];
            let denom = e5n[l] + 0.01 * e3n[l];
            let err = if denom > 0.0 {
                r.h * e5n[l] / (denom * 12.0).sqrt()
            } else {
                0.0
            };
            // As the scalar controller reads it: a step is taken only where the error is at most one
            // (a NaN error, from norms that overflowed, is a rejection).
            if err.is_nan() || err > 1.0 {
                r.rejected += 1;
                r.h *= (0.9 * inv_eighth_root(err)).max(0.2);
                continue;
            }
            let factor = if err == 0.0 {
                10.0
            } else {
                (0.9 * inv_eighth_root(err)).min(10.0)
            };
            // No cap on a J2 pair's steps; after the last step, clipped to the end, the step the
            // controller had proposed.
            r.next_step = if last[l] {
                wanted[l].max(r.h * factor)
            } else {
                r.h * factor
            };
            r.t = if last[l] { r.t1 } else { r.t + hs[l] };
            r.accepted += 1;
            for i in 0..12 {
                y[i][l] = y_new[i][l];
            }
            // The chaser's position from the lane's state where it stands (gathered, the lane's
            // state cost the leg 4 %).
            let chaser = Vec3::new(y[0][l] + y[6][l], y[1][l] + y[7][l], y[2][l] + y[8][l]);
            if let Some(radius_km) = legs[l].0.chaser_below_floor(chaser) {
                out[l] = Some(Err(PairError::BelowFloor { radius_km }));
                live[l] = false;
                continue;
            }
            if last[l] {
                out[l] = Some(Ok((PairState::from_array(&lane_of(&y, l)), r.next_step)));
                live[l] = false;
                continue;
            }
            r.h = r.next_step;
            accepted_any = true;
        }
        if accepted_any {
            k0 = rate(&c, &y);
        }
    }
    out
}
