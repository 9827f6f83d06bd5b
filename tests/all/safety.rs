//! Safety: the closest approach between burns, the keep-out zones and the abort drifts, against
//! CW's closed forms, a brute-force search of the same coasts, and the same flights integrated at
//! 1e-12; the summary's shares against the runs' flags and their published intervals.

use crate::common::*;
use rpod_physics::consts::{mean_motion_rad_s, orbit_radius_km};
use rpod_physics::forces::{Body, ForceModel, GravityModel};
use rpod_physics::frames::CircularTarget;
use rpod_physics::maneuver::watch::{Corridor, Motion, SpeedLimit, observe_beside};
use rpod_physics::maneuver::{
    self, CrossTrack, CwGuidance, Kepler, Linear, ManeuverKind, Nominal, Perturbed, Plan, Safety,
    Truth, TwoBody, Watch, Zones,
};
use rpod_physics::pair::Pair;
use rpod_physics::{HillState, Vec3};
use std::f64::consts::{PI, TAU};

fn n_at(altitude_km: f64) -> f64 {
    mean_motion_rad_s(orbit_radius_km(altitude_km))
}

/// Flies `plan` in `truth` with CW guidance, watched against `zones`, drifting `abort_revs`
/// revolutions from each burn: the watch.
fn watched<T: Truth>(plan: &Plan, n: f64, truth: &mut T, zones: Zones, abort_revs: f64) -> Safety {
    let period = TAU / n;
    let abort = (abort_revs > 0.0).then_some(abort_revs * period);
    let mut s = Safety::new(plan, zones, period, abort).keeping_drifts();
    maneuver::fly_observed(plan, &mut CwGuidance::new(n), truth, &mut Nominal, &mut s).unwrap();
    s
}

#[test]
fn in_cw_dynamics_the_nmc_keeps_its_radial_axis_and_the_safety_ellipse_its_smaller_axis() {
    let n = n_at(500.0);
    for (b, impulses) in [(1.0, 8), (3.0, 16), (0.2, 5)] {
        let plan = Plan::circle(ManeuverKind::Nmc, b, n, impulses, 1);
        let s = watched(&plan, n, &mut Linear::new(n), Zones::default(), 0.0);
        assert_close(
            s.flight.closest.range_km,
            b,
            1e-9 * b,
            "planar NMC's closest approach",
        );
        // x = b cos nt, z = 0: the radial/cross-track separation falls to 0 at the quarter periods.
        assert!(s.flight.closest.rc_km < 1e-9 * b);
    }
    for (b, c) in [(1.0, 0.5), (0.5, 1.0), (2.0, 2.0)] {
        let ellipse = |phase_deg: f64| {
            let plan = Plan::circle(ManeuverKind::Nmc, b, n, 12, 2)
                .with_cross_track(CrossTrack::new(c, phase_deg.to_radians()));
            watched(&plan, n, &mut Linear::new(n), Zones::default(), 0.0)
                .flight
                .closest
        };
        let safe = ellipse(0.0);
        assert_close(
            safe.rc_km,
            f64::min(b, c),
            1e-9,
            "safety ellipse: min(b, c)",
        );
        let crossing = ellipse(90.0);
        assert!(
            crossing.rc_km < 1e-9,
            "in phase it crosses the along-track axis: {crossing:?}"
        );
    }
}

