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

use super::{DensePath, DenseStep, Pair, PairError, PairState};
use crate::Vec3;
use crate::far::FarTerms;
use crate::ode::Dynamics;
use crate::ode::{OdeError, Tableau, WEIGHT_TERMS, inv_eighth_root};

/// The pairs flown side by side: the width of an AVX2 register of f64.
pub const LANES: usize = 4;

type L = [f64; LANES];
type State = [L; 12];

/// The forces of a kernel's lanes.
trait Forces {
    /// Every lane's rates at its time `t` (s from its integration's start).
    fn rate(&self, t: &L, y: &State) -> State;
    /// Lane `l`'s pair.
    fn pair(&self, l: usize) -> &Pair;
    /// Lane `l` takes `pair`'s constants.
    fn set_lane(&mut self, l: usize, pair: &Pair);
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
struct Consts {
    mu: L,
    zonal_mu: L,
    radius_km: L,
    j2: L,
    pairs: [Pair; LANES],
    drag: bool,
}

/// How a lane's leg ended: the pair's state at its end and the step the next may start from, or
/// why it stopped.
pub type LegEnd = Result<(PairState, f64), PairError>;

/// A leg for a lane: the pair (its forces, bodies and start time), its state, the span and the
/// first step (Hairer's estimate where `None`).
pub type Leg<'a> = (&'a Pair, PairState, f64, Option<f64>);

/// How a lane's leg ended, and where it was kept step by step, its steps.
pub type Ended = (LegEnd, Option<DensePath>);

/// Where the legs the lanes fly come from: a lane whose leg has ended asks for its next.
pub trait LegSource {
    /// Lane `lane`'s next leg and whether to keep it step by step ([`Pair::propagate_dense`]),
    /// given how its last one ended (`None` the first time it asks); `None` where it has no more
    /// to fly.
    fn next_leg(&mut self, lane: usize, ended: Option<Ended>) -> Option<(Leg<'_>, bool)>;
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

    /// [`Pair::propagate_from`] of each of `legs`, side by side, each lane taking the next leg
    /// as soon as its last has ended; each pair [`Pair::flies_in_lanes`], all of one
    /// [`Pair::lane_kind`]. The outcomes in the legs' order.
    #[inline]
    pub fn propagate_lanes(legs: &[Leg<'_>]) -> Vec<LegEnd> {
        let mut given = Given {
            legs,
            next: 0,
            flying: [usize::MAX; LANES],
            out: vec![None; legs.len()],
        };
        Pair::fly_lanes(&mut given);
        given.out.into_iter().map(|o| o.expect("flown")).collect()
    }

    /// Flies the legs `source` gives in lanes side by side until none is left: the kind of world
    /// the first leg's, every pair [`Pair::flies_in_lanes`] of that kind.
    #[inline]
    pub fn fly_lanes(source: &mut impl LegSource) {
        let Some(((pair, s, dt, first), dense)) = source.next_leg(0, None) else {
            return;
        };
        let pair = pair.clone();
        let kind = pair.lane_kind();
        if kind == LaneKind::J2 {
            crate::simd::dispatch(
                #[inline(always)]
                || fly(Consts::new(&pair), (s, dt, first, dense), source),
            )
        } else {
            crate::simd::dispatch(
                #[inline(always)]
                || fly(far::Consts::new(&pair), (s, dt, first, dense), source),
            )
        }
    }
}

/// Legs given at once, each flown once, in whichever lane asks next.
struct Given<'g, 'a> {
    legs: &'g [Leg<'a>],
    next: usize,
    /// The leg each lane flies.
    flying: [usize; LANES],
    out: Vec<Option<LegEnd>>,
}

impl LegSource for Given<'_, '_> {
    fn next_leg(&mut self, lane: usize, ended: Option<Ended>) -> Option<(Leg<'_>, bool)> {
        if let Some((e, _)) = ended {
            self.out[self.flying[lane]] = Some(e);
        }
        let leg = *self.legs.get(self.next)?;
        self.flying[lane] = self.next;
        self.next += 1;
        Some((leg, false))
    }
}

impl Consts {
    /// Every lane `pair`'s.
    fn new(pair: &Pair) -> Consts {
        let z = pair.forces.zonal.expect("J2");
        Consts {
            mu: [pair.forces.point_mass.mu; LANES],
            zonal_mu: [z.mu; LANES],
            radius_km: [z.radius_km; LANES],
            j2: [z.j[2]; LANES],
            pairs: std::array::from_fn(|_| pair.clone()),
            drag: pair.forces.drag.is_some(),
        }
    }
}

impl Forces for Consts {
    #[inline(always)]
    fn rate(&self, _t: &L, y: &State) -> State {
        rate(self, y)
    }

    #[inline(always)]
    fn pair(&self, l: usize) -> &Pair {
        &self.pairs[l]
    }

