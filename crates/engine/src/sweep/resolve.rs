//! A run's values: the cell's known ones, and fresh draws for the drawn ones, each drawn value on
//! its own stream of the run's seeds.

use super::seeds::{self, RunRng};
use crate::manifest::{CellValue, Draw, Kind, Param, Scenario, Source, Spec, Value};
use crate::record::{
    CrossTrackSpec, FarSpec, NavigationSpec, RunSpec, SafetySpec, Shape, StreamSeeds, TargetOrbit,
};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rpod_physics::Vec3;
use rpod_physics::maneuver::ManeuverKind;
use rpod_physics::maneuver::Sigmas;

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
        (_, k) if k.is_vector() => {
            let (x, y, z) = (comp(0, rng), comp(1, rng), comp(2, rng));
            Value::Vector(Vec3::new(x, y, z))
        }
        _ => Value::Real(comp(0, rng)),
    }
}

/// Why a run's values could not be resolved: a drawn value outside its parameter's domain (the
/// run's `invalid-draw` status), or a defect (a value of another type than its parameter's kind).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ResolveError {
    /// A drawn value fell outside its parameter's domain.
    #[error("drawn {} = {value} is out of its domain", param.name())]
    OutOfDomain {
        /// The parameter.
        param: Param,
        /// The value drawn.
        value: Value,
    },
    /// A parameter the run needs has no value.
    #[error("no {}", param.name())]
    Missing {
        /// The parameter.
        param: Param,
    },
    /// A parameter's value is not of its kind.
    #[error("{} has a value of the wrong type", param.name())]
    WrongType {
        /// The parameter.
        param: Param,
    },
    /// Fewer impulses than the maneuver needs.
    #[error("impulses = {impulses} is too few for {}", maneuver.name())]
    TooFewImpulses {
        /// The impulses.
        impulses: u64,
        /// The maneuver.
        maneuver: ManeuverKind,
    },
}

/// The run's values: the cell's known ones, and fresh draws (each drawn value from its own stream of
/// the run's seeds) for the drawn ones. An out-of-domain draw is the run's status.
pub fn resolve(
    sc: &Scenario,
    local_cell: u64,
    streams: StreamSeeds,
) -> Result<RunSpec, ResolveError> {
    resolve_watched(sc, local_cell, streams).map(|r| r.0)
}

