//! The pairs' lanes: legs flown side by side, each lane taking the next as its last ends, against
//! the same legs flown alone, bit for bit (an independent method: the scalar integrator).

use crate::common::*;
use rpod_physics::Vec3;
use rpod_physics::consts::MU_EARTH_KM3_S2 as MU;
use std::f64::consts::{PI, TAU};

/// A random leg of a pair for the lanes' tests: a target from 200 to 20 000 km in any plane (or,
/// now and then, a low one with its chaser sent down towards the Earth), the chaser 10 m to 300 km
/// away, a span of a hundredth to two revolutions (now and then none), a first step given or not.
fn random_pair_leg(rng: &mut TestRng) -> (rpod_physics::pair::PairState, f64, Option<f64>) {
    let falls = rng.uniform(0.0, 1.0) < 0.15;
    let a = if falls {
        rng.uniform(6578.0, 6800.0)
    } else {
        rng.uniform(6578.0, 26378.0)
    };
    let s0 = from_elements(
        MU,
        a,
        rng.uniform(0.0, 0.05),
        rng.uniform(0.0, PI),
        rng.uniform(0.0, TAU),
        rng.uniform(0.0, TAU),
        rng.uniform(0.0, TAU),
    );
    let dir = Vec3::new(
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
    );
    let dist = 10f64.powf(rng.uniform(-2.0, 2.5));
    let down = if rng.uniform(0.0, 1.0) < 0.15 {
        -1.5
    } else {
        0.0
    };
    let s = rpod_physics::pair::PairState {
        target: s0,
        offset_r_km: dir * (dist / dir.norm()),
        offset_v_kmps: dir * 1e-4 + s0.r_km * (down / s0.r_km.norm()),
    };
    let period = TAU * (a.powi(3) / MU).sqrt();
    let dt = if rng.uniform(0.0, 1.0) < 0.05 {
        0.0
    } else {
        period * 10f64.powf(rng.uniform(-2.0, 0.3))
    };
    let first = (rng.uniform(0.0, 1.0) < 0.8).then(|| period / 20.0 * rng.uniform(0.3, 3.0));
    (s, dt, first)
}

/// Each of `legs` flown side by side and alone: the same outcomes bit for bit. Gives how many legs
/// fell below the floor.
fn lanes_equal_alone(
    legs: &[(
        &rpod_physics::pair::Pair,
        rpod_physics::pair::PairState,
        f64,
        Option<f64>,
    )],
    round: usize,
) -> u32 {
    use rpod_physics::pair::{Pair, PairError};
    let out = Pair::propagate_lanes(legs);
    assert_eq!(out.len(), legs.len());
    let mut below = 0;
    for (l, (p, s, dt, first)) in legs.iter().enumerate() {
        let alone = p.propagate_from(s, *dt, *first);
        below += matches!(alone, Err(PairError::BelowFloor { .. })) as u32;
        assert_eq!(out[l], alone, "round {round} leg {l}");
    }
    below
}

#[test]
fn pairs_side_by_side_under_j2_and_drag_equal_pairs_alone_bit_for_bit() {
    // pair::lanes against Pair::propagate_from, lane by lane: under J2 and under J2 and drag (mixed
    // in one call, bodies with and without a ballistic coefficient), the legs of random_pair_leg,
    // one to twelve in a call (four lanes, each taking the next leg as its last ends), chasers that
    // fall below the floor mid-leg beside ones that do not.
    use rpod_physics::forces::{Body, ForceModel, GravityModel};
    use rpod_physics::pair::{Pair, lanes::LANES};
    let mut rng = TestRng(27);
    let body = Body {
        ballistic_m2_kg: 0.01,
        srp_m2_kg: 0.0,
    };
    let bare = Body {
        ballistic_m2_kg: 0.0,
        srp_m2_kg: 0.0,
    };
    let pairs = [
        Pair::earth(ForceModel::earth(GravityModel::J2, false), body, body),
        Pair::earth(ForceModel::earth(GravityModel::J2, true), body, body),
        Pair::earth(ForceModel::earth(GravityModel::J2, true), bare, body),
        Pair::earth(ForceModel::earth(GravityModel::J2, true), body, bare),
    ];
    assert!(pairs.iter().all(Pair::flies_in_lanes));
    let (mut below, mut legs_flown) = (0, 0);
    for round in 0..400 {
        let lanes = 1 + round % (3 * LANES);
        let legs: Vec<_> = (0..lanes)
            .map(|_| {
                let (s, dt, first) = random_pair_leg(&mut rng);
                (&pairs[(rng.next_u64() % 4) as usize], s, dt, first)
            })
            .collect();
        below += lanes_equal_alone(&legs, round);
        legs_flown += lanes as u32;
    }
    assert!(
        below > 10 && below < legs_flown / 2,
        "{below} of {legs_flown} legs fell below the floor"
    );
}

