//! The two-body truths: a circular equatorial target in closed form ([`TwoBody`]) and any target
//! orbit by Kepler's equation ([`Kepler`]), with exact guidance shot through their own propagation.

use super::{Failure, Truth, guidance_failure, lambert_hill, period_of};
use crate::consts::{MU_EARTH_KM3_S2, R_EARTH_KM};
use crate::cw::CwTransfer;
use crate::frames::{CircularFrame, CircularOrbit, CircularTarget};
use crate::kepler::{self, AngleHint, Track, TrackStep, step_beside};
use crate::maneuver::watch::{Motion, grid_time};
use crate::{HillFrame, HillState, InertialState, Vec3};
use std::cell::{Cell, RefCell};

/// Kepler shooting stops once the chaser arrives this near the aim (km): 10 µm, a hundredth of
/// [`super::EXACT_TOLERANCE_KM`].
const SHOT_TOLERANCE_KM: f64 = 1e-8;

/// What the shots over legs of one length share: the target's mean-anomaly advance over the leg (the
/// first guess of every Kepler solve over it) and CW's transfer over it (the shot's first guess and
/// Jacobian), so that equal legs pay their trigonometry once.
#[derive(Clone, Copy, Debug)]
struct Leg {
    dt_s: f64,
    hint: AngleHint,
    transfer: Option<CwTransfer>,
}

impl Leg {
    #[inline]
    fn new(n_rad_s: f64, dt_s: f64, hint: AngleHint) -> Self {
        Leg {
            dt_s,
            hint,
            transfer: CwTransfer::with_sincos(n_rad_s, dt_s, hint.sin, hint.cos).ok(),
        }
    }

    /// The leg `cached` holds if it is `dt_s` long (to the rounding of k T / N differences), else a
    /// new one put there, its hint from `clock` where the clock's last leg is that long.
    #[inline]
    fn for_length<'a>(
        cached: &'a mut Option<Leg>,
        clock: &LegClock,
        n_rad_s: f64,
        dt_s: f64,
    ) -> &'a Leg {
        match cached {
            Some(l) if same_length(l.dt_s, dt_s) => {}
            _ => *cached = Some(Leg::new(n_rad_s, dt_s, clock.hint_for(dt_s, n_rad_s))),
        }
        cached.as_ref().expect("set above")
    }
}

/// Whether a span of `dt_s` is the span `d_s`: the plan's schedule gives k T / N, whose differences
/// vary in the last bits.
#[inline(always)]
fn same_length(d_s: f64, dt_s: f64) -> bool {
    (dt_s - d_s).abs() <= 1e-12 * d_s
}

/// Below this miss of CW's first guess (km) CW's Φrv is Jacobian enough: a step gains about 1e-5 per
/// kilometre of separation, and the guess misses by about 1e-5 km per square kilometre, so one step
/// reaches [`SHOT_TOLERANCE_KM`]. Above it the propagation's own Jacobian saves steps.
const CW_JACOBIAN_MISS_KM: f64 = 1e-4;

