//! One run: its values resolved from the cell ([`resolve`]), the plan flown over the truth and over
//! the guidance model's own dynamics (the ideal), and the row that records it. A worker
//! ([`Worker`]) flies the runs of a batch, keeping what runs of a cell share.

pub use super::resolve::{ResolveError, resolve, resolve_watched, target_is_shared};
use super::seeds::{self, RunRng, Stream};
pub use super::worker::{Worker, Workers};
use crate::manifest::{Role, RunLocation, Scenario, Source};
use crate::record::{
    BurnLists, GuidanceModel, Navigated, NavigationSpec, RunIds, RunRecord, RunSpec, SafetyRow,
    SafetySpec, Status, StreamSeeds, Watched,
};
use rpod_physics::consts::orbit_radius_km;
use rpod_physics::frames::CircularTarget;
use rpod_physics::kepler::LANES;
use rpod_physics::maneuver::lanes::{Lane, PairLane};
use rpod_physics::maneuver::truth::Perturbed;
use rpod_physics::maneuver::watch::Trace;
use rpod_physics::maneuver::{
    self, Dispersed, Filtered, Nominal, Observer, Plan, Safety, Unobserved,
};
use rpod_physics::models::TruthModel;

/// The run's errors and its navigation filter, each kind on its own stream of the run's seeds.
#[inline(always)]
fn filtered(spec: &RunSpec, nav: &NavigationSpec, seeds: StreamSeeds) -> Filtered<RunRng> {
    Filtered::new(
        &spec.sigmas,
        nav.nav_spec(),
        spec.filter_dynamics(),
        seeds::stream(seeds.of(Source::Initial), Stream::Initial),
        seeds::stream(seeds.of(Source::Navigation), Stream::Navigation),
        seeds::stream(seeds.of(Source::SensorBias), Stream::SensorBias),
        seeds::stream(seeds.of(Source::Execution), Stream::Execution),
    )
}

/// The run's errors, each kind on its own stream of the run's seeds.
#[inline(always)]
fn dispersion(spec: &RunSpec, seeds: StreamSeeds) -> Dispersed<RunRng> {
    Dispersed::new(
        &spec.sigmas,
        seeds::stream(seeds.of(Source::Initial), Stream::Initial),
        seeds::stream(seeds.of(Source::Navigation), Stream::Navigation),
        seeds::stream(seeds.of(Source::Execution), Stream::Execution),
    )
}

/// A run's blank row: its seed, and its streams' seeds and role where its scenario has the error
/// budget's design.
#[inline(always)]
fn blank_row(sc: &Scenario, ids: RunIds, run_seeds: &seeds::RunSeeds) -> RunRecord {
    let mut rec = RunRecord::blank(ids, run_seeds.seed(ids.run));
    if let Some(d) = &sc.design {
        // The A and B rows draw from their own seeds; a swapped row from its sample's A and B rows'.
        let (j, role) = d.role(ids.sample);
        if let Role::Swapped(source) = role {
            let a = ids.run - ids.sample + j * d.rows();
            rec.streams = StreamSeeds::swapped(source, run_seeds.seed(a), run_seeds.seed(a + 1));
        }
        rec.design = Some((j, role));
    }
    rec
}

/// A replayed run: its values, every burn, and how the flight ended.
#[derive(Clone, Debug)]
pub struct Replay {
    /// The values the run flew with.
    pub spec: RunSpec,
    /// Every burn: true and estimated state, commanded and executed Δv.
    pub burns: Vec<maneuver::BurnLog>,
    /// The flight, or why it stopped.
    pub outcome: Result<maneuver::Flight, maneuver::Failure>,
    /// What the flight is watched for, where the run's scenario has a safety table.
    pub watch: Option<SafetySpec>,
    /// What the watch found.
    pub safety: Option<SafetyRow>,
    /// Each burn's abort drift, where it has them.
    pub drifts: Vec<maneuver::Closest>,
    /// Each burn's navigation estimate and the filter's σ, where the run navigates by a filter.
    pub estimates: Vec<maneuver::navigated::BurnEstimate>,
    /// The run's sensor and filter, where it navigates by one.
    pub navigation: Option<NavigationSpec>,
}

