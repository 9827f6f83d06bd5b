//! What one run is and what it produced: the values it flew with ([`RunSpec`]), its place in the
//! sweep ([`RunIds`]), how it ended ([`Status`]) and its row of `runs` ([`RunRecord`]).
//!
//! This is the layer the sweep fills in and the dataset writes out; it imports only the physics,
//! the maneuvers and the manifest below it.

use crate::manifest::{Role, RunLocation, Source, Zone};
use rpod_physics::maneuver::watch::{Corridor, SpeedLimit};
use rpod_physics::maneuver::{
    self, Aborts, Closest, CrossTrack, ManeuverKind, NavSpec, NavTally, Plan, Sigmas, Zones,
};
pub use rpod_physics::models::{GuidanceModel, TargetOrbit, TruthModel};
use rpod_physics::nav::{FilterKind, Sensor, SensorKind};
use rpod_physics::{HillState, Vec3};

/// Everything one run flies with, resolved from its cell and its draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSpec {
    /// What the run flies.
    pub maneuver: ManeuverKind,
    /// The target's orbit.
    pub orbit: TargetOrbit,
    /// The path's numbers: a circle's or an intercept's.
    pub shape: Shape,
    /// Burns a revolution (circles) or re-targeting burns (intercepts).
    pub impulses: u32,
    /// The world the plan is flown in.
    pub truth: TruthModel,
    /// How each burn is aimed.
    pub guidance: GuidanceModel,
    /// The chaser's ballistic coefficient (m²/kg), where drag acts.
    pub ballistic_chaser_m2_kg: f64,
    /// The target's ballistic coefficient (m²/kg), where drag acts.
    pub ballistic_target_m2_kg: f64,
    /// The 1-sigma errors drawn in flight.
    pub sigmas: Sigmas,
    /// The far world's: the epoch and the radiation pressure coefficients, where they act.
    pub far: FarSpec,
}

/// What a run of the far world flies with beyond its truth's terms.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FarSpec {
    /// Its t = 0, where its scenario has one.
    pub epoch: Option<crate::manifest::Epoch>,
    /// The file its Sun and Moon come from (the analytic series where `None`).
    pub ephemeris: Option<&'static crate::ephemeris::SpkFile>,
    /// The chaser's Cr·A/m (m²/kg), where radiation pressure acts.
    pub srp_chaser_m2_kg: f64,
    /// The target's Cr·A/m (m²/kg), where radiation pressure acts.
    pub srp_target_m2_kg: f64,
}

/// A run's safety watch as the manifest gives it (metres, degrees); `None` where not set.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SafetySpec {
    /// The keep-out sphere's radius.
    pub keep_out_m: Option<f64>,
    /// The keep-out ellipsoid's semi-axes along the Hill axes.
    pub ellipsoid_m: Option<Vec3>,
    /// The corridor: its axis (any length), half-angle and range.
    pub corridor: Option<(Vec3, f64, f64)>,
    /// The speed limit's v0 (m/s) and k.
    pub speed_limit: Option<(f64, f64)>,
    /// Each abort drift, in the target's revolutions (0: none).
    pub abort_revs: f64,
}

/// A run's sensor and filter as the manifest gives them (metres, degrees, seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavigationSpec {
    /// The filter.
    pub filter: FilterKind,
    /// The sensor.
    pub sensor: SensorKind,
    /// One measurement every this many seconds.
    pub rate_s: f64,
    /// `position`: noise per axis.
    pub position_sigma_m: f64,
    /// `range-angles`: the range noise's fixed part.
    pub range_sigma_m: f64,
    /// And its part proportional to the range.
    pub range_sigma_frac: f64,
    /// The angles' noise.
    pub angle_sigma_deg: f64,
    /// The angles' Gauss–Markov bias (1σ).
    pub angle_bias_deg: f64,
    /// Its correlation time.
    pub bias_tau_s: f64,
    /// The filter's white acceleration noise (m/s²/√Hz).
    pub process_noise_mps2: f64,
    /// No measurement beyond this range.
    pub max_range_km: f64,
}