/// Exact guidance through the two-body truth's own propagation: Newton's method on the departure
/// velocity from CW's targeting. The Jacobian is CW's Φrv where the first guess misses by little
/// (near the target the truth's differs from it by about the separation over the radius), else the
/// Kepler propagation's own ∂r/∂v0 at the first guess (closed form), kept for the later steps, which
/// are far shorter. `now` is the target's frame at departure, `now_axes` and `then_axes` turn an
/// inertial vector into its Hill axes at departure and arrival; `r2_km` is the aim, inertial; `leg`
/// the leg's CW transfer and the first guess of its Kepler solves. Gives the relative departure
/// velocity (Hill axes), or `None` where a step does not gain a factor of ten or the transfer found
/// is not prograde about `pole` (an aim far behind, where Lambert's prograde solution goes the long
/// way round), and Lambert answers.
#[allow(clippy::too_many_arguments)]
#[inline]
fn kepler_shot(
    now: &impl Fn(&HillState) -> InertialState,
    now_axes: &impl Fn(Vec3) -> Vec3,
    then_axes: &impl Fn(Vec3) -> Vec3,
    rho_km: Vec3,
    aim_km: Vec3,
    r2_km: Vec3,
    pole: Vec3,
    leg: &Leg,
) -> Option<Vec3> {
    let cw = leg.transfer.as_ref()?;
    let mut v_rel = cw.departure_velocity(rho_km, aim_km).ok()?;
    let mut start = now(&HillState::new(rho_km, v_rel));
    let (end, jacobian) =
        kepler::propagate_with_jacobian(MU_EARTH_KM3_S2, &start, leg.dt_s, Some(leg.hint), |end| {
            (end.r_km - r2_km).norm() > CW_JACOBIAN_MISS_KM
        })
        .ok()?;
    let mut miss = end.r_km - r2_km;
    let mut last = f64::INFINITY;
    for _ in 0..8 {
        let m = miss.norm();
        if m <= SHOT_TOLERANCE_KM {
            return (start.angular_momentum().dot(pole) > 0.0).then_some(v_rel);
        }
        if !(m < 0.1 * last) {
            return None;
        }
        last = m;
        v_rel -= match &jacobian {
            // The start position is held, so the inertial velocity's change is the Hill one turned.
            Some(j) => now_axes(j.solve(miss)?),
            None => cw.departure_velocity(Vec3::ZERO, then_axes(miss)).ok()?,
        };
        start = now(&HillState::new(rho_km, v_rel));
        let end =
            kepler::propagate_hinted(MU_EARTH_KM3_S2, &start, leg.dt_s, Some(leg.hint)).ok()?;
        miss = end.r_km - r2_km;
    }
    None
}

/// Two-body truth: a circular target (closed form) and the chaser propagated exactly by Kepler.
#[derive(Clone, Debug)]
pub struct TwoBody {
    target: CircularTarget,
    chaser: InertialState,
    frame: CircularFrame,
    clock: LegClock,
    floor_km: f64,
    /// The leg exact guidance last aimed over.
    aimed: RefCell<Option<Leg>>,
}

/// The time a two-body flight has reached, and the target's phase advance over the last leg length:
/// it steps the phase (by angle addition) and gives the chaser's Kepler solve its first guess, so that
/// equal legs cost no libm call.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LegClock {
    pub t_s: f64,
    step: Option<(f64, AngleHint)>,
}

impl LegClock {
    /// The coast to `t_s` at mean motion `n_rad_s`: its length and the target's phase advance over it.
    /// A leg within 1e-12 of the last one's length (schedules give k T / N, whose differences vary in
    /// the last bits) is flown as exactly that length, so that it reuses the phase step, and no libm
    /// call is made.
    #[inline(always)]
    pub fn step_to(&mut self, t_s: f64, n_rad_s: f64) -> (f64, AngleHint) {
        let dt = t_s - self.t_s;
        match self.step {
            Some((d, h)) if same_length(d, dt) => (d, h),
            _ => {
                let h = AngleHint::new(n_rad_s * dt);
                self.step = Some((dt, h));
                (dt, h)
            }
        }
    }

    /// The phase advance over a leg of `dt_s`: the last leg's where it is that long.
    #[inline]
    fn hint_for(&self, dt_s: f64, n_rad_s: f64) -> AngleHint {
        match self.step {
            Some((d, h)) if same_length(d, dt_s) => h,
            _ => AngleHint::new(n_rad_s * dt_s),
        }
    }
}

impl TwoBody {
    /// Two-body truth about a target on `target`'s circle.
    #[inline]
    pub fn new(target: CircularTarget) -> Self {
        TwoBody {
            target,
            chaser: target.state_at(0.0),
            frame: target.circular_frame(0.0, 1.0),
            clock: LegClock::default(),
            floor_km: R_EARTH_KM,
            aimed: RefCell::new(None),
        }
    }
    /// The chaser's inertial state.
    #[inline]
    pub fn chaser(&self) -> InertialState {
        self.chaser
    }
    /// The target's Hill frame now.
    #[inline]
    pub fn frame(&self) -> &CircularFrame {
        &self.frame
    }
}

