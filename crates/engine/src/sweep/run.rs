//! One run: its values resolved from the cell (drawing what is drawn), the plan flown over the truth
//! and over CW dynamics (the ideal), and the row that records it.

use super::seeds::RunRng;
use super::seeds::{self, Stream};
use crate::manifest::{CellValue, Draw, Kind, Param, Role, RunLocation, Scenario, Source, Value};
use crate::record::{
    BurnLists, GuidanceModel, RunIds, RunRecord, RunSpec, Shape, Status, StreamSeeds, TargetOrbit,
    TruthModel,
};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rpod_physics::Vec3;
use rpod_physics::consts::orbit_radius_km;
use rpod_physics::forces::{Body, ForceModel};
use rpod_physics::frames::CircularTarget;
use rpod_physics::kepler::LANES;
use rpod_physics::maneuver::lanes::Lane;
use rpod_physics::maneuver::{
    self, Dispersed, ExactGuidance, Kepler, Linear, LinearGuidance, ManeuverKind, Nominal,
    Perturbed, Plan, Sigmas, TwoBody,
};
use rpod_physics::pair::{Pair, TargetTrack};
use std::sync::Arc;

fn draw_value(d: &Draw, kind: Kind, rng: &mut RunRng) -> Value {
    let comp = |i: usize, rng: &mut RunRng| -> f64 {
        match d {
            Draw::Normal { mean, std } => {
                let z: f64 = StandardNormal.sample(rng);
                mean[i] + std[i] * z
            }
            Draw::Uniform { low, high } => low[i] + (high[i] - low[i]) * rng.random::<f64>(),
            Draw::LogUniform { low, high } => {
                (low[i].ln() + (high[i].ln() - low[i].ln()) * rng.random::<f64>()).exp()
            }
            Draw::Choice(_) => unreachable!(),
        }
    };
    match (d, kind) {
        (Draw::Choice(options), _) => options[rng.random_range(0..options.len())],
        (Draw::Uniform { low, high }, Kind::Count(_)) => {
            Value::Count(rng.random_range(low[0] as u64..=high[0] as u64))
        }
        (_, Kind::Vector) => {
            let (x, y, z) = (comp(0, rng), comp(1, rng), comp(2, rng));
            Value::Vector(Vec3::new(x, y, z))
        }
        _ => Value::Real(comp(0, rng)),
    }
}