/// Flies a run again from its seed, recording every burn: its true and estimated state and its
/// commanded and executed Δv. Gives the same flight as [`simulate`], bit for bit.
pub fn replay(
    sc: &Scenario,
    at: &RunLocation,
    run: u64,
    master_seed: u64,
) -> Result<Replay, ResolveError> {
    let row = blank_row(sc, RunIds::at(at, run), &seeds::RunSeeds::new(master_seed));
    let (spec, extras) = resolve_watched(sc, at.local_cell, row.streams)?;
    let Some(s) = extras.safety else {
        return replay_observed(sc, at, run, master_seed, &mut Unobserved);
    };
    // Watched as the sweep watched it: the same flight, and what the watch found.
    let n = spec.mean_motion_rad_s();
    let period_s = std::f64::consts::TAU / n;
    let abort_s = (s.abort_revs > 0.0).then_some(s.abort_revs * period_s);
    let mut watch = Safety::new(&spec.plan(), s.zones(n), period_s, abort_s).keeping_drifts();
    let mut r = replay_observed(sc, at, run, master_seed, &mut watch)?;
    r.watch = Some(s);
    if r.outcome.is_ok() {
        r.safety = Some(SafetyRow {
            flight: watch.flight.closest,
            aborts: abort_s.map(|_| watch.aborts),
        });
        r.drifts = watch.drifts.unwrap_or_default();
    }
    Ok(r)
}

/// [`replay`], with the flight's path for a picture: every coast sampled, and where its scenario
/// asks for aborts, the drift from each burn.
pub fn trace(
    sc: &Scenario,
    at: &RunLocation,
    run: u64,
    master_seed: u64,
) -> Result<(Replay, Trace), ResolveError> {
    let row = blank_row(sc, RunIds::at(at, run), &seeds::RunSeeds::new(master_seed));
    let (spec, extras) = resolve_watched(sc, at.local_cell, row.streams)?;
    let safety = extras.safety;
    let period_s = std::f64::consts::TAU / spec.mean_motion_rad_s();
    let abort_s = safety.map(|s| s.abort_revs * period_s);
    let mut t = Trace::new(period_s, abort_s);
    let mut replay = replay_observed(sc, at, run, master_seed, &mut t)?;
    replay.watch = safety;
    Ok((replay, t))
}

fn replay_observed<O: Observer>(
    sc: &Scenario,
    at: &RunLocation,
    run: u64,
    master_seed: u64,
    observer: &mut O,
) -> Result<Replay, ResolveError> {
    let row = blank_row(sc, RunIds::at(at, run), &seeds::RunSeeds::new(master_seed));
    let (local_cell, seed) = (at.local_cell, row.streams);
    let (spec, extras) = resolve_watched(sc, local_cell, seed)?;
    let mut w = Worker::default();
    let plan = w.plan(&spec);
    let n = spec.mean_motion_rad_s();
    let share = Worker::shares_target(&spec, sc);
    let mut estimates = Vec::new();
    let (burns, outcome) = if let Some(nav) = extras.navigation {
        let mut log = maneuver::Log::new(filtered(&spec, &nav, seed).keeping_burns());
        let outcome = w.fly_observed(&spec, &plan, n, share, &mut log, observer);
        estimates = log.inner.burns.take().unwrap_or_default();
        (log.burns, outcome)
    } else if spec.sigmas.any() {
        let mut log = maneuver::Log::new(dispersion(&spec, seed));
        let outcome = w.fly_observed(&spec, &plan, n, share, &mut log, observer);
        (log.burns, outcome)
    } else {
        let mut log = maneuver::Log::new(Nominal);
        let outcome = w.fly_observed(&spec, &plan, n, share, &mut log, observer);
        (log.burns, outcome)
    };
    Ok(Replay {
        spec,
        burns,
        outcome,
        watch: None,
        safety: None,
        drifts: Vec::new(),
        estimates,
        navigation: extras.navigation,
    })
}

