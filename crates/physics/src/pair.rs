//! A target and a chaser propagated together through a force model: the target's inertial state and
//! the chaser's state relative to it (inertial axes), integrated as one system by Dormand–Prince
//! 8(5,3). The relative state is integrated as such, with its error measured against its own size,
//! so that a separation of metres keeps its precision beside an orbit of thousands of kilometres.

use super::forces::{Body, ForceModel};
use super::ode::{Dop853, Dynamics, OdeError};
use super::{InertialState, Vec3};

pub mod lanes;

/// The target's inertial state and the chaser's, the latter as an offset from the target.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairState {
    /// The target.
    pub target: InertialState,
    /// The chaser's position minus the target's (km, inertial axes).
    pub offset_r_km: Vec3,
    /// The chaser's velocity minus the target's (km/s, inertial axes).
    pub offset_v_kmps: Vec3,
}

impl PairState {
    /// The chaser's inertial state.
    #[inline]
    pub fn chaser(&self) -> InertialState {
        InertialState::new(
            self.target.r_km + self.offset_r_km,
            self.target.v_kmps + self.offset_v_kmps,
        )
    }

    #[inline]
    fn to_array(self) -> [f64; 12] {
        let mut y = [0.0; 12];
        for (k, v) in [
            self.target.r_km,
            self.target.v_kmps,
            self.offset_r_km,
            self.offset_v_kmps,
        ]
        .iter()
        .enumerate()
        {
            y[3 * k..3 * k + 3].copy_from_slice(&v.to_array());
        }
        y
    }

    #[inline]
    fn from_array(y: &[f64; 12]) -> PairState {
        let v = |k: usize| Vec3::new(y[3 * k], y[3 * k + 1], y[3 * k + 2]);
        PairState {
            target: InertialState::new(v(0), v(1)),
            offset_r_km: v(2),
            offset_v_kmps: v(3),
        }
    }
}

/// Why a pair's propagation stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PairError {
    /// The chaser's altitude went below the floor at an integration step, at this radius (km).
    BelowFloor {
        /// The chaser's radius at that step.
        radius_km: f64,
    },
    /// The integrator failed.
    Integration(OdeError),
}

/// The target and the chaser under one force model, each with its own body (drag coefficient).
#[derive(Clone, Debug)]
pub struct Pair {
    /// The forces.
    pub forces: ForceModel,
    /// The target's body.
    pub target: Body,
    /// The chaser's body.
    pub chaser: Body,
    /// The integrator and its tolerances.
    pub integrator: Dop853,
    /// The chaser's radius below which it has hit the Earth (km).
    pub floor_km: f64,
    /// When (s past the flight's t = 0) an integration's start is: its own time runs from 0, so
    /// that a leg's steps do not depend on when it flies; the far world's forces add the two.
    pub t0_s: f64,
}

impl Dynamics<12> for Pair {
    #[inline(always)]
    fn rate(&self, t: f64, y: &[f64; 12]) -> [f64; 12] {
        let s = PairState::from_array(y);
        let c = s.chaser();
        let (a_t, a_c) = self.forces.pair_accelerations(
            self.t0_s + t,
            (s.target.r_km, s.target.v_kmps, &self.target),
            (c.r_km, c.v_kmps, &self.chaser),
        );
        let d = a_c - a_t;
        let (vt, dv) = (s.target.v_kmps, s.offset_v_kmps);
        [
            vt.x, vt.y, vt.z, a_t.x, a_t.y, a_t.z, dv.x, dv.y, dv.z, d.x, d.y, d.z,
        ]
    }

    /// Where radiation pressure acts, steps that resolve the Earth's penumbra for either body.
    #[inline(always)]
    fn max_step(&self, t: f64, y: &[f64; 12]) -> f64 {
        match &self.forces.far {
            Some(f)
                if f.terms.srp && (self.target.srp_m2_kg > 0.0 || self.chaser.srp_m2_kg > 0.0) =>
            {
                let s = PairState::from_array(y);
                let c = s.chaser();
                f.max_step_s(
                    self.t0_s + t,
                    [(s.target.r_km, s.target.v_kmps), (c.r_km, c.v_kmps)],
                )
            }
            _ => f64::INFINITY,
        }
    }