impl NavigationSpec {
    /// The physics' form (km, rad).
    pub fn nav_spec(&self) -> NavSpec {
        let angle = self.angle_sigma_deg.to_radians();
        NavSpec {
            sensor: match self.sensor {
                SensorKind::Position => Sensor::Position {
                    sigma_km: self.position_sigma_m * 1e-3,
                },
                SensorKind::RangeAngles => Sensor::RangeAngles {
                    range_sigma_km: self.range_sigma_m * 1e-3,
                    range_sigma_frac: self.range_sigma_frac,
                    angle_sigma_rad: angle,
                },
                SensorKind::Angles => Sensor::Angles {
                    angle_sigma_rad: angle,
                },
            },
            rate_s: self.rate_s,
            angle_bias_rad: match self.sensor {
                SensorKind::Position => 0.0,
                _ => self.angle_bias_deg.to_radians(),
            },
            bias_tau_s: self.bias_tau_s,
            process_noise_kmps2: self.process_noise_mps2 * 1e-3,
            max_range_km: self.max_range_km,
        }
    }
}

/// A navigated run's sensor and filter and what they did (out of line, as [`Watched`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Navigated {
    /// The sensor and filter.
    pub spec: NavigationSpec,
    /// What the filter tallied, where the run was flown.
    pub tally: Option<NavTally>,
}

impl SafetySpec {
    /// The zones in the watch's units (km, radians), about a target of mean motion `n_rad_s`.
    pub fn zones(&self, n_rad_s: f64) -> Zones {
        Zones {
            sphere_km: self.keep_out_m.map(|m| m * 1e-3),
            ellipsoid_km: self.ellipsoid_m.map(|a| a * 1e-3),
            corridor: self.corridor.map(|(axis, angle_deg, range_m)| Corridor {
                axis: axis.unit(),
                half_angle_rad: angle_deg.to_radians(),
                range_km: range_m * 1e-3,
            }),
            speed: self.speed_limit.map(|(v0, k)| SpeedLimit {
                v0_kmps: v0 * 1e-3,
                k,
                n_rad_s,
            }),
        }
    }
}

impl RunSpec {
    /// The target's mean motion, rad/s.
    pub fn mean_motion_rad_s(&self) -> f64 {
        self.orbit.mean_motion_rad_s()
    }

    /// Whether the run is CW-guided two-body truth about the circular equatorial target, which is
    /// flown in closed form (and, dispersed, side by side).
    pub fn is_closed_form_two_body(&self) -> bool {
        self.truth == TruthModel::TwoBody
            && self.orbit.is_circular_equatorial()
            && self.guidance == GuidanceModel::Cw
    }

    /// Schweighart–Sedwick's model about the target (r = a, i its inclination).
    pub fn ss_model(&self) -> rpod_physics::linear::Ss {
        rpod_physics::linear::Ss::new(
            self.mean_motion_rad_s(),
            self.orbit.semi_major_axis_km(),
            self.orbit.inclination_deg,
        )
    }

    /// Yamanaka–Ankersen's model about the target's osculating orbit at t = 0.
    pub fn ya_model(&self) -> rpod_physics::linear::Ya {
        let el = self.orbit.elements();
        rpod_physics::linear::Ya::new(el.a_km, el.e, el.true_anomaly_rad)
    }

    /// The dynamics a navigation filter propagates with: the guidance model's (CW's for `exact`).
    pub fn filter_dynamics(&self) -> rpod_physics::maneuver::navigated::FilterDynamics {
        use rpod_physics::maneuver::navigated::FilterDynamics;
        match self.guidance {
            GuidanceModel::Ss => FilterDynamics::Ss(self.ss_model()),
            GuidanceModel::Ya => FilterDynamics::Ya(self.ya_model()),
            GuidanceModel::Cw | GuidanceModel::Exact => {
                FilterDynamics::Cw(rpod_physics::linear::Cw {
                    n_rad_s: self.mean_motion_rad_s(),
                })
            }
        }
    }