/// A run resolved and its ideal flown: what its flight in the truth needs.
#[derive(Clone, Copy, Debug)]
struct Ready {
    spec: RunSpec,
    plan: Plan,
    n: f64,
    /// Whether the target is the same for every run of the scenario ([`target_is_shared`]).
    share_target: bool,
}

/// Resolves the run of `rec` and flies its ideal, filling in the row; `None` when the run ends there
/// (an invalid draw, a failed ideal).
#[inline(always)]
fn prepare(w: &mut Worker, rec: &mut RunRecord, sc: &Scenario, local_cell: u64) -> Option<Ready> {
    let (spec, extras) = match resolve_watched(sc, local_cell, rec.streams) {
        Ok(s) => s,
        Err(why) => {
            rec.status = Status::InvalidDraw;
            rec.status_detail = Some(why.to_string());
            return None;
        }
    };
    rec.spec = Some(spec);
    rec.safety = extras
        .safety
        .map(|spec| Box::new(Watched { spec, found: None }));
    rec.navigation = extras
        .navigation
        .map(|spec| Box::new(Navigated { spec, tally: None }));
    let plan = w.plan(&spec);
    let n = spec.mean_motion_rad_s();
    rec.burns = Some(plan.burn_count() as u32);
    // An undispersed exact-guided run is its own ideal: it is filled in from the flight.
    let own_ideal = spec.guidance == GuidanceModel::Exact && !spec.sigmas.any();
    if !own_ideal {
        match w.ideal_dv_kmps(&spec, &plan, n) {
            Ok(ideal) => rec.dv_ideal_mps = Some(ideal * 1e3),
            Err(f) => {
                rec.status = Status::of(&f);
                rec.status_detail = Some(format!("ideal ({}) flight: {f}", spec.guidance.name()));
                return None;
            }
        }
    }
    Some(Ready {
        spec,
        plan,
        n,
        share_target: Worker::shares_target(&spec, sc),
    })
}

/// The row's dispersion tallies.
fn record_dispersion(rec: &mut RunRecord, spec: &RunSpec, d: &Dispersed<RunRng>) {
    if spec.sigmas.any_initial() {
        rec.initial_error = Some(d.drawn_initial);
    }
    if spec.sigmas.any_execution() {
        rec.burn_error_mps = Some(d.execution_error_kmps() * 1e3);
    }
    if spec.sigmas.any_nav() && d.burns_seen > 0 {
        let k = d.burns_seen as f64;
        rec.nav_position_rms_m = Some((d.nav_pos_sq_km2 / k).sqrt() * 1e3);
        rec.nav_velocity_rms_mps = Some((d.nav_vel_sq_km2s2 / k).sqrt() * 1e3);
    }
}

/// The row's tallies of a navigated run.
fn record_navigation(rec: &mut RunRecord, spec: &RunSpec, f: &Filtered<RunRng>) {
    if spec.sigmas.any_initial() {
        rec.initial_error = Some(f.drawn_initial());
    }
    if spec.sigmas.any_execution() {
        rec.burn_error_mps = Some(f.execution_error_kmps() * 1e3);
    }
    let t = f.tally;
    if t.burns > 0 {
        let k = f64::from(t.burns);
        rec.nav_position_rms_m = Some((t.pos_sq_km2 / k).sqrt() * 1e3);
        rec.nav_velocity_rms_mps = Some((t.vel_sq_km2s2 / k).sqrt() * 1e3);
    }
    if let Some(n) = rec.navigation.as_mut() {
        n.tally = Some(t);
    }
}