    /// Each component against its vector's length.
    #[inline(always)]
    fn magnitudes(&self, y: &[f64; 12]) -> [f64; 12] {
        let mut m = [0.0; 12];
        for k in (0..12).step_by(3) {
            let n = (y[k] * y[k] + y[k + 1] * y[k + 1] + y[k + 2] * y[k + 2]).sqrt();
            m[k..k + 3].fill(n);
        }
        m
    }
}

/// The relative tolerance truths integrate at. Every Δv comes out within 1e-4 relative (or 1 µm/s) of
/// the same world integrated at 1e-12 (tested over circles and intercepts, 4 to 64 burns, 1 to 300 km,
/// J2, zonal and drag, circular and eccentric targets). On NMCs and forced circles of 1 to 100 km
/// with 4 to 64 burns under J2 and drag, 1e-7 keeps the worst error at a tenth of that allowance
/// (1e-8: 1.3 %), and a leg of a sixteenth of a revolution takes one step rather than two.
pub const RTOL: f64 = 1e-7;
/// The absolute tolerance (km, km/s): a micrometre, a micrometre a second.
pub const ATOL: f64 = 1e-12;

impl Pair {
    /// The Earth's `forces` on target and chaser, integrated at [`RTOL`], the floor at the surface.
    #[inline]
    pub fn earth(forces: ForceModel, target: Body, chaser: Body) -> Pair {
        Pair {
            forces,
            target,
            chaser,
            integrator: Dop853::new(RTOL, ATOL),
            floor_km: super::consts::R_EARTH_KM,
            t0_s: 0.0,
        }
    }

    /// The chaser's radius where state `y` has it below the floor (km): where an integration stops.
    #[inline(always)]
    pub(crate) fn below_floor(&self, y: &[f64; 12]) -> Option<f64> {
        self.chaser_below_floor(Vec3::new(y[0] + y[6], y[1] + y[7], y[2] + y[8]))
    }

    /// The radius of a chaser at `chaser_km` where it is below the floor (km).
    #[inline(always)]
    pub(crate) fn chaser_below_floor(&self, chaser_km: Vec3) -> Option<f64> {
        (chaser_km.norm2() < self.floor_km * self.floor_km).then(|| chaser_km.norm())
    }

    /// The target's acceleration in state `s` at the integration's start, [`Pair::t0_s`] (for its
    /// Hill frame's rotation rate).
    #[inline]
    pub fn target_acceleration(&self, s: &PairState) -> Vec3 {
        self.forces
            .acceleration(self.t0_s, s.target.r_km, s.target.v_kmps, &self.target)
    }

    /// The pair propagated by `dt_s`; fails where the chaser goes below the floor at a step.
    #[inline]
    pub fn propagate(&self, s: &PairState, dt_s: f64) -> Result<PairState, PairError> {
        self.propagate_from(s, dt_s, None).map(|(s, _)| s)
    }

    /// [`Pair::propagate`] from a first step of `first_step` (the last leg's proposal, say), giving
    /// the step the next leg may start from.
    #[inline]
    pub fn propagate_from(
        &self,
        s: &PairState,
        dt_s: f64,
        first_step: Option<f64>,
    ) -> Result<(PairState, f64), PairError> {
        crate::simd::dispatch(
            #[inline(always)]
            || self.integrate_from(s, dt_s, first_step),
        )
    }

    #[inline(always)]
    fn integrate_from(
        &self,
        s: &PairState,
        dt_s: f64,
        first_step: Option<f64>,
    ) -> Result<(PairState, f64), PairError> {
        let mut low = None;
        let end =
            self.integrator
                .integrate_observed(self, 0.0, s.to_array(), dt_s, first_step, |step| {
                    low = self.below_floor(step.y);
                    low.is_none()
                });
        match (end, low) {
            (_, Some(radius_km)) => Err(PairError::BelowFloor { radius_km }),
            (Ok(i), None) => Ok((PairState::from_array(&i.y), i.next_step)),
            (Err(e), None) => Err(PairError::Integration(e)),
        }
    }
}

