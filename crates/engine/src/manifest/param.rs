//! The parameters a scenario can set: their names, the values each takes, and where each applies.

use super::Value;
use rpod_physics::maneuver::ManeuverKind;
use rpod_physics::models::{GuidanceModel, TruthModel};
use rpod_physics::nav::{FilterKind, SensorKind};

/// The parameters a scenario can set, in the canonical order of grid axes (last varies fastest).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[allow(missing_docs)] // each variant is the parameter `name()` gives; docs/conventions.md defines them
pub enum Param {
    Maneuver,
    Guidance,
    Truth,
    AltitudeKm,
    Eccentricity,
    InclinationDeg,
    RaanDeg,
    ArgPeriapsisDeg,
    ArgLatitudeDeg,
    BallisticChaserM2Kg,
    BallisticTargetM2Kg,
    SizeKm,
    Revolutions,
    StartKm,
    GoalKm,
    SpanS,
    Impulses,
    DvBudgetMps,
    InitialPositionM,
    InitialVelocityMps,
    BurnMagnitude,
    BurnMagnitudeFixedMps,
    BurnPointingDeg,
    BurnPointingFixedMps,
    NavPositionM,
    NavVelocityMps,
    // Later parameters come last, so that the earlier ones keep their places (a drawn value's
    // random stream is its parameter's index).
    CrossTrackKm,
    CrossTrackPhaseDeg,
    KeepOutM,
    KeepOutEllipsoidM,
    CorridorAxis,
    CorridorHalfAngleDeg,
    CorridorRangeM,
    SpeedLimitMps,
    SpeedLimitK,
    AbortRevs,
    Filter,
    Sensor,
    RateS,
    PositionSigmaM,
    RangeSigmaM,
    RangeSigmaFrac,
    AngleSigmaDeg,
    AngleBiasDeg,
    BiasTauS,
    ProcessNoiseMps2,
    MaxRangeKm,
    SrpChaserM2Kg,
    SrpTargetM2Kg,
}

/// Where a parameter is set: in the scenario's table, or in one of its sections.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// `[[scenario]]` itself.
    Scenario,
    /// `[scenario.dispersion]`: the 1-sigma errors.
    Dispersion,
    /// `[scenario.safety]`: the zones and the aborts.
    Safety,
    /// `[scenario.navigation]`: the sensor and the filter.
    Navigation,
}

impl Section {
    /// The section's table name (`None`: the scenario's own).
    pub fn table(self) -> Option<&'static str> {
        match self {
            Section::Scenario => None,
            Section::Dispersion => Some("dispersion"),
            Section::Safety => Some("safety"),
            Section::Navigation => Some("navigation"),
        }
    }
}

/// What values a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// One of a set of names.
    Name(Names),
    /// A whole number at least this large.
    Count(u64),
    /// A real number; `strict` means > 0, else >= 0.
    Real {
        /// Whether zero is refused.
        strict: bool,
    },
    /// A real number of any sign.
    AnyReal,
    /// A real number in [0, 1).
    UnitInterval,
    /// Three real numbers [x, y, z].
    Vector,
    /// Three numbers [x, y, z], each greater than zero.
    PositiveVector,
    /// A direction [x, y, z], not zero (used as its unit vector).
    Direction,
    /// An angle strictly between 0 and 90 degrees.
    AcuteAngle,
}

impl Kind {
    /// Whether a value of the kind is three numbers.
    pub fn is_vector(self) -> bool {
        matches!(self, Kind::Vector | Kind::PositiveVector | Kind::Direction)
    }
}

/// The sets of names a parameter may take, each read once into its type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Names {
    /// The maneuvers (`maneuver`).
    Maneuver,
    /// The guidance models (`guidance`).
    Guidance,
    /// The truth models (`truth`): a gravity term, optionally with `+drag`, `+sun`, `+moon` and
    /// `+srp`, or CW dynamics.
    Truth,
    /// The navigation filters (`filter`).
    Filter,
    /// The navigation sensors (`sensor`).
    Sensor,
}

impl Names {
    /// Every value of the set, in the manifest's order.
    pub fn values(self) -> Vec<Value> {
        match self {
            Names::Maneuver => ManeuverKind::ALL.map(Value::Maneuver).to_vec(),
            Names::Guidance => GuidanceModel::ALL.map(Value::Guidance).to_vec(),
            Names::Truth => TruthModel::ALL.map(Value::Truth).to_vec(),
            Names::Filter => FilterKind::ALL.map(Value::Filter).to_vec(),
            Names::Sensor => SensorKind::ALL.map(Value::Sensor).to_vec(),
        }
    }