#[test]
fn an_abort_drift_follows_cws_closed_forms() {
    let n = n_at(400.0);
    let zones = Zones::default();
    // At rest on V-bar, a chaser whose burn does not happen stays where it is.
    let mut t = Linear::new(n);
    t.reset(HillState::new(Vec3::new(0.0, -5.0, 0.0), Vec3::ZERO));
    let mut w = Watch::new(zones, TAU / n);
    let end = t.drift(2.0 * TAU / n, &mut w, true).unwrap();
    assert_close(w.closest.range_km, 5.0, 1e-12, "held range");
    assert_vec_close(end.rho_km, Vec3::new(0.0, -5.0, 0.0), 1e-12, "held point");
    // A tangential Δv from rest at the origin: x = (2Δv/n)(1 − cos nt), y = (4Δv/n) sin nt − 3Δv t.
    let dv = 1e-3;
    let mut t = Linear::new(n);
    t.reset(HillState::new(Vec3::ZERO, Vec3::new(0.0, dv, 0.0)));
    let half = t
        .drift(PI / n, &mut Watch::new(zones, TAU / n), true)
        .unwrap();
    assert_close(
        half.rho_km.x,
        4.0 * dv / n,
        1e-12,
        "radial excursion's peak 4Δv/n",
    );
    let rev = t
        .drift(TAU / n, &mut Watch::new(zones, TAU / n), true)
        .unwrap();
    assert_close(
        rev.rho_km.y,
        -6.0 * PI * dv / n,
        1e-9,
        "along-track after a revolution −6πΔv/n",
    );
    assert_close(rev.rho_km.x, 0.0, 1e-12, "back on V-bar after a revolution");
    // The intercept's first burn not happening leaves the chaser at its start: the drift's range.
    let plan = Plan::Intercept {
        kind: ManeuverKind::InterceptCw,
        start_km: Vec3::new(0.0, -5.0, 0.0),
        goal_km: Vec3::new(0.0, -0.2, 0.0),
        span_s: 3000.0,
        impulses: 1,
    };
    let s = watched(&plan, n, &mut Linear::new(n), zones, 1.0);
    let drifts = s.drifts.unwrap();
    assert_close(
        drifts[0].range_km,
        5.0,
        1e-12,
        "burn 0 skipped: the start held",
    );
}

/// The least range of `m` by brute force: 10⁵ samples, the least refined by bisection on ρ·ρ̇.
fn brute_force_range(m: &dyn Motion) -> f64 {
    let (t0, t1) = m.span();
    let k = 100_000;
    let t = |i: usize| t0 + (t1 - t0) * i as f64 / k as f64;
    let (i, _) = (0..=k)
        .map(|i| (i, m.at(t(i)).rho_km.norm()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let f = |t: f64| {
        let s = m.at(t);
        s.rho_km.dot(s.rhodot_kmps)
    };
    let (mut a, mut b) = (t(i.saturating_sub(1)), t((i + 1).min(k)));
    let end = m.at(t(i)).rho_km.norm();
    if !(f(a) < 0.0 && f(b) > 0.0) {
        return end; // an end of the coast
    }
    for _ in 0..200 {
        let c = 0.5 * (a + b);
        if f(c) < 0.0 { a = c } else { b = c }
    }
    m.at(0.5 * (a + b)).rho_km.norm().min(end)
}

#[test]
fn the_closest_approach_equals_a_brute_force_search_of_the_same_coast_in_every_truth() {
    let mut rng = TestRng(2026);
    let alt = 500.0;
    let r = orbit_radius_km(alt);
    let n = n_at(alt);
    let target = CircularTarget::new(r);
    let elliptic = from_elements(398600.4418, r / 0.9, 0.1, 0.9, 0.3, 0.2, 0.4);
    let body = Body {
        ballistic_m2_kg: 0.01,
        srp_m2_kg: 0.0,
    };
    let pair = Pair::earth(ForceModel::earth(GravityModel::J2, true), body, body);
    for trial in 0..12 {
        let start = HillState::new(
            Vec3::new(
                rng.uniform(-2.0, 2.0),
                rng.uniform(-5.0, 5.0),
                rng.uniform(-1.0, 1.0),
            ),
            Vec3::new(
                rng.uniform(-2e-3, 2e-3),
                rng.uniform(-2e-3, 2e-3),
                rng.uniform(-1e-3, 1e-3),
            ),
        );
        let span = rng.uniform(0.2, 1.5) * TAU / n;
        let truths: [Box<dyn Truth>; 4] = [
            Box::new(Linear::new(n)),
            Box::new(TwoBody::new(target)),
            Box::new(Kepler::new(elliptic)),
            Box::new(Perturbed::new(pair.clone(), target.state_at(0.0))),
        ];
        for (k, mut truth) in truths.into_iter().enumerate() {
            truth.reset(start);
            let m = truth.motion(span).unwrap();
            let mut w = Watch::new(Zones::default(), TAU / n);
            w.observe(&*m, true);
            let brute = brute_force_range(&*m);
            let found = w.closest.range_km;
            assert!(
                found <= brute * (1.0 + 1e-9),
                "trial {trial}, truth {k}: found {found} above the brute force's {brute}"
            );
            assert_close(
                found,
                brute,
                1e-9 * brute,
                &format!("trial {trial}, truth {k}"),
            );
        }
    }
}

#[test]
fn a_numerical_motion_sampled_four_at_a_time_is_its_instants_read_one_by_one() {
    // A watch samples an integrated pair's motion on a grid, four instants side by side
    // (PairMotion's sample); each must be bit for bit what Motion::at gives at that instant alone
    // (itself tested against the integration), with grids of every length past and below four, in
    // worlds whose steps are cut at the Earth's shadow and whose chasers sit metres to kilometres away.
    use rpod_physics::far::{Ephemeris, FarTerms, FarWorld};
    use rpod_physics::maneuver::watch::grid_time;
    let mut rng = TestRng(4096);
    let body = Body {
        ballistic_m2_kg: 0.01,
        srp_m2_kg: 0.02,
    };
    let far = ForceModel::earth(GravityModel::Zonal, true).with_far(FarWorld {
        terms: FarTerms {
            sun: true,
            moon: true,
            srp: true,
        },
        ephemeris: std::sync::Arc::new(Ephemeris::analytic(0.0, 5.0 * 86_400.0)),
    });
    let mut sampled = 0;
    for (w, forces) in [ForceModel::earth(GravityModel::J2, true), far]
        .into_iter()
        .enumerate()
    {
        let pair = Pair::earth(forces, body, body);
        for trial in 0..12 {
            let alt = rng.uniform(400.0, 1500.0);
            let n = n_at(alt);
            let target = CircularTarget::new(orbit_radius_km(alt)).state_at(rng.uniform(0.0, 1e4));
            let mut truth = Perturbed::new(pair.clone(), target);
            let scale = 10f64.powf(rng.uniform(-2.0, 1.0));
            truth.reset(HillState::new(
                Vec3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                ) * scale,
                Vec3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                ) * (scale * n),
            ));
            let m = truth.motion(rng.uniform(0.05, 2.5) * TAU / n).unwrap();
            for k in (0..=9).chain([31, 64 + trial]) {
                let mut i = 0;
                m.sample(k, &mut |t, s| {
                    assert_eq!(
                        t,
                        grid_time(m.span(), i, k),
                        "world {w}, trial {trial}, {i} of {k}"
                    );
                    assert_eq!(*s, m.at(t), "world {w}, trial {trial}, {i} of {k} at {t} s");
                    i += 1;
                });
                assert_eq!(
                    i,
                    k + 1,
                    "world {w}, trial {trial}: every instant of {k} steps"
                );
                sampled += i;
            }
        }
    }
    assert!(sampled > 3000, "{sampled} instants");
}

