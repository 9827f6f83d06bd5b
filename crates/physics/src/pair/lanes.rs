//! Pairs integrated side by side: [`Pair::propagate_from`] for up to [`LANES`] pairs at once, each
//! component of the state a vector of the lanes' values, so that a stage's combinations and its
//! forces are computed for every lane in one pass. Each lane keeps its own time, step, step cap and
//! controller and does its integration's operations in the same order as alone (no fused
//! multiply-adds, the same association): the same bits. A lane that has ended or failed rides along
//! unread. The point mass and J2 (and drag) have a kernel of their own; every other world (J2 … J6,
//! the far world's terms) flies in [`far`]'s, its pairs grouped by [`Pair::lane_kind`].

// Loops over a lane index are the form in which the compiler makes one vector operation of them.
#![allow(clippy::needless_range_loop)]

pub mod far;

use super::{Pair, PairError, PairState};
use crate::Vec3;
use crate::far::FarTerms;
use crate::ode::{OdeError, Tableau, WEIGHT_TERMS, inv_eighth_root};

/// The pairs flown side by side: the width of an AVX2 register of f64.
pub const LANES: usize = 4;

type L = [f64; LANES];
type State = [L; 12];

/// The forces of a kernel's lanes.
trait Forces {
    /// Every lane's rates at its time `t` (s from its integration's start).
    fn rate(&self, t: &L, y: &State) -> State;
    /// The longest step lane `l` may take from `t` ([`crate::ode::Dynamics::max_step`]).
    #[inline(always)]
    fn max_step(&self, _l: usize, _t: f64, _y: &State) -> f64 {
        f64::INFINITY
    }
}

/// Every lane's tolerances.
struct Tolerances {
    atol: L,
    rtol: L,
}

/// The constants of a J2 pair's forces, lane by lane, and each lane's pair (for drag, lane by lane).
struct Consts<'a> {
    mu: L,
    zonal_mu: L,
    radius_km: L,
    j2: L,
    pairs: [&'a Pair; LANES],
    drag: bool,
}

/// What pairs flying side by side share: the zonal degree (0 where there is none) and the far
/// world's terms (drag and every constant may differ lane by lane).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LaneKind {
    degree: usize,
    far: (bool, bool, bool),
}

impl LaneKind {
    /// The point mass and J2 (drag or not): the J2 kernel's.
    const J2: LaneKind = LaneKind {
        degree: 2,
        far: (false, false, false),
    };
}

impl Pair {
    /// Whether the lanes fly these forces ([`Pair::propagate_lanes`]): zonal terms of degree 2 or
    /// 6 or none, with any other term.
    #[inline]
    pub fn flies_in_lanes(&self) -> bool {
        self.forces.zonal.is_none_or(|z| matches!(z.degree, 2 | 6))
    }

    /// The pairs these fly beside.
    #[inline]
    pub fn lane_kind(&self) -> LaneKind {
        let f = self
            .forces
            .far
            .as_ref()
            .map_or(FarTerms::default(), |f| f.terms);
        LaneKind {
            degree: self.forces.zonal.map_or(0, |z| z.degree),
            far: (f.sun, f.moon, f.srp),
        }
    }

    /// [`Pair::propagate_from`] of each of `legs` (a pair, its state, the span, the first step),
    /// side by side; each pair [`Pair::flies_in_lanes`], all of one [`Pair::lane_kind`]. `None`
    /// past the legs given.
    #[inline]
    pub fn propagate_lanes(
        legs: &[(&Pair, PairState, f64, Option<f64>)],
    ) -> [Option<Result<(PairState, f64), PairError>>; LANES] {
        let kind = legs[0].0.lane_kind();
        assert!(
            legs.iter()
                .all(|l| l.0.lane_kind() == kind && l.0.flies_in_lanes()),
            "pairs of one kind, which the lanes fly"
        );
        if kind == LaneKind::J2 {
            crate::simd::dispatch(
                #[inline(always)]
                || integrate_lanes(legs, &j2_consts(legs)),
            )
        } else {
            crate::simd::dispatch(
                #[inline(always)]
                || integrate_lanes(legs, &far::Consts::of(legs)),
            )
        }
    }
}

