//! A run's values: the cell's known ones, and fresh draws for the drawn ones, each drawn value on
//! its own stream of the run's seeds.

use super::seeds::{self, RunRng};
use crate::manifest::{CellValue, Draw, Kind, Param, Scenario, Source, Spec, Value};
use crate::record::{RunSpec, Shape, StreamSeeds, TargetOrbit};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rpod_physics::Vec3;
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
        .all(|p| !matches!(sc.specs[p.index()], Some(Spec::Drawn(_))))
}
