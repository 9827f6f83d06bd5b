//! Several dispersed runs flown side by side: [`fly`](super::fly) in two-body truth with the
//! chasers' Kepler solves computed together ([`kepler::coast_lanes`]) and every later stage of a
//! burn done for all runs before the next, one lane a run; and in a numerical world (J2 … J6, drag,
//! the Sun, the Moon, radiation pressure) with the pairs' integrations computed together
//! ([`crate::pair::lanes`]), each lane taking its flight's next leg (a coast, or where the flight
//! is watched, an abort drift) as its last ends. Each lane gives the same bits as its run flown
//! alone; a lane that fails stops, the others go on.

use super::Safety;
use super::truth::{LegClock, Perturbed, Truth};
use super::{Aim, CwGuidance, Failure, Flight, Perturb, Plan};
use crate::consts::{MU_EARTH_KM3_S2, R_EARTH_KM};
use crate::frames::{CircularFrame, CircularTarget};
use crate::kepler::{self, AngleHint, LANES, StateLanes};
use crate::pair::Pair;
use crate::pair::lanes::{Ended, LANES as PAIR_LANES, Leg, LegSource};
use crate::{HillState, Vec3};

/// One run of a side-by-side flight: its plan, the mean motion its guidance uses, its target, and
/// its errors.
pub struct Lane<'a, P: Perturb> {
    /// The lane's plan.
    pub plan: &'a Plan,
    /// The target's mean motion.
    pub n_rad_s: f64,
    /// The lane's target orbit.
    pub target: CircularTarget,
    /// The lane's own errors.
    pub perturb: &'a mut P,
}

