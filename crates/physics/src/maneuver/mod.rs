//! Maneuvers: what one run flies ([`plan`]), the worlds it is flown in ([`truth`]), the errors it meets
//! ([`dispersion`]), how each burn is aimed ([`guidance`]), and [`fly_with`], which flies a plan burn
//! by burn ([`fly`]: with CW guidance).

pub mod dispersion;
pub mod guidance;
pub mod lanes;
pub mod navigated;
pub mod plan;
pub mod truth;
pub mod watch;

pub use dispersion::{BurnLog, Dispersed, Log, Nominal, Perturb, Sigmas};
pub use guidance::{CwGuidance, ExactGuidance, Guidance, LinearGuidance};
pub use navigated::{Filtered, NavSpec, NavTally};
pub use plan::{Aim, CircleSteps, CrossTrack, ManeuverKind, Plan};
use truth::KeplerMotion;
pub use truth::{Failure, Kepler, Linear, Perturbed, Truth, TwoBody};
pub use watch::{Aborts, Closest, Watch, Zones};
use watch::{BESIDE, observe_beside};

use crate::cw::CwTransfer;
use crate::{HillState, Vec3};

/// What a flight cost and how well it arrived.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flight {
    /// Burns made.
    pub burns: u32,
    /// Sum of the executed burns' magnitudes (km/s).
    pub dv_total_kmps: f64,
    /// The largest executed burn (km/s).
    pub dv_max_kmps: f64,
    /// True position error at the final waypoint, before the burn there (km).
    pub miss_km: f64,
}

/// Flies `plan` about a target of mean motion `n_rad_s` with CW guidance: the chaser starts at the
/// plan's first point (plus the initial error), coasts each leg in `truth`, and at each burn CW
/// guidance computes, from the (navigated) relative state, the velocity that reaches the burn's aim;
/// the burn as executed is applied to the truth.
#[inline(always)]
pub fn fly<T: Truth, P: Perturb>(
    plan: &Plan,
    n_rad_s: f64,
    truth: &mut T,
    perturb: &mut P,
) -> Result<Flight, Failure> {
    fly_with(plan, &mut CwGuidance::new(n_rad_s), truth, perturb)
}

/// [`fly`] with any guidance model. The start's velocity is the model's for the first leg (aimed
/// from the truth at t = 0 where the model reads it).
#[inline(always)]
pub fn fly_with<T: Truth, G: Guidance, P: Perturb>(
    plan: &Plan,
    guidance: &mut G,
    truth: &mut T,
    perturb: &mut P,
) -> Result<Flight, Failure> {
    fly_observed(plan, guidance, truth, perturb, &mut Unobserved)
}

/// What a flight shows beyond its burns: nothing ([`Unobserved`]), or every instant of its coasts
/// and the drift that follows each burn that does not happen ([`Safety`]).
pub trait Observer {
    /// Whether it looks at all (a constant, so that a flight that is not watched pays nothing).
    const WATCHES: bool;
    /// Coasts `truth` to `t_s` as leg `leg` (0-based) of `legs`, watching it.
    fn coast<T: Truth>(
        &mut self,
        truth: &mut T,
        t_s: f64,
        leg: usize,
        legs: usize,
    ) -> Result<(), Failure>;
    /// Before burn `burn` (0-based) of `burns`, with `truth` at the state just before it.
    fn before_burn<T: Truth>(
        &mut self,
        truth: &T,
        burn: usize,
        burns: usize,
    ) -> Result<(), Failure>;
    /// After the flight, however it ended (the last burn made, or a failure): what the observer
    /// put off is done, so that it holds what it saw up to the end, as if it had not put it off.
    #[inline(always)]
    fn finish(&mut self) {}
}

/// A flight that shows nothing but its burns.
#[derive(Clone, Copy, Debug, Default)]
pub struct Unobserved;

impl Observer for Unobserved {
    const WATCHES: bool = false;
    #[inline(always)]
    fn coast<T: Truth>(
        &mut self,
        truth: &mut T,
        t_s: f64,
        leg: usize,
        _: usize,
    ) -> Result<(), Failure> {
        truth.coast_to(t_s, leg)
    }
    #[inline(always)]
    fn before_burn<T: Truth>(&mut self, _: &T, _: usize, _: usize) -> Result<(), Failure> {
        Ok(())
    }
}

