//! What one compute thread keeps from run to run: the last ideal flight, circles' unit costs, the
//! last shared target track, YA's leg matrices and a circle's first steps. Each is reused only where
//! it is what the run would compute itself, bit for bit, so a run's row does not depend on which
//! runs a worker flew before it. A sweep's pool hands each batch of runs a worker ([`Workers`]).

use super::resolve::target_is_shared;
use crate::manifest::Scenario;
use crate::record::{GuidanceModel, RunSpec, Shape, TargetOrbit, TruthModel};
use rpod_physics::consts::orbit_radius_km;
use rpod_physics::far::{Ephemeris, FarWorld};
use rpod_physics::forces::{Body, ForceModel};
use rpod_physics::frames::CircularTarget;
use rpod_physics::linear::Ya;
use rpod_physics::maneuver::{
    self, CircleSteps, CwGuidance, ExactGuidance, Failure, Flight, Kepler, Linear, LinearGuidance,
    ManeuverKind, Nominal, Observer, Perturb, Perturbed, Plan, Sigmas, Truth, TwoBody, Unobserved,
};
use rpod_physics::pair::{Pair, TargetTrack};
use std::sync::{Arc, Mutex};

/// What a target's track is computed for: its truth, orbit and body (ballistic and radiation
/// pressure coefficients, the epoch and the ephemeris file), and the plan's burn times.
type TrackKey = (
    TruthModel,
    TargetOrbit,
    ([f64; 3], Option<&'static str>),
    Vec<f64>,
);

/// A circle's ideal cost per unit n b: (maneuver, burns, revolutions) and the cost or the failure.
type CircleCost = ((ManeuverKind, u32, u32), Result<f64, Failure>);

/// The revolutions past a plan's last burn the Sun's and the Moon's nodes are kept for (abort
/// drifts fly on past it; a later instant computes its nodes, the same values, more slowly).
const EPHEMERIS_MARGIN_PERIODS: f64 = 4.0;

/// Circle costs a worker keeps (a sweep has a few impulse counts; past this many, start afresh).
const CIRCLES_KEPT: usize = 64;

/// One compute thread's caches.
#[derive(Default)]
pub struct Worker {
    /// The last ideal flight computed: the runs of a cell share it unless the plan is drawn.
    ideal: Option<(RunSpec, Result<f64, Failure>)>,
    /// Circles' ideal costs in units of n b, by (maneuver, burns, revolutions): CW dynamics are linear
    /// and scale-free, so the cost of a circle is n b times a number that depends on nothing else.
    /// Several are kept, for sweeps that draw the impulse count run by run.
    circles: Vec<CircleCost>,
    /// The last target track computed: the runs of a cell (and the cells of a size grid) share it
    /// where nothing about the target is drawn.
    track: Option<(TrackKey, Arc<TargetTrack>)>,
    /// YA guidance about the last orbit: the runs of a cell share their legs' matrices.
    ya: Option<LinearGuidance<Ya>>,
    /// The last impulse count's circle steps: a sweep's runs come cell by cell.
    steps: Option<CircleSteps>,
    /// The Sun and the Moon from the last epoch flown (the same values whatever span it keeps).
    ephemeris: Option<Arc<Ephemeris>>,
}

/// The target's body for a track's key: what it shares with the other runs.
fn target_body_key(spec: &RunSpec) -> ([f64; 3], Option<&'static str>) {
    (
        [
            spec.ballistic_target_m2_kg,
            spec.far.srp_target_m2_kg,
            spec.far.epoch.map_or(0.0, |e| e.tt_s),
        ],
        spec.far.ephemeris.map(|f| f.path),
    )
}

impl Worker {
    /// The plan the run flies (the CW waypoints and burn times).
    #[inline(always)]
    pub fn plan(&mut self, spec: &RunSpec) -> Plan {
        let n = spec.mean_motion_rad_s();
        match spec.shape {
            Shape::Circle {
                size_km,
                revolutions,
                cross_track,
            } => Plan::Circle {
                kind: spec.maneuver,
                size_km,
                n_rad_s: n,
                impulses: spec.impulses,
                revolutions,
                steps: CircleSteps::for_impulses(&mut self.steps, spec.impulses),
                cross_track: cross_track.cross_track(),
            },
            Shape::Intercept { .. } => spec.plan(),
        }
    }

    /// The target's track for the run's plan, from this worker's last one where it is the same.
    fn target_track(
        &mut self,
        spec: &RunSpec,
        plan: &Plan,
        pair: &Pair,
        first_step_s: f64,
    ) -> Arc<TargetTrack> {
        let ends = || plan.schedule().map(|(t, _)| t);
        // Compared with the plan's burn times as they come: a run that finds its track allocates nothing.
        if let Some(((truth, orbit, b, times), track)) = self.track.as_ref() {
            let same = (*truth, *orbit, *b) == (spec.truth, spec.orbit, target_body_key(spec));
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
        let key = (spec.truth, spec.orbit, target_body_key(spec), times);
        self.track = Some((key, track.clone()));
        track
    }

    /// The Sun and the Moon from the run's epoch, nodes kept for at least `span_s`: this worker's
    /// last ones where they are of that epoch and long enough (a node is the same whoever computes it).
    fn ephemeris(&mut self, spec: &RunSpec, span_s: f64) -> Arc<Ephemeris> {
        let epoch_tt_s = spec.far.epoch.map_or(0.0, |e| e.tt_s);
        let source = spec.far.ephemeris.map(|f| f.states());
        if let Some(e) = &self.ephemeris {
            if e.epoch_tt_s == epoch_tt_s && e.is_of(source.as_ref()) && e.span_s() >= span_s {
                return e.clone();
            }
        }
        let e = Arc::new(Ephemeris::of(source, epoch_tt_s, span_s));
        self.ephemeris = Some(e.clone());
        e
    }

    /// The target and chaser of a run in a numerical truth, the Sun and the Moon (where it has
    /// them) from this worker's ephemeris; `None` for the other truths.
    pub fn pair(&mut self, spec: &RunSpec, plan: &Plan, n: f64) -> Option<Pair> {
        let TruthModel::Numerical { gravity, drag, far } = spec.truth else {
            return None;
        };
        let mut forces = ForceModel::earth(gravity, drag);
        if far.any() {
            let span_s = plan.schedule().last().map_or(0.0, |(t, _)| t)
                + EPHEMERIS_MARGIN_PERIODS * std::f64::consts::TAU / n;
            forces = forces.with_far(FarWorld {
                terms: far,
                ephemeris: self.ephemeris(spec, span_s),
            });
        }
        Some(pair_of(spec, forces))
    }

    /// Flies the plan in `truth` with the run's guidance model, showing `observer` the flight.
    #[inline(always)]
    fn fly_guided<T: Truth, P: Perturb, O: Observer>(
        &mut self,
        spec: &RunSpec,
        plan: &Plan,
        n: f64,
        truth: &mut T,
        perturb: &mut P,
        observer: &mut O,
    ) -> Result<Flight, Failure> {
        match spec.guidance {
            GuidanceModel::Cw => {
                let mut g = CwGuidance::new(n);
                maneuver::fly_observed(plan, &mut g, truth, perturb, observer)
            }
            GuidanceModel::Ss => {
                let mut g = LinearGuidance::new(spec.ss_model());
                maneuver::fly_observed(plan, &mut g, truth, perturb, observer)
            }
            GuidanceModel::Ya => {
                let m = spec.ya_model();
                if self.ya.as_ref().is_none_or(|g| *g.model() != m) {
                    self.ya = Some(LinearGuidance::new(m));
                }
                let g = self.ya.as_mut().expect("set above");
                maneuver::fly_observed(plan, g, truth, perturb, observer)
            }
            GuidanceModel::Exact => {
                maneuver::fly_observed(plan, &mut ExactGuidance, truth, perturb, observer)
            }
        }
    }

    /// Flies the plan in the run's truth with its guidance model; `share_target`: the target's track
    /// is shared by the scenario's runs ([`target_is_shared`]).
    #[inline(always)]
    pub fn fly_truth<P: Perturb>(
        &mut self,
        spec: &RunSpec,
        plan: &Plan,
        n: f64,
        share_target: bool,
        perturb: &mut P,
    ) -> Result<Flight, Failure> {
        self.fly_observed(spec, plan, n, share_target, perturb, &mut Unobserved)
    }

    /// [`Worker::fly_truth`], showing `observer` the flight.
    #[inline(always)]
    pub fn fly_observed<P: Perturb, O: Observer>(
        &mut self,
        spec: &RunSpec,
        plan: &Plan,
        n: f64,
        share_target: bool,
        perturb: &mut P,
        observer: &mut O,
    ) -> Result<Flight, Failure> {
        match spec.truth {
            TruthModel::TwoBody if spec.orbit.is_circular_equatorial() => {
                let r = orbit_radius_km(spec.orbit.altitude_km);
                let mut t = TwoBody::new(CircularTarget::new(r));
                self.fly_guided(spec, plan, n, &mut t, perturb, observer)
            }
            TruthModel::TwoBody => {
                let mut t = Kepler::new(spec.orbit.initial_state());
                self.fly_guided(spec, plan, n, &mut t, perturb, observer)
            }
            TruthModel::Numerical { far, .. } => {
                let pair = self.pair(spec, plan, n).expect("a numerical truth");
                let target0 = spec.orbit.initial_state();
                let mut t = Perturbed::new(pair.clone(), target0);
                // A watched flight integrates its coasts as pairs, to see them between steps; under
                // radiation pressure each body's steps resolve the penumbra its own way.
                if share_target && !O::WATCHES && !far.srp {
                    let track = self.target_track(spec, plan, &pair, t.first_step_s());
                    t = t.with_track(track);
                }
                self.fly_guided(spec, plan, n, &mut t, perturb, observer)
            }
            TruthModel::Cw => {
                self.fly_guided(spec, plan, n, &mut Linear::new(n), perturb, observer)
            }
        }
    }

    /// Δv (km/s) of the run's plan flown with its guidance model's own dynamics as truth and no
    /// dispersion: CW's, SS's or YA's linear dynamics, or for exact guidance the truth itself.
    #[inline(always)]
    pub fn ideal_dv_kmps(&mut self, spec: &RunSpec, plan: &Plan, n: f64) -> Result<f64, Failure> {
        if spec.guidance != GuidanceModel::Cw {
            return self.other_ideal_dv_kmps(spec, plan, n);
        }
        if let Plan::Circle {
            kind,
            size_km,
            impulses,
            revolutions,
            steps,
            cross_track: None,
            ..
        } = *plan
        {
            let key = (kind, impulses, revolutions);
            let known = self
                .circles
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| *v);
            let unit = match known {
                Some(v) => v,
                None => {
                    let p = Plan::Circle {
                        kind,
                        size_km: 1.0,
                        n_rad_s: 1.0,
                        impulses,
                        revolutions,
                        steps,
                        cross_track: None,
                    };
                    let v = maneuver::fly(&p, 1.0, &mut Linear::new(1.0), &mut Nominal)
                        .map(|f| f.dv_total_kmps);
                    if self.circles.len() == CIRCLES_KEPT {
                        self.circles.clear();
                    }
                    self.circles.push((key, v));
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
        if let Some((k, v)) = self.ideal {
            if k == key {
                return v;
            }
        }
        let v = maneuver::fly(plan, n, &mut Linear::new(n), &mut Nominal).map(|f| f.dv_total_kmps);
        self.ideal = Some((key, v));
        v
    }

    /// [`Worker::ideal_dv_kmps`] for the guidance models other than CW, kept for the runs of a cell.
    fn other_ideal_dv_kmps(&mut self, spec: &RunSpec, plan: &Plan, n: f64) -> Result<f64, Failure> {
        let key = RunSpec {
            sigmas: Sigmas::default(),
            truth: match spec.guidance {
                GuidanceModel::Exact => spec.truth,
                _ => TruthModel::TwoBody,
            },
            ..*spec
        };
        if let Some((k, v)) = self.ideal {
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
            _ => self.fly_truth(&key, plan, n, false, &mut Nominal),
        }
        .map(|f| f.dv_total_kmps);
        self.ideal = Some((key, v));
        v
    }

    /// Whether the run's target track may be shared with the other runs of its scenario (a
    /// watched flight, or one under radiation pressure, still flies as a pair: [`Worker::fly_observed`]).
    pub fn shares_target(spec: &RunSpec, sc: &Scenario) -> bool {
        matches!(spec.truth, TruthModel::Numerical { .. }) && target_is_shared(sc)
    }
}

/// The workers of a sweep's pool: a batch takes one, flies its runs, and gives it back, so that the
/// caches outlive the batch without living in a thread.
#[derive(Default)]
pub struct Workers {
    idle: Mutex<Vec<Worker>>,
}

impl Workers {
    /// Runs `f` with an idle worker (a new one where none is idle), then keeps the worker.
    pub fn with<R>(&self, f: impl FnOnce(&mut Worker) -> R) -> R {
        let taken = self.idle.lock().unwrap_or_else(|e| e.into_inner()).pop();
        let mut w = taken.unwrap_or_default();
        let out = f(&mut w);
        self.idle.lock().unwrap_or_else(|e| e.into_inner()).push(w);
        out
    }
}

/// The run's target and chaser under `forces`, each with its own body.
#[inline]
pub(super) fn pair_of(spec: &RunSpec, forces: ForceModel) -> Pair {
    Pair::earth(
        forces,
        Body {
            ballistic_m2_kg: spec.ballistic_target_m2_kg,
            srp_m2_kg: spec.far.srp_target_m2_kg,
        },
        Body {
            ballistic_m2_kg: spec.ballistic_chaser_m2_kg,
            srp_m2_kg: spec.far.srp_chaser_m2_kg,
        },
    )
}