/// The run's values: the cell's known ones, and fresh draws (each drawn value from its own stream of
/// the run's seeds) for the drawn ones. An out-of-domain draw is an error message for the run's status.
pub fn resolve(sc: &Scenario, local_cell: u64, streams: StreamSeeds) -> Result<RunSpec, String> {
    // Known values are borrowed from the manifest: a run allocates nothing unless it draws text.
    let mut known: [Option<&Value>; Param::COUNT] = [None; Param::COUNT];
    let mut drawn: [Option<Value>; Param::COUNT] = Default::default();
    for p in Param::ALL {
        match sc.value(p, local_cell) {
            None => {}
            Some(CellValue::Known(v)) => known[p.index()] = Some(v),
            Some(CellValue::Drawn(d)) => {
                let mut r = seeds::drawn_stream(streams.of(Source::Drawn(p)), p.index());
                let v = draw_value(d, p.kind(), &mut r);
                let bad = match (&v, p.kind()) {
                    (Value::Real(x), Kind::Real { strict: true }) => !(*x > 0.0),
                    (Value::Real(x), Kind::Real { strict: false }) => !(*x >= 0.0),
                    (Value::Real(x), Kind::UnitInterval) => !(0.0..1.0).contains(x),
                    _ => false,
                };
                if bad {
                    return Err(format!("drawn {} = {v} is out of its domain", p.name()));
                }
                drawn[p.index()] = Some(v);
            }
        }
    }
    let get = |p: Param| known[p.index()].or(drawn[p.index()].as_ref());
    // The parser gives each parameter a value of its kind (and its default where it has one); a
    // value of another type is a defect, reported as the run's status, never read as a number.
    let typed = |p: Param, v: Option<&Value>, x: Option<f64>| match (v, x) {
        (Some(_), None) => Err(format!("{} has a value of the wrong type", p.name())),
        (_, x) => Ok(x),
    };
    let real = |p: Param| typed(p, get(p), get(p).and_then(Value::real));
    let need = |p: Param| real(p)?.ok_or_else(|| format!("no {}", p.name()));
    let maneuver = get(Param::Maneuver)
        .and_then(Value::maneuver)
        .ok_or("no maneuver")?;
    let vector = |p: Param| -> Result<Vec3, String> {
        get(p)
            .and_then(Value::vector)
            .ok_or_else(|| format!("no vector {}", p.name()))
    };
    let count = |p: Param| get(p).and_then(Value::count);
    let impulses = count(Param::Impulses).unwrap_or(0);
    if impulses < maneuver.min_impulses() as u64 || impulses > u32::MAX as u64 {
        return Err(format!(
            "impulses = {impulses} is too few for {}",
            maneuver.name()
        ));
    }
    let orbit = TargetOrbit {
        altitude_km: need(Param::AltitudeKm)?,
        eccentricity: need(Param::Eccentricity)?,
        inclination_deg: need(Param::InclinationDeg)?,
        raan_deg: need(Param::RaanDeg)?,
        arg_periapsis_deg: need(Param::ArgPeriapsisDeg)?,
        arg_latitude_deg: need(Param::ArgLatitudeDeg)?,
    };
    Ok(RunSpec {
        maneuver,
        orbit,
        shape: if maneuver.is_circumnavigation() {
            Shape::Circle {
                size_km: need(Param::SizeKm)?,
                revolutions: count(Param::Revolutions).ok_or("no revolutions")? as u32,
            }
        } else {
            Shape::Intercept {
                start_km: vector(Param::StartKm)?,
                goal_km: vector(Param::GoalKm)?,
                span_s: need(Param::SpanS)?,
            }
        },
        impulses: impulses as u32,
        truth: get(Param::Truth)
            .and_then(Value::truth)
            .ok_or("no truth model")?,
        guidance: get(Param::Guidance)
            .and_then(Value::guidance)
            .ok_or("no guidance model")?,
        ballistic_chaser_m2_kg: need(Param::BallisticChaserM2Kg)?,
        ballistic_target_m2_kg: need(Param::BallisticTargetM2Kg)?,
        sigmas: Sigmas {
            initial_position_m: need(Param::InitialPositionM)?,
            initial_velocity_mps: need(Param::InitialVelocityMps)?,
            burn_magnitude: need(Param::BurnMagnitude)?,
            burn_magnitude_fixed_mps: need(Param::BurnMagnitudeFixedMps)?,
            burn_pointing_deg: need(Param::BurnPointingDeg)?,
            burn_pointing_fixed_mps: need(Param::BurnPointingFixedMps)?,
            nav_position_m: need(Param::NavPositionM)?,
            nav_velocity_mps: need(Param::NavVelocityMps)?,
        },
    })
}

/// What a target's track is computed for: its truth, orbit and body, and the plan's burn times.
type TrackKey = (TruthModel, TargetOrbit, f64, Vec<f64>);

thread_local! {
    /// The last target track this thread computed: the runs of a cell (and the cells of a size grid)
    /// share it where nothing about the target is drawn.
    static TRACK: std::cell::RefCell<Option<(TrackKey, Arc<TargetTrack>)>> =
        const { std::cell::RefCell::new(None) };
}

/// The target's track for the run's plan, from this thread's last one where it is the same.
fn target_track(spec: &RunSpec, plan: &Plan, pair: &Pair, first_step_s: f64) -> Arc<TargetTrack> {
    let ends = || plan.schedule().map(|(t, _)| t);
    TRACK.with_borrow_mut(|last| {
        // Compared with the plan's burn times as they come: a run that finds its track allocates nothing.
        if let Some(((truth, orbit, b, times), track)) = last.as_ref() {
            let same =
                (*truth, *orbit, *b) == (spec.truth, spec.orbit, spec.ballistic_target_m2_kg);
            if same && times.iter().copied().eq(ends()) {
                return track.clone();
            }
        }
        let times: Vec<f64> = ends().collect();
        let track = Arc::new(TargetTrack::build(
            pair,
            spec.orbit.initial_state(),
            &times,
            first_step_s,
        ));
        let key = (spec.truth, spec.orbit, spec.ballistic_target_m2_kg, times);
        *last = Some((key, track.clone()));
        track
    })
}