/// A flight watched for its safety: every instant of its coasts, and, where `abort_s` is set, a
/// free drift of that long from the state before each burn as if that burn and every later one did
/// not happen.
#[derive(Clone, Debug)]
pub struct Safety {
    /// The flight's coasts (complete once the flight is flown: two-body coasts are watched four at
    /// a time, the last of them at [`Observer::finish`]).
    pub flight: Watch,
    /// How long each abort drift lasts (s); `None`: no aborts.
    pub abort_s: Option<f64>,
    /// What the drifts found.
    pub aborts: Aborts,
    /// Each burn's own drift, where kept (`record_burns`).
    pub drifts: Option<Vec<Closest>>,
    /// Whether the plan's goal lies inside a keep-out zone, so that its final approach (the last leg,
    /// and the drift from the last burn) is not charged against it.
    pub goal_inside: bool,
    /// Two-body drifts not yet watched (their burn, whether charged, the motion): watched
    /// [`BESIDE`] at a time, side by side, and what each found added in burn order.
    pending: Vec<(usize, bool, KeplerMotion)>,
    /// Two-body coasts not yet watched (whether charged, the motion): watched likewise, what each
    /// found taken into the flight's watch in flight order.
    coasts: Vec<(bool, KeplerMotion)>,
}

impl Safety {
    /// Watches a flight of `plan` against `zones` about a target of period `period_s`.
    #[inline]
    pub fn new(plan: &Plan, zones: Zones, period_s: f64, abort_s: Option<f64>) -> Self {
        let (sphere, ellipsoid) = zones.inside(plan.final_point_km());
        Safety {
            flight: Watch::new(zones, period_s),
            abort_s: abort_s.filter(|s| *s > 0.0),
            aborts: Aborts::default(),
            drifts: None,
            goal_inside: sphere || ellipsoid,
            pending: Vec::new(),
            coasts: Vec::new(),
        }
    }

    /// A watch like the flight's that has seen nothing yet (for a drift, or a coast watched apart).
    #[inline]
    pub(crate) fn fresh_watch(&self) -> Watch {
        Watch {
            closest: Closest::default(),
            ..self.flight.clone()
        }
    }

    /// Whether leg `leg` of `legs` (a coast, or the drift from burn `leg` of `legs` burns) counts
    /// against the keep-out zones: all but the final approach to a goal inside them.
    #[inline]
    pub(crate) fn charged(&self, leg: usize, legs: usize) -> bool {
        !(self.goal_inside && leg + 1 == legs)
    }

    /// Burn `burn`'s abort drift found `found`.
    #[inline]
    pub(crate) fn add_drift(&mut self, burn: usize, found: Closest) {
        self.aborts.add(burn, &found);
        if let Some(d) = self.drifts.as_mut() {
            d.push(found);
        }
    }

    /// [`BESIDE`] or fewer two-body motions, each watched by a fresh watch like the flight's,
    /// side by side: what each found, in order.
    fn watch_beside<'a>(
        &self,
        motions: impl Iterator<Item = (bool, &'a KeplerMotion)>,
    ) -> ([Closest; BESIDE], usize) {
        let mut watches: [Watch; BESIDE] = std::array::from_fn(|_| self.fresh_watch());
        let (mut ms, mut charged) = ([None; BESIDE], [false; BESIDE]);
        let mut n = 0;
        for (c, m) in motions.take(BESIDE) {
            (ms[n], charged[n]) = (Some(m), c);
            n += 1;
        }
        let Some(first) = ms[0] else {
            return ([Closest::default(); BESIDE], 0);
        };
        // Slots past the n motions repeat the first, unread.
        let ms: [&KeplerMotion; BESIDE] = std::array::from_fn(|l| ms[l].unwrap_or(first));
        observe_beside(&mut watches[..n], &ms[..n], &charged[..n]);
        (std::array::from_fn(|l| watches[l].closest), n)
    }

