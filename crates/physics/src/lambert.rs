//! Lambert's problem, by Izzo's solver (the `lambert_izzo` crate): the velocity that carries a body
//! from one position to another in a given time under point-mass gravity.

use super::Vec3;
use super::cw::GuidanceError;
use lambert_izzo::{LambertInput, RevolutionBudget, TransferWay, lambert};

/// The departure velocity (km/s, inertial) from `r1_km` to `r2_km` in `dt_s` about a body of
/// gravitational parameter `mu`, going prograde about `pole` (the transfer's angular momentum
/// points along it), with as many whole revolutions as a circular orbit of period `period_s` makes
/// in `dt_s`. Where that is one or more, each revolution count has two solutions; the one whose
/// departure velocity is nearer `guess_kmps` is taken.
pub fn departure_velocity(
    mu: f64,
    r1_km: Vec3,
    r2_km: Vec3,
    dt_s: f64,
    pole: Vec3,
    period_s: f64,
    guess_kmps: Vec3,
) -> Result<Vec3, GuidanceError> {
    let way = if r1_km.cross(r2_km).dot(pole) >= 0.0 {
        TransferWay::Short
    } else {
        TransferWay::Long
    };
    let revs = (dt_s / period_s).floor();
    let revolutions = if revs >= 1.0 {
        RevolutionBudget::try_up_to(revs as u32).map_err(|_| GuidanceError::Lambert)?
    } else {
        RevolutionBudget::SingleOnly
    };
    let input = LambertInput {
        r1: r1_km.to_array(),
        r2: r2_km.to_array(),
        tof: dt_s,
        mu,
        way,
        revolutions,
    };
    let sol = lambert(&input).map_err(|_| GuidanceError::Lambert)?;
    if revs < 1.0 {
        return Ok(Vec3::from_array(sol.single.v1));
    }
    let pair = sol
        .multi
        .iter()
        .find(|p| p.n_revs.get() == revs as u32)
        .ok_or(GuidanceError::Lambert)?;
    let (a, b) = (
        Vec3::from_array(pair.long_period.v1),
        Vec3::from_array(pair.short_period.v1),
    );
    Ok(if (a - guess_kmps).norm() <= (b - guess_kmps).norm() {
        a
    } else {
        b
    })
}
