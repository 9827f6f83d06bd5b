//! The checks a scenario's keys get together, once each is valid alone: what its maneuvers need,
//! enough impulses for them, and guidance that can aim every leg.

use super::parse::Ctx;
use super::{Draw, Param, Spec, Value, spec_values};
use crate::error::InputError;
use rpod_physics::maneuver::ManeuverKind;
use rpod_physics::models::{GuidanceModel, TruthModel};
use std::ops::Range;

/// Every parameter the scenario's maneuvers need is set.
pub(super) fn check_required(
    ctx: &Ctx,
    label: &str,
    span: &Range<usize>,
    specs: &[Option<Spec>],
    maneuvers: &[ManeuverKind],
) -> Result<(), InputError> {
    let circles = maneuvers.iter().any(|m| m.is_circumnavigation());
    let intercepts = maneuvers.iter().any(|m| !m.is_circumnavigation());
    let mut required = vec![Param::Impulses, Param::AltitudeKm];
    if circles {
        required.push(Param::SizeKm);
    }
    if intercepts {
        required.extend([Param::StartKm, Param::SpanS]);
    }
    for p in required {
        if specs[p.index()].is_none() {
            let what = match p {
                Param::StartKm => "an intercept needs a start position [x, y, z] in km".to_string(),
                Param::SpanS => "an intercept needs its duration in s".to_string(),
                Param::SizeKm => "a circumnavigation needs its size in km".to_string(),
                Param::Impulses => "say how many burns (a revolution, for circles)".to_string(),
                _ => format!("required for {}", p.name()),
            };
            return Err(ctx.err(
                span,
                &format!("{label}.{}", p.name()),
                format!("missing: {what}"),
            ));
        }
    }
    Ok(())
}

/// The fewest impulses the scenario can take is enough for each of its maneuvers.
pub(super) fn check_impulses(
    specs: &[Option<Spec>],
    maneuvers: &[ManeuverKind],
    err_at: &dyn Fn(Param, String) -> InputError,
) -> Result<(), InputError> {
    let Some(spec) = &specs[Param::Impulses.index()] else {
        return Ok(());
    };
    let least = match spec {
        Spec::Drawn(Draw::Uniform { low, .. }) => low[0] as u64,
        s => spec_values(s)
            .iter()
            .filter_map(Value::count)
            .min()
            .unwrap_or(0),
    };
    for m in maneuvers {
        if least < m.min_impulses() as u64 {
            return Err(err_at(
                Param::Impulses,
                format!(
                    "{least} is too few for {} (it needs at least {}{})",
                    m.name(),
                    m.min_impulses(),
                    if m.is_circumnavigation() {
                        " a revolution: CW targeting is singular over half a revolution"
                    } else {
                        ""
                    }
                ),
            ));
        }
    }
    Ok(())
}

/// Whether exact guidance can aim every leg: Lambert's solver takes up to 32 whole revolutions, so
/// an intercept's longest leg (the whole span for `intercept-cw`, a leg of it for `intercept-line`)
/// must be shorter than 33 periods of the lowest circular orbit the scenario's altitudes give.
pub(super) fn check_guidance(
    specs: &[Option<Spec>],
    maneuvers: &[ManeuverKind],
    err_at: &dyn Fn(Param, String) -> InputError,
) -> Result<(), InputError> {
    let values = |p: Param| {
        specs[p.index()]
            .as_ref()
            .map(spec_values)
            .unwrap_or_default()
    };
    if !values(Param::Guidance)
        .iter()
        .any(|v| v.guidance() == Some(GuidanceModel::Exact))
    {
        return Ok(());
    }
    let reals = |p: Param| values(p).iter().filter_map(Value::real).collect::<Vec<_>>();
    let (Some(span), Some(low)) = (
        reals(Param::SpanS).into_iter().reduce(f64::max),
        reals(Param::AltitudeKm).into_iter().reduce(f64::min),
    ) else {
        return Ok(());
    };
    let impulses = values(Param::Impulses)
        .iter()
        .filter_map(Value::count)
        .min()
        .unwrap_or(1)
        .max(1);
    let period = std::f64::consts::TAU
        / rpod_physics::consts::mean_motion_rad_s(rpod_physics::consts::orbit_radius_km(low));
    for m in maneuvers {
        let leg = match m {
            ManeuverKind::InterceptCw => span,
            ManeuverKind::InterceptLine => span / impulses as f64,
            _ => continue,
        };
        let revs = leg / period;
        if revs >= 33.0 {
            return Err(err_at(
                Param::Guidance,
                format!(
                    "`exact` cannot aim {}: its leg of {leg} s is {revs:.1} revolutions at altitude_km = {low}, and Lambert's solver takes at most 32",
                    m.name()
                ),
            ));
        }
    }
    Ok(())
}

/// A corridor is its axis, half-angle and range together; a speed limit's slope needs its speed.
pub(super) fn check_safety(
    specs: &[Option<Spec>],
    err_at: &dyn Fn(Param, String) -> InputError,
) -> Result<(), InputError> {
    let set = |p: Param| specs[p.index()].is_some();
    let corridor = [
        Param::CorridorAxis,
        Param::CorridorHalfAngleDeg,
        Param::CorridorRangeM,
    ];
    if let Some(given) = corridor.iter().find(|p| set(**p)) {
        if let Some(missing) = corridor.iter().find(|p| !set(**p)) {
            return Err(err_at(
                *given,
                format!(
                    "a corridor needs corridor_axis, corridor_half_angle_deg and corridor_range_m together ({} is missing)",
                    missing.name()
                ),
            ));
        }
    }
    if set(Param::SpeedLimitK) && !set(Param::SpeedLimitMps) {
        return Err(err_at(
            Param::SpeedLimitK,
            "a speed limit's slope needs its speed at the target, speed_limit_mps".to_string(),
        ));
    }
    Ok(())
}

/// A navigation table replaces the white navigation errors: a scenario sets one or the other.
pub(super) fn check_navigation(
    specs: &[Option<Spec>],
    navigation: bool,
    err_at: &dyn Fn(Param, String) -> InputError,
) -> Result<(), InputError> {
    if !navigation {
        return Ok(());
    }
    for p in [Param::NavPositionM, Param::NavVelocityMps] {
        if specs[p.index()].is_some() {
            return Err(err_at(
                p,
                "a [scenario.navigation] table replaces the white navigation errors: set one or the other".into(),
            ));
        }
    }
    Ok(())
}

/// What is wrong with truth `s`, in words.
pub(super) fn unknown_truth(s: &str) -> String {
    let expected = format!(
        "a gravity term ({}), optionally followed by any of {}, or cw",
        TruthModel::GRAVITY_TERMS.join(", "),
        TruthModel::ADDED_TERMS.map(|t| format!("+{t}")).join(", ")
    );
    let mut terms = s.split('+');
    let gravity = terms.next().unwrap_or("");
    if !TruthModel::GRAVITY_TERMS.contains(&gravity) {
        return format!("unknown truth term `{gravity}` in `{s}` (a truth is {expected})");
    }
    let rest: Vec<&str> = terms.collect();
    if let Some(t) = rest.iter().find(|t| !TruthModel::ADDED_TERMS.contains(t)) {
        return format!("unknown truth term `{t}` in `{s}` (a truth is {expected})");
    }
    if let Some(t) = rest
        .iter()
        .enumerate()
        .find(|(i, t)| rest[..*i].contains(t))
    {
        return format!("truth term `+{}` twice in `{s}`", t.1);
    }
    format!("`{s}` is not a truth model (a truth is {expected})")
}