    /// Watches the coasts put off, side by side, and takes what each found in flight order.
    fn watch_coasts(&mut self) {
        if self.coasts.is_empty() {
            return;
        }
        let (found, n) = self.watch_beside(self.coasts.iter().map(|(c, m)| (*c, m)));
        for c in &found[..n] {
            self.flight.closest.then(c);
        }
        self.coasts.clear();
    }

    /// Watches the drifts put off, side by side, and adds what each found in burn order.
    fn watch_pending(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        let (found, n) = self.watch_beside(self.pending.iter().map(|(_, c, m)| (*c, m)));
        for (l, c) in found[..n].iter().enumerate() {
            self.add_drift(self.pending[l].0, *c);
        }
        self.pending.clear();
    }

    /// Keeps each burn's drift.
    #[inline]
    pub fn keeping_drifts(mut self) -> Self {
        self.drifts = Some(Vec::new());
        self
    }
}

impl Observer for Safety {
    const WATCHES: bool = true;
    #[inline]
    fn coast<T: Truth>(
        &mut self,
        truth: &mut T,
        t_s: f64,
        leg: usize,
        legs: usize,
    ) -> Result<(), Failure> {
        let charged = self.charged(leg, legs);
        if let Some(m) = truth.two_body_motion(t_s - truth.now_s()) {
            self.coasts.push((charged, m));
            if self.coasts.len() == BESIDE {
                self.watch_coasts();
            }
            return truth.coast_to(t_s, leg);
        }
        truth.coast_watched(t_s, leg, &mut self.flight, charged)
    }

    #[inline]
    fn before_burn<T: Truth>(
        &mut self,
        truth: &T,
        burn: usize,
        burns: usize,
    ) -> Result<(), Failure> {
        let Some(span) = self.abort_s else {
            return Ok(());
        };
        let charged = self.charged(burn, burns);
        if let Some(m) = truth.two_body_motion(span) {
            self.pending.push((burn, charged, m));
            if self.pending.len() == BESIDE {
                self.watch_pending();
            }
            return Ok(());
        }
        let mut w = self.fresh_watch();
        truth.drift(span, &mut w, charged)?;
        self.add_drift(burn, w.closest);
        Ok(())
    }

    #[inline]
    fn finish(&mut self) {
        self.watch_coasts();
        self.watch_pending();
    }
}

/// [`fly_with`], showing `observer` every coast and every burn's state before it. Each truth,
/// guidance, perturbation and observer makes a flight of its own (some two hundred in a sweep),
/// each its own pair of functions ([`crate::simd::dispatch`]): one function holding them all was a
/// release build's slowest minutes, on one core.
#[inline(always)]
pub fn fly_observed<T: Truth, G: Guidance, P: Perturb, O: Observer>(
    plan: &Plan,
    guidance: &mut G,
    truth: &mut T,
    perturb: &mut P,
    observer: &mut O,
) -> Result<Flight, Failure> {
    crate::simd::dispatch(
        #[inline(always)]
        || fly_observed_here(plan, guidance, truth, perturb, observer),
    )
}

/// [`fly_observed_legs`], the observer finishing what it put off however the flight ended.
#[inline(always)]
fn fly_observed_here<T: Truth, G: Guidance, P: Perturb, O: Observer>(
    plan: &Plan,
    guidance: &mut G,
    truth: &mut T,
    perturb: &mut P,
    observer: &mut O,
) -> Result<Flight, Failure> {
    let flight = fly_observed_legs(plan, guidance, truth, perturb, observer);
    if O::WATCHES {
        observer.finish();
    }
    flight
}