impl Truth for TwoBody {
    #[inline]
    fn reset(&mut self, initial: HillState) {
        self.clock.t_s = 0.0;
        self.frame = self.target.circular_frame(0.0, 1.0);
        self.chaser = self.frame.to_inertial(&initial);
    }

    #[inline(always)]
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure> {
        let (dt, h) = self.clock.step_to(t_s, self.target.mean_motion_rad_s);
        self.chaser = kepler::coast(MU_EARTH_KM3_S2, &self.chaser, dt, Some(h), self.floor_km)
            .map_err(|e| Failure::of_coast(e, leg))?;
        self.clock.t_s = t_s;
        self.frame = self.frame.advanced(h.sin, h.cos);
        Ok(())
    }

    #[inline(always)]
    fn hill(&self) -> HillState {
        self.frame.to_hill(&self.chaser)
    }

    #[inline(always)]
    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.chaser.v_kmps += self.frame.vector_to_inertial(dv_hill_kmps);
    }

    #[inline]
    fn exact_velocity(
        &self,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure> {
        let n = self.target.mean_motion_rad_s;
        let mut aimed = self.aimed.borrow_mut();
        let l = Leg::for_length(&mut aimed, &self.clock, n, dt_s);
        let then = self.frame.advanced(l.hint.sin, l.hint.cos);
        let r2 = then.to_inertial(&HillState::new(aim_km, Vec3::ZERO)).r_km;
        let now = |h: &HillState| self.frame.to_inertial(h);
        let now_axes = |v: Vec3| self.frame.vector_to_hill(v);
        let then_axes = |v: Vec3| then.vector_to_hill(v);
        let (pole, period) = (Vec3::new(0.0, 0.0, 1.0), self.target.period_s());
        if let Some(v) = kepler_shot(&now, &now_axes, &then_axes, rho_km, aim_km, r2, pole, l) {
            return Ok(v);
        }
        let here = self.frame.to_inertial(&HillState::new(rho_km, Vec3::ZERO));
        lambert_hill(here, r2, dt_s, pole, period, |s| self.frame.to_hill(s))
            .map_err(guidance_failure(leg))
    }

    #[inline]
    fn motion(&self, dt_s: f64) -> Result<Box<dyn Motion>, Failure> {
        Ok(Box::new(self.kepler_motion(self.clock.t_s + dt_s)))
    }

    #[inline(always)]
    fn two_body_motion(&self, dt_s: f64) -> Option<KeplerMotion> {
        Some(self.kepler_motion(self.clock.t_s + dt_s))
    }

    #[inline]
    fn now_s(&self) -> f64 {
        self.clock.t_s
    }
}

/// A two-body world's motion from now: the chaser by Kepler's equation from its state now, the
/// target on its circle, or by Kepler's equation too.
#[derive(Clone, Copy, Debug)]
pub struct KeplerMotion {
    t0: f64,
    t1: f64,
    chaser: Track,
    target: TargetMotion,
}

/// Where a [`KeplerMotion`]'s target is at any time.
#[derive(Clone, Copy, Debug)]
enum TargetMotion {
    /// On a circle in the equator's plane.
    Circle(CircularTarget),
    /// On a circle in any plane, at mean motion n.
    Orbit(CircularOrbit, f64),
    /// On any conic, from its state at t = 0.
    Conic(Track),
}

const NAN_STATE: HillState = HillState {
    rho_km: Vec3::new(f64::NAN, f64::NAN, f64::NAN),
    rhodot_kmps: Vec3::ZERO,
};

/// What a [`KeplerMotion`] carries from one sample to the next, so that the next is a step.
#[derive(Clone, Copy)]
struct Hints {
    chaser: Option<TrackStep>,
    target: Option<AngleHint>,
    target_step: Option<TrackStep>,
}

const NO_HINTS: Hints = Hints {
    chaser: None,
    target: None,
    target_step: None,
};