#[test]
fn watched_flights_agree_with_the_same_flights_integrated_at_1e_12() {
    let alt = 400.0;
    let r = orbit_radius_km(alt);
    let n = n_at(alt);
    let zones = Zones {
        sphere_km: Some(0.3),
        ..Default::default()
    };
    let body = Body {
        ballistic_m2_kg: 0.01,
        srp_m2_kg: 0.0,
    };
    let tight = |gravity| {
        let mut p = Pair::earth(ForceModel::earth(gravity, false), body, body);
        p.integrator = rpod_physics::ode::Dop853::new(1e-12, 1e-12);
        p
    };
    let target = CircularTarget::new(r);
    let plans = [
        Plan::circle(ManeuverKind::Nmc, 2.0, n, 8, 1),
        Plan::Intercept {
            kind: ManeuverKind::InterceptLine,
            start_km: Vec3::new(0.0, -3.0, 0.0),
            goal_km: Vec3::new(0.0, -0.5, 0.0),
            span_s: 2400.0,
            impulses: 4,
        },
    ];
    for plan in plans {
        for gravity in [GravityModel::PointMass, GravityModel::J2] {
            let sweep = Pair::earth(ForceModel::earth(gravity, false), body, body);
            let fast = match gravity {
                GravityModel::PointMass => watched(&plan, n, &mut TwoBody::new(target), zones, 1.5),
                _ => watched(
                    &plan,
                    n,
                    &mut Perturbed::new(sweep, target.state_at(0.0)),
                    zones,
                    1.5,
                ),
            };
            let exact = watched(
                &plan,
                n,
                &mut Perturbed::new(tight(gravity), target.state_at(0.0)),
                zones,
                1.5,
            );
            let what = format!("{:?} under {gravity:?}", plan.kind());
            let (f, e) = (fast.flight.closest, exact.flight.closest);
            assert_close(
                f.range_km,
                e.range_km,
                1e-4 * e.range_km,
                &format!("{what}: range"),
            );
            assert_close(
                f.rc_km,
                e.rc_km,
                1e-4 * e.rc_km.max(1e-3),
                &format!("{what}: rc"),
            );
            let (fa, ea) = (fast.aborts, exact.aborts);
            assert_close(
                fa.range_km,
                ea.range_km,
                1e-4 * ea.range_km,
                &format!("{what}: abort"),
            );
            assert_eq!(fa.worst_burn, ea.worst_burn, "{what}: worst burn");
            assert_eq!(fa.violated, ea.violated, "{what}: abort violation");
        }
    }
}

