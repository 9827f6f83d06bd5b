//! The dataset's columns, each declared once: its name, type, unit, a short label for figures and
//! tables, what it means, and (for `runs`) how a run's record fills it. The part writer, the summary,
//! the figures' labels, `rpod check` and the column tables of docs/conventions.md all read them here;
//! a column's name is written nowhere else. A column that is one of the manifest's parameters takes
//! the parameter's name ([`Param::name`]), so a parameter and its column are one declaration too.
//!
//! Reading goes through [`Column`] as well: [`Column::f64s`] and its kin fail with the column's name
//! when a frame lacks it, where a typo used to read as a column of nulls.

use crate::error::{Error, Result};
use crate::manifest::{Param, Zone};
use crate::record::{RunRecord, RunSpec, TargetOrbit};
use polars::prelude::{DataFrame, DataType};
use rpod_physics::maneuver::{Aborts, Closest, ManeuverKind, Sigmas};
use rpod_physics::{HillState, Vec3};

mod checks;
pub use checks::{check_frame, doc_mismatches, doc_tables, markdown_table};

/// A column's type in the Parquet files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DType {
    /// Unsigned 64-bit, never null.
    U64,
    /// Unsigned 32-bit, null where it does not apply.
    U32,
    /// A float, null where it does not apply.
    F64,
    /// Text, null where it does not apply.
    Text,
    /// True or false, null where it does not apply.
    Bool,
    /// A list of floats a row.
    ListF64,
}

impl DType {
    /// Its name in the docs' tables.
    pub fn name(self) -> &'static str {
        match self {
            DType::U64 => "u64",
            DType::U32 => "u32",
            DType::F64 => "f64",
            DType::Text => "text",
            DType::Bool => "bool",
            DType::ListF64 => "list of f64",
        }
    }
}

/// One column of a dataset's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// Its name in the Parquet file.
    pub name: &'static str,
    /// Its type.
    pub dtype: DType,
    /// Its unit (`""`: a count, a name or a pure number).
    pub unit: &'static str,
    /// A few words for a figure's axis or a table's header.
    pub label: &'static str,
    /// What it means, for the docs.
    pub meaning: &'static str,
}

impl Column {
    /// The label with its unit: `total Δv (m/s)`.
    pub fn axis(&self) -> String {
        if self.unit.is_empty() {
            self.label.to_string()
        } else {
            format!("{} ({})", self.label, self.unit)
        }
    }

    /// This column of `df`, as floats (any numeric type), or an error naming it and `what` holds it.
    pub fn f64s(&self, df: &DataFrame, what: &str) -> Result<Vec<Option<f64>>> {
        let c = self.of(df, what)?;
        Ok(c.cast(&DataType::Float64)?.f64()?.iter().collect())
    }

    /// This column of `df` as texts, or an error naming it.
    pub fn strings(&self, df: &DataFrame, what: &str) -> Result<Vec<Option<String>>> {
        let c = self.of(df, what)?;
        Ok(c.cast(&DataType::String)?
            .str()?
            .iter()
            .map(|s| s.map(str::to_string))
            .collect())
    }

    /// This column of `df` where the frame has it (a column that datasets of older engines lack).
    pub fn f64s_if_present(&self, df: &DataFrame) -> Result<Option<Vec<Option<f64>>>> {
        match df.column(self.name) {
            Ok(_) => self.f64s(df, "").map(Some),
            Err(_) => Ok(None),
        }
    }

    /// The column itself, or an error naming it and `what` holds it.
    pub fn of<'a>(&self, df: &'a DataFrame, what: &str) -> Result<&'a polars::prelude::Column> {
        df.column(self.name).map_err(|_| Error::MissingColumn {
            column: self.name.to_string(),
            within: what.to_string(),
        })
    }
}

/// One column of `runs` as gathered from a batch of records, before it is a polars or Arrow column.
pub enum Values<'a> {
    /// A u64 column.
    U64(Vec<u64>),
    /// A u32 column with nulls.
    U32(Vec<Option<u32>>),
    /// An f64 column with nulls.
    F64(Vec<Option<f64>>),
    /// A text column with nulls.
    Text(Vec<Option<&'a str>>),
    /// A true-or-false column with nulls.
    Bool(Vec<Option<bool>>),
}

impl Values<'_> {
    /// Empty values of `dtype`, with room for `n`.
    fn with_capacity(dtype: DType, n: usize) -> Self {
        match dtype {
            DType::U64 => Values::U64(Vec::with_capacity(n)),
            DType::U32 => Values::U32(Vec::with_capacity(n)),
            DType::F64 => Values::F64(Vec::with_capacity(n)),
            DType::Text => Values::Text(Vec::with_capacity(n)),
            DType::Bool => Values::Bool(Vec::with_capacity(n)),
            DType::ListF64 => unreachable!("no run column gathered so"),
        }
    }
}

fn spec(r: &RunRecord) -> Option<&RunSpec> {
    r.spec.as_ref()
}
fn orbit(r: &RunRecord) -> Option<TargetOrbit> {
    spec(r).map(|s| s.orbit)
}
fn start(r: &RunRecord) -> Option<Vec3> {
    spec(r).and_then(|s| s.shape.start_km())
}
fn goal(r: &RunRecord) -> Option<Vec3> {
    spec(r).and_then(|s| s.shape.goal_km())
}
fn sigmas(r: &RunRecord) -> Option<Sigmas> {
    spec(r).map(|s| s.sigmas)
}
/// The drawn initial error, km and km/s (its columns are in m and m/s).
fn error(r: &RunRecord) -> Option<HillState> {
    r.initial_error
}

