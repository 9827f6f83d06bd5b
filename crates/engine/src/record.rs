//! What one run is and what it produced: the values it flew with ([`RunSpec`]), its place in the
//! sweep ([`RunIds`]), how it ended ([`Status`]) and its row of `runs` ([`RunRecord`]).
//!
//! This is the layer the sweep fills in and the dataset writes out; it imports only the physics,
//! the maneuvers and the manifest below it.

use crate::manifest::{Role, RunLocation, Source};
use rpod_physics::consts::{MU_EARTH_KM3_S2, mean_motion_rad_s, orbit_radius_km};
use rpod_physics::elements::Elements;
use rpod_physics::forces::GravityModel;
use rpod_physics::maneuver::{self, ManeuverKind, Plan, Sigmas};
use rpod_physics::{HillState, InertialState, Vec3};

/// The world a run's plan is flown in (`truth`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TruthModel {
    /// Point-mass gravity on target and chaser, each propagated exactly (Kepler).
    TwoBody,
    /// CW dynamics themselves: the control with no model mismatch.
    Cw,
    /// Target and chaser integrated numerically through a force model.
    Numerical {
        /// The gravity field.
        gravity: GravityModel,
        /// Whether drag acts.
        drag: bool,
    },
}

impl TruthModel {
    /// The manifest's and the dataset's name of the model.
    pub fn name(self) -> &'static str {
        match self {
            TruthModel::TwoBody => "two-body",
            TruthModel::Cw => "cw",
            TruthModel::Numerical { gravity, drag } => match (gravity, drag) {
                (GravityModel::PointMass, false) => "two-body",
                (GravityModel::PointMass, true) => "two-body+drag",
                (GravityModel::J2, false) => "j2",
                (GravityModel::J2, true) => "j2+drag",
                (GravityModel::Zonal, false) => "zonal",
                (GravityModel::Zonal, true) => "zonal+drag",
            },
        }
    }

    /// The model of that name (`two-body` is the exact Kepler truth).
    pub fn parse(name: &str) -> Option<TruthModel> {
        let (gravity, drag) = match name.strip_suffix("+drag") {
            Some(g) => (g, true),
            None => (name, false),
        };
        let gravity = match gravity {
            "cw" if !drag => return Some(TruthModel::Cw),
            "two-body" if !drag => return Some(TruthModel::TwoBody),
            "two-body" => GravityModel::PointMass,
            "j2" => GravityModel::J2,
            "zonal" => GravityModel::Zonal,
            _ => return None,
        };
        Some(TruthModel::Numerical { gravity, drag })
    }
}

/// How each burn is aimed (`guidance`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GuidanceModel {
    /// Clohessy–Wiltshire's state-transition matrix.
    Cw,
    /// Schweighart–Sedwick's J2-linearized model.
    Ss,
    /// Yamanaka–Ankersen's eccentric-target model.
    Ya,
    /// The truth itself: Lambert under two-body, shooting through the numerical truths.
    Exact,
}

impl GuidanceModel {
    /// Every model, in the manifest's order.
    pub const ALL: [GuidanceModel; 4] = [
        GuidanceModel::Cw,
        GuidanceModel::Ss,
        GuidanceModel::Ya,
        GuidanceModel::Exact,
    ];

    /// The manifest's and the dataset's name of the model.
    pub fn name(self) -> &'static str {
        match self {
            GuidanceModel::Cw => "cw",
            GuidanceModel::Ss => "ss",
            GuidanceModel::Ya => "ya",
            GuidanceModel::Exact => "exact",
        }
    }

    /// The model of that name.
    pub fn parse(name: &str) -> Option<GuidanceModel> {
        Self::ALL.into_iter().find(|g| g.name() == name)
    }
}

/// The target's orbit at t = 0: osculating elements in the Earth-centred inertial frame whose z axis
/// is the Earth's rotation axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetOrbit {
    /// The altitude of periapsis (for a circle, its altitude).
    pub altitude_km: f64,
    /// Eccentricity, 0 ≤ e < 1.
    pub eccentricity: f64,
    /// Inclination.
    pub inclination_deg: f64,
    /// Right ascension of the ascending node.
    pub raan_deg: f64,
    /// Argument of periapsis.
    pub arg_periapsis_deg: f64,
    /// Argument of latitude u = ω + ν.
    pub arg_latitude_deg: f64,
}