/// Uniform motion from `from` to `to` over `span_s`: the zones' closed forms are its geometry.
struct Line {
    from: Vec3,
    to: Vec3,
    span_s: f64,
}

impl Motion for Line {
    fn span(&self) -> (f64, f64) {
        (0.0, self.span_s)
    }
    fn at(&self, t_s: f64) -> HillState {
        let v = (self.to - self.from) / self.span_s;
        HillState::new(self.from + v * t_s, v)
    }
}

#[test]
fn zones_are_entered_where_the_motion_enters_them() {
    let n = n_at(500.0);
    let zones = Zones {
        sphere_km: Some(0.5),
        ellipsoid_km: Some(Vec3::new(0.3, 1.0, 0.3)),
        corridor: Some(Corridor {
            axis: Vec3::new(0.0, -1.0, 0.0),
            half_angle_rad: 10f64.to_radians(),
            range_km: 1.0,
        }),
        speed: Some(SpeedLimit {
            v0_kmps: 5e-3,
            k: 2.0,
            n_rad_s: n,
        }),
    };
    let watch = |line: &Line, charged: bool| {
        let mut w = Watch::new(zones, TAU / n);
        w.observe(line, charged);
        w.closest
    };
    // Passing the target on V-bar at a radial miss: the least range is the miss; the sphere is
    // entered below 0.5 km, the ellipsoid (0.3 km radially) below 0.3 km.
    for (miss, sphere, ellipsoid) in [(0.1, true, true), (0.4, true, false), (0.7, false, false)] {
        let line = Line {
            from: Vec3::new(miss, -2.0, 0.0),
            to: Vec3::new(miss, 1.7, 0.0),
            span_s: 1000.0,
        };
        let c = watch(&line, true);
        assert_close(c.range_km, miss, 1e-12, "least range of a pass");
        assert_close(c.range_t_s, 2.0 / 3.7 * 1000.0, 1e-6, "when");
        assert_eq!(
            (c.sphere, c.ellipsoid),
            (sphere, ellipsoid),
            "a pass at {miss} km"
        );
        // Not charged (a final approach to a goal inside the zones): neither is broken.
        let c = watch(&line, false);
        assert!(!c.sphere && !c.ellipsoid);
    }
    // Approaches along the corridor's axis: within 10° of it inside 1 km, or not.
    for (lateral, end_y, broken) in [(0.0, -0.05, false), (0.1, -0.7, false), (0.3, -0.5, true)] {
        let line = Line {
            from: Vec3::new(lateral, -2.0, 0.0),
            to: Vec3::new(lateral, end_y, 0.0),
            span_s: 2000.0,
        };
        assert_eq!(watch(&line, true).corridor, broken, "lateral {lateral} km");
    }
    // The speed limit v0 + k n |ρ|: 1.5 m/s is within it everywhere; 6 m/s breaks it near the target
    // (5 m/s + 2 n · 0.1 km there) but not 2 km out.
    for (span_s, broken) in [(2600.0, false), (650.0, true)] {
        let line = Line {
            from: Vec3::new(0.0, -4.0, 0.0),
            to: Vec3::new(0.0, -0.1, 0.0),
            span_s,
        };
        assert_eq!(watch(&line, true).speed, broken, "over {span_s} s");
    }
}

