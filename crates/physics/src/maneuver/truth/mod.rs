//! The world a plan is flown in: exact two-body motion of target and chaser (about a circular
//! equatorial target in closed form, [`TwoBody`], or about any target orbit, [`Kepler`]), target and
//! chaser integrated through a force model ([`Perturbed`]: J2, zonal harmonics, drag), or CW
//! dynamics itself ([`Linear`], which gives the ideal cost of a plan, with no model mismatch).

use super::watch::{Motion, Watch, grid_time};
use crate::consts::{MU_EARTH_KM3_S2, R_EARTH_KM};
use crate::cw::{GuidanceError, HillStm};
use crate::kepler::{self, CoastError, KeplerError};
use crate::lambert;
use crate::linear::{Cw, LinearModel};
use crate::ode::OdeError;
use crate::pair::{DensePath, Pair, PairError, PairState, TargetTrack};
use crate::{HillFrame, HillState, InertialState, Vec3};

mod two_body;

pub(crate) use two_body::LegClock;
pub use two_body::{Kepler, KeplerMotion, TwoBody};

/// Why a flight stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// The chaser's conic dips below the Earth's surface on leg `leg` (0-based), to `min_radius_km`.
    BelowSurface {
        /// The leg (0-based).
        leg: usize,
        /// The lowest radius reached (km).
        min_radius_km: f64,
    },
    /// The propagation of leg `leg` failed.
    Propagation {
        /// The leg (0-based).
        leg: usize,
        /// Why.
        error: KeplerError,
    },
    /// Guidance had no solution at burn `burn`.
    Guidance {
        /// The burn (0-based).
        burn: usize,
        /// Why.
        error: crate::cw::GuidanceError,
    },
    /// A burn or state was not finite at burn `burn`.
    NonFinite {
        /// The burn (0-based).
        burn: usize,
    },
    /// The numerical integration of leg `leg` failed.
    Integration {
        /// The leg (0-based).
        leg: usize,
        /// Why.
        error: OdeError,
    },
}

impl Failure {
    /// The failure of leg `leg` whose coast failed so.
    #[inline]
    pub(crate) fn of_coast(e: CoastError, leg: usize) -> Failure {
        match e {
            CoastError::Kepler(error) => Failure::Propagation { leg, error },
            CoastError::BelowFloor { min_radius_km } => {
                Failure::BelowSurface { leg, min_radius_km }
            }
        }
    }

    /// The leg a failure names where it failed in a free motion off the flight's legs: an abort
    /// drift (the motion itself does not know which of the flight's legs it follows).
    pub const DRIFT: usize = usize::MAX;

    /// This failure, where it names [`Failure::DRIFT`], as leg `leg`'s: a motion read along a coast
    /// (for a watch or a sensor) that failed is that coast's failure.
    #[inline]
    #[must_use]
    pub fn on_leg(self, leg: usize) -> Failure {
        let named = |l: usize| if l == Self::DRIFT { leg } else { l };
        match self {
            Failure::BelowSurface {
                leg: l,
                min_radius_km,
            } => Failure::BelowSurface {
                leg: named(l),
                min_radius_km,
            },
            Failure::Propagation { leg: l, error } => Failure::Propagation {
                leg: named(l),
                error,
            },
            Failure::Integration { leg: l, error } => Failure::Integration {
                leg: named(l),
                error,
            },
            other => other,
        }
    }
}

/// How a failure names its leg: from 1, or as the abort drift it was.
struct LegName(usize);

impl std::fmt::Display for LegName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0 == Failure::DRIFT {
            write!(f, "an abort drift")
        } else {
            write!(f, "leg {}", self.0 + 1)
        }
    }
}

impl std::error::Error for Failure {}

impl std::fmt::Display for Failure {
    #[inline]
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::BelowSurface { leg, min_radius_km } => write!(
                f,
                "{} passes {:.1} km below the surface (radius {:.1} km)",
                LegName(*leg),
                R_EARTH_KM - min_radius_km,
                min_radius_km
            ),
            Failure::Propagation { leg, error } => write!(f, "{}: {error}", LegName(*leg)),
            Failure::Guidance { burn, error } => write!(f, "burn {}: {error}", burn + 1),
            Failure::NonFinite { burn } => write!(f, "burn {}: non-finite state", burn + 1),
            Failure::Integration { leg, error } => write!(f, "{}: {error}", LegName(*leg)),
        }
    }
}