impl Forces for Consts<'_> {
    #[inline(always)]
    fn rate(&self, _t: &L, y: &State) -> State {
        rate(self, y)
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

/// One step of every lane from `y` at `t` by `hs` (the first stage's rates in `k[0]`): the
/// eighth-order state and the squared norms of the fifth- and third-order error estimates.
#[inline(always)]
fn step<F: Forces>(
    c: &F,
    tol: &Tolerances,
    y: &State,
    t: &L,
    hs: &L,
    k: &mut [State; 12],
) -> (State, L, L) {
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
        let ts: L = std::array::from_fn(|l| t[l] + Tableau::C[s] * hs[l]);
        k[s] = c.rate(&ts, &ys);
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
            let scale = tol.atol[l] + tol.rtol[l] * size0[i][l].max(size1[i][l]);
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

/// The J2 kernel's constants for `legs` (lanes past them repeat the first).
fn j2_consts<'a>(legs: &[(&'a Pair, PairState, f64, Option<f64>)]) -> Consts<'a> {
    let leg = |l: usize| legs[l.min(legs.len() - 1)].0;
    let zonal = |l: usize| leg(l).forces.zonal.expect("J2");
    Consts {
        mu: std::array::from_fn(|l| leg(l).forces.point_mass.mu),
        zonal_mu: std::array::from_fn(|l| zonal(l).mu),
        radius_km: std::array::from_fn(|l| zonal(l).radius_km),
        j2: std::array::from_fn(|l| zonal(l).j[2]),
        pairs: std::array::from_fn(leg),
        drag: legs.iter().any(|l| l.0.forces.drag.is_some()),
    }
}

/// The lanes' tolerances, states and runs at the start, and the outcomes of the legs of no span.
#[allow(clippy::type_complexity)]
fn start(
    legs: &[(&Pair, PairState, f64, Option<f64>)],
) -> (
    Tolerances,
    State,
    [Run; LANES],
    [bool; LANES],
    [Option<Result<(PairState, f64), PairError>>; LANES],
) {
    let n_lanes = legs.len();
    assert!((1..=LANES).contains(&n_lanes), "1 to {LANES} lanes");
    let mut out: [Option<Result<(PairState, f64), PairError>>; LANES] = [None; LANES];
    // Lanes past the legs given repeat the first, so that every lane computes finite values.
    let leg = |l: usize| &legs[l.min(n_lanes - 1)];
    let tol = Tolerances {
        atol: std::array::from_fn(|l| leg(l).0.integrator.atol),
        rtol: std::array::from_fn(|l| leg(l).0.integrator.rtol),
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
    (tol, y, runs, live, out)
}

#[inline(always)]
fn integrate_lanes<F: Forces>(
    legs: &[(&Pair, PairState, f64, Option<f64>)],
    c: &F,
) -> [Option<Result<(PairState, f64), PairError>>; LANES] {
    let n_lanes = legs.len();
    let (tol, mut y, mut runs, mut live, mut out) = start(legs);
    let times = |runs: &[Run; LANES]| -> L { std::array::from_fn(|l| runs[l].t) };
    let mut k0 = c.rate(&times(&runs), &y);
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
        let mut capped = [false; LANES];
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
            // As the scalar controller caps a step (an edge of the Earth's shadow ahead, say).
            wanted[l] = r.h;
            let cap = c.max_step(l, r.t, &y);
            if r.h > cap {
                r.h = cap;
            }
            capped[l] = r.h < wanted[l];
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
        let (y_new, e5n, e3n) = step(c, &tol, &y, &times(&runs), &hs, &mut k);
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
            // After the last step, clipped to the end, or a capped one, the step the controller
            // had proposed.
            r.next_step = if last[l] || capped[l] {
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
            k0 = c.rate(&times(&runs), &y);
        }
    }
    out
}