/// A track's state at `dt_s`, stepped from `prev` where it can be, else solved afresh.
#[inline(always)]
fn track_at(
    track: &Track,
    dt_s: f64,
    prev: Option<TrackStep>,
) -> Option<(InertialState, Option<TrackStep>)> {
    if let Some((s, next)) = prev.and_then(|p| track.step(dt_s, &p)) {
        return Some((s, Some(next)));
    }
    track.at(dt_s).ok()
}

impl KeplerMotion {
    /// The relative state at `t_s`, stepped from `hints` where they are given, and the hints for
    /// the next instant.
    #[inline(always)]
    fn at_hinted(&self, t_s: f64, hints: Hints) -> (HillState, Hints) {
        let Some((chaser, ch)) = track_at(&self.chaser, t_s - self.t0, hints.chaser) else {
            return (NAN_STATE, NO_HINTS);
        };
        self.relative(t_s, chaser, ch, hints)
    }

    /// The relative state at `t_s` of the chaser there (`chaser`, its step `ch`), the target's from
    /// `hints`, and the hints for the next instant.
    #[inline(always)]
    fn relative(
        &self,
        t_s: f64,
        chaser: InertialState,
        ch: Option<TrackStep>,
        hints: Hints,
    ) -> (HillState, Hints) {
        let phase_of = |phase: f64| match hints.target {
            Some(h) => h.toward(phase),
            None => AngleHint::new(phase),
        };
        match &self.target {
            TargetMotion::Circle(c) => {
                let h = phase_of(c.mean_motion_rad_s * t_s);
                let s = c.circular_frame(h.sin, h.cos).to_hill(&chaser);
                (
                    s,
                    Hints {
                        chaser: ch,
                        target: Some(h),
                        target_step: None,
                    },
                )
            }
            TargetMotion::Orbit(o, n) => {
                let h = phase_of(n * t_s);
                let s = o.frame(h.sin, h.cos).to_hill(&chaser);
                (
                    s,
                    Hints {
                        chaser: ch,
                        target: Some(h),
                        target_step: None,
                    },
                )
            }
            TargetMotion::Conic(t0) => match track_at(t0, t_s, hints.target_step) {
                Some((t, th)) => (
                    HillFrame::of_target(t).to_hill(&chaser),
                    Hints {
                        chaser: ch,
                        target: None,
                        target_step: th,
                    },
                ),
                None => (NAN_STATE, NO_HINTS),
            },
        }
    }
}

impl KeplerMotion {
    /// Samples several motions side by side, each at the instants and from the hints that
    /// [`Motion::sample`] gives it (`ks[l] + 1` instants of motion `l`), given to `f(l, t, s)` in
    /// each motion's order: every lane's solution at a sample before any is shown, so that the core
    /// overlaps the lanes' chains of dependent operations.
    #[inline(always)]
    pub(crate) fn sample_beside(
        ms: &[&KeplerMotion],
        ks: &[usize],
        f: &mut impl FnMut(usize, f64, &HillState),
    ) {
        const MAX: usize = crate::maneuver::watch::BESIDE;
        assert!(ms.len() <= MAX && ks.len() == ms.len());
        let mut hints = [NO_HINTS; MAX];
        let mut at = [(0.0, NAN_STATE); MAX];
        let Some(first) = ms.first() else { return };
        let idle = first.chaser.first_step();
        for i in 0..=ks.iter().copied().max().unwrap_or(0) {
            let live = |l: usize| l < ms.len() && i <= ks[l];
            // The chasers that step from their last solve, side by side (an idle lane steps the
            // first track by nothing, unread).
            let (mut times, mut stepping) = ([0.0; MAX], [false; MAX]);
            let (mut tracks, mut dts, mut prevs) = ([&first.chaser; MAX], [0.0; MAX], [&idle; MAX]);
            for l in (0..MAX).filter(|l| live(*l)) {
                times[l] = grid_time((ms[l].t0, ms[l].t1), i, ks[l]);
                if let Some(prev) = hints[l].chaser.as_ref() {
                    stepping[l] = true;
                    (tracks[l], dts[l], prevs[l]) = (&ms[l].chaser, times[l] - ms[l].t0, prev);
                }
            }
            let stepped = step_beside::<MAX>(tracks, dts, prevs);
            for l in (0..ms.len()).filter(|l| live(*l)) {
                let (m, t) = (ms[l], times[l]);
                let (s, next) = match stepped[l] {
                    Some((chaser, ch)) if stepping[l] => m.relative(t, chaser, Some(ch), hints[l]),
                    _ => m.at_hinted(t, hints[l]),
                };
                (hints[l], at[l]) = (next, (t, s));
            }
            for l in (0..ms.len()).filter(|l| live(*l)) {
                f(l, at[l].0, &at[l].1);
            }
        }
    }
}