/// Flies up to [`LANES`] plans of one burn count, as [`super::fly`] flies each over
/// [`super::TwoBody`]; gives each lane's outcome, in order (`None` past `lanes.len()`).
#[inline(always)]
pub fn fly_two_body<P: Perturb>(
    lanes: &mut [Lane<'_, P>],
) -> [Option<Result<Flight, Failure>>; LANES] {
    let k = lanes.len();
    assert!((1..=LANES).contains(&k), "1 to {LANES} lanes");
    let burns = lanes[0].plan.burn_count();
    assert!(lanes.iter().all(|l| l.plan.burn_count() == burns));
    let mut out: [Option<Result<Flight, Failure>>; LANES] = [None; LANES];
    let mut live = [false; LANES];
    let mut transfers: [CwGuidance; LANES] =
        std::array::from_fn(|l| CwGuidance::new(lanes[l.min(k - 1)].n_rad_s));
    let mut schedules: [_; LANES] = std::array::from_fn(|l| lanes[l.min(k - 1)].plan.schedule());
    let mut frames: [CircularFrame; LANES] =
        std::array::from_fn(|l| lanes[l.min(k - 1)].target.circular_frame(0.0, 1.0));
    let mut clocks = [LegClock::default(); LANES];
    let mut flights = [Flight::default(); LANES];
    let mut last_dv_norm2 = [0.0; LANES];
    let mut states = StateLanes::default();
    for l in 0..k {
        let lane = &mut lanes[l];
        let (p0, departure) = lane.plan.start();
        let v0 = departure.map_or(Ok(Vec3::ZERO), |aim| {
            aim_velocity(aim, &mut transfers[l], p0, 0)
        });
        let v0 = match v0 {
            Ok(v) => v,
            Err(f) => {
                out[l] = Some(Err(f));
                continue;
            }
        };
        let e = lane.perturb.initial_error();
        let initial = HillState::new(p0 + e.rho_km, v0 + e.rhodot_kmps);
        states.set(l, &frames[l].to_inertial(&initial));
        flights[l].burns = burns as u32;
        live[l] = true;
    }
    for j in 0..burns {
        if !live.iter().any(|l| *l) {
            break;
        }
        let mut aims = [Aim::Stop; LANES];
        let mut coasting = [false; LANES];
        let mut t_next = [0.0; LANES];
        let mut dt = [0.0; LANES];
        let mut hints = [AngleHint::ZERO; LANES];
        for l in (0..k).filter(|l| live[*l]) {
            let (t_s, aim) = schedules[l].next().expect("one entry a burn");
            aims[l] = aim;
            if t_s > clocks[l].t_s {
                (dt[l], hints[l]) = clocks[l].step_to(t_s, lanes[l].target.mean_motion_rad_s);
                coasting[l] = true;
                t_next[l] = t_s;
            }
        }
        if coasting.iter().any(|c| *c) {
            let ends = kepler::coast_lanes(
                MU_EARTH_KM3_S2,
                &mut states,
                &dt,
                &hints,
                R_EARTH_KM,
                coasting,
            );
            for l in (0..k).filter(|l| coasting[*l]) {
                match ends[l] {
                    Ok(()) => {
                        clocks[l].t_s = t_next[l];
                        frames[l] = frames[l].advanced(hints[l].sin, hints[l].cos);
                    }
                    Err(e) => {
                        out[l] = Some(Err(Failure::of_coast(e, j)));
                        live[l] = false;
                    }
                }
            }
        }
        // Each stage for every lane before the next, so that the lanes' chains overlap: the true
        // relative state and what navigation makes of it, the velocity guidance wants, the burn
        // as executed, and the burn applied.
        let mut seen = [HillState::default(); LANES];
        for l in (0..k).filter(|l| live[*l]) {
            let state = frames[l].to_hill(&states.get(l));
            if j + 1 == burns {
                flights[l].miss_km = (state.rho_km - lanes[l].plan.final_point_km()).norm();
            }
            seen[l] = lanes[l].perturb.navigate(state);
        }
        let mut wanted = [Vec3::ZERO; LANES];
        for l in 0..k {
            if !live[l] {
                continue;
            }
            match aim_velocity(aims[l], &mut transfers[l], seen[l].rho_km, j) {
                Ok(w) => wanted[l] = w,
                Err(f) => {
                    out[l] = Some(Err(f));
                    live[l] = false;
                }
            }
        }
        let mut dv = [Vec3::ZERO; LANES];
        for l in (0..k).filter(|l| live[*l]) {
            dv[l] = lanes[l].perturb.execute(wanted[l] - seen[l].rhodot_kmps);
        }
        for l in 0..k {
            if !live[l] {
                continue;
            }
            if !dv[l].is_finite() {
                out[l] = Some(Err(Failure::NonFinite { burn: j }));
                live[l] = false;
                continue;
            }
            states.add_velocity(l, frames[l].vector_to_inertial(dv[l]));
            // The last burn's magnitude, not this one's, as `Dispersed` tallies its errors: its
            // square root does not wait at the end of this burn's chain.
            tally(&mut flights[l], last_dv_norm2[l]);
            last_dv_norm2[l] = dv[l].norm2();
        }
    }
    for l in (0..k).filter(|l| live[*l]) {
        tally(&mut flights[l], last_dv_norm2[l]);
        out[l] = Some(Ok(flights[l]));
    }
    out
}

/// One run of a side-by-side flight in a numerical world: its plan, the mean motion its guidance
/// uses, its world (no shared track), its errors, and where it is watched, its watch.
pub struct PairLane<'a, P: Perturb> {
    /// The lane's plan.
    pub plan: &'a Plan,
    /// The mean motion CW guidance uses.
    pub n_rad_s: f64,
    /// The lane's world.
    pub truth: &'a mut Perturbed,
    /// The lane's own errors.
    pub perturb: &'a mut P,
    /// The flight's watch: its coasts kept step by step and watched, and its abort drifts flown
    /// (as [`Safety`] watches a numerical world's flight alone).
    pub safety: Option<&'a mut Safety>,
}