/// One accepted step of a pair's integration with the state and rates at both its ends: for each
/// body its position, velocity and acceleration at each end, which a quintic Hermite polynomial
/// matches (error of the sixth order in the step: over the integrator's steps of a tenth to half a
/// radian, up to 5e-5 of the chaser's offset in position and 5e-4 in velocity in the random J2 and
/// drag legs of the dense-path test, millimetres at a closest approach of a hundred metres; well
/// above the integration's own error, well below what a watch resolves).
#[derive(Clone, Copy, Debug)]
pub struct DenseStep {
    /// Where the step starts (s, from the integration's start).
    pub t0: f64,
    /// Its length (s).
    pub h: f64,
    y0: [f64; 12],
    f0: [f64; 12],
    y1: [f64; 12],
    f1: [f64; 12],
}

/// A pair's integration, kept step by step, so that the pair can be read at any instant of it.
#[derive(Clone, Debug, Default)]
pub struct DensePath {
    /// The steps, in order.
    pub steps: Vec<DenseStep>,
}

/// The quintic Hermite polynomial of position `p`, velocity `v` and acceleration `a` at both ends
/// of a step of `h`, at `u` (0 to 1) of it: position and velocity there.
#[inline(always)]
fn quintic(
    (p0, v0, a0): (Vec3, Vec3, Vec3),
    (p1, v1, a1): (Vec3, Vec3, Vec3),
    h: f64,
    u: f64,
) -> (Vec3, Vec3) {
    let (u2, u3) = (u * u, u * u * u);
    let (u4, u5) = (u3 * u, u3 * u2);
    let p = p0 * (1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5)
        + v0 * (h * (u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5))
        + a0 * (h * h * 0.5 * (u2 - 3.0 * u3 + 3.0 * u4 - u5))
        + p1 * (10.0 * u3 - 15.0 * u4 + 6.0 * u5)
        + v1 * (h * (-4.0 * u3 + 7.0 * u4 - 3.0 * u5))
        + a1 * (h * h * 0.5 * (u3 - 2.0 * u4 + u5));
    let v = (p0 - p1) * ((-30.0 * u2 + 60.0 * u3 - 30.0 * u4) / h)
        + v0 * (1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4)
        + a0 * (h * 0.5 * (2.0 * u - 9.0 * u2 + 12.0 * u3 - 5.0 * u4))
        + v1 * (-12.0 * u2 + 28.0 * u3 - 15.0 * u4)
        + a1 * (h * 0.5 * (3.0 * u2 - 8.0 * u3 + 5.0 * u4));
    (p, v)
}

/// The acceleration of [`quintic`]'s polynomial at `u` (a chaser's offset needs none).
#[inline(always)]
fn quintic_acceleration(
    (p0, v0, a0): (Vec3, Vec3, Vec3),
    (p1, v1, a1): (Vec3, Vec3, Vec3),
    h: f64,
    u: f64,
) -> Vec3 {
    let (u2, u3) = (u * u, u * u * u);
    (p0 - p1) * ((-60.0 * u + 180.0 * u2 - 120.0 * u3) / (h * h))
        + v0 * ((-36.0 * u + 96.0 * u2 - 60.0 * u3) / h)
        + a0 * (0.5 * (2.0 - 18.0 * u + 36.0 * u2 - 20.0 * u3))
        + v1 * ((-24.0 * u + 84.0 * u2 - 60.0 * u3) / h)
        + a1 * (0.5 * (6.0 * u - 24.0 * u2 + 20.0 * u3))
}

impl DenseStep {
    /// The pair at `t` (within the step), and the target's acceleration there.
    #[inline(always)]
    fn at(&self, t: f64) -> (PairState, Vec3) {
        let u = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let v3 = |y: &[f64; 12], k: usize| Vec3::new(y[k], y[k + 1], y[k + 2]);
        let ends = |k: usize| {
            (
                (v3(&self.y0, k), v3(&self.y0, k + 3), v3(&self.f0, k + 3)),
                (v3(&self.y1, k), v3(&self.y1, k + 3), v3(&self.f1, k + 3)),
            )
        };
        let ((target0, target1), (offset0, offset1)) = (ends(0), ends(6));
        let ((rt, vt), at) = (
            quintic(target0, target1, self.h, u),
            quintic_acceleration(target0, target1, self.h, u),
        );
        let (dr, dv) = quintic(offset0, offset1, self.h, u);
        let s = PairState {
            target: InertialState::new(rt, vt),
            offset_r_km: dr,
            offset_v_kmps: dv,
        };
        (s, at)
    }
}