    /// The names of the set, in the manifest's order.
    pub fn names(self) -> Vec<&'static str> {
        self.values().iter().filter_map(Value::name).collect()
    }

    /// The value of that name.
    pub fn parse(self, name: &str) -> Option<Value> {
        match self {
            Names::Maneuver => ManeuverKind::parse(name).map(Value::Maneuver),
            Names::Guidance => GuidanceModel::parse(name).map(Value::Guidance),
            Names::Truth => TruthModel::parse(name).map(Value::Truth),
            Names::Filter => FilterKind::parse(name).map(Value::Filter),
            Names::Sensor => SensorKind::parse(name).map(Value::Sensor),
        }
    }
}

impl Param {
    /// How many parameters there are.
    pub const COUNT: usize = 49;
    /// Every parameter, in the canonical order.
    pub const ALL: [Param; Param::COUNT] = [
        Param::Maneuver,
        Param::Guidance,
        Param::Truth,
        Param::AltitudeKm,
        Param::Eccentricity,
        Param::InclinationDeg,
        Param::RaanDeg,
        Param::ArgPeriapsisDeg,
        Param::ArgLatitudeDeg,
        Param::BallisticChaserM2Kg,
        Param::BallisticTargetM2Kg,
        Param::SizeKm,
        Param::Revolutions,
        Param::StartKm,
        Param::GoalKm,
        Param::SpanS,
        Param::Impulses,
        Param::DvBudgetMps,
        Param::InitialPositionM,
        Param::InitialVelocityMps,
        Param::BurnMagnitude,
        Param::BurnMagnitudeFixedMps,
        Param::BurnPointingDeg,
        Param::BurnPointingFixedMps,
        Param::NavPositionM,
        Param::NavVelocityMps,
        Param::CrossTrackKm,
        Param::CrossTrackPhaseDeg,
        Param::KeepOutM,
        Param::KeepOutEllipsoidM,
        Param::CorridorAxis,
        Param::CorridorHalfAngleDeg,
        Param::CorridorRangeM,
        Param::SpeedLimitMps,
        Param::SpeedLimitK,
        Param::AbortRevs,
        Param::Filter,
        Param::Sensor,
        Param::RateS,
        Param::PositionSigmaM,
        Param::RangeSigmaM,
        Param::RangeSigmaFrac,
        Param::AngleSigmaDeg,
        Param::AngleBiasDeg,
        Param::BiasTauS,
        Param::ProcessNoiseMps2,
        Param::MaxRangeKm,
        Param::SrpChaserM2Kg,
        Param::SrpTargetM2Kg,
    ];