    /// The plan the run flies (the CW waypoints and burn times).
    pub fn plan(&self) -> Plan {
        let n = self.mean_motion_rad_s();
        match self.shape {
            Shape::Circle {
                size_km,
                revolutions,
                cross_track,
            } => Plan::circle(self.maneuver, size_km, n, self.impulses, revolutions)
                .with_cross_track(cross_track.cross_track()),
            Shape::Intercept {
                start_km,
                goal_km,
                span_s,
            } => Plan::Intercept {
                kind: self.maneuver,
                start_km,
                goal_km,
                span_s,
                impulses: self.impulses,
            },
        }
    }
}

/// A run's path: a circumnavigation's size and revolutions, or an intercept's start, goal and span.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// An NMC or forced circle.
    Circle {
        /// Its radial semi-axis.
        size_km: f64,
        /// Revolutions flown.
        revolutions: u32,
        /// An NMC's cross-track motion (amplitude 0: none).
        cross_track: CrossTrackSpec,
    },
    /// A CW or straight-line intercept.
    Intercept {
        /// The start, at rest in the Hill frame.
        start_km: Vec3,
        /// The goal, Hill frame.
        goal_km: Vec3,
        /// The time to reach it.
        span_s: f64,
    },
}

/// An NMC's cross-track motion as the manifest gives it: c sin(nt + φ).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CrossTrackSpec {
    /// c (`cross_track_km`).
    pub amplitude_km: f64,
    /// φ (`cross_track_phase_deg`).
    pub phase_deg: f64,
}

impl CrossTrackSpec {
    /// The plan's cross-track motion; `None` without one.
    pub fn cross_track(&self) -> Option<CrossTrack> {
        CrossTrack::new(self.amplitude_km, self.phase_deg.to_radians())
    }
}

impl Shape {
    /// A circle's size.
    pub fn size_km(&self) -> Option<f64> {
        match *self {
            Shape::Circle { size_km, .. } => Some(size_km),
            Shape::Intercept { .. } => None,
        }
    }
    /// A circle's revolutions.
    pub fn revolutions(&self) -> Option<u32> {
        match *self {
            Shape::Circle { revolutions, .. } => Some(revolutions),
            Shape::Intercept { .. } => None,
        }
    }
    /// An intercept's start.
    pub fn start_km(&self) -> Option<Vec3> {
        match *self {
            Shape::Intercept { start_km, .. } => Some(start_km),
            Shape::Circle { .. } => None,
        }
    }
    /// An intercept's goal.
    pub fn goal_km(&self) -> Option<Vec3> {
        match *self {
            Shape::Intercept { goal_km, .. } => Some(goal_km),
            Shape::Circle { .. } => None,
        }
    }
    /// An intercept's span.
    pub fn span_s(&self) -> Option<f64> {
        match *self {
            Shape::Intercept { span_s, .. } => Some(span_s),
            Shape::Circle { .. } => None,
        }
    }
}

/// Where a run sits in the sweep: its global index, its cell and scenario, and its sample in the cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunIds {
    /// The global run index (the `run` column).
    pub run: u64,
    /// The global cell index.
    pub cell: u32,
    /// The scenario's index in the manifest.
    pub scenario: u32,
    /// The run's sample number within its cell.
    pub sample: u64,
}

impl RunIds {
    /// The ids of global run `run`, located at `at`.
    pub fn at(at: &RunLocation, run: u64) -> RunIds {
        RunIds {
            run,
            cell: at.cell as u32,
            scenario: at.scenario as u32,
            sample: at.sample,
        }
    }
}

/// The seeds of a run's random streams, source by source. A run draws everything from its own seed,
/// but for a row of the error budget's design, whose swapped source draws from the B row's seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StreamSeeds {
    own: u64,
    other: u64,
    swapped: Option<Source>,
}

impl StreamSeeds {
    /// Every source from `seed`.
    pub fn single(seed: u64) -> StreamSeeds {
        StreamSeeds {
            own: seed,
            other: seed,
            swapped: None,
        }
    }

    /// The seeds of a design's row whose `source` draws from the B row's seed and every other
    /// source from the A row's.
    pub fn swapped(source: Source, a_seed: u64, b_seed: u64) -> StreamSeeds {
        StreamSeeds {
            own: a_seed,
            other: b_seed,
            swapped: Some(source),
        }
    }