/// Whether every run of the scenario's cells flies the same target over the same burn times, so
/// that numerical truths integrate the target once (a cell's runs then differ only in their chasers).
pub fn target_is_shared(sc: &Scenario) -> bool {
    use Param as P;
    let fixed = [
        P::Maneuver,
        P::Truth,
        P::AltitudeKm,
        P::Eccentricity,
        P::InclinationDeg,
        P::RaanDeg,
        P::ArgPeriapsisDeg,
        P::ArgLatitudeDeg,
        P::BallisticTargetM2Kg,
        P::Revolutions,
        P::SpanS,
        P::Impulses,
    ];
    fixed
        .iter()
        .all(|p| !matches!(sc.specs[p.index()], Some(crate::manifest::Spec::Drawn(_))))
}

thread_local! {
    static YA_GUIDANCE: std::cell::RefCell<Option<LinearGuidance<rpod_physics::linear::Ya>>> =
        const { std::cell::RefCell::new(None) };
}

/// Flies the plan in `truth` with the run's guidance model.
#[inline(always)]
fn fly_guided<T: maneuver::Truth, P: maneuver::Perturb>(
    spec: &RunSpec,
    plan: &Plan,
    n: f64,
    truth: &mut T,
    perturb: &mut P,
) -> Result<maneuver::Flight, maneuver::Failure> {
    match spec.guidance {
        GuidanceModel::Cw => maneuver::fly(plan, n, truth, perturb),
        GuidanceModel::Ss => {
            let mut g = LinearGuidance::new(spec.ss_model());
            maneuver::fly_with(plan, &mut g, truth, perturb)
        }
        GuidanceModel::Ya => YA_GUIDANCE.with(|g| {
            // Kept by the thread: the runs of a cell about one orbit share their legs' matrices.
            let mut g = g.borrow_mut();
            let m = spec.ya_model();
            if g.as_ref().is_none_or(|g| *g.model() != m) {
                *g = Some(LinearGuidance::new(m));
            }
            maneuver::fly_with(plan, g.as_mut().expect("set above"), truth, perturb)
        }),
        GuidanceModel::Exact => maneuver::fly_with(plan, &mut ExactGuidance, truth, perturb),
    }
}

#[inline(always)]
fn fly_truth<P: maneuver::Perturb>(
    spec: &RunSpec,
    plan: &Plan,
    n: f64,
    share_target: bool,
    perturb: &mut P,
) -> Result<maneuver::Flight, maneuver::Failure> {
    match spec.truth {
        TruthModel::TwoBody if spec.orbit.is_circular_equatorial() => {
            let r = orbit_radius_km(spec.orbit.altitude_km);
            let mut t = TwoBody::new(CircularTarget::new(r));
            fly_guided(spec, plan, n, &mut t, perturb)
        }
        TruthModel::TwoBody => {
            let mut t = Kepler::new(spec.orbit.initial_state());
            fly_guided(spec, plan, n, &mut t, perturb)
        }
        TruthModel::Numerical { gravity, drag } => {
            let pair = Pair::earth(
                ForceModel::earth(gravity, drag),
                Body {
                    ballistic_m2_kg: spec.ballistic_target_m2_kg,
                },
                Body {
                    ballistic_m2_kg: spec.ballistic_chaser_m2_kg,
                },
            );
            let target0 = spec.orbit.initial_state();
            let mut t = Perturbed::new(pair, target0);
            if share_target {
                let track = target_track(spec, plan, &pair, t.first_step_s());
                t = t.with_track(track);
            }
            fly_guided(spec, plan, n, &mut t, perturb)
        }
        TruthModel::Cw => fly_guided(spec, plan, n, &mut Linear::new(n), perturb),
    }
}

/// A cached ideal flight: what it was computed for, and its Δv (km/s) or why it failed.
type Cached<K> = std::cell::Cell<Option<(K, Result<f64, maneuver::Failure>)>>;

/// A circle's ideal cost per unit n b: (maneuver, burns, revolutions) and the cost or the failure.
type CircleCost = ((ManeuverKind, u32, u32), Result<f64, maneuver::Failure>);

/// Circle costs a thread keeps (a sweep has a few impulse counts; past this many, start afresh).
const CIRCLES_KEPT: usize = 64;