    /// The manifest's (and the dataset's) name of the parameter.
    pub const fn name(self) -> &'static str {
        match self {
            Param::Maneuver => "maneuver",
            Param::Guidance => "guidance",
            Param::Truth => "truth",
            Param::AltitudeKm => "altitude_km",
            Param::Eccentricity => "eccentricity",
            Param::InclinationDeg => "inclination_deg",
            Param::RaanDeg => "raan_deg",
            Param::ArgPeriapsisDeg => "arg_periapsis_deg",
            Param::ArgLatitudeDeg => "arg_latitude_deg",
            Param::BallisticChaserM2Kg => "ballistic_chaser_m2_kg",
            Param::BallisticTargetM2Kg => "ballistic_target_m2_kg",
            Param::SizeKm => "size_km",
            Param::Revolutions => "revolutions",
            Param::StartKm => "start_km",
            Param::GoalKm => "goal_km",
            Param::SpanS => "span_s",
            Param::Impulses => "impulses",
            Param::DvBudgetMps => "dv_budget_mps",
            Param::InitialPositionM => "initial_position_m",
            Param::InitialVelocityMps => "initial_velocity_mps",
            Param::BurnMagnitude => "burn_magnitude",
            Param::BurnMagnitudeFixedMps => "burn_magnitude_fixed_mps",
            Param::BurnPointingDeg => "burn_pointing_deg",
            Param::BurnPointingFixedMps => "burn_pointing_fixed_mps",
            Param::NavPositionM => "nav_position_m",
            Param::NavVelocityMps => "nav_velocity_mps",
            Param::CrossTrackKm => "cross_track_km",
            Param::CrossTrackPhaseDeg => "cross_track_phase_deg",
            Param::KeepOutM => "keep_out_m",
            Param::KeepOutEllipsoidM => "keep_out_ellipsoid_m",
            Param::CorridorAxis => "corridor_axis",
            Param::CorridorHalfAngleDeg => "corridor_half_angle_deg",
            Param::CorridorRangeM => "corridor_range_m",
            Param::SpeedLimitMps => "speed_limit_mps",
            Param::SpeedLimitK => "speed_limit_k",
            Param::AbortRevs => "abort_revs",
            Param::Filter => "filter",
            Param::Sensor => "sensor",
            Param::RateS => "rate_s",
            Param::PositionSigmaM => "position_sigma_m",
            Param::RangeSigmaM => "range_sigma_m",
            Param::RangeSigmaFrac => "range_sigma_frac",
            Param::AngleSigmaDeg => "angle_sigma_deg",
            Param::AngleBiasDeg => "angle_bias_deg",
            Param::BiasTauS => "bias_tau_s",
            Param::ProcessNoiseMps2 => "process_noise_mps2",
            Param::MaxRangeKm => "max_range_km",
            Param::SrpChaserM2Kg => "srp_chaser_m2_kg",
            Param::SrpTargetM2Kg => "srp_target_m2_kg",
        }
    }

    /// The parameter's position in [`Param::ALL`] (and in a scenario's specs).
    pub fn index(self) -> usize {
        self as usize
    }

    /// What values the parameter takes.
    pub fn kind(self) -> Kind {
        match self {
            Param::Maneuver => Kind::Name(Names::Maneuver),
            Param::Guidance => Kind::Name(Names::Guidance),
            Param::Truth => Kind::Name(Names::Truth),
            Param::AltitudeKm | Param::SizeKm | Param::SpanS => Kind::Real { strict: true },
            Param::Revolutions => Kind::Count(1),
            Param::Impulses => Kind::Count(1),
            Param::StartKm | Param::GoalKm => Kind::Vector,
            Param::Eccentricity => Kind::UnitInterval,
            Param::InclinationDeg
            | Param::RaanDeg
            | Param::ArgPeriapsisDeg
            | Param::ArgLatitudeDeg
            | Param::CrossTrackPhaseDeg => Kind::AnyReal,
            Param::KeepOutM | Param::CorridorRangeM => Kind::Real { strict: true },
            Param::KeepOutEllipsoidM => Kind::PositiveVector,
            Param::CorridorAxis => Kind::Direction,
            Param::CorridorHalfAngleDeg => Kind::AcuteAngle,
            Param::Filter => Kind::Name(Names::Filter),
            Param::Sensor => Kind::Name(Names::Sensor),
            Param::RateS | Param::BiasTauS | Param::MaxRangeKm => Kind::Real { strict: true },
            _ => Kind::Real { strict: false },
        }
    }

    /// The value a scenario that leaves the parameter unset flies with (where it applies), or
    /// `None` where the parameter must be set (or, the budget, is simply absent). The one place a
    /// default is written: the parser fills it in, and tables and titles leave it unsaid.
    pub fn default_value(self) -> Option<Value> {
        Some(match self {
            Param::Guidance => Value::Guidance(GuidanceModel::Cw),
            Param::Truth => Value::Truth(TruthModel::TwoBody),
            Param::Eccentricity
            | Param::InclinationDeg
            | Param::RaanDeg
            | Param::ArgPeriapsisDeg
            | Param::ArgLatitudeDeg => Value::Real(0.0),
            Param::BallisticChaserM2Kg | Param::BallisticTargetM2Kg => Value::Real(0.01),
            Param::SrpChaserM2Kg | Param::SrpTargetM2Kg => Value::Real(0.01),
            Param::Revolutions => Value::Count(1),
            Param::GoalKm => Value::Vector(rpod_physics::Vec3::ZERO),
            p if p.is_dispersion() => Value::Real(0.0),
            Param::Filter => Value::Filter(FilterKind::Ekf),
            Param::Sensor => Value::Sensor(SensorKind::RangeAngles),
            Param::RateS => Value::Real(10.0),
            Param::PositionSigmaM => Value::Real(1.0),
            Param::RangeSigmaM => Value::Real(0.5),
            Param::RangeSigmaFrac => Value::Real(0.001),
            Param::AngleSigmaDeg => Value::Real(0.05),
            Param::AngleBiasDeg | Param::ProcessNoiseMps2 => Value::Real(0.0),
            Param::BiasTauS => Value::Real(1800.0),
            Param::MaxRangeKm => Value::Real(100.0),
            _ => return None,
        })
    }

    /// [`Param::default_value`] as a number.
    pub fn default_real(self) -> Option<f64> {
        self.default_value().as_ref().and_then(Value::real)
    }

    /// Whether the parameter is a 1-sigma error of `[scenario.dispersion]`.
    pub fn is_dispersion(self) -> bool {
        self.section() == Section::Dispersion
    }

    /// Where the parameter is set.
    pub fn section(self) -> Section {
        use Param as P;
        match self {
            P::InitialPositionM
            | P::InitialVelocityMps
            | P::BurnMagnitude
            | P::BurnMagnitudeFixedMps
            | P::BurnPointingDeg
            | P::BurnPointingFixedMps
            | P::NavPositionM
            | P::NavVelocityMps => Section::Dispersion,
            P::KeepOutM
            | P::KeepOutEllipsoidM
            | P::CorridorAxis
            | P::CorridorHalfAngleDeg
            | P::CorridorRangeM
            | P::SpeedLimitMps
            | P::SpeedLimitK
            | P::AbortRevs => Section::Safety,
            P::Filter
            | P::Sensor
            | P::RateS
            | P::PositionSigmaM
            | P::RangeSigmaM
            | P::RangeSigmaFrac
            | P::AngleSigmaDeg
            | P::AngleBiasDeg
            | P::BiasTauS
            | P::ProcessNoiseMps2
            | P::MaxRangeKm => Section::Navigation,
            _ => Section::Scenario,
        }
    }

    /// The parameters of `[scenario.safety]` and the NMC's cross-track motion, which only a
    /// scenario watched for its safety (or flying the cross-track motion) sets.
    pub fn is_safety(self) -> bool {
        self.section() == Section::Safety
            || matches!(self, Param::CrossTrackKm | Param::CrossTrackPhaseDeg)
    }

    /// Whether a list of the parameter's values is a grid axis. A list of budgets is not: every
    /// budget is held against the same runs (a grid of budgets would fly them again for each).
    pub fn is_axis(self) -> bool {
        self != Param::DvBudgetMps
    }

    /// Whether the parameter means something for a maneuver.
    pub fn applies_to(self, m: ManeuverKind) -> bool {
        match self {
            Param::SizeKm | Param::Revolutions => m.is_circumnavigation(),
            Param::StartKm | Param::GoalKm | Param::SpanS => !m.is_circumnavigation(),
            Param::CrossTrackKm | Param::CrossTrackPhaseDeg => m == ManeuverKind::Nmc,
            _ => true,
        }
    }

    /// The target's orbit and the ballistic coefficients, in order.
    pub fn orbit() -> impl Iterator<Item = Param> {
        (Param::Eccentricity.index()..=Param::BallisticTargetM2Kg.index()).map(|i| Param::ALL[i])
    }

    /// The dispersion parameters, in order.
    pub fn dispersions() -> impl Iterator<Item = Param> {
        Param::ALL.into_iter().filter(|p| p.is_dispersion())
    }

    /// The parameter of that name in `section`.
    pub fn from_name(s: &str, section: Section) -> Option<Param> {
        Param::ALL
            .into_iter()
            .find(|p| p.name() == s && p.section() == section)
    }

    /// The names of the parameters of `section`, for messages.
    pub fn names(section: Section) -> Vec<&'static str> {
        Param::ALL
            .into_iter()
            .filter(|p| p.section() == section)
            .map(|p| p.name())
            .collect()
    }

    /// What values the parameter takes, in words.
    pub fn describe(self) -> String {
        match self.kind() {
            Kind::Name(names) => format!("one of: {}", names.names().join(", ")),
            Kind::Count(min) => format!("a whole number of at least {min}"),
            Kind::Real { strict: true } => "a number greater than zero".into(),
            Kind::Real { strict: false } => "a number, zero or more".into(),
            Kind::AnyReal => "a number".into(),
            Kind::UnitInterval => "a number from 0 up to (not including) 1".into(),
            Kind::Vector => "a vector [x, y, z] of numbers".into(),
            Kind::PositiveVector => "a vector [x, y, z] of numbers greater than zero".into(),
            Kind::Direction => "a direction [x, y, z], not zero".into(),
            Kind::AcuteAngle => "an angle in degrees, above 0 and below 90".into(),
        }
    }
}