impl DensePath {
    /// The pair at `t` (from the integration's start) and the target's acceleration there; the
    /// ends of the path where `t` lies beyond them.
    #[inline]
    pub fn at(&self, t: f64) -> Option<(PairState, Vec3)> {
        let i = self.step_at(t, None)?;
        Some(self.steps[i].at(t))
    }

    /// [`DensePath::at`], looking first at step `hint` and the one after it (a watch reads a path
    /// in order): the same step, found without a search where one of them holds `t`.
    #[inline]
    pub fn at_near(&self, t: f64, hint: &std::cell::Cell<usize>) -> Option<(PairState, Vec3)> {
        let i = self.step_at(t, Some(hint.get()))?;
        hint.set(i);
        Some(self.steps[i].at(t))
    }

    /// [`DensePath::at_near`] at each of `ts` in turn, side by side: each instant's step found as
    /// `at_near` finds it, then every instant's polynomials evaluated at once (each lane the same
    /// operations as alone, which the compiler makes vector operations of).
    #[inline(always)]
    // Loops over a lane index are the form in which the compiler makes one vector operation of them.
    #[allow(clippy::needless_range_loop)]
    pub fn at_near_lanes<const N: usize>(
        &self,
        ts: [f64; N],
        hint: &std::cell::Cell<usize>,
    ) -> Option<[(PairState, Vec3); N]> {
        let mut at = [0; N];
        for l in 0..N {
            at[l] = self.step_at(ts[l], Some(hint.get()))?;
            hint.set(at[l]);
        }
        let mut out = [(PairState::default(), Vec3::ZERO); N];
        for l in 0..N {
            out[l] = self.steps[at[l]].at(ts[l]);
        }
        Some(out)
    }

    /// The step that holds `t`: the first whose end is not before it, the last where none is.
    /// Step `i` is that step exactly where the one before it ends before `t` and it does not (the
    /// ends rise step by step), so a hint that passes the test is the search's own answer.
    #[inline]
    fn step_at(&self, t: f64, hint: Option<usize>) -> Option<usize> {
        let last = self.steps.len().checked_sub(1)?;
        let before = |i: usize| self.steps[i].t0 + self.steps[i].h < t;
        let holds = |i: usize| (i == 0 || before(i - 1)) && (i == last || !before(i));
        if let Some(h) = hint {
            for i in [h.min(last), (h + 1).min(last)] {
                if holds(i) {
                    return Some(i);
                }
            }
        }
        Some(self.steps.partition_point(|s| s.t0 + s.h < t).min(last))
    }
}

impl Pair {
    /// [`Pair::propagate_from`], keeping every step for reading the pair at any instant: the same
    /// integration, the same end, one more force evaluation a step.
    #[inline]
    pub fn propagate_dense(
        &self,
        s: &PairState,
        dt_s: f64,
        first_step: Option<f64>,
    ) -> Result<(PairState, f64, DensePath), PairError> {
        crate::simd::dispatch(
            #[inline(always)]
            || self.integrate_dense(s, dt_s, first_step),
        )
    }

    #[inline(always)]
    fn integrate_dense(
        &self,
        s: &PairState,
        dt_s: f64,
        first_step: Option<f64>,
    ) -> Result<(PairState, f64, DensePath), PairError> {
        let mut low = None;
        let mut path = DensePath::default();
        let end =
            self.integrator
                .integrate_observed(self, 0.0, s.to_array(), dt_s, first_step, |step| {
                    let y = step.y;
                    low = self.below_floor(y);
                    path.steps.push(DenseStep {
                        t0: step.t - step.h,
                        h: step.h,
                        y0: step.stages[0],
                        f0: step.rates[0],
                        y1: *y,
                        f1: self.rate(step.t, y),
                    });
                    low.is_none()
                });
        match (end, low) {
            (_, Some(radius_km)) => Err(PairError::BelowFloor { radius_km }),
            (Ok(i), None) => Ok((PairState::from_array(&i.y), i.next_step, path)),
            (Err(e), None) => Err(PairError::Integration(e)),
        }
    }
}