/// A world in which the chaser coasts and burns; it reports the true relative state.
pub trait Truth {
    /// Places the chaser at `initial` at t = 0.
    fn reset(&mut self, initial: HillState);
    /// Coasts both spacecraft to `t_s`, as leg number `leg`.
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure>;
    /// The chaser's true state relative to the target, in the Hill frame.
    fn hill(&self) -> HillState;
    /// An instantaneous velocity change, given in Hill axes.
    fn apply_dv(&mut self, dv_hill_kmps: Vec3);
    /// Exact guidance: the relative velocity (Hill axes) that carries a chaser at `rho_km` now to
    /// `aim_km` after `dt_s` in this world, as leg `leg` (0-based) of the flight.
    fn exact_velocity(
        &self,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure>;
    /// The free motion of target and chaser from now over `dt_s`, this world left where it is:
    /// the relative state at any instant of it.
    fn motion(&self, dt_s: f64) -> Result<Box<dyn Motion>, Failure>;
    /// [`Truth::motion`] where this is a two-body world, as the two-body motion it is (which a
    /// watch samples side by side with others: [`super::watch::observe_beside`]); `None` elsewhere.
    #[inline(always)]
    fn two_body_motion(&self, _dt_s: f64) -> Option<KeplerMotion> {
        None
    }
    /// [`Truth::coast_to`], showing `watch` every instant of the coast (`charged`: against the
    /// keep-out zones too).
    #[inline]
    fn coast_watched(
        &mut self,
        t_s: f64,
        leg: usize,
        watch: &mut Watch,
        charged: bool,
    ) -> Result<(), Failure> {
        let m = self.motion(t_s - self.now_s()).map_err(|e| e.on_leg(leg))?;
        watch.observe(&*m, charged);
        self.coast_to(t_s, leg)
    }
    /// A free drift of target and chaser from now over `dt_s`, this world left where it is:
    /// `watch` sees every instant of it. Gives the relative state at its end.
    #[inline]
    fn drift(&self, dt_s: f64, watch: &mut Watch, charged: bool) -> Result<HillState, Failure> {
        let m = self.motion(dt_s)?;
        watch.observe(&*m, charged);
        Ok(m.at(m.span().1))
    }
    /// The time the world has reached (s).
    fn now_s(&self) -> f64;
}

/// How near the aim exact guidance's shooting must arrive (km): a millimetre.
pub const EXACT_TOLERANCE_KM: f64 = 1e-6;

/// Lambert's answer as a relative velocity: from `rho_km` in the frame `now` (its target's state
/// `target_now`) to the inertial point `r2_km` in `dt_s`, prograde about `pole`. `to_hill` turns an
/// inertial state into the frame's relative one.
#[inline]
fn lambert_hill(
    from_km: InertialState,
    r2_km: Vec3,
    dt_s: f64,
    pole: Vec3,
    period_s: f64,
    to_hill: impl Fn(&InertialState) -> HillState,
) -> Result<Vec3, GuidanceError> {
    let v1 = lambert::departure_velocity(
        MU_EARTH_KM3_S2,
        from_km.r_km,
        r2_km,
        dt_s,
        pole,
        period_s,
        from_km.v_kmps,
    )?;
    Ok(to_hill(&InertialState::new(from_km.r_km, v1)).rhodot_kmps)
}

#[inline]
fn guidance_failure(leg: usize) -> impl Fn(GuidanceError) -> Failure {
    move |error| Failure::Guidance {
        burn: leg.saturating_sub(1),
        error,
    }
}

/// A linear model's dynamics as the truth (CW's by default): the relative state moves by the model's
/// state-transition matrix. It gives a plan's ideal cost under each linear guidance model.
#[derive(Clone, Debug)]
pub struct Linear<M: LinearModel = Cw> {
    model: M,
    state: HillState,
    t_s: f64,
    cached: Option<(f64, HillStm)>,
    memo: M::Memo,
}

impl Linear<Cw> {
    /// CW dynamics of mean motion `n_rad_s`.
    #[inline]
    pub fn new(n_rad_s: f64) -> Self {
        Linear::of(Cw { n_rad_s })
    }
}

impl<M: LinearModel> Linear<M> {
    /// The dynamics of `model`.
    #[inline]
    pub fn of(model: M) -> Self {
        Linear {
            model,
            state: HillState::default(),
            t_s: 0.0,
            cached: None,
            memo: M::Memo::default(),
        }
    }
}

impl<M: LinearModel> Truth for Linear<M> {
    #[inline]
    fn reset(&mut self, initial: HillState) {
        self.state = initial;
        self.t_s = 0.0;
        self.memo = M::Memo::default();
    }