    /// The seed `source` draws from.
    #[inline(always)]
    pub fn of(&self, source: Source) -> u64 {
        if self.swapped == Some(source) {
            self.other
        } else {
            self.own
        }
    }
}

/// How a run ended: the dataset's `status` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Flown to the end.
    Ok,
    /// A drawn value fell outside its parameter's domain; nothing was flown.
    InvalidDraw,
    /// The chaser passed below the Earth's surface.
    BelowSurface,
    /// The truth's propagation failed.
    PropagationFailed,
    /// The guidance model had no solution (a singular transfer).
    GuidanceSingular,
    /// A burn or state was not finite.
    NonFinite,
}

impl Status {
    /// Every status, in the order the docs list them.
    pub const ALL: [Status; 6] = [
        Status::Ok,
        Status::InvalidDraw,
        Status::BelowSurface,
        Status::PropagationFailed,
        Status::GuidanceSingular,
        Status::NonFinite,
    ];

    /// The text written to the dataset.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::InvalidDraw => "invalid-draw",
            Status::BelowSurface => "below-surface",
            Status::PropagationFailed => "propagation-failed",
            Status::GuidanceSingular => "guidance-singular",
            Status::NonFinite => "non-finite",
        }
    }

    /// The status of a flight that stopped so.
    pub fn of(failure: &maneuver::Failure) -> Status {
        match failure {
            maneuver::Failure::BelowSurface { .. } => Status::BelowSurface,
            maneuver::Failure::Propagation { .. } => Status::PropagationFailed,
            maneuver::Failure::Guidance { .. } => Status::GuidanceSingular,
            maneuver::Failure::NonFinite { .. } => Status::NonFinite,
            maneuver::Failure::Integration { .. } => Status::PropagationFailed,
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One row of `runs`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    /// Where the run sits in the sweep.
    pub ids: RunIds,
    /// The run's own seed (from the master seed and its index).
    pub seed: u64,
    /// The seeds its random streams draw from (its own seed, but in the error budget's design).
    pub streams: StreamSeeds,
    /// Its base sample and role in the error budget's design, where the scenario has one.
    pub design: Option<(u64, Role)>,
    /// `None` when a drawn value was out of its domain (see `status_detail`).
    pub spec: Option<RunSpec>,
    /// The drawn initial state error, in the Hill frame (km, km/s), where initial errors are dispersed.
    pub initial_error: Option<HillState>,
    /// Burns the plan makes.
    pub burns: Option<u32>,
    /// Sum of the executed burns' magnitudes.
    pub dv_total_mps: Option<f64>,
    /// The largest executed burn.
    pub dv_max_mps: Option<f64>,
    /// The plan flown in CW dynamics without dispersion.
    pub dv_ideal_mps: Option<f64>,
    /// The true position error at the final waypoint.
    pub miss_m: Option<f64>,
    /// Sum over the burns of |executed − commanded|, where execution errors are dispersed.
    pub burn_error_mps: Option<f64>,
    /// RMS over the burns of the navigation position error.
    pub nav_position_rms_m: Option<f64>,
    /// RMS over the burns of the navigation velocity error.
    pub nav_velocity_rms_mps: Option<f64>,
    /// How the run ended.
    pub status: Status,
    /// Why it failed, in words.
    pub status_detail: Option<String>,
    /// Every burn's Δv and draws, where the manifest asks for them (`record_burns`).
    pub burn_lists: Option<Box<BurnLists>>,
    /// The flight's watch and what it found, where its scenario has a safety table.
    pub safety: Option<Box<Watched>>,
    /// The run's navigation filter and what it tallied, where its scenario has a navigation table.
    pub navigation: Option<Box<Navigated>>,
}

/// A watched run's safety watch and what it found (kept out of line: most runs are not watched, and
/// a run's row stays small).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Watched {
    /// What the flight is watched for.
    pub spec: SafetySpec,
    /// What the watch found, where the run was flown to the end.
    pub found: Option<SafetyRow>,
}

/// What a watched flight found: its own closest approach and zones, and its abort drifts' where
/// it drifts from its burns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyRow {
    /// The flight's coasts.
    pub flight: Closest,
    /// The abort drifts, where the scenario asks for them.
    pub aborts: Option<Aborts>,
}