/// The target alone under its forces, for a [`TargetTrack`], its integration starting at `t0_s`.
struct Target<'a> {
    forces: &'a ForceModel,
    body: &'a Body,
    t0_s: f64,
}

impl Dynamics<6> for Target<'_> {
    #[inline(always)]
    fn rate(&self, t: f64, y: &[f64; 6]) -> [f64; 6] {
        let (r, v) = (Vec3::new(y[0], y[1], y[2]), Vec3::new(y[3], y[4], y[5]));
        let a = self.forces.acceleration(self.t0_s + t, r, v, self.body);
        [v.x, v.y, v.z, a.x, a.y, a.z]
    }

    #[inline(always)]
    fn magnitudes(&self, y: &[f64; 6]) -> [f64; 6] {
        let (r, v) = (
            (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt(),
            (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt(),
        );
        [r, r, r, v, v, v]
    }
}

/// One accepted step of the target: its length and its twelve stages' states and accelerations.
#[derive(Clone, Debug)]
struct TrackStep {
    h: f64,
    stages: [[f64; 6]; 12],
    accel: [[f64; 3]; 12],
}

/// One leg of a [`TargetTrack`]: from `t0` to `t1`, its steps, and the target at its end.
#[derive(Clone, Debug)]
pub struct TrackLeg {
    /// Where the leg starts.
    pub t0: f64,
    /// Where it ends.
    pub t1: f64,
    steps: Vec<TrackStep>,
    /// The target at `t1`.
    pub end: InertialState,
}

/// The target's path over a plan's legs, integrated once, step by step with every stage kept, so
/// that many chasers can fly beside the same target (a cell's runs, where nothing about the target is
/// drawn) integrating only themselves, on the target's own steps.
#[derive(Clone, Debug)]
pub struct TargetTrack {
    /// The legs, in order.
    pub legs: Vec<TrackLeg>,
}

impl TargetTrack {
    /// The target of `pair` from `target0` at t = 0 over the legs ending at `ends_s` (one a burn,
    /// not decreasing; a burn with no coast before it has an empty leg), each leg starting from the
    /// last one's step (the first from `first_step_s`).
    #[inline]
    pub fn build(pair: &Pair, target0: InertialState, ends_s: &[f64], first_step_s: f64) -> Self {
        crate::simd::dispatch(
            #[inline(always)]
            || Self::integrate(pair, target0, ends_s, first_step_s),
        )
    }

    #[inline(always)]
    fn integrate(pair: &Pair, target0: InertialState, ends_s: &[f64], first_step_s: f64) -> Self {
        let mut f = Target {
            forces: &pair.forces,
            body: &pair.target,
            t0_s: 0.0,
        };
        let mut legs = Vec::with_capacity(ends_s.len());
        let (r, v) = (target0.r_km, target0.v_kmps);
        let (mut t0, mut state) = (0.0, [r.x, r.y, r.z, v.x, v.y, v.z]);
        let mut step = Some(first_step_s);
        for &t1 in ends_s {
            if t1 == t0 {
                // A burn with no coast before it (an intercept's first): an empty leg.
                legs.push(TrackLeg {
                    t0,
                    t1,
                    steps: Vec::new(),
                    end: InertialState::new(
                        Vec3::new(state[0], state[1], state[2]),
                        Vec3::new(state[3], state[4], state[5]),
                    ),
                });
                continue;
            }
            let mut steps = Vec::new();
            f.t0_s = t0;
            let end = pair
                .integrator
                .integrate_observed(&f, 0.0, state, t1 - t0, step, |a| {
                    steps.push(TrackStep {
                        h: a.h,
                        stages: *a.stages,
                        accel: a.rates.map(|k| [k[3], k[4], k[5]]),
                    });
                    true
                });
            let Ok(end) = end else {
                // A target that cannot be integrated leaves the legs after it to the pair.
                break;
            };
            state = end.y;
            step = Some(end.next_step);
            legs.push(TrackLeg {
                t0,
                t1,
                steps,
                end: InertialState::new(
                    Vec3::new(state[0], state[1], state[2]),
                    Vec3::new(state[3], state[4], state[5]),
                ),
            });
            t0 = t1;
        }
        TargetTrack { legs }
    }
}

impl Pair {
    /// The chaser of `s` flown over `leg` beside the target's track, integrating only the chaser's
    /// offset on the target's steps. `None` where a step's error in the offset is past the
    /// tolerance (the caller then integrates the pair), or where the chaser goes below the floor
    /// (`Some(Err)`).
    #[inline]
    pub fn propagate_on_track(
        &self,
        s: &PairState,
        leg: &TrackLeg,
    ) -> Option<Result<PairState, PairError>> {
        crate::simd::dispatch(
            #[inline(always)]
            || self.integrate_on_track(s, leg),
        )
    }

    #[inline(always)]
    fn integrate_on_track(
        &self,
        s: &PairState,
        leg: &TrackLeg,
    ) -> Option<Result<PairState, PairError>> {
        use super::ode::Tableau as T;
        let mut d = [
            s.offset_r_km.x,
            s.offset_r_km.y,
            s.offset_r_km.z,
            s.offset_v_kmps.x,
            s.offset_v_kmps.y,
            s.offset_v_kmps.z,
        ];
        let floor2 = self.floor_km * self.floor_km;
        let mut t_step = leg.t0;
        for (n, st) in leg.steps.iter().enumerate() {
            let h = st.h;
            let mut k = [[0.0; 6]; 12];
            for stage in 0..12 {
                let mut ds = d;
                for (kj, a) in k.iter().zip(&T::A[stage]).take(stage) {
                    let a = h * a;
                    if a != 0.0 {
                        for (v, kj) in ds.iter_mut().zip(kj) {
                            *v += a * kj;
                        }
                    }
                }
                let t = &st.stages[stage];
                let r = Vec3::new(t[0] + ds[0], t[1] + ds[1], t[2] + ds[2]);
                let v = Vec3::new(t[3] + ds[3], t[4] + ds[4], t[5] + ds[5]);
                let a = self
                    .forces
                    .acceleration(t_step + T::C[stage] * h, r, v, &self.chaser);
                let at = st.accel[stage];
                k[stage] = [ds[3], ds[4], ds[5], a.x - at[0], a.y - at[1], a.z - at[2]];
            }
            let mut dn = d;
            let (mut d5, mut d3) = ([0.0; 6], [0.0; 6]);
            for j in [0, 5, 6, 7, 8, 9, 10, 11] {
                let (b, e5, e3) = (h * T::B[j], T::E5[j], T::E3[j]);
                for i in 0..6 {
                    dn[i] += b * k[j][i];
                    d5[i] += e5 * k[j][i];
                    d3[i] += e3 * k[j][i];
                }
            }
            let size = |y: &[f64; 6], o: usize| {
                (y[o] * y[o] + y[o + 1] * y[o + 1] + y[o + 2] * y[o + 2]).sqrt()
            };
            let (mut e5n, mut e3n) = (0.0, 0.0);
            for i in 0..6 {
                let o = 3 * (i / 3);
                let scale =
                    self.integrator.atol + self.integrator.rtol * size(&d, o).max(size(&dn, o));
                e5n += (d5[i] / scale).powi(2);
                e3n += (d3[i] / scale).powi(2);
            }
            let denom = e5n + 0.01 * e3n;
            let err = if denom > 0.0 {
                h.abs() * e5n / (denom * 6.0).sqrt()
            } else {
                0.0
            };
            if !(err <= 1.0) || !dn.iter().all(|x| x.is_finite()) {
                return None;
            }
            d = dn;
            t_step += h;
            // The target at this step's end is the next step's first stage, or the leg's end.
            let c = Vec3::new(d[0], d[1], d[2]);
            let tr = match leg.steps.get(n + 1) {
                Some(next) => Vec3::new(next.stages[0][0], next.stages[0][1], next.stages[0][2]),
                None => leg.end.r_km,
            };
            let rc = tr + c;
            if rc.norm2() < floor2 {
                return Some(Err(PairError::BelowFloor {
                    radius_km: rc.norm(),
                }));
            }
        }
        Some(Ok(PairState {
            target: leg.end,
            offset_r_km: Vec3::new(d[0], d[1], d[2]),
            offset_v_kmps: Vec3::new(d[3], d[4], d[5]),
        }))
    }
}