#[test]
fn pairs_side_by_side_in_the_far_world_equal_pairs_alone_bit_for_bit() {
    // The far world's kernel against Pair::propagate_from, lane by lane: J2 … J6 with and without
    // drag, the point mass with the Sun, the Moon and radiation pressure, and every term at once;
    // in each call one kind of world (what the lanes fly together), one to twelve legs, their
    // bodies, epochs and start times different; legs whose steps are cut at the Earth's shadow (counted) beside ones
    // whose are not, and chasers that fall below the floor.
    use rpod_physics::far::{Ephemeris, FarTerms, FarWorld, sunlit_fraction};
    use rpod_physics::forces::{Body, ForceModel, GravityModel};
    use rpod_physics::pair::{Pair, lanes::LANES};
    use std::sync::Arc;
    let mut rng = TestRng(28);
    let all = FarTerms {
        sun: true,
        moon: true,
        srp: true,
    };
    let kinds = [
        (GravityModel::Zonal, false, FarTerms::default()),
        (GravityModel::Zonal, true, FarTerms::default()),
        (GravityModel::PointMass, false, all),
        (GravityModel::J2, false, FarTerms { srp: false, ..all }),
        (GravityModel::Zonal, true, all),
    ];
    let (mut below, mut shadowed, mut legs_flown) = (0, 0, 0);
    for round in 0..500 {
        let (gravity, drag, terms) = kinds[round % kinds.len()];
        let lanes = 1 + (round / kinds.len()) % (3 * LANES);
        let pairs: Vec<Pair> = (0..lanes)
            .map(|_| {
                let mut body = || Body {
                    ballistic_m2_kg: [0.0, 0.01, 0.03][(rng.next_u64() % 3) as usize],
                    srp_m2_kg: [0.0, 0.01, 0.02][(rng.next_u64() % 3) as usize],
                };
                let (target, chaser) = (body(), body());
                let epoch_tt_s = rng.uniform(-1e9, 1e9);
                let forces = ForceModel::earth(gravity, drag).with_far(FarWorld {
                    terms,
                    ephemeris: Arc::new(Ephemeris::analytic(epoch_tt_s, 86_400.0)),
                });
                let mut p = Pair::earth(forces, target, chaser);
                p.t0_s = rng.uniform(0.0, 3.0 * 86_400.0);
                p
            })
            .collect();
        assert!(pairs.iter().all(Pair::flies_in_lanes));
        let legs: Vec<_> = pairs
            .iter()
            .map(|p| {
                let (s, dt, first) = random_pair_leg(&mut rng);
                (p, s, dt, first)
            })
            .collect();
        below += lanes_equal_alone(&legs, round);
        legs_flown += lanes as u32;
        // A leg whose target went from sunlight to shadow or back had its steps cut.
        for (p, s, dt, first) in &legs {
            let (Some(far), Ok((end, _))) = (&p.forces.far, p.propagate_from(s, *dt, *first))
            else {
                continue;
            };
            let sun = |t: f64| far.ephemeris.at(p.t0_s + t).0;
            let lit = |r: Vec3, t: f64| sunlit_fraction(r, sun(t)) > 0.5;
            shadowed += (terms.srp && lit(s.target.r_km, 0.0) != lit(end.target.r_km, *dt)) as u32;
        }
    }
    assert!(
        below > 10 && below < legs_flown / 2,
        "{below} of {legs_flown} legs fell below the floor"
    );
    assert!(shadowed > 20, "{shadowed} legs crossed the shadow's edge");
}

#[test]
fn a_dense_path_read_in_order_is_the_path_searched_and_the_integration_at_each_instant() {
    // A watch reads a pair's dense path in order from a hint (DensePath::at_near); read so, backwards
    // and at random, it gives what the search gives bit for bit, and at each instant the chaser's
    // offset near the pair integrated to that instant on its own (an independent integration):
    // within 1e-4 of the offset in position and 1e-3 in velocity. The quintic between steps of
    // minutes (a tenth to a half of a radian of the orbit) errs by the sixth power of the step:
    // up to 5e-5 and 5e-4 were seen, millimetres at a closest approach of a hundred metres.
    use rpod_physics::forces::{Body, ForceModel, GravityModel};
    use rpod_physics::pair::Pair;
    let mut rng = TestRng(29);
    let body = Body {
        ballistic_m2_kg: 0.01,
        srp_m2_kg: 0.0,
    };
    let pair = Pair::earth(ForceModel::earth(GravityModel::J2, true), body, body);
    let mut checked = 0;
    for _ in 0..40 {
        let (s, dt, first) = random_pair_leg(&mut rng);
        let Ok((_, _, path)) = pair.propagate_dense(&s, dt, first) else {
            continue;
        };
        if dt == 0.0 {
            continue;
        }
        let k = 1 + (rng.next_u64() % 97) as usize;
        let mut ts: Vec<f64> = (0..=k).map(|i| dt * i as f64 / k as f64).collect();
        let forwards = ts.clone();
        ts.extend(forwards.iter().rev());
        ts.extend((0..50).map(|_| rng.uniform(0.0, dt)));
        let hint = std::cell::Cell::new(0);
        for &t in &ts {
            let near = path.at_near(t, &hint).unwrap();
            assert_eq!(near, path.at(t).unwrap(), "the step at {t} s of {dt} s");
        }
        for &t in &forwards[1..] {
            let (at, _) = path.at(t).unwrap();
            let (flown, _) = pair.propagate_from(&s, t, first).unwrap();
            let dr = (at.offset_r_km - flown.offset_r_km).norm();
            let dv = (at.offset_v_kmps - flown.offset_v_kmps).norm();
            let (rr, rv) = (
                dr / flown.offset_r_km.norm(),
                dv / flown.offset_v_kmps.norm(),
            );
            assert!(rr < 1e-4 && rv < 1e-3, "{rr:e}, {rv:e} at {t} s of {dt} s");
            checked += 1;
        }
    }
    assert!(checked > 500, "{checked} instants checked");
}