impl Motion for KeplerMotion {
    #[inline]
    fn span(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }

    #[inline]
    fn at(&self, t_s: f64) -> HillState {
        self.at_hinted(t_s, NO_HINTS).0
    }
    fn sample(&self, k: usize, f: &mut dyn FnMut(f64, &HillState)) {
        let span = (self.t0, self.t1);
        let mut hints = NO_HINTS;
        for i in 0..=k {
            let t = grid_time(span, i, k);
            let (s, next) = self.at_hinted(t, hints);
            hints = next;
            f(t, &s);
        }
    }
}

impl TwoBody {
    #[inline]
    fn kepler_motion(&self, t1: f64) -> KeplerMotion {
        KeplerMotion {
            t0: self.clock.t_s,
            t1,
            chaser: Track::new(MU_EARTH_KM3_S2, &self.chaser),
            target: TargetMotion::Circle(self.target),
        }
    }
}

/// The target of a [`Kepler`] flight at one time: its Hill frame (which holds its state), and its
/// mean-anomaly advance since t = 0 (the first guess of the next solve from t = 0).
#[derive(Clone, Copy, Debug)]
struct TargetAt {
    t_s: f64,
    frame: HillFrame,
    phase: AngleHint,
}

/// Legs after which the target's phase is computed afresh rather than by angle addition, so that
/// its sine and cosine stay within a few ulps of its angle over any flight.
const PHASE_REFRESH_LEGS: u32 = 32;

/// Two-body truth about any target orbit: target and chaser each propagated exactly by Kepler's
/// equation, the relative state formed from the two at every burn in the target's Hill frame.
#[derive(Clone, Debug)]
pub struct Kepler {
    target0: InertialState,
    /// The target's mean motion (rad/s) and period (s), fixed in two-body motion.
    n_rad_s: f64,
    period_s: f64,
    /// The target's orbit where it is circular: its frame at any time is then a closed form.
    circle: Option<CircularOrbit>,
    target: TargetAt,
    /// Legs flown since the target's phase was last computed afresh.
    phase_legs: u32,
    chaser: InertialState,
    clock: LegClock,
    floor_km: f64,
    /// The target at the end of the leg exact guidance last aimed through, which the coast to that
    /// time reuses, and that leg.
    ahead: Cell<Option<TargetAt>>,
    aimed: RefCell<Option<Leg>>,
}

impl Kepler {
    /// Two-body truth about a target in state `target0` at t = 0.
    #[inline]
    pub fn new(target0: InertialState) -> Self {
        let period_s = period_of(&target0);
        Kepler {
            target0,
            n_rad_s: std::f64::consts::TAU / period_s,
            period_s,
            circle: CircularOrbit::of(&target0, MU_EARTH_KM3_S2),
            target: Self::start(target0),
            phase_legs: 0,
            chaser: target0,
            clock: LegClock::default(),
            floor_km: R_EARTH_KM,
            ahead: Cell::new(None),
            aimed: RefCell::new(None),
        }
    }

    #[inline]
    fn start(target0: InertialState) -> TargetAt {
        TargetAt {
            t_s: 0.0,
            frame: HillFrame::of_target(target0),
            phase: AngleHint::ZERO,
        }
    }