    #[inline]
    fn coast_to(&mut self, t_s: f64, _leg: usize) -> Result<(), Failure> {
        let dt = t_s - self.t_s;
        if M::TIME_INVARIANT {
            // Borrowed, not copied: the matrix is 36 numbers.
            let stm = match &self.cached {
                Some((d, stm)) if *d == dt => stm,
                _ => &self.cached.insert((dt, self.model.stm(0.0, dt))).1,
            };
            self.state = stm.propagate(&self.state);
        } else {
            self.state = self
                .model
                .stm_memo(self.t_s, dt, &mut self.memo)
                .propagate(&self.state);
        }
        self.t_s = t_s;
        Ok(())
    }

    #[inline]
    fn hill(&self) -> HillState {
        self.state
    }

    #[inline]
    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.state.rhodot_kmps += dv_hill_kmps;
    }

    /// The model's own targeting (for CW, CW guidance's, bit for bit).
    #[inline]
    fn exact_velocity(
        &self,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure> {
        self.model
            .target_velocity(self.t_s, dt_s, rho_km, aim_km)
            .map_err(guidance_failure(leg))
    }

    #[inline]
    fn motion(&self, dt_s: f64) -> Result<Box<dyn Motion>, Failure> {
        Ok(Box::new(LinearMotion {
            model: self.model,
            t0: self.t_s,
            t1: self.t_s + dt_s,
            start: self.state,
        }))
    }

    #[inline]
    fn now_s(&self) -> f64 {
        self.t_s
    }
}

/// A linear model's motion from a state: its transition matrix from the start to any instant.
struct LinearMotion<M: LinearModel> {
    model: M,
    t0: f64,
    t1: f64,
    start: HillState,
}

impl<M: LinearModel> Motion for LinearMotion<M> {
    #[inline]
    fn span(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    #[inline]
    fn at(&self, t_s: f64) -> HillState {
        self.model
            .stm(self.t0, t_s - self.t0)
            .propagate(&self.start)
    }
}

/// The period of the osculating orbit of `s` (s).
#[inline]
fn period_of(s: &InertialState) -> f64 {
    let a = -MU_EARTH_KM3_S2 / (2.0 * s.energy(MU_EARTH_KM3_S2));
    std::f64::consts::TAU * (a * a * a / MU_EARTH_KM3_S2).sqrt()
}

/// Target and chaser integrated together through a force model ([`Pair`]): the Hill frame at every
/// burn is the target's true one, turning at the rate its true acceleration gives.
#[derive(Clone, Debug)]
pub struct Perturbed {
    pair: Pair,
    target0: InertialState,
    state: PairState,
    /// The target's Hill frame now (a burn changes only the chaser).
    frame: HillFrame,
    t_s: f64,
    /// Where the next leg's integration starts: the last one's proposed step (a twentieth of the
    /// target's period for the first leg, about what the tolerance allows).
    step_s: Option<f64>,
    first_step_s: f64,
    /// The target's path over the plan's legs, where it is shared with other runs.
    track: Option<std::sync::Arc<TargetTrack>>,
}

impl Perturbed {
    /// The world of `pair` about a target in state `target0` at t = 0.
    #[inline]
    pub fn new(mut pair: Pair, target0: InertialState) -> Self {
        pair.t0_s = 0.0;
        let state = PairState {
            target: target0,
            ..Default::default()
        };
        let a = -pair.forces.point_mass.mu / (2.0 * target0.energy(pair.forces.point_mass.mu));
        let period = std::f64::consts::TAU * (a * a * a / pair.forces.point_mass.mu).sqrt();
        let first_step_s = if period.is_finite() {
            period / 20.0
        } else {
            60.0
        };
        Perturbed {
            frame: Self::frame_of(&pair, &state),
            pair,
            target0,
            state,
            t_s: 0.0,
            step_s: Some(first_step_s),
            first_step_s,
            track: None,
        }
    }