#[test]
fn two_body_drifts_watched_side_by_side_find_what_each_finds_alone() {
    // The abort drifts of a two-body flight are watched four at a time, sampled side by side: each
    // watch must see its own samples in its own order, whatever the others are doing (spans of
    // other lengths, an empty one, other zones charged), and find the same bits.
    let mut rng = TestRng(77);
    let n = n_at(700.0);
    let r = orbit_radius_km(700.0);
    let zones = Zones {
        sphere_km: Some(0.8),
        ellipsoid_km: Some(Vec3::new(0.5, 1.5, 0.5)),
        corridor: Some(Corridor {
            axis: Vec3::new(0.0, -1.0, 0.0),
            half_angle_rad: 15f64.to_radians(),
            range_km: 2.0,
        }),
        speed: Some(SpeedLimit {
            v0_kmps: 1e-3,
            k: 1.0,
            n_rad_s: n,
        }),
    };
    let inclined = from_elements(398600.4418, r, 0.0, 0.9, 0.3, 0.2, 0.4);
    let eccentric = from_elements(398600.4418, r / 0.9, 0.1, 0.9, 0.3, 0.2, 0.4);
    let bits = |c: &maneuver::Closest| format!("{c:?}");
    let below = |rng: &mut TestRng, k: u64| (rng.next_u64() % k) as usize;
    for trial in 0..24 {
        let mut truths: Vec<Box<dyn Truth>> = vec![
            Box::new(TwoBody::new(CircularTarget::new(r))),
            Box::new(Kepler::new(inclined)),
            Box::new(Kepler::new(eccentric)),
        ];
        let lanes = 1 + trial % 4;
        let mut motions = Vec::new();
        let mut charged = Vec::new();
        for l in 0..lanes {
            let truth = &mut truths[(trial + l) % 3];
            let scale = [0.3, 3.0, 40.0][below(&mut rng, 3)];
            truth.reset(HillState::new(
                Vec3::new(
                    scale * rng.uniform(-1.0, 1.0),
                    scale * rng.uniform(-2.0, 2.0),
                    scale * rng.uniform(-1.0, 1.0),
                ),
                Vec3::new(
                    n * scale * rng.uniform(-1.0, 1.0),
                    n * scale * rng.uniform(-1.0, 1.0),
                    n * scale * rng.uniform(-1.0, 1.0),
                ),
            ));
            // Drifts that start at different times of the flight.
            let t0 = truth.now_s() + rng.uniform(0.0, 3.0) * TAU / n;
            truth.coast_to(t0, 0).unwrap();
            // Two revolutions mostly, a shorter span, and in every fifth trial none at all.
            let span = match below(&mut rng, 4) {
                _ if trial % 5 == 1 && l == 0 => 0.0,
                0 => rng.uniform(0.1, 1.3),
                _ => 2.0,
            } * TAU
                / n;
            motions.push(truth.two_body_motion(span).expect("a two-body world"));
            charged.push(below(&mut rng, 3) != 0);
        }
        let alone: Vec<String> = motions
            .iter()
            .zip(&charged)
            .map(|(m, c)| {
                let mut w = Watch::new(zones, TAU / n);
                w.observe(m, *c);
                bits(&w.closest)
            })
            .collect();
        let kepler: Vec<_> = motions.iter().collect();
        let mut watches = vec![Watch::new(zones, TAU / n); lanes];
        observe_beside(&mut watches, &kepler, &charged);
        let beside: Vec<String> = watches.iter().map(|w| bits(&w.closest)).collect();
        assert_eq!(beside, alone, "trial {trial}");
    }
}