/// Flies the plans of `lanes`, as [`super::fly`] flies each over its [`Perturbed`] world with CW
/// guidance, [`PAIR_LANES`] at a time side by side: a lane whose leg ends burns and takes its
/// flight's next leg, or the next flight's first, while the others go on. The worlds are of one
/// [`Pair::lane_kind`]. Gives each flight's outcome, in order.
pub fn fly_perturbed<P: Perturb>(lanes: &mut [PairLane<'_, P>]) -> Vec<Result<Flight, Failure>> {
    assert!(
        !P::MEASURES,
        "a filter sees the coasts; the lanes do not show them"
    );
    let mut flights = Flights {
        lanes,
        next: 0,
        flying: std::array::from_fn(|_| None),
        out: Vec::new(),
    };
    flights.out.resize_with(flights.lanes.len(), || None);
    Pair::fly_lanes(&mut flights);
    flights.out.into_iter().map(|o| o.expect("flown")).collect()
}

/// What a lane flies for its flight: a coast to its next burn, or that burn's abort drift.
#[derive(Clone, Copy, PartialEq)]
enum Phase {
    Coast,
    Drift,
}

/// A flight under way in a lane: its guidance, schedule, totals, time and burn.
struct Flying<'a> {
    phase: Phase,
    /// Whether the burn's abort drift has been flown.
    drifted: bool,
    /// Which of the flights.
    run: usize,
    guidance: CwGuidance,
    schedule: super::plan::Schedule<'a>,
    flight: Flight,
    t_now: f64,
    /// The burn the flight is coasting to and its aim.
    burn: usize,
    aim: Aim,
    /// The coast's end.
    t_s: f64,
}

/// The flights of [`fly_perturbed`], handed to the lanes leg by leg.
struct Flights<'l, 'a, P: Perturb> {
    lanes: &'l mut [PairLane<'a, P>],
    next: usize,
    flying: [Option<Flying<'a>>; PAIR_LANES],
    out: Vec<Option<Result<Flight, Failure>>>,
}

impl<P: Perturb> Flights<'_, '_, P> {
    /// Lane `lane`'s flight from its burn on, burning where no coast comes first (each flight kept
    /// where it stands: a copy of its guidance a burn cost the J2 sweeps a tenth). True where a
    /// leg is next (a coast, or a burn's abort drift: `phase` says which); false where the flight
    /// has ended (its outcome given) or the lane has none.
    // Inlined, with `next_leg`, into the lanes' kernel (compiled for AVX2 where the CPU has it):
    // J2 sweeps 6 % faster end to end; inlining `ended` and `start_next` too made them slower.
    #[inline(always)]
    fn burn_on(&mut self, lane: usize) -> bool {
        let Some(f) = self.flying[lane].as_mut() else {
            return false;
        };
        let run = &mut self.lanes[f.run];
        let burns = run.plan.burn_count();
        let outcome = loop {
            if f.t_s > f.t_now {
                f.phase = Phase::Coast;
                return true;
            }
            let drifts = run.safety.as_ref().is_some_and(|w| w.abort_s.is_some());
            if drifts && !f.drifted {
                f.phase = Phase::Drift;
                return true;
            }
            f.drifted = false;
            let j = f.burn;
            let state = run.truth.hill();
            if j + 1 == burns {
                f.flight.miss_km = (state.rho_km - run.plan.final_point_km()).norm();
            }
            let seen = run.perturb.navigate(state);
            let wanted = match aim_velocity(f.aim, &mut f.guidance, seen.rho_km, j) {
                Ok(w) => w,
                Err(e) => break Err(e),
            };
            let dv = run.perturb.execute(wanted - seen.rhodot_kmps);
            if !dv.is_finite() {
                break Err(Failure::NonFinite { burn: j });
            }
            run.truth.apply_dv(dv);
            let m = dv.norm();
            f.flight.dv_total_kmps += m;
            f.flight.dv_max_kmps = f.flight.dv_max_kmps.max(m);
            f.burn += 1;
            if f.burn == burns {
                break Ok(f.flight);
            }
            (f.t_s, f.aim) = f.schedule.next().expect("one entry a burn");
        };
        self.out[f.run] = Some(outcome);
        self.flying[lane] = None;
        false
    }

    /// The next flight started in lane `lane` (and burned up to its first coast); `None` where
    /// none is left.
    fn start_next(&mut self, lane: usize) -> Option<()> {
        let run = self.next;
        let l = self.lanes.get_mut(run)?;
        self.next += 1;
        let mut guidance = CwGuidance::new(l.n_rad_s);
        let (p0, departure) = l.plan.start();
        let v0 = departure.map_or(Ok(Vec3::ZERO), |aim| {
            aim_velocity(aim, &mut guidance, p0, 0)
        });
        let v0 = match v0 {
            Ok(v0) => v0,
            Err(e) => {
                self.out[run] = Some(Err(e));
                return Some(());
            }
        };
        let e = l.perturb.initial_error();
        l.truth
            .reset(HillState::new(p0 + e.rho_km, v0 + e.rhodot_kmps));
        let mut schedule = l.plan.schedule();
        let (t_s, aim) = schedule.next().expect("one entry a burn");
        self.flying[lane] = Some(Flying {
            phase: Phase::Coast,
            drifted: false,
            run,
            guidance,
            schedule,
            flight: Flight {
                burns: l.plan.burn_count() as u32,
                ..Flight::default()
            },
            t_now: 0.0,
            burn: 0,
            aim,
            t_s,
        });
        self.burn_on(lane);
        Some(())
    }
}