    /// The kind of its pair's world, for the lanes ([`Pair::lane_kind`]).
    #[inline]
    pub fn lane_kind(&self) -> crate::pair::lanes::LaneKind {
        self.pair.lane_kind()
    }

    /// The first step a numerical flight about this target starts from: a twentieth of its period.
    #[inline]
    pub fn first_step_s(&self) -> f64 {
        self.first_step_s
    }

    /// This world with the chaser flown beside `track` (the same target's, from the same start),
    /// leg by leg, integrating only itself; a leg whose steps do not hold the chaser's error within
    /// the tolerance is integrated as a pair.
    #[inline]
    pub fn with_track(self, track: std::sync::Arc<TargetTrack>) -> Self {
        Perturbed {
            track: Some(track),
            ..self
        }
    }

    #[inline]
    fn frame_of(pair: &Pair, s: &PairState) -> HillFrame {
        HillFrame::of_accelerated_target(s.target, pair.target_acceleration(s))
    }

    /// The target's Hill frame now.
    #[inline]
    pub fn frame(&self) -> HillFrame {
        self.frame
    }

    /// Both spacecraft now.
    #[inline]
    pub fn state(&self) -> &PairState {
        &self.state
    }
}

impl Perturbed {
    /// A coast to `t_s` as pairs flown side by side take it ([`crate::pair::lanes`]): the pair, its
    /// state, the span and the first step; `None` where the world has a shared track to fly on.
    #[inline]
    pub(crate) fn lane_leg(&self, t_s: f64) -> Option<(&Pair, PairState, f64, Option<f64>)> {
        self.track
            .is_none()
            .then_some((&self.pair, self.state, t_s - self.t_s, self.step_s))
    }

    /// The lanes' leg for a free drift of `dt_s` from now, this world left where it is.
    #[inline(always)]
    pub(crate) fn lane_drift(&self, dt_s: f64) -> (&Pair, PairState, f64, Option<f64>) {
        (&self.pair, self.state, dt_s, self.step_s)
    }

    /// `watch` shown the pair's motion from now to `t1` kept in `path` (`charged`: against the
    /// keep-out zones too), as [`Truth::coast_watched`] and [`Truth::drift`] show it.
    #[inline]
    pub(crate) fn watch_path(&self, path: DensePath, t1: f64, watch: &mut Watch, charged: bool) {
        watch.observe(&self.pair_motion(path, t1), charged);
    }

    /// The end of a coast to `t_s` (leg `leg`), the pair integrated to `end`.
    #[inline(always)]
    pub(crate) fn end_leg(
        &mut self,
        t_s: f64,
        leg: usize,
        end: Result<(PairState, f64), PairError>,
    ) -> Result<(), Failure> {
        let step;
        (self.state, step) = end.map_err(|e| pair_failure(e, leg))?;
        self.step_s = Some(step);
        self.t_s = t_s;
        self.pair.t0_s = t_s;
        self.frame = Self::frame_of(&self.pair, &self.state);
        Ok(())
    }
}

impl Truth for Perturbed {
    #[inline]
    fn reset(&mut self, initial: HillState) {
        self.t_s = 0.0;
        self.pair.t0_s = 0.0;
        self.step_s = Some(self.first_step_s);
        self.state = PairState {
            target: self.target0,
            ..Default::default()
        };
        self.frame = Self::frame_of(&self.pair, &self.state);
        (self.state.offset_r_km, self.state.offset_v_kmps) = self.frame.hill_to_offset(&initial);
    }

    #[inline(always)]
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure> {
        let below = |radius_km| Failure::BelowSurface {
            leg,
            min_radius_km: radius_km,
        };
        if let Some(l) = self.track.as_ref().and_then(|t| t.legs.get(leg)) {
            if l.t0 == self.t_s && l.t1 == t_s {
                match self.pair.propagate_on_track(&self.state, l) {
                    Some(Ok(s)) => {
                        self.state = s;
                        self.t_s = t_s;
                        self.pair.t0_s = t_s;
                        self.frame = Self::frame_of(&self.pair, &self.state);
                        return Ok(());
                    }
                    Some(Err(PairError::BelowFloor { radius_km })) => return Err(below(radius_km)),
                    Some(Err(PairError::Integration(error))) => {
                        return Err(Failure::Integration { leg, error });
                    }
                    None => {} // the chaser needs steps of its own: the pair, below
                }
            }
        }
        let end = self
            .pair
            .propagate_from(&self.state, t_s - self.t_s, self.step_s);
        self.end_leg(t_s, leg, end)
    }