#[inline(always)]
fn fly_observed_legs<T: Truth, G: Guidance, P: Perturb, O: Observer>(
    plan: &Plan,
    guidance: &mut G,
    truth: &mut T,
    perturb: &mut P,
    observer: &mut O,
) -> Result<Flight, Failure> {
    let (p0, departure) = plan.start();
    let v0 = match departure {
        Some(Aim::Reach { rho_km, dt_s }) => {
            if G::READS_TRUTH {
                truth.reset(HillState::new(p0, Vec3::ZERO));
            }
            guidance.velocity(truth, 0.0, p0, rho_km, dt_s, 0)?
        }
        _ => Vec3::ZERO,
    };
    let e = perturb.initial_error();
    truth.reset(HillState::new(p0 + e.rho_km, v0 + e.rhodot_kmps));

    let burns = plan.burn_count();
    let mut flight = Flight {
        burns: burns as u32,
        ..Flight::default()
    };
    let mut t_now = 0.0;
    for (j, (t_s, aim)) in plan.schedule().enumerate() {
        if t_s > t_now {
            if P::MEASURES {
                perturb.coast(&*truth.motion(t_s - t_now).map_err(|e| e.on_leg(j))?);
            }
            if O::WATCHES {
                observer.coast(truth, t_s, j, burns)?;
            } else {
                truth.coast_to(t_s, j)?;
            }
            t_now = t_s;
        }
        if O::WATCHES {
            observer.before_burn(truth, j, burns)?;
        }
        let state = truth.hill();
        if j + 1 == burns {
            flight.miss_km = (state.rho_km - plan.final_point_km()).norm();
        }
        let seen = perturb.navigate(state);
        let wanted = match aim {
            Aim::Reach { rho_km, dt_s } => {
                guidance.velocity(truth, t_s, seen.rho_km, rho_km, dt_s, j + 1)?
            }
            Aim::Stop => Vec3::ZERO,
        };
        let dv = perturb.execute(wanted - seen.rhodot_kmps);
        if !dv.is_finite() {
            return Err(Failure::NonFinite { burn: j });
        }
        truth.apply_dv(dv);
        let m = dv.norm();
        flight.dv_total_kmps += m;
        flight.dv_max_kmps = flight.dv_max_kmps.max(m);
    }
    Ok(flight)
}

/// The Δv (km/s) an intercept costs flown in CW dynamics with CW guidance and no errors, in closed
/// form: what [`fly`] gives over [`Linear`] with [`Nominal`], to rounding, without the flight.
///
/// - `intercept-line`: one transfer of one leg's length; each waypoint's burn is the next leg's
///   departure velocity less the last leg's arrival velocity, the last one stops.
/// - `intercept-cw`: in CW dynamics the first burn's transfer arrives on time, so every later
///   re-targeting finds the velocity it wants (a burn of zero, to rounding) and the cost is the
///   departure and the stop. The flight also checks every remaining time's transfer, which this
///   cannot without its trigonometry; so `None` unless every remaining time lies in (0.01, π − 0.01)
///   rad of phase, where no transfer is near singular (in-plane only at whole revolutions; cross-track
///   at half ones): then fly it.
///
/// `None` for circles too (their ideal is CW's scale invariance, see the sweep).
#[inline]
pub fn intercept_ideal_kmps(plan: &Plan, n_rad_s: f64) -> Option<Result<f64, Failure>> {
    let Plan::Intercept {
        kind,
        start_km,
        goal_km,
        span_s,
        impulses,
    } = *plan
    else {
        return None;
    };
    let guidance = |burn: usize| move |error| Failure::Guidance { burn, error };
    match kind {
        ManeuverKind::InterceptCw => {
            let phase = (n_rad_s * plan.leg_s(), n_rad_s * span_s);
            if !(phase.0 >= 0.01 && phase.1 <= std::f64::consts::PI - 0.01) {
                return None;
            }
            Some((|| {
                let t = CwTransfer::new(n_rad_s, span_s).map_err(guidance(0))?;
                let v0 = t
                    .departure_velocity(start_km, goal_km)
                    .map_err(guidance(0))?;
                Ok(v0.norm() + t.arrival_velocity(start_km, v0).norm())
            })())
        }
        _ => Some((|| {
            let t = CwTransfer::new(n_rad_s, plan.leg_s()).map_err(guidance(0))?;
            let mut total = 0.0;
            let (mut arriving, mut rho) = (Vec3::ZERO, plan.waypoint_km(0));
            for k in 0..impulses as usize {
                let next = plan.waypoint_km(k + 1);
                let leaving = t.departure_velocity(rho, next).map_err(guidance(k))?;
                total += (leaving - arriving).norm();
                arriving = t.arrival_velocity(rho, leaving);
                rho = next;
            }
            Ok(total + arriving.norm())
        })()),
    }
}
