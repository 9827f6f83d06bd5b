//! Several dispersed runs flown side by side: [`fly`](super::fly) in two-body truth with the
//! chasers' Kepler solves computed together ([`kepler::coast_lanes`]) and every later stage of a
//! burn done for all runs before the next, one lane a run; and in a world of the point mass and J2
//! (and drag) with the pairs' integrations computed together ([`crate::pair::lanes`]). Each lane
//! gives the same bits as its run flown alone; a lane that fails stops, the others go on.

use super::truth::{LegClock, Perturbed, Truth};
use super::{Aim, CwGuidance, Failure, Flight, Perturb, Plan};
use crate::consts::{MU_EARTH_KM3_S2, R_EARTH_KM};
use crate::frames::{CircularFrame, CircularTarget};
use crate::kepler::{self, AngleHint, LANES, StateLanes};
use crate::pair::lanes::LANES as PAIR_LANES;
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
/// uses, its world (the point mass and J2, and drag; no shared track) and its errors.
pub struct PairLane<'a, P: Perturb> {
    /// The lane's plan.
    pub plan: &'a Plan,
    /// The mean motion CW guidance uses.
    pub n_rad_s: f64,
    /// The lane's world.
    pub truth: &'a mut Perturbed,
    /// The lane's own errors.
    pub perturb: &'a mut P,
}

/// Flies up to [`PAIR_LANES`] plans of one burn count, as [`super::fly`] flies each over its
/// [`Perturbed`] world with CW guidance; gives each lane's outcome, in order (`None` past
/// `lanes.len()`).
#[inline(always)]
pub fn fly_perturbed<P: Perturb>(
    lanes: &mut [PairLane<'_, P>],
) -> [Option<Result<Flight, Failure>>; PAIR_LANES] {
    let k = lanes.len();
    assert!((1..=PAIR_LANES).contains(&k), "1 to {PAIR_LANES} lanes");
    assert!(
        !P::MEASURES,
        "a filter sees the coasts; the lanes do not show them"
    );
    let burns = lanes[0].plan.burn_count();
    assert!(lanes.iter().all(|l| l.plan.burn_count() == burns));
    let mut out: [Option<Result<Flight, Failure>>; PAIR_LANES] = [None; PAIR_LANES];
    let mut live = [false; PAIR_LANES];
    let mut guidance: [CwGuidance; PAIR_LANES] =
        std::array::from_fn(|l| CwGuidance::new(lanes[l.min(k - 1)].n_rad_s));
    let mut schedules: [_; PAIR_LANES] =
        std::array::from_fn(|l| lanes[l.min(k - 1)].plan.schedule());
    let mut flights = [Flight::default(); PAIR_LANES];
    let mut t_now = [0.0; PAIR_LANES];
    for (l, lane) in lanes.iter_mut().enumerate() {
        let (p0, departure) = lane.plan.start();
        let v0 = departure.map_or(Ok(Vec3::ZERO), |aim| {
            aim_velocity(aim, &mut guidance[l], p0, 0)
        });
        match v0 {
            Ok(v0) => {
                let e = lane.perturb.initial_error();
                lane.truth
                    .reset(HillState::new(p0 + e.rho_km, v0 + e.rhodot_kmps));
                flights[l].burns = burns as u32;
                live[l] = true;
            }
            Err(f) => out[l] = Some(Err(f)),
        }
    }
    for j in 0..burns {
        let mut aims = [Aim::Stop; PAIR_LANES];
        let mut coasting = [None; PAIR_LANES];
        for l in (0..k).filter(|l| live[*l]) {
            let (t_s, aim) = schedules[l].next().expect("one entry a burn");
            aims[l] = aim;
            if t_s > t_now[l] {
                coasting[l] = Some(t_s);
            }
        }
        let coasts = (0..k).filter_map(|l| Some((l, coasting[l]?)));
        if let Some((first, t_first)) = coasts.clone().next() {
            let leg = |l: usize, t_s: f64| lanes[l].truth.lane_leg(t_s).expect("no shared track");
            let mut legs = [leg(first, t_first); PAIR_LANES];
            for (slot, (l, t_s)) in legs.iter_mut().zip(coasts.clone()) {
                *slot = leg(l, t_s);
            }
            let n = coasts.clone().count();
            let ends = crate::pair::Pair::propagate_lanes(&legs[..n]);
            for ((l, t_s), end) in coasts.zip(ends) {
                let end = end.expect("flown");
                if let Err(f) = lanes[l].truth.end_leg(t_s, j, end) {
                    out[l] = Some(Err(f));
                    live[l] = false;
                    continue;
                }
                t_now[l] = t_s;
            }
        }
        for l in 0..k {
            if !live[l] {
                continue;
            }
            let lane = &mut lanes[l];
            let state = lane.truth.hill();
            if j + 1 == burns {
                flights[l].miss_km = (state.rho_km - lane.plan.final_point_km()).norm();
            }
            let seen = lane.perturb.navigate(state);
            let wanted = match aim_velocity(aims[l], &mut guidance[l], seen.rho_km, j) {
                Ok(w) => w,
                Err(f) => {
                    out[l] = Some(Err(f));
                    live[l] = false;
                    continue;
                }
            };
            let dv = lane.perturb.execute(wanted - seen.rhodot_kmps);
            if !dv.is_finite() {
                out[l] = Some(Err(Failure::NonFinite { burn: j }));
                live[l] = false;
                continue;
            }
            lane.truth.apply_dv(dv);
            let m = dv.norm();
            flights[l].dv_total_kmps += m;
            flights[l].dv_max_kmps = flights[l].dv_max_kmps.max(m);
        }
    }
    for l in (0..k).filter(|l| live[*l]) {
        out[l] = Some(Ok(flights[l]));
    }
    out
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