    #[inline]
    fn hill(&self) -> HillState {
        self.frame
            .offset_to_hill(self.state.offset_r_km, self.state.offset_v_kmps)
    }

    #[inline]
    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.state.offset_v_kmps += self.frame.vector_to_inertial(dv_hill_kmps);
    }

    /// Shooting through this world, from Lambert's answer about the target's osculating orbit.
    /// Each trial is a copy of this world flying the leg as the flight itself will (on the shared
    /// track where there is one, from the same first step), so that the velocity found is the one
    /// that arrives.
    #[inline]
    fn exact_velocity(
        &self,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure> {
        let mut t1 = self.t_s + dt_s;
        if let Some(l) = self.track.as_ref().and_then(|t| t.legs.get(leg)) {
            if l.t0 == self.t_s && (l.t1 - t1).abs() <= 1e-9 * dt_s {
                t1 = l.t1;
            }
        }
        let target = self.state.target;
        let then = kepler::propagate(MU_EARTH_KM3_S2, &target, dt_s)
            .map_err(|error| Failure::Propagation { leg, error })?;
        let r2 = HillFrame::of_target(then)
            .to_inertial(&HillState::new(aim_km, Vec3::ZERO))
            .r_km;
        let now = self.frame;
        let here = now.to_inertial(&HillState::new(rho_km, Vec3::ZERO));
        let guess = lambert_hill(
            here,
            r2,
            dt_s,
            target.angular_momentum(),
            period_of(&target),
            |s| now.to_hill(s),
        )
        .map_err(guidance_failure(leg))?;
        let miss = |v: Vec3| -> Result<Vec3, Failure> {
            let mut w = self.clone();
            (w.state.offset_r_km, w.state.offset_v_kmps) =
                w.frame.hill_to_offset(&HillState::new(rho_km, v));
            w.coast_to(t1, leg)?;
            Ok(w.hill().rho_km - aim_km)
        };
        shoot(miss, guess).map_err(|e| match e {
            Shot::Flight(f) => f,
            Shot::Guidance(error) => guidance_failure(leg)(error),
        })
    }

    /// The pair integrated as such (not on a shared track), every step kept for the watch.
    #[inline]
    fn coast_watched(
        &mut self,
        t_s: f64,
        leg: usize,
        watch: &mut Watch,
        charged: bool,
    ) -> Result<(), Failure> {
        let (state, step, path) = self
            .pair
            .propagate_dense(&self.state, t_s - self.t_s, self.step_s)
            .map_err(|e| pair_failure(e, leg))?;
        watch.observe(&self.pair_motion(path, t_s), charged);
        self.step_s = Some(step);
        self.state = state;
        self.t_s = t_s;
        self.pair.t0_s = t_s;
        self.frame = Self::frame_of(&self.pair, &self.state);
        Ok(())
    }

    #[inline]
    fn motion(&self, dt_s: f64) -> Result<Box<dyn Motion>, Failure> {
        let (_, _, path) = self
            .pair
            .propagate_dense(&self.state, dt_s, self.step_s)
            .map_err(|e| pair_failure(e, Failure::DRIFT))?;
        Ok(Box::new(self.pair_motion(path, self.t_s + dt_s)))
    }

    #[inline]
    fn now_s(&self) -> f64 {
        self.t_s
    }
}

/// A pair's failure on leg `leg` as a flight's.
#[inline]
pub(crate) fn pair_failure(e: PairError, leg: usize) -> Failure {
    match e {
        PairError::BelowFloor { radius_km } => Failure::BelowSurface {
            leg,
            min_radius_km: radius_km,
        },
        PairError::Integration(error) => Failure::Integration { leg, error },
    }
}

/// A numerical world's motion over a kept integration, from its start at `t0`.
struct PairMotion {
    t0: f64,
    t1: f64,
    path: DensePath,
    /// The step last read.
    hint: std::cell::Cell<usize>,
}

impl Motion for PairMotion {
    #[inline]
    fn span(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    #[inline]
    fn at(&self, t_s: f64) -> HillState {
        let (s, a) = self
            .path
            .at_near(t_s - self.t0, &self.hint)
            .expect("a path of at least one step");
        hill_of(&s, a)
    }

    /// The grid's instants read four at a time ([`DensePath::at_near_lanes`]), each lane's Hill
    /// state computed as [`Motion::at`] computes it, side by side.
    fn sample(&self, k: usize, f: &mut dyn FnMut(f64, &HillState)) {
        crate::simd::dispatch(
            #[inline(always)]
            || {
                const N: usize = 4;
                let span = self.span();
                for i in (0..=k).step_by(N) {
                    // Past the grid's end a lane reads its last instant again, unread.
                    let (mut ts, mut dts) = ([0.0; N], [0.0; N]);
                    for l in 0..N {
                        ts[l] = grid_time(span, (i + l).min(k), k);
                        dts[l] = ts[l] - self.t0;
                    }
                    let read = self
                        .path
                        .at_near_lanes(dts, &self.hint)
                        .expect("a path of at least one step");
                    let mut hill = [HillState::default(); N];
                    for l in 0..N {
                        hill[l] = hill_of(&read[l].0, read[l].1);
                    }
                    for l in 0..N.min(k + 1 - i) {
                        f(ts[l], &hill[l]);
                    }
                }
            },
        )
    }
}

/// The chaser's state in the Hill frame of the target of `s` accelerated by `a`.
#[inline(always)]
fn hill_of(s: &PairState, a: Vec3) -> HillState {
    HillFrame::of_accelerated_target(s.target, a).offset_to_hill(s.offset_r_km, s.offset_v_kmps)
}

impl Perturbed {
    #[inline]
    fn pair_motion(&self, path: DensePath, t1: f64) -> PairMotion {
        PairMotion {
            t0: self.t_s,
            t1,
            path,
            hint: std::cell::Cell::new(0),
        }
    }
}

/// Why shooting stopped.
enum Shot {
    /// A trial's flight failed.
    Flight(Failure),
    /// The solve did not converge.
    Guidance(GuidanceError),
}

/// Trials of shooting before it gives up.
const SHOTS: usize = 12;

/// Newton's method on `miss(v) = 0` from `guess`: the Jacobian by forward differences of 1 mm/s
/// (a response of metres over a leg, far above the integration's noise, far below its curvature),
/// factored by faer (partial-pivoting LU) and kept while each step gains a factor of ten (a chord
/// method: the Lambert guess is near), computed afresh where one does not.
#[inline]
fn shoot(miss: impl Fn(Vec3) -> Result<Vec3, Failure>, guess: Vec3) -> Result<Vec3, Shot> {
    use faer::Mat;
    use faer::linalg::solvers::{PartialPivLu, Solve};
    const H: f64 = 1e-6;
    let jacobian = |v: Vec3, f: Vec3| -> Result<PartialPivLu<f64>, Shot> {
        let mut cols = [Vec3::ZERO; 3];
        for (k, col) in cols.iter_mut().enumerate() {
            let mut e = [0.0; 3];
            e[k] = H;
            *col = (miss(v + Vec3::from_array(e)).map_err(Shot::Flight)? - f) / H;
        }
        Ok(Mat::<f64>::from_fn(3, 3, |r, c| cols[c].to_array()[r]).partial_piv_lu())
    };
    let mut v = guess;
    let mut f = miss(v).map_err(Shot::Flight)?;
    let mut lu: Option<PartialPivLu<f64>> = None;
    for _ in 0..SHOTS {
        if f.norm() <= EXACT_TOLERANCE_KM {
            return Ok(v);
        }
        let j = match lu.take() {
            Some(j) => j,
            None => jacobian(v, f)?,
        };
        let rhs = Mat::<f64>::from_fn(3, 1, |r, _| f.to_array()[r]);
        let d = j.solve(&rhs);
        let step = Vec3::new(d[(0, 0)], d[(1, 0)], d[(2, 0)]);
        if !step.is_finite() {
            return Err(Shot::Guidance(GuidanceError::Singular));
        }
        let before = f.norm();
        v -= step;
        f = miss(v).map_err(Shot::Flight)?;
        if f.norm() * 10.0 <= before {
            lu = Some(j);
        }
    }
    if f.norm() <= EXACT_TOLERANCE_KM {
        return Ok(v);
    }
    Err(Shot::Guidance(GuidanceError::NoConvergence {
        miss_km: f.norm(),
    }))
}
