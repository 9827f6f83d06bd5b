//! The four maneuvers against closed forms, scaling laws and the seed study's recomputed trends.

use rpod_physics::Vec3;
use rpod_physics::consts::{mean_motion_rad_s, orbit_radius_km};
use rpod_physics::frames::CircularTarget;
use rpod_physics::maneuver::{self, Failure, Linear, ManeuverKind, Nominal, Plan, TwoBody};

fn circle(kind: ManeuverKind, size_km: f64, impulses: u32, altitude_km: f64) -> (Plan, f64) {
    let n = mean_motion_rad_s(orbit_radius_km(altitude_km));
    (Plan::circle(kind, size_km, n, impulses, 1), n)
}

/// Δv (m/s) of a plan over two-body truth.
fn two_body(plan: &Plan, n: f64, altitude_km: f64) -> Result<f64, Failure> {
    let mut truth = TwoBody::new(CircularTarget::new(orbit_radius_km(altitude_km)));
    Ok(maneuver::fly(plan, n, &mut truth, &mut Nominal)?.dv_total_kmps * 1e3)
}

/// Δv (m/s) of a plan with CW dynamics as the truth.
fn ideal(plan: &Plan, n: f64) -> f64 {
    maneuver::fly(plan, n, &mut Linear::new(n), &mut Nominal)
        .unwrap()
        .dv_total_kmps
        * 1e3
}

#[test]
fn in_cw_dynamics_the_nmc_is_free_and_the_circle_costs_its_closed_form() {
    for size in [1.0, 100.0, 1000.0] {
        for n_imp in [4, 16, 64] {
            let (p, n) = circle(ManeuverKind::Nmc, size, n_imp, 2000.0);
            assert!(
                ideal(&p, n) < 1e-9 * size,
                "NMC {size} km, {n_imp} burns: {}",
                ideal(&p, n)
            );
        }
    }
    // docs/reference-cases.md, "The forced circle in CW dynamics": 500 km altitude, b = 1 km.
    for (n_imp, want) in [
        (4, 4.03983),
        (16, 10.06062),
        (64, 10.68006),
        (256, 10.72032),
    ] {
        let (p, n) = circle(ManeuverKind::ForcedCircle, 1.0, n_imp, 500.0);
        let got = ideal(&p, n);
        assert!(
            (got - want).abs() < 0.6e-5,
            "forced circle, {n_imp} burns: {got} vs {want}"
        );
        assert!(
            got < 9.688448 * n * 1e3,
            "below the continuous-thrust limit"
        );
    }
    // And the limit itself: 9.688448 n b.
    let (_, n) = circle(ManeuverKind::ForcedCircle, 1.0, 4, 500.0);
    assert!((9.688448 * n * 1e3 - 10.72301).abs() < 1e-5);
}

fn slope(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    (f(b) / f(a)).ln() / (b / a).ln()
}

#[test]
fn nmc_correction_scales_as_size_squared_and_the_circle_as_size() {
    for alt in [500.0, 2000.0] {
        for n_imp in [4, 8, 16, 32, 64] {
            let nmc = |s: f64| {
                let (p, n) = circle(ManeuverKind::Nmc, s, n_imp, alt);
                two_body(&p, n, alt).unwrap()
            };
            let fc = |s: f64| {
                let (p, n) = circle(ManeuverKind::ForcedCircle, s, n_imp, alt);
                two_body(&p, n, alt).unwrap()
            };
            let k = slope(nmc, 1.0, 10.0);
            assert!(
                (k - 2.0).abs() < 0.02,
                "NMC slope {k} at {alt} km, {n_imp} burns"
            );
            let k = slope(fc, 1.0, 10.0);
            assert!(
                (k - 1.0).abs() < 0.02,
                "forced-circle slope {k} at {alt} km, {n_imp} burns"
            );
        }
    }
}

fn sizes() -> Vec<f64> {
    (0..=12).map(|i| 10f64.powf(i as f64 / 4.0)).collect()
}