/// One run's burns as list columns: Δv magnitudes (one a burn) and Hill-axis error vectors (x, y, z a burn).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BurnLists {
    /// Each executed burn's magnitude.
    pub dv_mps: Vec<f64>,
    /// Each burn's navigation position error (estimate − truth), x, y, z.
    pub nav_position_m: Vec<f64>,
    /// Each burn's navigation velocity error (estimate − truth), x, y, z.
    pub nav_velocity_mps: Vec<f64>,
    /// Each burn's execution error (executed − commanded), x, y, z.
    pub execution_error_mps: Vec<f64>,
    /// Each burn's abort drift's least range (m), where the flight drifts from its burns.
    pub abort_range_min_m: Vec<f64>,
    /// The navigation filter's 3σ of the position at each burn, x, y, z (m), where it has one.
    pub nav_sigma3_position_m: Vec<f64>,
    /// Its 3σ of the velocity, x, y, z (m/s).
    pub nav_sigma3_velocity_mps: Vec<f64>,
}

impl BurnLists {
    /// The lists of a flight's burn log.
    pub fn from_log(burns: &[maneuver::BurnLog]) -> Box<BurnLists> {
        let mut l = BurnLists::default();
        for b in burns {
            l.dv_mps.push(b.executed_kmps.norm() * 1e3);
            l.nav_position_m
                .extend(((b.estimate.rho_km - b.truth.rho_km) * 1e3).to_array());
            l.nav_velocity_mps
                .extend(((b.estimate.rhodot_kmps - b.truth.rhodot_kmps) * 1e3).to_array());
            l.execution_error_mps
                .extend(((b.executed_kmps - b.commanded_kmps) * 1e3).to_array());
        }
        Box::new(l)
    }

    /// The filter's 3σ at each burn, from its burn estimates.
    pub fn with_filter(
        mut self: Box<Self>,
        burns: &[maneuver::navigated::BurnEstimate],
    ) -> Box<Self> {
        for b in burns {
            self.nav_sigma3_position_m
                .extend((b.sigma_km * 3e3).to_array());
            self.nav_sigma3_velocity_mps
                .extend((b.sigma_kmps * 3e3).to_array());
        }
        self
    }
}

impl RunRecord {
    /// A row with only its identity filled in, `ok` until something says otherwise.
    pub fn blank(ids: RunIds, seed: u64) -> RunRecord {
        RunRecord {
            ids,
            seed,
            streams: StreamSeeds::single(seed),
            design: None,
            spec: None,
            initial_error: None,
            burns: None,
            dv_total_mps: None,
            dv_max_mps: None,
            dv_ideal_mps: None,
            miss_m: None,
            burn_error_mps: None,
            nav_position_rms_m: None,
            nav_velocity_rms_mps: None,
            status: Status::Ok,
            status_detail: None,
            burn_lists: None,
            safety: None,
            navigation: None,
        }
    }

    /// `dv_total_mps − dv_ideal_mps`: what the model mismatch cost.
    pub fn dv_mismatch_mps(&self) -> Option<f64> {
        Some(self.dv_total_mps? - self.dv_ideal_mps?)
    }

    /// Whether the run broke `zone` (`None` where it does not have the zone, or was not flown).
    pub fn violation(&self, zone: Zone) -> Option<bool> {
        let w = self.safety.as_ref()?;
        let (s, row) = (w.spec, w.found?);
        let (has, broke) = match zone {
            Zone::KeepOut => (s.keep_out_m.is_some(), row.flight.sphere),
            Zone::Ellipsoid => (s.ellipsoid_m.is_some(), row.flight.ellipsoid),
            Zone::Corridor => (s.corridor.is_some(), row.flight.corridor),
            Zone::Speed => (s.speed_limit.is_some(), row.flight.speed),
            Zone::Abort => (row.aborts.is_some(), row.aborts.is_some_and(|a| a.violated)),
        };
        has.then_some(broke)
    }

    /// Whether the run was flown to the end.
    pub fn ok(&self) -> bool {
        self.status == Status::Ok
    }
}