impl TargetOrbit {
    /// The circular equatorial orbit at `altitude_km`, at phase zero.
    pub fn circular(altitude_km: f64) -> TargetOrbit {
        TargetOrbit {
            altitude_km,
            eccentricity: 0.0,
            inclination_deg: 0.0,
            raan_deg: 0.0,
            arg_periapsis_deg: 0.0,
            arg_latitude_deg: 0.0,
        }
    }

    /// a = (R + altitude) / (1 − e).
    pub fn semi_major_axis_km(&self) -> f64 {
        orbit_radius_km(self.altitude_km) / (1.0 - self.eccentricity)
    }

    /// n = sqrt(μ / a³): the mean motion every plan and guidance model uses.
    pub fn mean_motion_rad_s(&self) -> f64 {
        mean_motion_rad_s(self.semi_major_axis_km())
    }

    /// Whether it is the circular equatorial orbit at phase zero, which two-body truth flies in
    /// closed form.
    pub fn is_circular_equatorial(&self) -> bool {
        self.eccentricity == 0.0
            && self.inclination_deg == 0.0
            && self.raan_deg == 0.0
            && self.arg_latitude_deg == 0.0
    }

    /// The osculating elements.
    pub fn elements(&self) -> Elements {
        let rad = |d: f64| d.to_radians();
        Elements {
            a_km: self.semi_major_axis_km(),
            e: self.eccentricity,
            i_rad: rad(self.inclination_deg),
            raan_rad: rad(self.raan_deg),
            arg_periapsis_rad: rad(self.arg_periapsis_deg),
            true_anomaly_rad: rad(self.arg_latitude_deg - self.arg_periapsis_deg),
        }
    }

    /// The target's inertial state at t = 0.
    pub fn initial_state(&self) -> InertialState {
        self.elements().state(MU_EARTH_KM3_S2)
    }
}

/// Everything one run flies with, resolved from its cell and its draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSpec {
    /// What the run flies.
    pub maneuver: ManeuverKind,
    /// The target's orbit.
    pub orbit: TargetOrbit,
    /// A circumnavigation's size (its radial semi-axis); `None` for intercepts.
    pub size_km: Option<f64>,
    /// A circumnavigation's revolutions; `None` for intercepts.
    pub revolutions: Option<u32>,
    /// An intercept's start in the Hill frame; `None` for circumnavigations.
    pub start_km: Option<Vec3>,
    /// An intercept's goal in the Hill frame; `None` for circumnavigations.
    pub goal_km: Option<Vec3>,
    /// An intercept's duration; `None` for circumnavigations.
    pub span_s: Option<f64>,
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

    /// The plan the run flies (the CW waypoints and burn times).
    pub fn plan(&self) -> Plan {
        let n = self.mean_motion_rad_s();
        if self.maneuver.is_circumnavigation() {
            Plan::Circle {
                kind: self.maneuver,
                size_km: self.size_km.unwrap_or(f64::NAN),
                n_rad_s: n,
                impulses: self.impulses,
                revolutions: self.revolutions.unwrap_or(1),
            }
        } else {
            Plan::Intercept {
                kind: self.maneuver,
                start_km: self.start_km.unwrap_or_default(),
                goal_km: self.goal_km.unwrap_or_default(),
                span_s: self.span_s.unwrap_or(f64::NAN),
                impulses: self.impulses,
            }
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
        }
    }

    /// `dv_total_mps − dv_ideal_mps`: what the model mismatch cost.
    pub fn dv_mismatch_mps(&self) -> Option<f64> {
        Some(self.dv_total_mps? - self.dv_ideal_mps?)
    }

    /// Whether the run was flown to the end.
    pub fn ok(&self) -> bool {
        self.status == Status::Ok
    }
}