#[test]
fn seed_study_trends_in_the_number_of_burns() {
    for alt in [500.0, 2000.0] {
        for size in sizes() {
            let cost = |kind, n_imp| {
                let (p, n) = circle(kind, size, n_imp, alt);
                two_body(&p, n, alt)
            };
            let nmc: Vec<_> = [4, 8, 16, 32, 64]
                .iter()
                .map(|&k| cost(ManeuverKind::Nmc, k))
                .collect();
            if nmc.iter().any(|c| c.is_err()) {
                assert!(
                    alt == 500.0 && size > 400.0,
                    "only large NMCs about a low orbit dip below the surface"
                );
                continue;
            }
            let nmc: Vec<f64> = nmc.into_iter().map(Result::unwrap).collect();
            assert!(
                nmc[0] < nmc[1],
                "NMC {size} km at {alt} km: 4 burns cost less than 8 ({nmc:?})"
            );
            for w in nmc[1..].windows(2) {
                assert!(
                    w[1] < w[0],
                    "NMC {size} km at {alt} km: more burns from 8 up cost less ({nmc:?})"
                );
            }
            let fc: Vec<f64> = [4, 8, 16, 32, 64]
                .iter()
                .map(|&k| cost(ManeuverKind::ForcedCircle, k).unwrap())
                .collect();
            for w in fc.windows(2) {
                assert!(
                    w[1] > w[0],
                    "forced circle {size} km at {alt} km: more burns cost more ({fc:?})"
                );
            }
        }
    }
}

#[test]
fn forced_circle_beats_the_nmc_only_with_few_burns_at_large_sizes() {
    let alt = 2000.0;
    let cost = |kind, size, n_imp| {
        let (p, n) = circle(kind, size, n_imp, alt);
        two_body(&p, n, alt).unwrap()
    };
    assert!(cost(ManeuverKind::ForcedCircle, 1000.0, 4) < cost(ManeuverKind::Nmc, 1000.0, 4));
    for size in [1.0, 10.0, 100.0] {
        for n_imp in [4, 8, 16, 32, 64] {
            assert!(
                cost(ManeuverKind::Nmc, size, n_imp)
                    < cost(ManeuverKind::ForcedCircle, size, n_imp)
            );
        }
    }
    for n_imp in [8, 16, 32, 64] {
        assert!(
            cost(ManeuverKind::Nmc, 1000.0, n_imp)
                < cost(ManeuverKind::ForcedCircle, 1000.0, n_imp)
        );
    }
}

#[test]
fn intercepts_one_burn_alike_and_cw_transfer_cheaper_with_more() {
    let alt = 2000.0;
    let n = mean_motion_rad_s(orbit_radius_km(alt));
    let plan = |kind, start: Vec3, impulses| Plan::Intercept {
        kind,
        start_km: start,
        goal_km: Vec3::ZERO,
        span_s: 3600.0,
        impulses,
    };
    for start in [
        Vec3::new(0.0, -10.0, 0.0),
        Vec3::new(-10.0, 0.0, 0.0),
        Vec3::new(0.0, -250.0, 0.0),
        Vec3::new(-100.0, 0.0, 0.0),
    ] {
        let cw1 = two_body(&plan(ManeuverKind::InterceptCw, start, 1), n, alt).unwrap();
        let line1 = two_body(&plan(ManeuverKind::InterceptLine, start, 1), n, alt).unwrap();
        assert!(
            (cw1 - line1).abs() <= 1e-9 * cw1,
            "one burn: {cw1} vs {line1}"
        );
        for k in [2, 4, 8, 16, 32, 64] {
            let cw = two_body(&plan(ManeuverKind::InterceptCw, start, k), n, alt).unwrap();
            let line = two_body(&plan(ManeuverKind::InterceptLine, start, k), n, alt).unwrap();
            assert!(
                cw < line,
                "{k} burns from {start:?}: CW {cw} vs line {line}"
            );
        }
    }
}

#[test]
fn a_large_nmc_about_a_low_orbit_dips_below_the_surface() {
    let (p, n) = circle(ManeuverKind::Nmc, 1000.0, 16, 500.0);
    match two_body(&p, n, 500.0) {
        Err(Failure::BelowSurface { min_radius_km, .. }) => assert!(min_radius_km < 6378.137),
        other => panic!("expected below-surface, got {other:?}"),
    }
    // The CW ideal of the same plan knows no Earth and flies.
    assert!(ideal(&p, n) < 1e-6);
}