/// Declares a table's columns: a module of [`Column`]s and `ALL`, every one in order.
macro_rules! columns {
    ($(#[$doc:meta])* $module:ident { $($id:ident: $ty:ident, $name:expr, $unit:literal, $label:literal, $meaning:literal;)* }) => {
        $(#[$doc])*
        pub mod $module {
            #[allow(unused_imports)]
            use super::{Column, DType, Param};
            $(
                #[doc = $meaning]
                pub const $id: Column = Column {
                    name: $name,
                    dtype: DType::$ty,
                    unit: $unit,
                    label: $label,
                    meaning: $meaning,
                };
            )*
            /// Every one, in order.
            pub const ALL: &[Column] = &[$($id),*];
        }
    };
}

/// Declares the `runs` columns (module [`runs`]) and [`gather_block`], which fills them from records
/// column by column, each column's getter inlined where it is used.
macro_rules! run_columns {
    ($(#[$doc:meta])* $module:ident, $gather:ident { $($id:ident: $ty:ident, $name:expr, $unit:literal, $label:literal, $meaning:literal, |$r:ident| $get:expr;)* }) => {
        columns! {
            $(#[$doc])*
            $module { $($id: $ty, $name, $unit, $label, $meaning;)* }
        }

        /// Appends `block`'s values of every column of its module to `columns`, in order.
        #[inline(always)]
        fn $gather<'a>(block: &'a [RunRecord], columns: &mut [Values<'a>]) {
            let mut i = 0;
            $(
                match &mut columns[i] {
                    Values::$ty(v) => v.extend(block.iter().map(|$r: &'a RunRecord| $get)),
                    _ => unreachable!("a column's values are of its type"),
                }
                i += 1;
            )*
            debug_assert_eq!(i, columns.len());
        }
    };
}

run_columns! {
    /// The columns of `runs` every dataset has, in the order they are written.
    runs, gather_block {
    RUN: U64, "run", "", "run", "the run's global index", |r| r.ids.run;
    CELL: U32, "cell", "", "cell", "the cell, counted across the manifest", |r| Some(r.ids.cell);
    SCENARIO: U32, "scenario", "", "scenario", "the scenario, 0-based in the manifest's order", |r| Some(r.ids.scenario);
    SAMPLE: U64, "sample", "", "sample", "the run's sample within its cell", |r| r.ids.sample;
    SEED: U64, "seed", "", "seed", "the run's own seed, from the master seed and the run's index", |r| r.seed;
    MANEUVER: Text, Param::Maneuver.name(), "", "maneuver", "what the run flies", |r| spec(r).map(|s| s.maneuver.name());
    GUIDANCE: Text, Param::Guidance.name(), "", "guidance", "how each burn is aimed", |r| spec(r).map(|s| s.guidance.name());
    TRUTH: Text, Param::Truth.name(), "", "truth", "the world the plan is flown in", |r| spec(r).map(|s| s.truth.name());
    ALTITUDE_KM: F64, Param::AltitudeKm.name(), "km", "altitude", "the target's periapsis altitude", |r| orbit(r).map(|o| o.altitude_km);
    ECCENTRICITY: F64, Param::Eccentricity.name(), "", "eccentricity", "the target's eccentricity", |r| orbit(r).map(|o| o.eccentricity);
    INCLINATION_DEG: F64, Param::InclinationDeg.name(), "deg", "inclination", "the target's inclination", |r| orbit(r).map(|o| o.inclination_deg);
    RAAN_DEG: F64, Param::RaanDeg.name(), "deg", "RAAN", "the target's right ascension of the ascending node", |r| orbit(r).map(|o| o.raan_deg);
    ARG_PERIAPSIS_DEG: F64, Param::ArgPeriapsisDeg.name(), "deg", "argument of periapsis", "the target's argument of periapsis", |r| orbit(r).map(|o| o.arg_periapsis_deg);
    ARG_LATITUDE_DEG: F64, Param::ArgLatitudeDeg.name(), "deg", "argument of latitude", "the target's argument of latitude at t = 0", |r| orbit(r).map(|o| o.arg_latitude_deg);
    BALLISTIC_CHASER_M2_KG: F64, Param::BallisticChaserM2Kg.name(), "m²/kg", "chaser Cd·A/m", "the chaser's ballistic coefficient, where drag acts", |r| spec(r).map(|s| s.ballistic_chaser_m2_kg);
    BALLISTIC_TARGET_M2_KG: F64, Param::BallisticTargetM2Kg.name(), "m²/kg", "target Cd·A/m", "the target's ballistic coefficient, where drag acts", |r| spec(r).map(|s| s.ballistic_target_m2_kg);
    SIZE_KM: F64, Param::SizeKm.name(), "km", "size", "a circle's size: its radial semi-axis", |r| spec(r).and_then(|s| s.shape.size_km());
    REVOLUTIONS: U32, Param::Revolutions.name(), "", "revolutions", "a circle's revolutions flown", |r| spec(r).and_then(|s| s.shape.revolutions());
    START_X_KM: F64, "start_x_km", "km", "start x", "an intercept's start, Hill x (radial)", |r| start(r).map(|v| v.x);
    START_Y_KM: F64, "start_y_km", "km", "start y", "an intercept's start, Hill y (along-track)", |r| start(r).map(|v| v.y);
    START_Z_KM: F64, "start_z_km", "km", "start z", "an intercept's start, Hill z (cross-track)", |r| start(r).map(|v| v.z);
    GOAL_X_KM: F64, "goal_x_km", "km", "goal x", "an intercept's goal, Hill x", |r| goal(r).map(|v| v.x);
    GOAL_Y_KM: F64, "goal_y_km", "km", "goal y", "an intercept's goal, Hill y", |r| goal(r).map(|v| v.y);
    GOAL_Z_KM: F64, "goal_z_km", "km", "goal z", "an intercept's goal, Hill z", |r| goal(r).map(|v| v.z);
    SPAN_S: F64, Param::SpanS.name(), "s", "span", "an intercept's duration", |r| spec(r).and_then(|s| s.shape.span_s());
    IMPULSES: U32, Param::Impulses.name(), "", "burns", "burns a revolution (circles) or re-targeting burns (intercepts)", |r| spec(r).map(|s| s.impulses);
    INITIAL_POSITION_M: F64, Param::InitialPositionM.name(), "m", "initial position σ", "1σ initial position error, per Hill axis", |r| sigmas(r).map(|s| s.initial_position_m);
    INITIAL_VELOCITY_MPS: F64, Param::InitialVelocityMps.name(), "m/s", "initial velocity σ", "1σ initial velocity error, per Hill axis", |r| sigmas(r).map(|s| s.initial_velocity_mps);
    BURN_MAGNITUDE: F64, Param::BurnMagnitude.name(), "", "burn magnitude σ", "Gates: 1σ proportional magnitude error (a fraction)", |r| sigmas(r).map(|s| s.burn_magnitude);
    BURN_MAGNITUDE_FIXED_MPS: F64, Param::BurnMagnitudeFixedMps.name(), "m/s", "fixed magnitude σ", "Gates: 1σ fixed magnitude error", |r| sigmas(r).map(|s| s.burn_magnitude_fixed_mps);
    BURN_POINTING_DEG: F64, Param::BurnPointingDeg.name(), "deg", "pointing σ", "Gates: 1σ proportional pointing error", |r| sigmas(r).map(|s| s.burn_pointing_deg);
    BURN_POINTING_FIXED_MPS: F64, Param::BurnPointingFixedMps.name(), "m/s", "fixed pointing σ", "Gates: 1σ fixed pointing error, per perpendicular axis", |r| sigmas(r).map(|s| s.burn_pointing_fixed_mps);
    NAV_POSITION_M: F64, Param::NavPositionM.name(), "m", "navigation position σ", "1σ navigation position error at each burn, per Hill axis", |r| sigmas(r).map(|s| s.nav_position_m);
    NAV_VELOCITY_MPS: F64, Param::NavVelocityMps.name(), "m/s", "navigation velocity σ", "1σ navigation velocity error at each burn, per Hill axis", |r| sigmas(r).map(|s| s.nav_velocity_mps);
    INITIAL_ERROR_X_M: F64, "initial_error_x_m", "m", "initial error x", "the drawn initial position error, Hill x", |r| error(r).map(|e| e.rho_km.x * 1e3);
    INITIAL_ERROR_Y_M: F64, "initial_error_y_m", "m", "initial error y", "the drawn initial position error, Hill y", |r| error(r).map(|e| e.rho_km.y * 1e3);
    INITIAL_ERROR_Z_M: F64, "initial_error_z_m", "m", "initial error z", "the drawn initial position error, Hill z", |r| error(r).map(|e| e.rho_km.z * 1e3);
    INITIAL_ERROR_VX_MPS: F64, "initial_error_vx_mps", "m/s", "initial error vx", "the drawn initial velocity error, Hill x", |r| error(r).map(|e| e.rhodot_kmps.x * 1e3);
    INITIAL_ERROR_VY_MPS: F64, "initial_error_vy_mps", "m/s", "initial error vy", "the drawn initial velocity error, Hill y", |r| error(r).map(|e| e.rhodot_kmps.y * 1e3);
    INITIAL_ERROR_VZ_MPS: F64, "initial_error_vz_mps", "m/s", "initial error vz", "the drawn initial velocity error, Hill z", |r| error(r).map(|e| e.rhodot_kmps.z * 1e3);
    BURNS: U32, "burns", "", "burns made", "the burns the plan makes", |r| r.burns;
    DV_TOTAL_MPS: F64, "dv_total_mps", "m/s", "total Δv", "the sum of the executed burns' magnitudes", |r| r.dv_total_mps;
    DV_MAX_MPS: F64, "dv_max_mps", "m/s", "largest burn", "the largest executed burn", |r| r.dv_max_mps;
    DV_IDEAL_MPS: F64, "dv_ideal_mps", "m/s", "ideal Δv", "the plan flown in the guidance model's own dynamics, without dispersion", |r| r.dv_ideal_mps;
    DV_MISMATCH_MPS: F64, "dv_mismatch_mps", "m/s", "mismatch Δv", "dv_total_mps − dv_ideal_mps: what the model mismatch cost", |r| r.dv_mismatch_mps();
    MISS_M: F64, "miss_m", "m", "miss", "the true position error at the final waypoint, before the burn there", |r| r.miss_m;
    BURN_ERROR_MPS: F64, "burn_error_mps", "m/s", "execution error", "the sum over the burns of |executed − commanded|", |r| r.burn_error_mps;
    NAV_ERROR_POSITION_RMS_M: F64, "nav_error_position_rms_m", "m", "navigation position error", "the RMS over the burns of the navigation position error", |r| r.nav_position_rms_m;
    NAV_ERROR_VELOCITY_RMS_MPS: F64, "nav_error_velocity_rms_mps", "m/s", "navigation velocity error", "the RMS over the burns of the navigation velocity error", |r| r.nav_velocity_rms_mps;
    STATUS: Text, "status", "", "status", "`ok`, or why the run failed (docs/conventions.md, Statuses)", |r| Some(r.status.as_str());
    STATUS_DETAIL: Text, "status_detail", "", "status detail", "why the run failed, in words", |r| r.status_detail.as_deref();
    SOBOL_SAMPLE: U32, "sobol_sample", "", "Sobol sample", "the error budget's base sample (with `sensitivity`)", |r| r.design.map(|d| d.0 as u32);
    SOBOL_MATRIX: Text, "sobol_matrix", "", "Sobol matrix", "the row's role in the error budget's design: `A`, `B` or the swapped source", |r| r.design.map(|d| d.1.name());
}
}

fn safety_spec(r: &RunRecord) -> Option<crate::record::SafetySpec> {
    r.safety.as_ref().map(|w| w.spec)
}
fn cross_track(r: &RunRecord) -> Option<crate::record::CrossTrackSpec> {
    match spec(r)?.shape {
        crate::record::Shape::Circle { cross_track, .. }
            if spec(r)?.maneuver == ManeuverKind::Nmc =>
        {
            Some(cross_track)
        }
        _ => None,
    }
}
fn watched(r: &RunRecord) -> Option<Closest> {
    r.safety.as_ref()?.found.map(|s| s.flight)
}
fn aborts(r: &RunRecord) -> Option<Aborts> {
    r.safety.as_ref()?.found?.aborts
}
fn m(km: Option<f64>) -> Option<f64> {
    km.map(|x| x * 1e3)
}

run_columns! {
    /// The columns of a watched flight (where any scenario has a `[scenario.safety]` table or flies
    /// the NMC's cross-track motion), after the others: its safety parameters and what the watch
    /// found.
    safety, gather_safety {
    CROSS_TRACK_KM: F64, Param::CrossTrackKm.name(), "km", "cross-track amplitude", "an NMC's cross-track amplitude c: z = c sin(nt + φ)", |r| cross_track(r).map(|c| c.amplitude_km);
    CROSS_TRACK_PHASE_DEG: F64, Param::CrossTrackPhaseDeg.name(), "deg", "cross-track phase", "the cross-track motion's phase φ (0: the safety ellipse)", |r| cross_track(r).map(|c| c.phase_deg);
    KEEP_OUT_M: F64, Param::KeepOutM.name(), "m", "keep-out radius", "the keep-out sphere's radius", |r| safety_spec(r).and_then(|s| s.keep_out_m);
    KEEP_OUT_ELLIPSOID_X_M: F64, "keep_out_ellipsoid_x_m", "m", "ellipsoid x semi-axis", "the keep-out ellipsoid's radial semi-axis", |r| safety_spec(r).and_then(|s| s.ellipsoid_m).map(|a| a.x);
    KEEP_OUT_ELLIPSOID_Y_M: F64, "keep_out_ellipsoid_y_m", "m", "ellipsoid y semi-axis", "the keep-out ellipsoid's along-track semi-axis", |r| safety_spec(r).and_then(|s| s.ellipsoid_m).map(|a| a.y);
    KEEP_OUT_ELLIPSOID_Z_M: F64, "keep_out_ellipsoid_z_m", "m", "ellipsoid z semi-axis", "the keep-out ellipsoid's cross-track semi-axis", |r| safety_spec(r).and_then(|s| s.ellipsoid_m).map(|a| a.z);
    CORRIDOR_AXIS_X: F64, "corridor_axis_x", "", "corridor axis x", "the approach corridor's axis (unit), Hill x", |r| safety_spec(r).and_then(|s| s.corridor).map(|c| c.0.unit().x);
    CORRIDOR_AXIS_Y: F64, "corridor_axis_y", "", "corridor axis y", "the approach corridor's axis, Hill y", |r| safety_spec(r).and_then(|s| s.corridor).map(|c| c.0.unit().y);
    CORRIDOR_AXIS_Z: F64, "corridor_axis_z", "", "corridor axis z", "the approach corridor's axis, Hill z", |r| safety_spec(r).and_then(|s| s.corridor).map(|c| c.0.unit().z);
    CORRIDOR_HALF_ANGLE_DEG: F64, Param::CorridorHalfAngleDeg.name(), "deg", "corridor half-angle", "the corridor cone's half-angle", |r| safety_spec(r).and_then(|s| s.corridor).map(|c| c.1);
    CORRIDOR_RANGE_M: F64, Param::CorridorRangeM.name(), "m", "corridor range", "the range inside which the corridor holds", |r| safety_spec(r).and_then(|s| s.corridor).map(|c| c.2);
    SPEED_LIMIT_MPS: F64, Param::SpeedLimitMps.name(), "m/s", "speed limit at the target", "v0 of the speed limit |ρ̇| ≤ v0 + k n |ρ|", |r| safety_spec(r).and_then(|s| s.speed_limit).map(|l| l.0);
    SPEED_LIMIT_K: F64, Param::SpeedLimitK.name(), "", "speed limit slope", "k of the speed limit", |r| safety_spec(r).and_then(|s| s.speed_limit).map(|l| l.1);
    ABORT_REVS: F64, Param::AbortRevs.name(), "", "abort drift", "each abort drift's length, in target revolutions (0: no aborts)", |r| safety_spec(r).map(|s| s.abort_revs);
    RANGE_MIN_M: F64, "range_min_m", "m", "closest approach", "the least chaser–target distance at any instant of the flight (t = 0 to the last burn)", |r| m(watched(r).map(|c| c.range_km));
    RANGE_MIN_TIME_S: F64, "range_min_time_s", "s", "time of closest approach", "when it was", |r| watched(r).map(|c| c.range_t_s);
    RC_SEPARATION_MIN_M: F64, "rc_separation_min_m", "m", "least radial/cross-track separation", "the least sqrt(x² + z²) over the flight: what along-track uncertainty cannot erode", |r| m(watched(r).map(|c| c.rc_km));
    KEEP_OUT_VIOLATION: Bool, "keep_out_violation", "", "keep-out sphere entered", "the chaser entered the keep-out sphere (a final approach to a goal inside it not charged)", |r| r.violation(Zone::KeepOut);
    ELLIPSOID_VIOLATION: Bool, "ellipsoid_violation", "", "keep-out ellipsoid entered", "the chaser entered the keep-out ellipsoid (likewise)", |r| r.violation(Zone::Ellipsoid);
    CORRIDOR_VIOLATION: Bool, "corridor_violation", "", "corridor left", "inside the corridor's range, the chaser was outside its cone", |r| r.violation(Zone::Corridor);
    SPEED_VIOLATION: Bool, "speed_violation", "", "speed limit broken", "the chaser's speed exceeded v0 + k n |ρ|", |r| r.violation(Zone::Speed);
    ABORT_RANGE_MIN_M: F64, "abort_range_min_m", "m", "closest approach of an abort drift", "the least range over every abort drift (a burn and all after it skipped)", |r| m(aborts(r).map(|a| a.range_km));
    ABORT_WORST_BURN: U32, "abort_worst_burn", "", "worst abort", "the burn (0-based, in flight order) whose drift came closest", |r| aborts(r).and_then(|a| a.worst_burn).map(|b| b as u32);
    ABORT_RC_SEPARATION_MIN_M: F64, "abort_rc_separation_min_m", "m", "least radial/cross-track separation of an abort drift", "the least sqrt(x² + z²) over every abort drift", |r| m(aborts(r).map(|a| a.rc_km));
    ABORT_VIOLATION: Bool, "abort_violation", "", "an abort drift broke a zone", "some abort drift entered a keep-out zone, left the corridor or broke the speed limit", |r| r.violation(Zone::Abort);
}
}

fn far_spec(r: &RunRecord) -> Option<crate::record::FarSpec> {
    spec(r).map(|s| s.far)
}
/// A Cr·A/m where the run's truth has radiation pressure.
fn srp(r: &RunRecord, of: fn(&crate::record::FarSpec) -> f64) -> Option<f64> {
    let s = spec(r)?;
    s.truth.far().srp.then(|| of(&s.far))
}
/// The revolutions of the target a run's plan spans: a circle's, or an intercept's span over the
/// period.
fn revolutions_flown(r: &RunRecord) -> Option<f64> {
    let s = spec(r)?;
    match s.shape {
        crate::record::Shape::Circle { revolutions, .. } => Some(revolutions as f64),
        crate::record::Shape::Intercept { span_s, .. } => {
            Some(span_s * s.mean_motion_rad_s() / std::f64::consts::TAU)
        }
    }
}

run_columns! {
    /// The far world's columns (where any scenario flies the Sun, the Moon or radiation pressure,
    /// or sets an epoch), after the navigation columns.
    far, gather_far {
    EPOCH: Text, "epoch", "", "epoch", "the flight's t = 0 (UTC), for the Sun and the Moon", |r| far_spec(r).and_then(|f| f.epoch).map(|e| e.text);
    EPHEMERIS: Text, "ephemeris", "", "ephemeris", "the JPL ephemeris file the Sun and the Moon came from (null: the analytic series)", |r| far_spec(r).and_then(|f| f.ephemeris).map(|e| e.path);
    SRP_CHASER_M2_KG: F64, Param::SrpChaserM2Kg.name(), "m²/kg", "chaser Cr·A/m", "the chaser's radiation pressure coefficient times area over mass, where radiation pressure acts", |r| srp(r, |f| f.srp_chaser_m2_kg);
    SRP_TARGET_M2_KG: F64, Param::SrpTargetM2Kg.name(), "m²/kg", "target Cr·A/m", "the target's, where radiation pressure acts", |r| srp(r, |f| f.srp_target_m2_kg);
    DV_PER_REV_MPS: F64, "dv_per_rev_mps", "m/s", "Δv a revolution", "dv_total_mps over the target revolutions the plan spans", |r| r.dv_total_mps.zip(revolutions_flown(r)).map(|(dv, n)| dv / n);
}
}

fn nav_spec(r: &RunRecord) -> Option<crate::record::NavigationSpec> {
    r.navigation.as_ref().map(|n| n.spec)
}
fn nav_tally(r: &RunRecord) -> Option<rpod_physics::maneuver::NavTally> {
    r.navigation.as_ref()?.tally
}

run_columns! {
    /// The columns of a navigated flight (where any scenario has a `[scenario.navigation]` table),
    /// after the safety columns: its sensor and filter, and the filter's consistency.
    navigation, gather_navigation {
    FILTER: Text, Param::Filter.name(), "", "filter", "the navigation filter", |r| nav_spec(r).map(|s| s.filter.name());
    SENSOR: Text, Param::Sensor.name(), "", "sensor", "what the sensor measures", |r| nav_spec(r).map(|s| s.sensor.name());
    RATE_S: F64, Param::RateS.name(), "s", "measurement interval", "one measurement every rate_s seconds", |r| nav_spec(r).map(|s| s.rate_s);
    POSITION_SIGMA_M: F64, Param::PositionSigmaM.name(), "m", "position noise", "`position`: the noise per Hill axis (1σ)", |r| nav_spec(r).map(|s| s.position_sigma_m);
    RANGE_SIGMA_M: F64, Param::RangeSigmaM.name(), "m", "range noise", "`range-angles`: the range noise's fixed part (1σ)", |r| nav_spec(r).map(|s| s.range_sigma_m);
    RANGE_SIGMA_FRAC: F64, Param::RangeSigmaFrac.name(), "", "proportional range noise", "its part proportional to the range", |r| nav_spec(r).map(|s| s.range_sigma_frac);
    ANGLE_SIGMA_DEG: F64, Param::AngleSigmaDeg.name(), "deg", "angle noise", "the azimuth's and elevation's noise (1σ)", |r| nav_spec(r).map(|s| s.angle_sigma_deg);
    ANGLE_BIAS_DEG: F64, Param::AngleBiasDeg.name(), "deg", "angle bias", "each angle's first-order Gauss–Markov bias (1σ; 0: none)", |r| nav_spec(r).map(|s| s.angle_bias_deg);
    BIAS_TAU_S: F64, Param::BiasTauS.name(), "s", "bias correlation time", "the bias's correlation time", |r| nav_spec(r).map(|s| s.bias_tau_s);
    PROCESS_NOISE_MPS2: F64, Param::ProcessNoiseMps2.name(), "m/s²/√Hz", "process noise", "the filter's white acceleration noise (its spectral density's square root)", |r| nav_spec(r).map(|s| s.process_noise_mps2);
    MAX_RANGE_KM: F64, Param::MaxRangeKm.name(), "km", "sensor range", "no measurement beyond this range", |r| nav_spec(r).map(|s| s.max_range_km);
    MEASUREMENTS: U32, "measurements", "", "measurements", "the measurements the filter took", |r| nav_tally(r).map(|t| t.measurements);
    NEES_MEAN: F64, "nees_mean", "", "mean NEES", "the mean normalized estimation error squared of the six relative-state components after each measurement (6 for a consistent filter)", |r| nav_tally(r).filter(|t| t.nees_count > 0).map(|t| t.nees_sum / f64::from(t.nees_count));
}
}

columns! {
    /// The per-burn list of a watched flight with aborts (`record_burns = true`), after the others.
    safety_lists {
        ABORT_RANGE_MIN_BY_BURN_M: ListF64, "abort_range_min_by_burn_m", "m", "abort drift's closest approach", "each burn's abort drift's least range, one a burn";
    }
}

columns! {
    /// The per-burn lists of a navigated flight (`record_burns = true`), after the safety lists.
    navigation_lists {
        NAV_SIGMA3_POSITION_M: ListF64, "nav_sigma3_position_m", "m", "filter's 3σ of position", "the navigation filter's 3σ of the position at each burn, Hill x, y, z a burn (empty where the run navigates without a filter)";
        NAV_SIGMA3_VELOCITY_MPS: ListF64, "nav_sigma3_velocity_mps", "m/s", "filter's 3σ of velocity", "its 3σ of the velocity at each burn, Hill x, y, z a burn";
    }
}

columns! {
    /// The per-burn list columns (`record_burns = true`), after the others: element 3k + axis of a
    /// vector list is burn k's Hill axis.
    burn_lists {
        BURN_DV_MPS: ListF64, "burn_dv_mps", "m/s", "burn Δv", "each executed burn's magnitude, one a burn";
        NAV_ERROR_POSITION_M: ListF64, "nav_error_position_m", "m", "navigation position error", "each burn's navigation position error (estimate − truth), Hill x, y, z a burn";
        NAV_ERROR_VELOCITY_MPS: ListF64, "nav_error_velocity_mps", "m/s", "navigation velocity error", "each burn's navigation velocity error (estimate − truth), Hill x, y, z a burn";
        BURN_EXECUTION_ERROR_MPS: ListF64, "burn_execution_error_mps", "m/s", "execution error", "each burn's execution error (executed − commanded), Hill x, y, z a burn";
    }
}

/// Records gathered at a time: a block stays in the core's cache while every column reads it (a
/// part's records are a few MB; read column by column whole, they came from memory 44 times).
const GATHER_BLOCK: usize = 256;

/// The optional column groups a dataset's parts carry, as its manifest asks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Groups {
    /// The safety columns ([`safety`]).
    pub safety: bool,
    /// The navigation columns ([`navigation`]).
    pub navigation: bool,
    /// The far world's columns ([`far`]).
    pub far: bool,
    /// The per-burn lists ([`burn_lists`], and [`safety_lists`] and [`navigation_lists`] with
    /// those groups).
    pub lists: bool,
}

/// The column groups the parts of `m`'s dataset carry: the safety columns where a scenario is
/// watched or flies the cross-track motion, the lists where it records every burn.
pub fn groups_of(m: &crate::manifest::Manifest) -> Groups {
    Groups {
        safety: m.scenarios.iter().any(|sc| {
            sc.safety
                || Param::ALL
                    .iter()
                    .any(|p| p.is_safety() && sc.specs[p.index()].is_some())
        }),
        navigation: m.scenarios.iter().any(|sc| sc.navigation),
        far: m.scenarios.iter().any(|sc| sc.epoch.is_some()),
        lists: m.record_burns,
    }
}

/// The columns of `runs` a dataset of `groups` has, in order.
pub fn run_columns(groups: Groups) -> Vec<Column> {
    let mut out = runs::ALL.to_vec();
    if groups.safety {
        out.extend(safety::ALL);
    }
    if groups.navigation {
        out.extend(navigation::ALL);
    }
    if groups.far {
        out.extend(far::ALL);
    }
    if groups.lists {
        out.extend(burn_lists::ALL);
        if groups.safety {
            out.extend(safety_lists::ALL);
        }
        if groups.navigation {
            out.extend(navigation_lists::ALL);
        }
    }
    out
}

/// The `runs` columns without the per-burn lists, in order, for a batch of records.
pub fn runs_columns(records: &[RunRecord], groups: Groups) -> Vec<(&'static str, Values<'_>)> {
    let mut out = gathered(records, runs::ALL, gather_block);
    if groups.safety {
        out.extend(gathered(records, safety::ALL, gather_safety));
    }
    if groups.navigation {
        out.extend(gathered(records, navigation::ALL, gather_navigation));
    }
    if groups.far {
        out.extend(gathered(records, far::ALL, gather_far));
    }
    out
}

/// The columns `all` of `records`, filled block by block by `gather`.
#[inline(always)]
fn gathered<'a>(
    records: &'a [RunRecord],
    all: &'static [Column],
    gather: impl Fn(&'a [RunRecord], &mut [Values<'a>]),
) -> Vec<(&'static str, Values<'a>)> {
    let mut values: Vec<Values<'a>> = all
        .iter()
        .map(|c| Values::with_capacity(c.dtype, records.len()))
        .collect();
    for block in records.chunks(GATHER_BLOCK) {
        gather(block, &mut values);
    }
    all.iter().map(|c| c.name).zip(values).collect()
}

columns! {
    /// The summary's statistics of a cell, after the cell's own values (its run columns of the
    /// manifest's parameters, null where drawn per run). Statistics are over the cell's `ok` runs.
    summary {
        CELL: U32, "cell", "", "cell", "the cell, counted across the manifest";
        SCENARIO: U32, "scenario", "", "scenario", "the scenario, 0-based";
        DV_BUDGET_MPS: F64, Param::DvBudgetMps.name(), "m/s", "Δv budget", "the cell's Δv budget, where the scenario sets one";
        DRAWN: Text, "drawn", "", "drawn", "the parameters drawn per run, comma-separated";
        N: U64, "n", "", "runs", "the cell's runs, flown or failed";
        N_FAILED: U64, "n_failed", "", "failed runs", "the runs that failed";
        N_OK: U64, "n_ok", "", "ok runs", "the runs flown to the end, which the statistics are over";
        DV_MEAN_MPS: F64, "dv_mean_mps", "m/s", "mean total Δv", "the mean of dv_total_mps";
        DV_STD_MPS: F64, "dv_std_mps", "m/s", "Δv standard deviation", "the sample standard deviation of dv_total_mps";
        DV_MIN_MPS: F64, "dv_min_mps", "m/s", "smallest total Δv", "the smallest dv_total_mps";
        DV_P05_MPS: F64, "dv_p05_mps", "m/s", "5th percentile of total Δv", "the 5th percentile of dv_total_mps (linear between order statistics)";
        DV_P50_MPS: F64, "dv_p50_mps", "m/s", "median total Δv", "the median of dv_total_mps";
        DV_P95_MPS: F64, "dv_p95_mps", "m/s", "95th percentile of total Δv", "the 95th percentile of dv_total_mps";
        DV_MAX_MPS: F64, "dv_max_mps", "m/s", "largest total Δv", "the largest dv_total_mps";
        DV_MEAN_CI95_MPS: F64, "dv_mean_ci95_mps", "m/s", "95 % half-width of the mean", "the Student-t 95 % half-width of dv_mean_mps";
        CONVERGED: Bool, "converged", "", "converged", "under a stopping rule: whether the cell stopped on it";
        DV_ABSDEV_MEAN_MPS: F64, "dv_absdev_mean_mps", "m/s", "mean absolute deviation", "the mean absolute deviation of dv_total_mps from its median";
        DV_ABSDEV_STD_MPS: F64, "dv_absdev_std_mps", "m/s", "absolute deviations' spread", "the standard deviation of those absolute deviations (Brown–Forsythe)";
        DV_IDEAL_MEAN_MPS: F64, "dv_ideal_mean_mps", "m/s", "mean ideal Δv", "the mean of dv_ideal_mps";
        DV_MISMATCH_MEAN_MPS: F64, "dv_mismatch_mean_mps", "m/s", "mean mismatch Δv", "the mean of dv_mismatch_mps";
        DV_MISMATCH_STD_MPS: F64, "dv_mismatch_std_mps", "m/s", "mismatch Δv spread", "the standard deviation of dv_mismatch_mps";
        DV_BURN_MAX_MPS: F64, "dv_burn_max_mps", "m/s", "largest burn", "the largest single burn of any run";
        MISS_MEAN_M: F64, "miss_mean_m", "m", "mean miss", "the mean of miss_m";
        MISS_STD_M: F64, "miss_std_m", "m", "miss spread", "the standard deviation of miss_m";
        MISS_P95_M: F64, "miss_p95_m", "m", "95th percentile of miss", "the 95th percentile of miss_m";
        MISS_MAX_M: F64, "miss_max_m", "m", "largest miss", "the largest miss_m";
        FIRST_FAILURE: Text, "first_failure", "", "first failure", "the status of the cell's first failed run";
        DV_P05_CI95_LOW_MPS: F64, "dv_p05_ci95_low_mps", "m/s", "p05 lower bound", "the distribution-free 95 % interval of dv_p05_mps, lower end";
        DV_P05_CI95_HIGH_MPS: F64, "dv_p05_ci95_high_mps", "m/s", "p05 upper bound", "the same, upper end";
        DV_P50_CI95_LOW_MPS: F64, "dv_p50_ci95_low_mps", "m/s", "median lower bound", "the distribution-free 95 % interval of dv_p50_mps, lower end";
        DV_P50_CI95_HIGH_MPS: F64, "dv_p50_ci95_high_mps", "m/s", "median upper bound", "the same, upper end";
        DV_P95_CI95_LOW_MPS: F64, "dv_p95_ci95_low_mps", "m/s", "p95 lower bound", "the distribution-free 95 % interval of dv_p95_mps, lower end";
        DV_P95_CI95_HIGH_MPS: F64, "dv_p95_ci95_high_mps", "m/s", "p95 upper bound", "the same, upper end: the Δv budget that holds at 95 % with 95 % confidence";
        MISS_P95_CI95_LOW_M: F64, "miss_p95_ci95_low_m", "m", "miss p95 lower bound", "the distribution-free 95 % interval of miss_p95_m, lower end";
        MISS_P95_CI95_HIGH_M: F64, "miss_p95_ci95_high_m", "m", "miss p95 upper bound", "the same, upper end";
        P_OVER_BUDGET: F64, "p_over_budget", "", "share over budget", "with dv_budget_mps: the share of ok runs whose dv_total_mps exceeds it";
        P_OVER_BUDGET_CI95_LOW: F64, "p_over_budget_ci95_low", "", "share over budget, lower bound", "its Clopper–Pearson 95 % interval, lower end";
        P_OVER_BUDGET_CI95_HIGH: F64, "p_over_budget_ci95_high", "", "share over budget, upper bound", "its Clopper–Pearson 95 % interval, upper end";
    }
}

columns! {
    /// A watched dataset's summary columns, after the others: each zone's share of the `ok` runs
    /// that broke it (over the runs that have the zone) with its Clopper–Pearson 95 % interval, and
    /// the near tail of the closest approaches with its distribution-free 95 % interval.
    summary_safety {
        P_KEEP_OUT_VIOLATION: F64, "p_keep_out_violation", "", "share entering the keep-out sphere", "the share of runs whose flight entered the keep-out sphere";
        P_KEEP_OUT_VIOLATION_CI95_LOW: F64, "p_keep_out_violation_ci95_low", "", "lower bound", "its Clopper–Pearson 95 % interval, lower end";
        P_KEEP_OUT_VIOLATION_CI95_HIGH: F64, "p_keep_out_violation_ci95_high", "", "upper bound", "its Clopper–Pearson 95 % interval, upper end";
        P_ELLIPSOID_VIOLATION: F64, "p_ellipsoid_violation", "", "share entering the ellipsoid", "the share of runs whose flight entered the keep-out ellipsoid";
        P_ELLIPSOID_VIOLATION_CI95_LOW: F64, "p_ellipsoid_violation_ci95_low", "", "lower bound", "its Clopper–Pearson 95 % interval, lower end";
        P_ELLIPSOID_VIOLATION_CI95_HIGH: F64, "p_ellipsoid_violation_ci95_high", "", "upper bound", "its Clopper–Pearson 95 % interval, upper end";
        P_CORRIDOR_VIOLATION: F64, "p_corridor_violation", "", "share leaving the corridor", "the share of runs that left the approach corridor";
        P_CORRIDOR_VIOLATION_CI95_LOW: F64, "p_corridor_violation_ci95_low", "", "lower bound", "its Clopper–Pearson 95 % interval, lower end";
        P_CORRIDOR_VIOLATION_CI95_HIGH: F64, "p_corridor_violation_ci95_high", "", "upper bound", "its Clopper–Pearson 95 % interval, upper end";
        P_SPEED_VIOLATION: F64, "p_speed_violation", "", "share breaking the speed limit", "the share of runs that broke the speed limit";
        P_SPEED_VIOLATION_CI95_LOW: F64, "p_speed_violation_ci95_low", "", "lower bound", "its Clopper–Pearson 95 % interval, lower end";
        P_SPEED_VIOLATION_CI95_HIGH: F64, "p_speed_violation_ci95_high", "", "upper bound", "its Clopper–Pearson 95 % interval, upper end";
        P_ABORT_VIOLATION: F64, "p_abort_violation", "", "share with a violating abort", "the share of runs some abort drift of which broke a zone";
        P_ABORT_VIOLATION_CI95_LOW: F64, "p_abort_violation_ci95_low", "", "lower bound", "its Clopper–Pearson 95 % interval, lower end";
        P_ABORT_VIOLATION_CI95_HIGH: F64, "p_abort_violation_ci95_high", "", "upper bound", "its Clopper–Pearson 95 % interval, upper end: the figure a sign-off holds below its threshold";
        RANGE_MIN_P05_M: F64, "range_min_p05_m", "m", "5th percentile of the closest approach", "the 5th percentile of range_min_m";
        RANGE_MIN_P05_CI95_LOW_M: F64, "range_min_p05_ci95_low_m", "m", "lower bound", "its distribution-free 95 % interval, lower end";
        RANGE_MIN_P05_CI95_HIGH_M: F64, "range_min_p05_ci95_high_m", "m", "upper bound", "its distribution-free 95 % interval, upper end";
        RANGE_MIN_MIN_M: F64, "range_min_min_m", "m", "closest approach of any run", "the least range_min_m of the cell";
        ABORT_RANGE_MIN_P05_M: F64, "abort_range_min_p05_m", "m", "5th percentile of the abort drifts' closest approach", "the 5th percentile of abort_range_min_m";
        ABORT_RANGE_MIN_P05_CI95_LOW_M: F64, "abort_range_min_p05_ci95_low_m", "m", "lower bound", "its distribution-free 95 % interval, lower end";
        ABORT_RANGE_MIN_P05_CI95_HIGH_M: F64, "abort_range_min_p05_ci95_high_m", "m", "upper bound", "its distribution-free 95 % interval, upper end";
        ABORT_RANGE_MIN_MIN_M: F64, "abort_range_min_min_m", "m", "closest abort drift of any run", "the least abort_range_min_m of the cell";
    }
}

/// A summary column that holds a cell's value of a parameter (one axis of a vector's), null where
/// the cell draws it per run or its maneuver does not take it.
#[derive(Clone, Copy, Debug)]
pub struct CellValue {
    /// The column.
    pub column: Column,
    /// The parameter.
    pub param: Param,
    /// A vector's axis (0, 1, 2), for a vector parameter.
    pub axis: Option<usize>,
}

const fn value(column: Column, param: Param) -> CellValue {
    CellValue {
        column,
        param,
        axis: None,
    }
}

const fn axis(column: Column, param: Param, axis: usize) -> CellValue {
    CellValue {
        column,
        param,
        axis: Some(axis),
    }
}

/// The cell's values in the summary, after `cell` and `scenario`, in order: the names, the altitude,
/// the path's numbers, the burns, the rest of the target's orbit and the ballistic coefficients, the
/// dispersions and the budget.
pub const CELL_VALUES: [CellValue; 29] = {
    use runs as r;
    [
        value(r::MANEUVER, Param::Maneuver),
        value(r::GUIDANCE, Param::Guidance),
        value(r::TRUTH, Param::Truth),
        value(r::ALTITUDE_KM, Param::AltitudeKm),
        value(r::SIZE_KM, Param::SizeKm),
        value(r::REVOLUTIONS, Param::Revolutions),
        axis(r::START_X_KM, Param::StartKm, 0),
        axis(r::START_Y_KM, Param::StartKm, 1),
        axis(r::START_Z_KM, Param::StartKm, 2),
        axis(r::GOAL_X_KM, Param::GoalKm, 0),
        axis(r::GOAL_Y_KM, Param::GoalKm, 1),
        axis(r::GOAL_Z_KM, Param::GoalKm, 2),
        value(r::SPAN_S, Param::SpanS),
        value(r::IMPULSES, Param::Impulses),
        value(r::ECCENTRICITY, Param::Eccentricity),
        value(r::INCLINATION_DEG, Param::InclinationDeg),
        value(r::RAAN_DEG, Param::RaanDeg),
        value(r::ARG_PERIAPSIS_DEG, Param::ArgPeriapsisDeg),
        value(r::ARG_LATITUDE_DEG, Param::ArgLatitudeDeg),
        value(r::BALLISTIC_CHASER_M2_KG, Param::BallisticChaserM2Kg),
        value(r::BALLISTIC_TARGET_M2_KG, Param::BallisticTargetM2Kg),
        value(r::INITIAL_POSITION_M, Param::InitialPositionM),
        value(r::INITIAL_VELOCITY_MPS, Param::InitialVelocityMps),
        value(r::BURN_MAGNITUDE, Param::BurnMagnitude),
        value(r::BURN_MAGNITUDE_FIXED_MPS, Param::BurnMagnitudeFixedMps),
        value(r::BURN_POINTING_DEG, Param::BurnPointingDeg),
        value(r::BURN_POINTING_FIXED_MPS, Param::BurnPointingFixedMps),
        value(r::NAV_POSITION_M, Param::NavPositionM),
        value(r::NAV_VELOCITY_MPS, Param::NavVelocityMps),
    ]
};

/// A watched dataset's cell values in the summary, after the others' (before the statistics).
pub const SAFETY_CELL_VALUES: [CellValue; 14] = {
    use safety as s;
    [
        value(s::CROSS_TRACK_KM, Param::CrossTrackKm),
        value(s::CROSS_TRACK_PHASE_DEG, Param::CrossTrackPhaseDeg),
        value(s::KEEP_OUT_M, Param::KeepOutM),
        axis(s::KEEP_OUT_ELLIPSOID_X_M, Param::KeepOutEllipsoidM, 0),
        axis(s::KEEP_OUT_ELLIPSOID_Y_M, Param::KeepOutEllipsoidM, 1),
        axis(s::KEEP_OUT_ELLIPSOID_Z_M, Param::KeepOutEllipsoidM, 2),
        axis(s::CORRIDOR_AXIS_X, Param::CorridorAxis, 0),
        axis(s::CORRIDOR_AXIS_Y, Param::CorridorAxis, 1),
        axis(s::CORRIDOR_AXIS_Z, Param::CorridorAxis, 2),
        value(s::CORRIDOR_HALF_ANGLE_DEG, Param::CorridorHalfAngleDeg),
        value(s::CORRIDOR_RANGE_M, Param::CorridorRangeM),
        value(s::SPEED_LIMIT_MPS, Param::SpeedLimitMps),
        value(s::SPEED_LIMIT_K, Param::SpeedLimitK),
        value(s::ABORT_REVS, Param::AbortRevs),
    ]
};

/// A navigated dataset's cell values in the summary, after the safety ones.
pub const NAVIGATION_CELL_VALUES: [CellValue; 11] = {
    use navigation as v;
    [
        value(v::FILTER, Param::Filter),
        value(v::SENSOR, Param::Sensor),
        value(v::RATE_S, Param::RateS),
        value(v::POSITION_SIGMA_M, Param::PositionSigmaM),
        value(v::RANGE_SIGMA_M, Param::RangeSigmaM),
        value(v::RANGE_SIGMA_FRAC, Param::RangeSigmaFrac),
        value(v::ANGLE_SIGMA_DEG, Param::AngleSigmaDeg),
        value(v::ANGLE_BIAS_DEG, Param::AngleBiasDeg),
        value(v::BIAS_TAU_S, Param::BiasTauS),
        value(v::PROCESS_NOISE_MPS2, Param::ProcessNoiseMps2),
        value(v::MAX_RANGE_KM, Param::MaxRangeKm),
    ]
};

/// A far-world dataset's cell values in the summary, after the navigation ones.
pub const FAR_CELL_VALUES: [CellValue; 2] = [
    value(far::SRP_CHASER_M2_KG, Param::SrpChaserM2Kg),
    value(far::SRP_TARGET_M2_KG, Param::SrpTargetM2Kg),
];

/// Every column of `summary.parquet` in the order it is written: `cell`, `scenario`, the cell's
/// values ([`CELL_VALUES`] and the budget), `drawn`, then the statistics. Some appear only where they
/// apply: `converged` under a stopping rule.
pub fn summary_columns(groups: Groups) -> Vec<Column> {
    let head = [summary::CELL, summary::SCENARIO];
    let safety_values = SAFETY_CELL_VALUES
        .iter()
        .filter(|_| groups.safety)
        .map(|v| v.column);
    let navigation_values = NAVIGATION_CELL_VALUES
        .iter()
        .filter(|_| groups.navigation)
        .map(|v| v.column);
    let far_values = FAR_CELL_VALUES
        .iter()
        .filter(|_| groups.far)
        .map(|v| v.column);
    let values = CELL_VALUES
        .iter()
        .map(|v| v.column)
        .chain(safety_values)
        .chain(navigation_values)
        .chain(far_values)
        .chain([summary::DV_BUDGET_MPS, summary::DRAWN]);
    let stats = summary::ALL
        .iter()
        .copied()
        .filter(|c| !head.contains(c) && *c != summary::DV_BUDGET_MPS && *c != summary::DRAWN);
    let safety_stats = summary_safety::ALL
        .iter()
        .copied()
        .filter(|_| groups.safety);
    head.into_iter()
        .chain(values)
        .chain(stats)
        .chain(safety_stats)
        .collect()
}

/// The columns of `budgets.parquet`: a row a cell and budget, each budget held against the same runs.
pub const BUDGET_COLUMNS: [Column; 7] = [
    summary::CELL,
    summary::SCENARIO,
    summary::DV_BUDGET_MPS,
    summary::N_OK,
    summary::P_OVER_BUDGET,
    summary::P_OVER_BUDGET_CI95_LOW,
    summary::P_OVER_BUDGET_CI95_HIGH,
];