/// [`resolve`], with the run's safety watch and navigation filter where its scenario has their tables.
pub fn resolve_watched(
    sc: &Scenario,
    local_cell: u64,
    streams: StreamSeeds,
) -> Result<(RunSpec, Extras), ResolveError> {
    // Known values are borrowed from the manifest: a run allocates nothing.
    let mut known: [Option<&Value>; Param::COUNT] = [None; Param::COUNT];
    let mut drawn: [Option<Value>; Param::COUNT] = [None; Param::COUNT];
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
                    (Value::Real(x), Kind::AcuteAngle) => !(*x > 0.0 && *x < 90.0),
                    (Value::Vector(v), Kind::PositiveVector) => {
                        !(v.x > 0.0 && v.y > 0.0 && v.z > 0.0)
                    }
                    (Value::Vector(v), Kind::Direction) => !(v.norm() > 0.0),
                    _ => false,
                };
                if bad {
                    return Err(ResolveError::OutOfDomain { param: p, value: v });
                }
                drawn[p.index()] = Some(v);
            }
        }
    }
    // The parser gives each parameter a value of its kind (and its default where it has one); a
    // value of another type is a defect, reported as the run's status, never read as a number.
    let get = |p: Param| known[p.index()].or(drawn[p.index()].as_ref());
    fn typed<T>(
        p: Param,
        v: Option<&Value>,
        of: fn(&Value) -> Option<T>,
    ) -> Result<T, ResolveError> {
        let v = v.ok_or(ResolveError::Missing { param: p })?;
        of(v).ok_or(ResolveError::WrongType { param: p })
    }
    let real = |p: Param| typed(p, get(p), Value::real);
    // A parameter without a default: absent where the scenario does not set it.
    let optional = |p: Param| get(p).map(|v| typed(p, Some(v), Value::real)).transpose();
    let vector = |p: Param| typed(p, get(p), Value::vector);
    let maneuver = typed(Param::Maneuver, get(Param::Maneuver), Value::maneuver)?;
    let impulses = typed(Param::Impulses, get(Param::Impulses), Value::count)?;
    if impulses < maneuver.min_impulses() as u64 || impulses > u32::MAX as u64 {
        return Err(ResolveError::TooFewImpulses { impulses, maneuver });
    }
    // The dispersions' parameters come in the order of Sigmas' fields.
    let mut sigmas = [0.0; 8];
    for (s, p) in sigmas.iter_mut().zip(Param::dispersions()) {
        *s = real(p)?;
    }
    let orbit = TargetOrbit {
        altitude_km: real(Param::AltitudeKm)?,
        eccentricity: real(Param::Eccentricity)?,
        inclination_deg: real(Param::InclinationDeg)?,
        raan_deg: real(Param::RaanDeg)?,
        arg_periapsis_deg: real(Param::ArgPeriapsisDeg)?,
        arg_latitude_deg: real(Param::ArgLatitudeDeg)?,
    };
    let navigation = if sc.navigation {
        Some(NavigationSpec {
            filter: typed(Param::Filter, get(Param::Filter), Value::filter)?,
            sensor: typed(Param::Sensor, get(Param::Sensor), Value::sensor)?,
            rate_s: real(Param::RateS)?,
            position_sigma_m: real(Param::PositionSigmaM)?,
            range_sigma_m: real(Param::RangeSigmaM)?,
            range_sigma_frac: real(Param::RangeSigmaFrac)?,
            angle_sigma_deg: real(Param::AngleSigmaDeg)?,
            angle_bias_deg: real(Param::AngleBiasDeg)?,
            bias_tau_s: real(Param::BiasTauS)?,
            process_noise_mps2: real(Param::ProcessNoiseMps2)?,
            max_range_km: real(Param::MaxRangeKm)?,
        })
    } else {
        None
    };
    let safety = if sc.safety {
        let vector = |p: Param| get(p).map(|v| typed(p, Some(v), Value::vector)).transpose();
        Some(safety(&optional, &vector)?)
    } else {
        None
    };
    let spec = RunSpec {
        maneuver,
        orbit,
        shape: if maneuver.is_circumnavigation() {
            Shape::Circle {
                size_km: real(Param::SizeKm)?,
                revolutions: typed(Param::Revolutions, get(Param::Revolutions), Value::count)?
                    as u32,
                cross_track: CrossTrackSpec {
                    amplitude_km: optional(Param::CrossTrackKm)?.unwrap_or(0.0),
                    phase_deg: optional(Param::CrossTrackPhaseDeg)?.unwrap_or(0.0),
                },
            }
        } else {
            Shape::Intercept {
                start_km: vector(Param::StartKm)?,
                goal_km: vector(Param::GoalKm)?,
                span_s: real(Param::SpanS)?,
            }
        },
        impulses: impulses as u32,
        truth: typed(Param::Truth, get(Param::Truth), Value::truth)?,
        guidance: typed(Param::Guidance, get(Param::Guidance), Value::guidance)?,
        ballistic_chaser_m2_kg: real(Param::BallisticChaserM2Kg)?,
        ballistic_target_m2_kg: real(Param::BallisticTargetM2Kg)?,
        sigmas: Sigmas::from_array(sigmas),
        far: FarSpec {
            epoch: sc.epoch,
            ephemeris: sc.ephemeris,
            srp_chaser_m2_kg: optional(Param::SrpChaserM2Kg)?.unwrap_or(0.0),
            srp_target_m2_kg: optional(Param::SrpTargetM2Kg)?.unwrap_or(0.0),
        },
    };
    Ok((spec, Extras { safety, navigation }))
}

/// What a run has beyond its [`RunSpec`], where its scenario asks for it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Extras {
    /// Its safety watch.
    pub safety: Option<SafetySpec>,
    /// Its navigation filter.
    pub navigation: Option<NavigationSpec>,
}

/// A run's safety watch from its values.
fn safety(
    real: &dyn Fn(Param) -> Result<Option<f64>, ResolveError>,
    vector: &dyn Fn(Param) -> Result<Option<Vec3>, ResolveError>,
) -> Result<SafetySpec, ResolveError> {
    let corridor = match (
        vector(Param::CorridorAxis)?,
        real(Param::CorridorHalfAngleDeg)?,
        real(Param::CorridorRangeM)?,
    ) {
        (Some(axis), Some(angle), Some(range)) => Some((axis, angle, range)),
        _ => None,
    };
    let speed_limit = match real(Param::SpeedLimitMps)? {
        Some(v0) => Some((v0, real(Param::SpeedLimitK)?.unwrap_or(0.0))),
        None => None,
    };
    Ok(SafetySpec {
        keep_out_m: real(Param::KeepOutM)?,
        ellipsoid_m: vector(Param::KeepOutEllipsoidM)?,
        corridor,
        speed_limit,
        abort_revs: real(Param::AbortRevs)?.unwrap_or(0.0),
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
        P::SrpTargetM2Kg,
        P::Revolutions,
        P::SpanS,
        P::Impulses,
    ];
    fixed
        .iter()
        .all(|p| !matches!(sc.specs[p.index()], Some(Spec::Drawn(_))))
}