#[test]
fn nmc_mismatch_scales_as_mean_motion_times_size_squared_over_radius() {
    // Dimensional analysis of the leading nonlinearity: Δv ~ n d^2 / R, i.e. d^2 R^-2.5.
    let cost = |size: f64, alt: f64| {
        let (p, n) = circle(ManeuverKind::Nmc, size, 16, alt);
        two_body(&p, n, alt).unwrap()
    };
    let (r1, r2) = (orbit_radius_km(1000.0), orbit_radius_km(20000.0));
    let radius_exponent = (cost(2.0, 20000.0) / cost(2.0, 1000.0)).ln() / (r2 / r1).ln();
    assert!(
        (radius_exponent + 2.5).abs() < 0.01,
        "radius exponent {radius_exponent}"
    );
    let size_exponent = (cost(4.0, 20000.0) / cost(1.0, 20000.0)).ln() / 4f64.ln();
    assert!(
        (size_exponent - 2.0).abs() < 0.005,
        "size exponent {size_exponent}"
    );
}

#[test]
fn intercepts_ideal_in_closed_form_is_the_cw_flight() {
    // The closed form against the flight it stands for (CW truth, CW guidance, no errors), over
    // starts along and across the track, out of plane, burn counts and altitudes; and its refusals.
    let flown = |p: &Plan, n: f64| maneuver::fly(p, n, &mut Linear::new(n), &mut Nominal);
    let plan = |kind, start_km, span_s, impulses| Plan::Intercept {
        kind,
        start_km,
        goal_km: Vec3::ZERO,
        span_s,
        impulses,
    };
    let mut compared = 0;
    for kind in [ManeuverKind::InterceptCw, ManeuverKind::InterceptLine] {
        for start in [
            Vec3::new(0.0, -10.0, 0.0),
            Vec3::new(-100.0, 0.0, 0.0),
            Vec3::new(3.0, -500.0, 2.0),
        ] {
            for impulses in [1, 2, 7, 64] {
                for (altitude_km, span_s) in [(400.0, 600.0), (2000.0, 3600.0), (35786.0, 40000.0)]
                {
                    let n = mean_motion_rad_s(orbit_radius_km(altitude_km));
                    let p = plan(kind, start, span_s, impulses);
                    let want = flown(&p, n).unwrap().dv_total_kmps;
                    let got = maneuver::intercept_ideal_kmps(&p, n)
                        .expect("a closed form")
                        .unwrap();
                    assert!(
                        (got - want).abs() <= 1e-12 * want,
                        "{kind:?} from {start:?}, {impulses} burns, {altitude_km} km: {got} vs {want}"
                    );
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 72);
    let n = mean_motion_rad_s(orbit_radius_km(2000.0));
    let half = std::f64::consts::PI / n;
    // A CW intercept whose remaining times come within 0.01 rad of half a revolution (here 0.005),
    // or of none, is flown, not closed.
    for span_s in [(std::f64::consts::PI - 0.005) / n, 1.5 * half, 0.005 / n] {
        let near = plan(
            ManeuverKind::InterceptCw,
            Vec3::new(0.0, -10.0, 0.0),
            span_s,
            1,
        );
        assert!(
            maneuver::intercept_ideal_kmps(&near, n).is_none(),
            "{span_s} s"
        );
        assert!(flown(&near, n).is_ok());
    }
    // Legs of half a revolution cannot steer out of plane: both fail the same way, at the first burn.
    let stuck = plan(
        ManeuverKind::InterceptLine,
        Vec3::new(0.0, -10.0, 1.0),
        2.0 * half,
        2,
    );
    let closed = maneuver::intercept_ideal_kmps(&stuck, n).expect("a closed form");
    assert_eq!(closed.unwrap_err(), flown(&stuck, n).unwrap_err());
    assert!(matches!(closed, Err(Failure::Guidance { burn: 0, .. })));
    // Circles are not intercepts.
    let (c, n) = circle(ManeuverKind::Nmc, 1.0, 8, 2000.0);
    assert!(maneuver::intercept_ideal_kmps(&c, n).is_none());
}