/// The row's results.
fn record_outcome(rec: &mut RunRecord, outcome: Result<maneuver::Flight, maneuver::Failure>) {
    match outcome {
        Ok(f) => {
            rec.dv_total_mps = Some(f.dv_total_kmps * 1e3);
            rec.dv_ideal_mps = rec.dv_ideal_mps.or(Some(f.dv_total_kmps * 1e3));
            rec.dv_max_mps = Some(f.dv_max_kmps * 1e3);
            rec.miss_m = Some(f.miss_km * 1e3);
        }
        Err(f) => {
            rec.status = Status::of(&f);
            rec.status_detail = Some(f.to_string());
        }
    }
}

/// Flies a ready run alone, watched where its scenario has a safety table.
#[inline(always)]
fn fly_ready(w: &mut Worker, rec: &mut RunRecord, r: &Ready, record_burns: bool) {
    let Some(s) = rec.safety.as_ref().map(|w| w.spec) else {
        return fly_ready_with(w, rec, r, record_burns, &mut Unobserved);
    };
    let mut watch = safety_watch(s, r, record_burns);
    fly_ready_with(w, rec, r, record_burns, &mut watch);
    record_safety(rec, s, &watch);
}

/// The watch of a run whose scenario has the safety table `s` (its drifts kept where the row lists
/// its burns).
fn safety_watch(s: SafetySpec, r: &Ready, record_burns: bool) -> Safety {
    let period_s = std::f64::consts::TAU / r.n;
    let abort_s = (s.abort_revs > 0.0).then_some(s.abort_revs * period_s);
    let watch = Safety::new(&r.plan, s.zones(r.n), period_s, abort_s);
    if record_burns && abort_s.is_some() {
        watch.keeping_drifts()
    } else {
        watch
    }
}

/// What `watch` found, in the row of a run flown to its end (one that failed has none).
fn record_safety(rec: &mut RunRecord, s: SafetySpec, watch: &Safety) {
    if !rec.ok() {
        return;
    }
    rec.safety = Some(Box::new(Watched {
        spec: s,
        found: Some(SafetyRow {
            flight: watch.flight.closest,
            aborts: watch.abort_s.map(|_| watch.aborts),
        }),
    }));
    if let (Some(lists), Some(drifts)) = (rec.burn_lists.as_mut(), &watch.drifts) {
        lists.abort_range_min_m = drifts.iter().map(|d| d.range_km * 1e3).collect();
    }
}

/// [`fly_ready`], showing `observer` the flight.
#[inline(always)]
fn fly_ready_with<O: Observer>(
    w: &mut Worker,
    rec: &mut RunRecord,
    r: &Ready,
    record_burns: bool,
    observer: &mut O,
) {
    let Ready {
        spec,
        plan,
        n,
        share_target: share,
    } = *r;
    let seed = rec.streams;
    let outcome = if let Some(nav) = rec.navigation.as_ref().map(|n| n.spec) {
        let (out, f) = if record_burns {
            let mut log = maneuver::Log::new(filtered(&spec, &nav, seed).keeping_burns());
            let out = w.fly_observed(&spec, &plan, n, share, &mut log, observer);
            let estimates = log.inner.burns.take().unwrap_or_default();
            rec.burn_lists = Some(BurnLists::from_log(&log.burns).with_filter(&estimates));
            (out, log.inner)
        } else {
            let mut f = filtered(&spec, &nav, seed);
            (w.fly_observed(&spec, &plan, n, share, &mut f, observer), f)
        };
        record_navigation(rec, &spec, &f);
        out
    } else if spec.sigmas.any() {
        let (out, d) = if record_burns {
            let mut log = maneuver::Log::new(dispersion(&spec, seed));
            let out = w.fly_observed(&spec, &plan, n, share, &mut log, observer);
            rec.burn_lists = Some(BurnLists::from_log(&log.burns));
            (out, log.inner)
        } else {
            let mut d = dispersion(&spec, seed);
            (w.fly_observed(&spec, &plan, n, share, &mut d, observer), d)
        };
        record_dispersion(rec, &spec, &d);
        out
    } else if record_burns {
        let mut log = maneuver::Log::new(Nominal);
        let out = w.fly_observed(&spec, &plan, n, share, &mut log, observer);
        rec.burn_lists = Some(BurnLists::from_log(&log.burns));
        out
    } else {
        w.fly_observed(&spec, &plan, n, share, &mut Nominal, observer)
    };
    record_outcome(rec, outcome);
}