impl<P: Perturb> Flights<'_, '_, P> {
    /// Lane `lane`'s leg ended with `end` (its steps `path` where kept): the flight watches it and
    /// goes on to its next leg, or has failed.
    fn ended(&mut self, lane: usize, (end, path): Ended) {
        let f = self.flying[lane].as_mut().expect("a flight in the lane");
        let run = &mut self.lanes[f.run];
        let burns = run.plan.burn_count();
        let (burn, t_s) = (f.burn, f.t_s);
        let watched = match (f.phase, &end, run.safety.as_deref_mut(), path) {
            (Phase::Coast, Ok(_), Some(w), Some(path)) => {
                let charged = w.charged(burn, burns);
                run.truth.watch_path(path, t_s, &mut w.flight, charged);
                Ok(())
            }
            (Phase::Drift, Ok(_), Some(w), Some(path)) => {
                let (span, charged) = (w.abort_s.expect("a drift"), w.charged(burn, burns));
                let mut d = w.fresh_watch();
                run.truth
                    .watch_path(path, run.truth.now_s() + span, &mut d, charged);
                w.add_drift(burn, d.closest);
                f.drifted = true;
                Ok(())
            }
            (Phase::Drift, Err(e), ..) => Err(super::truth::pair_failure(*e, Failure::DRIFT)),
            _ => Ok(()),
        };
        let moved = match (f.phase, watched) {
            (_, Err(e)) => Err(e),
            (Phase::Coast, Ok(())) => run.truth.end_leg(t_s, burn, end).map(|()| f.t_now = t_s),
            (Phase::Drift, Ok(())) => Ok(()),
        };
        match moved {
            Ok(()) => {
                self.burn_on(lane);
            }
            Err(e) => {
                self.out[f.run] = Some(Err(e));
                self.flying[lane] = None;
            }
        }
    }
}

impl<P: Perturb> LegSource for Flights<'_, '_, P> {
    #[inline(always)]
    fn next_leg(&mut self, lane: usize, ended: Option<Ended>) -> Option<(Leg<'_>, bool)> {
        if let Some(e) = ended {
            self.ended(lane, e);
        }
        while self.flying[lane].is_none() {
            self.start_next(lane)?;
        }
        let f = self.flying[lane].as_ref().expect("a flight in the lane");
        let run = &self.lanes[f.run];
        let watched = run.safety.is_some();
        match f.phase {
            Phase::Coast => {
                let leg = run
                    .truth
                    .lane_leg(f.t_s)
                    .expect("a world with no shared track");
                Some((leg, watched))
            }
            Phase::Drift => {
                let span = run
                    .safety
                    .as_ref()
                    .and_then(|w| w.abort_s)
                    .expect("a drift");
                Some((run.truth.lane_drift(span), true))
            }
        }
    }
}

/// The velocity a burn wants in CW dynamics to go from `from_km` to its aim (zero for a stop).
#[inline(always)]
fn aim_velocity(
    aim: Aim,
    transfers: &mut CwGuidance,
    from_km: Vec3,
    burn: usize,
) -> Result<Vec3, Failure> {
    match aim {
        Aim::Reach { rho_km, dt_s } => transfers
            .transfer(dt_s)
            .and_then(|t| t.departure_velocity(from_km, rho_km))
            .map_err(|error| Failure::Guidance { burn, error }),
        Aim::Stop => Ok(Vec3::ZERO),
    }
}

/// Adds a burn of magnitude squared `dv_norm2` to a flight's totals (a zero one changes nothing).
#[inline(always)]
fn tally(flight: &mut Flight, dv_norm2: f64) {
    let m = dv_norm2.sqrt();
    flight.dv_total_kmps += m;
    flight.dv_max_kmps = flight.dv_max_kmps.max(m);
}