    /// The target at `t_s`, one leg (of phase advance `step`) after now: propagated from t = 0 each
    /// time, so that its errors do not add up leg by leg.
    #[inline]
    fn target_at(&self, t_s: f64, step: &AngleHint, leg: usize) -> Result<TargetAt, Failure> {
        let phase = if self.phase_legs + 1 >= PHASE_REFRESH_LEGS {
            AngleHint::reduced(self.n_rad_s * t_s)
        } else {
            self.target.phase.plus(step)
        };
        let frame = match &self.circle {
            Some(c) => c.frame(phase.sin, phase.cos),
            None => HillFrame::of_target(
                kepler::propagate_hinted(MU_EARTH_KM3_S2, &self.target0, t_s, Some(phase))
                    .map_err(|error| Failure::Propagation { leg, error })?,
            ),
        };
        Ok(TargetAt { t_s, frame, phase })
    }
}

impl Truth for Kepler {
    #[inline]
    fn reset(&mut self, initial: HillState) {
        self.clock.t_s = 0.0;
        self.target = Self::start(self.target0);
        self.phase_legs = 0;
        self.ahead.set(None);
        self.chaser = self.target.frame.to_inertial(&initial);
    }

    #[inline]
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure> {
        let (dt, h) = self.clock.step_to(t_s, self.n_rad_s);
        self.chaser = kepler::coast(MU_EARTH_KM3_S2, &self.chaser, dt, Some(h), self.floor_km)
            .map_err(|e| Failure::of_coast(e, leg))?;
        self.target = match self.ahead.take() {
            // The plan's burn times and the leg lengths aimed over agree to rounding.
            Some(a) if (a.t_s - t_s).abs() <= 1e-12 * t_s.abs() => a,
            _ => self.target_at(t_s, &h, leg)?,
        };
        self.phase_legs = (self.phase_legs + 1) % PHASE_REFRESH_LEGS;
        self.clock.t_s = t_s;
        Ok(())
    }

    #[inline]
    fn hill(&self) -> HillState {
        self.target.frame.to_hill(&self.chaser)
    }

    #[inline]
    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.chaser.v_kmps += self.target.frame.vector_to_inertial(dv_hill_kmps);
    }

    #[inline]
    fn exact_velocity(
        &self,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure> {
        let mut aimed = self.aimed.borrow_mut();
        let l = Leg::for_length(&mut aimed, &self.clock, self.n_rad_s, dt_s);
        let then = self.target_at(self.clock.t_s + dt_s, &l.hint, leg)?;
        self.ahead.set(Some(then));
        let r2 = then
            .frame
            .to_inertial(&HillState::new(aim_km, Vec3::ZERO))
            .r_km;
        let now = self.target.frame;
        let to_inertial = |h: &HillState| now.to_inertial(h);
        let now_axes = |v: Vec3| now.vector_to_hill(v);
        let then_axes = |v: Vec3| then.frame.vector_to_hill(v);
        let pole = now.target().angular_momentum();
        let shot = kepler_shot(
            &to_inertial,
            &now_axes,
            &then_axes,
            rho_km,
            aim_km,
            r2,
            pole,
            l,
        );
        if let Some(v) = shot {
            return Ok(v);
        }
        let here = now.to_inertial(&HillState::new(rho_km, Vec3::ZERO));
        lambert_hill(here, r2, dt_s, pole, self.period_s, |s| now.to_hill(s))
            .map_err(guidance_failure(leg))
    }

    #[inline]
    fn motion(&self, dt_s: f64) -> Result<Box<dyn Motion>, Failure> {
        Ok(Box::new(self.kepler_motion(self.clock.t_s + dt_s)))
    }

    #[inline(always)]
    fn two_body_motion(&self, dt_s: f64) -> Option<KeplerMotion> {
        Some(self.kepler_motion(self.clock.t_s + dt_s))
    }

    #[inline]
    fn now_s(&self) -> f64 {
        self.clock.t_s
    }
}

impl Kepler {
    #[inline]
    fn kepler_motion(&self, t1: f64) -> KeplerMotion {
        KeplerMotion {
            t0: self.clock.t_s,
            t1,
            chaser: Track::new(MU_EARTH_KM3_S2, &self.chaser),
            target: match self.circle {
                Some(c) => TargetMotion::Orbit(c, self.n_rad_s),
                None => TargetMotion::Conic(Track::new(MU_EARTH_KM3_S2, &self.target0)),
            },
        }
    }
}