/// Flies one run and returns its row.
#[inline(always)]
pub fn simulate(
    sc: &Scenario,
    local_cell: u64,
    ids: RunIds,
    master_seed: u64,
    record_burns: bool,
) -> RunRecord {
    let mut rec = blank_row(sc, ids, &seeds::RunSeeds::new(master_seed));
    let mut w = Worker::default();
    if let Some(r) = prepare(&mut w, &mut rec, sc, local_cell) {
        fly_ready(&mut w, &mut rec, &r, record_burns);
    }
    rec
}

/// A run to compute: its scenario, the scenario's local cell, and its ids.
#[derive(Clone, Copy, Debug)]
pub struct RunJob<'a> {
    /// The run's scenario.
    pub scenario: &'a Scenario,
    /// The run's cell, counted within its scenario.
    pub local_cell: u64,
    /// Where the run sits in the sweep.
    pub ids: RunIds,
}

/// The rows of several runs, in order, as [`simulate`] gives each (with a fresh worker).
pub fn simulate_many(runs: &[RunJob<'_>], master_seed: u64, record_burns: bool) -> Vec<RunRecord> {
    Worker::default().simulate_many(runs, master_seed, record_burns)
}

impl Worker {
    /// The rows of several runs, in order, as [`simulate`] gives each.
    pub fn simulate_many(
        &mut self,
        runs: &[RunJob<'_>],
        master_seed: u64,
        record_burns: bool,
    ) -> Vec<RunRecord> {
        simulate_many_with(self, runs, master_seed, record_burns)
    }
}

/// Runs that can fly side by side ([`maneuver::lanes`]) do: dispersed runs without burn lists or a
/// filter, two-body ones in closed form [`LANES`] at a time grouped by burn count, numerical ones
/// (watched or not) four at a time grouped by kind of world ([`lane_world`]).
fn simulate_many_with(
    w: &mut Worker,
    runs: &[RunJob<'_>],
    master_seed: u64,
    record_burns: bool,
) -> Vec<RunRecord> {
    let mut rows = Vec::with_capacity(runs.len());
    let mut waiting: Vec<(usize, Ready)> = Vec::new();
    let mut waiting_pairs: Vec<(usize, Ready, Perturbed)> = Vec::new();
    let run_seeds = seeds::RunSeeds::new(master_seed);
    for job in runs {
        // Built where it stays, not built and then moved in.
        rows.push(blank_row(job.scenario, job.ids, &run_seeds));
        let i = rows.len() - 1;
        let rec = &mut rows[i];
        if let Some(r) = prepare(w, rec, job.scenario, job.local_cell) {
            let watched = rec.safety.is_some();
            let side_by_side = !record_burns && rec.navigation.is_none() && r.spec.sigmas.any();
            if side_by_side && !watched && r.spec.is_closed_form_two_body() {
                waiting.push((i, r));
            } else if let Some(world) = side_by_side.then(|| lane_world(w, &r, watched)).flatten() {
                waiting_pairs.push((i, r, world));
            } else {
                fly_ready(w, rec, &r, record_burns);
            }
        }
    }
    // Stable: within a kind of world, run order (each lane's flight is its own, whatever its group).
    let key = |(_, _, world): &(usize, Ready, Perturbed)| world.lane_kind();
    waiting_pairs.sort_by_key(key);
    for same in waiting_pairs.chunk_by_mut(|a, b| key(a) == key(b)) {
        fly_pairs_side_by_side(&mut rows, same);
    }
    // Stable: within a burn count, run order (each lane's flight is its own, whatever its group).
    waiting.sort_by_key(|(_, r)| r.plan.burn_count());
    for same in waiting.chunk_by(|a, b| a.1.plan.burn_count() == b.1.plan.burn_count()) {
        for group in same.chunks(LANES) {
            rpod_physics::simd::dispatch(
                #[inline(always)]
                || fly_side_by_side(&mut rows, group),
            );
        }
    }
    rows
}

/// The run's world where its flight can fly in the pairs' lanes ([`maneuver::lanes::fly_perturbed`]):
/// a numerical truth built as [`super::worker::Worker::fly_observed`] builds it, whose forces the
/// lanes fly ([`rpod_physics::pair::Pair::flies_in_lanes`]), guided by CW, where that flight flies
/// no shared target track (`watched`, or under radiation pressure, it never does).
fn lane_world(w: &mut Worker, r: &Ready, watched: bool) -> Option<Perturbed> {
    let TruthModel::Numerical { far, .. } = r.spec.truth else {
        return None;
    };
    if r.spec.guidance != GuidanceModel::Cw || (r.share_target && !far.srp && !watched) {
        return None;
    }
    let pair = w.pair(&r.spec, &r.plan, r.n)?;
    pair.flies_in_lanes()
        .then(|| Perturbed::new(pair, r.spec.orbit.initial_state()))
}

/// Flies ready runs in numerical worlds of one kind side by side ([`maneuver::lanes::fly_perturbed`])
/// into their rows, each watched where its scenario has a safety table.
fn fly_pairs_side_by_side(rows: &mut [RunRecord], group: &mut [(usize, Ready, Perturbed)]) {
    let mut draws: Vec<Dispersed<RunRng>> = group
        .iter()
        .map(|(i, r, _)| dispersion(&r.spec, rows[*i].streams))
        .collect();
    let specs: Vec<Option<SafetySpec>> = group
        .iter()
        .map(|(i, _, _)| rows[*i].safety.as_ref().map(|w| w.spec))
        .collect();
    let mut watches: Vec<Option<Safety>> = group
        .iter()
        .zip(&specs)
        .map(|((_, r, _), s)| s.map(|s| safety_watch(s, r, false)))
        .collect();
    let mut lanes: Vec<PairLane<'_, Dispersed<RunRng>>> = group
        .iter_mut()
        .zip(draws.iter_mut())
        .zip(watches.iter_mut())
        .map(|(((_, r, world), d), watch)| PairLane {
            plan: &r.plan,
            n_rad_s: r.n,
            truth: world,
            perturb: d,
            safety: watch.as_mut(),
        })
        .collect();
    let outcomes = maneuver::lanes::fly_perturbed(&mut lanes);
    drop(lanes);
    for (l, (i, r, _)) in group.iter().enumerate() {
        let rec = &mut rows[*i];
        record_dispersion(rec, &r.spec, &draws[l]);
        record_outcome(rec, outcomes[l]);
        if let (Some(s), Some(watch)) = (specs[l], &watches[l]) {
            record_safety(rec, s, watch);
        }
    }
}

/// Flies up to [`LANES`] ready runs of one burn count side by side into their rows.
#[inline(always)]
fn fly_side_by_side(rows: &mut [RunRecord], group: &[(usize, Ready)]) {
    let mut draws: [Option<Dispersed<RunRng>>; LANES] = Default::default();
    for (d, (i, r)) in draws.iter_mut().zip(group) {
        *d = Some(dispersion(&r.spec, rows[*i].streams));
    }
    let mut lanes: Vec<Lane<'_, Dispersed<RunRng>>> = group
        .iter()
        .zip(draws.iter_mut().flatten())
        .map(|((_, r), d)| Lane {
            plan: &r.plan,
            n_rad_s: r.n,
            target: CircularTarget::new(orbit_radius_km(r.spec.orbit.altitude_km)),
            perturb: d,
        })
        .collect();
    let outcomes = maneuver::lanes::fly_two_body(&mut lanes);
    drop(lanes);
    for (l, (i, r)) in group.iter().enumerate() {
        let rec = &mut rows[*i];
        record_dispersion(rec, &r.spec, draws[l].as_ref().expect("drawn"));
        record_outcome(rec, outcomes[l].expect("flown"));
    }
}