thread_local! {
    /// The last ideal flight this thread computed: the runs of a cell share it unless the plan is drawn.
    static IDEAL: Cached<RunSpec> = const { std::cell::Cell::new(None) };
    /// Circles' ideal costs in units of n b, by (maneuver, burns, revolutions): CW dynamics are linear
    /// and scale-free, so the cost of a circle is n b times a number that depends on nothing else.
    /// Several are kept, for sweeps that draw the impulse count run by run.
    static CIRCLES: std::cell::RefCell<Vec<CircleCost>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Δv (km/s) of the run's plan flown with its guidance model's own dynamics as truth and no
/// dispersion: CW's, SS's or YA's linear dynamics, or for exact guidance the truth itself.
#[inline(always)]
fn ideal_dv_kmps(spec: &RunSpec, plan: &Plan, n: f64) -> Result<f64, maneuver::Failure> {
    if spec.guidance != GuidanceModel::Cw {
        return other_ideal_dv_kmps(spec, plan, n);
    }
    if let Plan::Circle {
        kind,
        size_km,
        impulses,
        revolutions,
        ..
    } = *plan
    {
        let key = (kind, impulses, revolutions);
        let known = CIRCLES.with_borrow(|c| c.iter().find(|(k, _)| *k == key).map(|(_, v)| *v));
        let unit = match known {
            Some(v) => v,
            None => {
                let p = Plan::Circle {
                    kind,
                    size_km: 1.0,
                    n_rad_s: 1.0,
                    impulses,
                    revolutions,
                };
                let v = maneuver::fly(&p, 1.0, &mut Linear::new(1.0), &mut Nominal)
                    .map(|f| f.dv_total_kmps);
                CIRCLES.with_borrow_mut(|c| {
                    if c.len() == CIRCLES_KEPT {
                        c.clear();
                    }
                    c.push((key, v));
                });
                v
            }
        };
        return unit.map(|u| u * n * size_km);
    }
    if let Some(v) = maneuver::intercept_ideal_kmps(plan, n) {
        return v;
    }
    let key = RunSpec {
        sigmas: Sigmas::default(),
        truth: TruthModel::TwoBody,
        ..*spec
    };
    if let Some((k, v)) = IDEAL.get() {
        if k == key {
            return v;
        }
    }
    let v = maneuver::fly(plan, n, &mut Linear::new(n), &mut Nominal).map(|f| f.dv_total_kmps);
    IDEAL.set(Some((key, v)));
    v
}

/// [`ideal_dv_kmps`] for the guidance models other than CW, kept per thread for the runs of a cell.
fn other_ideal_dv_kmps(spec: &RunSpec, plan: &Plan, n: f64) -> Result<f64, maneuver::Failure> {
    let key = RunSpec {
        sigmas: Sigmas::default(),
        truth: match spec.guidance {
            GuidanceModel::Exact => spec.truth,
            _ => TruthModel::TwoBody,
        },
        ..*spec
    };
    if let Some((k, v)) = IDEAL.get() {
        if k == key {
            return v;
        }
    }
    let v = match spec.guidance {
        GuidanceModel::Ss => {
            let m = spec.ss_model();
            let mut g = LinearGuidance::new(m);
            maneuver::fly_with(plan, &mut g, &mut Linear::of(m), &mut Nominal)
        }
        GuidanceModel::Ya => {
            let m = spec.ya_model();
            let mut g = LinearGuidance::new(m);
            maneuver::fly_with(plan, &mut g, &mut Linear::of(m), &mut Nominal)
        }
        _ => fly_truth(&key, plan, n, false, &mut Nominal),
    }
    .map(|f| f.dv_total_kmps);
    IDEAL.set(Some((key, v)));
    v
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
}

/// Flies a run again from its seed, recording every burn: its true and estimated state and its
/// commanded and executed Δv. Gives the same flight as [`simulate`], bit for bit.
pub fn replay(
    sc: &Scenario,
    at: &RunLocation,
    run: u64,
    master_seed: u64,
) -> Result<Replay, String> {
    let row = blank_row(sc, RunIds::at(at, run), &seeds::RunSeeds::new(master_seed));
    let (local_cell, seed) = (at.local_cell, row.streams);
    let spec = resolve(sc, local_cell, seed)?;
    let plan = spec.plan();
    let n = spec.mean_motion_rad_s();
    let share = target_is_shared(sc);
    if spec.sigmas.any() {
        let mut log = maneuver::Log::new(dispersion(&spec, seed));
        let outcome = fly_truth(&spec, &plan, n, share, &mut log);
        Ok(Replay {
            spec,
            burns: log.burns,
            outcome,
        })
    } else {
        let mut log = maneuver::Log::new(Nominal);
        let outcome = fly_truth(&spec, &plan, n, share, &mut log);
        Ok(Replay {
            spec,
            burns: log.burns,
            outcome,
        })
    }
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
fn prepare(rec: &mut RunRecord, sc: &Scenario, local_cell: u64) -> Option<Ready> {
    let spec = match resolve(sc, local_cell, rec.streams) {
        Ok(s) => s,
        Err(why) => {
            rec.status = Status::InvalidDraw;
            rec.status_detail = Some(why);
            return None;
        }
    };
    rec.spec = Some(spec);
    let plan = spec.plan();
    let n = spec.mean_motion_rad_s();
    rec.burns = Some(plan.burn_count() as u32);
    // An undispersed exact-guided run is its own ideal: it is filled in from the flight.
    let own_ideal = spec.guidance == GuidanceModel::Exact && !spec.sigmas.any();
    if !own_ideal {
        match ideal_dv_kmps(&spec, &plan, n) {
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
        share_target: matches!(spec.truth, TruthModel::Numerical { .. }) && target_is_shared(sc),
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

/// Flies a ready run alone.
#[inline(always)]
fn fly_ready(rec: &mut RunRecord, r: &Ready, record_burns: bool) {
    let Ready {
        spec,
        plan,
        n,
        share_target: share,
    } = *r;
    let seed = rec.streams;
    let outcome = if spec.sigmas.any() {
        let (out, d) = if record_burns {
            let mut log = maneuver::Log::new(dispersion(&spec, seed));
            let out = fly_truth(&spec, &plan, n, share, &mut log);
            rec.burn_lists = Some(BurnLists::from_log(&log.burns));
            (out, log.inner)
        } else {
            let mut d = dispersion(&spec, seed);
            (fly_truth(&spec, &plan, n, share, &mut d), d)
        };
        record_dispersion(rec, &spec, &d);
        out
    } else if record_burns {
        let mut log = maneuver::Log::new(Nominal);
        let out = fly_truth(&spec, &plan, n, share, &mut log);
        rec.burn_lists = Some(BurnLists::from_log(&log.burns));
        out
    } else {
        fly_truth(&spec, &plan, n, share, &mut Nominal)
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
    if let Some(r) = prepare(&mut rec, sc, local_cell) {
        fly_ready(&mut rec, &r, record_burns);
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

/// The rows of several runs, in order, as [`simulate`] gives each. On
/// x86-64 cores with AVX2 and FMA the flights are compiled for them (VEX encoding, no fused
/// multiply-adds: the arithmetic, and so every bit, is the same as the portable build's).
pub fn simulate_many(runs: &[RunJob<'_>], master_seed: u64, record_burns: bool) -> Vec<RunRecord> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the features are present on this core.
        return unsafe { simulate_many_avx2(runs, master_seed, record_burns) };
    }
    simulate_many_portable(runs, master_seed, record_burns)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
fn simulate_many_avx2(runs: &[RunJob<'_>], master_seed: u64, record_burns: bool) -> Vec<RunRecord> {
    simulate_many_portable(runs, master_seed, record_burns)
}

/// Runs that can fly side by side ([`maneuver::lanes`]) do, [`LANES`] at a time: dispersed two-body
/// runs without burn lists, grouped by burn count. A plain loop, not an iterator closure: a closure
/// would be compiled once, outside the caller's target features.
#[inline(always)]
fn simulate_many_portable(
    runs: &[RunJob<'_>],
    master_seed: u64,
    record_burns: bool,
) -> Vec<RunRecord> {
    let mut rows = Vec::with_capacity(runs.len());
    let mut waiting: Vec<(usize, Ready)> = Vec::new();
    let run_seeds = seeds::RunSeeds::new(master_seed);
    for job in runs {
        // Built where it stays, not built and then moved in.
        rows.push(blank_row(job.scenario, job.ids, &run_seeds));
        let i = rows.len() - 1;
        let rec = &mut rows[i];
        if let Some(r) = prepare(rec, job.scenario, job.local_cell) {
            if !record_burns && r.spec.is_closed_form_two_body() && r.spec.sigmas.any() {
                waiting.push((i, r));
            } else {
                fly_ready(rec, &r, record_burns);
            }
        }
    }
    // Stable: within a burn count, run order (each lane's flight is its own, whatever its group).
    waiting.sort_by_key(|(_, r)| r.plan.burn_count());
    for same in waiting.chunk_by(|a, b| a.1.plan.burn_count() == b.1.plan.burn_count()) {
        for group in same.chunks(LANES) {
            fly_side_by_side(&mut rows, group);
        }
    }
    rows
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