    #[inline]
    fn set_lane(&mut self, l: usize, pair: &Pair) {
        assert_eq!(pair.lane_kind(), LaneKind::J2, "one kind of world");
        let z = pair.forces.zonal.expect("J2");
        self.mu[l] = pair.forces.point_mass.mu;
        self.zonal_mu[l] = z.mu;
        self.radius_km[l] = z.radius_km;
        self.j2[l] = z.j[2];
        self.pairs[l].clone_from(pair);
        self.drag = self.pairs.iter().any(|p| p.forces.drag.is_some());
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
        drag_of(&c.pairs[l], &r, &v, &norms, &mut a, l);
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

/// Every lane's state `y` in lane `l`.
#[inline(always)]
fn set_column(y: &mut State, l: usize, s: &PairState) {
    let a = s.to_array();
    for i in 0..12 {
        y[i][l] = a[i];
    }
}

/// A leg's start: its state, span, first step, and whether it is kept step by step.
type Start = (PairState, f64, Option<f64>, bool);

/// The lanes between steps: each lane's forces, tolerances, state, first-stage rates and run.
struct Kernel<F> {
    c: F,
    tol: Tolerances,
    y: State,
    k0: State,
    runs: [Run; LANES],
    /// The lanes flying a leg.
    live: [bool; LANES],
    /// The lanes with no more to fly.
    idle: [bool; LANES],
    /// How each lane's last leg ended, until it asks for its next.
    ended: [Option<Ended>; LANES],
    /// The steps of the lanes' legs kept step by step.
    paths: [Option<DensePath>; LANES],
    /// Whether the first-stage rates are to be computed again (a lane has moved or started).
    fresh: bool,
    /// The lanes whose first step is Hairer's estimate, to come.
    hairer: [bool; LANES],
}

impl<F: Forces> Kernel<F> {
    /// Every lane at `s`, none flying (lanes that never fly compute from it: finite values, unread).
    fn new(c: F, s: &PairState) -> Self {
        let p = c.pair(0);
        let tol = Tolerances {
            atol: [p.integrator.atol; LANES],
            rtol: [p.integrator.rtol; LANES],
        };
        let mut y: State = [[0.0; LANES]; 12];
        for l in 0..LANES {
            set_column(&mut y, l, s);
        }
        Kernel {
            c,
            tol,
            y,
            k0: [[0.0; LANES]; 12],
            runs: [Run::default(); LANES],
            live: [false; LANES],
            idle: [false; LANES],
            ended: std::array::from_fn(|_| None),
            paths: std::array::from_fn(|_| None),
            fresh: false,
            hairer: [false; LANES],
        }
    }

    /// Lane `l` starts the leg of `pair` (the one it has where `None`) from `s` over `dt` from a
    /// step of `first`, kept step by step where `dense`; a leg of no span ends at once.
    #[inline(always)]
    fn start(&mut self, l: usize, pair: Option<&Pair>, (s, dt, first, dense): Start) {
        if let Some(p) = pair {
            self.c.set_lane(l, p);
        }
        // Room for the steps the first one foretells (the path's growth was 2 % of a watched sweep).
        let foretold = match first {
            Some(h) if h > 0.0 => (dt / h).clamp(0.0, 4096.0) as usize + 2,
            _ => 8,
        };
        self.paths[l] = dense.then(|| DensePath {
            steps: Vec::with_capacity(foretold),
        });
        if dt == 0.0 {
            self.ended[l] = Some((Ok((s, 0.0)), self.paths[l].take()));
            return;
        }
        debug_assert!(dt > 0.0, "lanes integrate forwards");
        let p = self.c.pair(l);
        (self.tol.atol[l], self.tol.rtol[l]) = (p.integrator.atol, p.integrator.rtol);
        set_column(&mut self.y, l, &s);
        // A step of zero: none given, Hairer's to come.
        let h = match first {
            Some(h) if h > 0.0 => h.min(dt),
            _ => 0.0,
        };
        self.hairer[l] = h == 0.0;
        self.runs[l] = Run {
            t1: dt,
            h,
            ..Run::default()
        };
        self.live[l] = true;
        self.fresh = true;
    }

    /// Every lane not flying and not idle asks `source` for its next leg (the first one `waiting`).
    #[inline(always)]
    fn refill(&mut self, waiting: &mut Option<Start>, source: &mut impl LegSource) {
        for l in 0..LANES {
            while !self.live[l] && !self.idle[l] {
                if let Some(first) = waiting.take() {
                    self.start(l, None, first);
                    continue;
                }
                match source.next_leg(l, self.ended[l].take()) {
                    Some(((p, s, dt, first), dense)) => {
                        self.start(l, Some(p), (s, dt, first, dense));
                    }
                    None => self.idle[l] = true,
                }
            }
        }
    }

    /// Every lane's first-stage rates (the lanes that have not moved get what they had), and the
    /// first steps still to be estimated.
    #[inline(always)]
    fn first_rates(&mut self) {
        self.k0 = self.c.rate(&self.times(), &self.y);
        self.fresh = false;
        for l in 0..LANES {
            if !self.hairer[l] {
                continue;
            }
            let pair = self.c.pair(l);
            let (y, k0) = (lane_of(&self.y, l), lane_of(&self.k0, l));
            let h = pair.integrator.initial_step_of(pair, 0.0, &y, &k0, 1.0);
            self.runs[l].h = h.min(self.runs[l].t1);
            self.hairer[l] = false;
        }
    }

    #[inline(always)]
    fn times(&self) -> L {
        std::array::from_fn(|l| self.runs[l].t)
    }

    /// Lane `l`'s leg ends with `e`.
    #[inline(always)]
    fn end(&mut self, l: usize, e: LegEnd) {
        self.ended[l] = Some((e, self.paths[l].take()));
        self.live[l] = false;
    }

    /// One step tried in every flying lane, as the scalar controller tries it.
    #[inline(always)]
    fn attempt(&mut self, k: &mut [State; 12]) {
        let mut hs = [0.0; LANES];
        let mut last = [false; LANES];
        let mut wanted = [0.0; LANES];
        let mut capped = [false; LANES];
        for l in 0..LANES {
            if !self.live[l] {
                continue;
            }
            let r = &mut self.runs[l];
            if r.accepted + r.rejected >= self.c.pair(l).integrator.max_steps {
                self.end(l, Err(PairError::Integration(OdeError::StepBudgetExceeded)));
                continue;
            }
            let remaining = (r.t1 - r.t).abs();
            // As the scalar controller caps a step (an edge of the Earth's shadow ahead, say).
            wanted[l] = r.h;
            let cap = self.c.max_step(l, r.t, &self.y);
            if r.h > cap {
                r.h = cap;
            }
            capped[l] = r.h < wanted[l];
            last[l] = r.h >= remaining * (1.0 - 1e-9);
            if last[l] {
                r.h = remaining;
            }
            if r.h < 1e-14 * r.t.abs().max(r.t1) {
                self.end(l, Err(PairError::Integration(OdeError::StepTooSmall)));
                continue;
            }
            hs[l] = r.h;
        }
        k[0] = self.k0;
        let (y_new, e5n, e3n) = step(&self.c, &self.tol, &self.y, &self.times(), &hs, k);
        for l in 0..LANES {
            if !self.live[l] {
                continue;
            }
            if !(0..12).all(|i| y_new[i][l].is_finite()) {
                self.end(l, Err(PairError::Integration(OdeError::NonFinite)));
                continue;
            }
            let r = &mut self.runs[l];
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
            if let Some(path) = self.paths[l].as_mut() {
                // As Pair::propagate_dense keeps a step: from its end back by its length, the
                // end's rates the pair's own.
                let y1 = lane_of(&y_new, l);
                path.steps.push(DenseStep {
                    t0: r.t - hs[l],
                    h: hs[l],
                    y0: lane_of(&self.y, l),
                    f0: lane_of(&k[0], l),
                    y1,
                    f1: self.c.pair(l).rate(r.t, &y1),
                });
            }
            let y = &mut self.y;
            for i in 0..12 {
                y[i][l] = y_new[i][l];
            }
            // The chaser's position from the lane's state where it stands (gathered, the lane's
            // state cost the leg 4 %).
            let chaser = Vec3::new(y[0][l] + y[6][l], y[1][l] + y[7][l], y[2][l] + y[8][l]);
            if let Some(radius_km) = self.c.pair(l).chaser_below_floor(chaser) {
                self.end(l, Err(PairError::BelowFloor { radius_km }));
                continue;
            }
            if last[l] {
                let next_step = r.next_step;
                let end = PairState::from_array(&lane_of(&self.y, l));
                self.end(l, Ok((end, next_step)));
                continue;
            }
            r.h = r.next_step;
            self.fresh = true;
        }
    }
}

/// Flies `first` in lane 0 and every leg `source` gives after it, each lane asking for its next
/// leg as its last ends, until no lane has one.
#[inline(always)]
fn fly<F: Forces>(c: F, first: Start, source: &mut impl LegSource) {
    let mut kernel = Kernel::new(c, &first.0);
    let mut waiting = Some(first);
    let mut k: [State; 12] = [[[0.0; LANES]; 12]; 12];
    loop {
        kernel.refill(&mut waiting, source);
        if !kernel.live.iter().any(|l| *l) {
            return;
        }
        if kernel.fresh {
            kernel.first_rates();
        }
        kernel.attempt(&mut k);
    }
}