#[test]
fn a_flights_coasts_and_drifts_put_off_and_watched_four_at_a_time_equal_them_one_at_a_time() {
    // Circles whose burn counts leave one to three coasts and drifts for the flight's end, and
    // approaches whose last leg alone enters the sphere about their goal (that leg and the last
    // drift not charged); circular, inclined and eccentric targets. The flags must differ between
    // flights for the comparison to mean anything: each is counted below.
    let n = n_at(600.0);
    let r = orbit_radius_km(600.0);
    let inclined = from_elements(398600.4418, r, 0.0, 0.9, 0.3, 0.2, 0.4);
    let eccentric = from_elements(398600.4418, r / 0.95, 0.05, 0.7, 0.1, 0.2, 0.3);
    let mut flights: Vec<(Plan, Zones)> = Vec::new();
    for (impulses, b, sphere, corridor, v0) in [
        (5, 2.0, 1.0, 1.5, 0.2),
        (7, 10.0, 12.0, 0.9, 3.0),
        (16, 1.0, 0.5, 1.5, 3.0),
        (6, 30.0, 40.0, 0.9, 0.2),
    ] {
        let zones = Zones {
            sphere_km: Some(sphere),
            ellipsoid_km: Some(Vec3::new(0.4 * b, 1.2 * b, 0.4 * b)),
            corridor: Some(Corridor {
                axis: Vec3::new(0.0, -1.0, 0.0),
                half_angle_rad: 20f64.to_radians(),
                range_km: corridor * b,
            }),
            speed: Some(SpeedLimit {
                v0_kmps: v0 * n * b,
                k: 1.0,
                n_rad_s: n,
            }),
        };
        for kind in [ManeuverKind::Nmc, ManeuverKind::ForcedCircle] {
            flights.push((Plan::circle(kind, b, n, impulses, 1), zones));
        }
    }
    for (kind, impulses, speed) in [
        (ManeuverKind::InterceptLine, 5, 5e-3),
        (ManeuverKind::InterceptCw, 6, 1e-3),
        (ManeuverKind::InterceptLine, 3, 1e-4),
    ] {
        let plan = Plan::Intercept {
            kind,
            start_km: Vec3::new(0.0, -10.0, 0.0),
            goal_km: Vec3::new(0.0, -0.3, 0.0),
            span_s: 3000.0,
            impulses,
        };
        let zones = Zones {
            sphere_km: Some(1.0),
            ellipsoid_km: None,
            corridor: Some(Corridor {
                axis: Vec3::new(0.0, -1.0, 0.0),
                half_angle_rad: 5f64.to_radians(),
                range_km: 12.0,
            }),
            speed: Some(SpeedLimit {
                v0_kmps: speed,
                k: 0.0,
                n_rad_s: n,
            }),
        };
        flights.push((plan, zones));
    }
    let mut broken = [0usize; 4];
    for (plan, zones) in &flights {
        for c in [
            same_one_at_a_time(
                plan,
                *zones,
                n,
                || TwoBody::new(CircularTarget::new(r)),
                "circular",
            ),
            same_one_at_a_time(plan, *zones, n, || Kepler::new(inclined), "inclined"),
            same_one_at_a_time(plan, *zones, n, || Kepler::new(eccentric), "eccentric"),
        ] {
            for (k, flag) in [c.sphere, c.ellipsoid, c.corridor, c.speed]
                .into_iter()
                .enumerate()
            {
                broken[k] += flag as usize;
            }
        }
    }
    let flown = 3 * flights.len();
    assert!(
        broken.iter().all(|b| *b > 0 && *b < flown),
        "each zone broken in some flights and not in others: {broken:?} of {flown}"
    );
}

/// Flies `plan` watched in the world `make` builds and in the same world watched one at a time:
/// the flight's findings, its aborts and its drifts the same bits; what the flight found.
fn same_one_at_a_time<T: Truth>(
    plan: &Plan,
    zones: Zones,
    n: f64,
    make: impl Fn() -> T,
    target: &str,
) -> maneuver::Closest {
    let put_off = watched(plan, n, &mut make(), zones, 1.5);
    let alone = watched(plan, n, &mut Recorder::new(make()), zones, 1.5);
    let c = put_off.flight.closest;
    assert_eq!(
        format!("{:?}", (c, put_off.aborts, &put_off.drifts)),
        format!("{:?}", (alone.flight.closest, alone.aborts, &alone.drifts)),
        "{plan:?}, {target} target"
    );
    c
}

#[test]
fn closest_then_is_one_watch_seeing_both() {
    // The first instant a least value is reached wins, as one watch keeps it; zones broken in either.
    let earlier = maneuver::Closest {
        range_km: 1.0,
        range_t_s: 10.0,
        rc_km: 2.0,
        rc_t_s: 11.0,
        sphere: true,
        ..Default::default()
    };
    let later = maneuver::Closest {
        range_km: 1.0,
        range_t_s: 20.0,
        rc_km: 1.5,
        rc_t_s: 21.0,
        corridor: true,
        ..Default::default()
    };
    let mut c = earlier;
    c.then(&later);
    assert_eq!(
        (c.range_km, c.range_t_s),
        (1.0, 10.0),
        "a tie keeps the earlier"
    );
    assert_eq!((c.rc_km, c.rc_t_s), (1.5, 21.0), "a lower later value wins");
    assert!(c.sphere && c.corridor && !c.ellipsoid && !c.speed);
    let mut none = maneuver::Closest::default();
    none.then(&earlier);
    assert_eq!(none, earlier, "after nothing, what the later saw");
}
