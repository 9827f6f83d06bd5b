//! Truth propagation, frames and CW guidance against published cases, closed forms, conservation
//! laws and independent methods.

use crate::common::*;
use rpod_physics::consts::MU_EARTH_KM3_S2 as MU;
use rpod_physics::cw::{self, CwTransfer};
use rpod_physics::frames::{CircularOrbit, CircularTarget};
use rpod_physics::kepler::{self, leg_min_radius_km};
use rpod_physics::ode::{CwDynamics, Dop853, Gravity};
use rpod_physics::{HillFrame, HillState, InertialState, Vec3};
use std::f64::consts::{PI, TAU};

fn to_y(s: &InertialState) -> [f64; 6] {
    [
        s.r_km.x, s.r_km.y, s.r_km.z, s.v_kmps.x, s.v_kmps.y, s.v_kmps.z,
    ]
}

fn from_y(y: &[f64; 6]) -> InertialState {
    state([y[0], y[1], y[2]], [y[3], y[4], y[5]])
}

#[test]
fn kepler_vallado_2_4_to_printed_digits() {
    let s0 = state(
        [1131.340, -2282.343, 6672.423],
        [-5.64305, 4.30333, 2.42879],
    );
    for f in [kepler::propagate, kepler::propagate_universal] {
        let s = f(398600.4418, &s0, 2400.0).unwrap();
        assert_vec_close(
            s.r_km,
            Vec3::new(-4219.7527, 4363.0292, -3958.7666),
            0.5e-4,
            "Vallado 2-4 r",
        );
        assert_vec_close(
            s.v_kmps,
            Vec3::new(3.689866, -1.916735, -6.112511),
            0.5e-6,
            "Vallado 2-4 v",
        );
    }
}

#[test]
fn kepler_curtis_3_7_with_corrected_vy() {
    let s0 = state([7000.0, -12124.0, 0.0], [2.6679, 4.6210, 0.0]);
    for f in [kepler::propagate, kepler::propagate_universal] {
        let s = f(398600.0, &s0, 3600.0).unwrap();
        assert_vec_close(
            s.r_km,
            Vec3::new(-3297.769, 7413.397, 0.0),
            0.5e-3,
            "Curtis 3.7 r",
        );
        assert_vec_close(
            s.v_kmps,
            Vec3::new(-8.29760, -0.964045, 0.0),
            0.5e-5,
            "Curtis 3.7 v",
        );
    }
}

#[test]
fn kepler_curtis_3_5_hyperbolic() {
    // Curtis's own perigee radius, 6378 + 300 km: the recomputed 163176 km belongs to it (from
    // 6678.137 km the same conic reaches 163177.4 km, by an independent hyperbolic-anomaly solve).
    let s0 = state([6678.0, 0.0, 0.0], [0.0, 15.0, 0.0]);
    let s = kepler::propagate(398600.0, &s0, 14941.0).unwrap();
    assert_close(s.r_km.norm(), 163176.0, 0.5, "Curtis 3.5 |r|");
    assert_close(s.v_kmps.norm(), 10.512, 0.5e-3, "Curtis 3.5 |v|");
}

fn test_orbits() -> Vec<(&'static str, InertialState, f64)> {
    let d = PI / 180.0;
    let leo = from_elements(MU, 7000.0, 0.01, 51.6 * d, 30.0 * d, 40.0 * d, 10.0 * d);
    let geo = from_elements(MU, 42164.0, 0.0002, 0.1 * d, 80.0 * d, 0.0, 200.0 * d);
    let molniya = from_elements(MU, 26600.0, 0.74, 63.4 * d, 100.0 * d, 270.0 * d, 0.0);
    let period = |a: f64| TAU * (a * a * a / MU).sqrt();
    vec![
        ("LEO", leo, period(7000.0)),
        ("GEO", geo, period(42164.0)),
        ("Molniya", molniya, period(26600.0)),
    ]
}

#[test]
fn energy_and_angular_momentum_kept_over_100_revolutions() {
    for (name, s0, period) in test_orbits() {
        let e0 = s0.energy(MU);
        let h0 = s0.angular_momentum();
        // 100 revolutions in 1600 legs, and in a single call.
        let mut s = s0;
        for _ in 0..1600 {
            s = kepler::propagate(MU, &s, period / 16.0).unwrap();
        }
        let one = kepler::propagate(MU, &s0, 100.0 * period).unwrap();
        for (how, s) in [("legs", s), ("one call", one)] {
            assert!(
                ((s.energy(MU) - e0) / e0).abs() < 1e-12,
                "{name} {how}: energy drift {:e}",
                (s.energy(MU) - e0) / e0
            );
            let dh = (s.angular_momentum() - h0).norm() / h0.norm();
            assert!(dh < 1e-12, "{name} {how}: angular momentum drift {dh:e}");
        }
    }
}

#[test]
fn analytic_and_numerical_propagation_agree_over_10_revolutions() {
    let ode = Dop853::new(1e-14, 1e-12);
    let mut cases = test_orbits();
    // A hyperbolic pass: periapsis 7000 km, e = 1.5, from 2 h before periapsis to 2 h after.
    let d = PI / 180.0;
    let hyper = from_elements(MU, -14000.0, 1.5, 28.5 * d, 0.0, 0.0, -100.0 * d);
    cases.push(("hyperbolic", hyper, 0.4 * 3600.0));
    for (name, s0, period) in cases {
        // Ten revolutions; for the hyperbola ten times 0.4 h, two hours either side of periapsis.
        let span = 10.0 * period;
        let a = kepler::propagate(MU, &s0, span).unwrap();
        let u = kepler::propagate_universal(MU, &s0, span).unwrap();
        let n = from_y(
            &ode.integrate(&Gravity::point_mass(MU), 0.0, to_y(&s0), span)
                .unwrap()
                .y,
        );
        let rel = |x: &InertialState, y: &InertialState| {
            ((x.r_km - y.r_km).norm() / y.r_km.norm())
                .max((x.v_kmps - y.v_kmps).norm() / y.v_kmps.norm())
        };
        assert!(
            rel(&a, &n) < 1e-9,
            "{name}: analytic vs DOP853 {:e}",
            rel(&a, &n)
        );
        assert!(
            rel(&a, &u) < 1e-12,
            "{name}: fast path vs universal variable {:e}",
            rel(&a, &u)
        );
    }
}

/// An ellipse of semi-major axis 6600–50000 km, eccentricity below `sqrt_e_max` squared and any
/// orientation and phase: (a, e, its state, its period).
fn random_ellipse(rng: &mut TestRng, sqrt_e_max: f64) -> (f64, f64, InertialState, f64) {
    let a = rng.uniform(6600.0, 50000.0);
    let e = rng.uniform(0.0, sqrt_e_max).powi(2);
    let s0 = from_elements(
        MU,
        a,
        e,
        rng.uniform(0.0, PI),
        rng.uniform(0.0, TAU),
        rng.uniform(0.0, TAU),
        rng.uniform(0.0, TAU),
    );
    (a, e, s0, TAU * (a * a * a / MU).sqrt())
}

#[test]
fn fast_elliptic_path_matches_universal_variable_on_random_conics() {
    let mut rng = TestRng(7);
    for _ in 0..2000 {
        let (a, e, s0, period) = random_ellipse(&mut rng, 0.94);
        let dt = rng.uniform(-3.0, 3.0) * period;
        let f = kepler::propagate(MU, &s0, dt).unwrap();
        let u = kepler::propagate_universal(MU, &s0, dt).unwrap();
        let err = (f.r_km - u.r_km).norm() / a;
        assert!(err < 1e-10, "a {a} e {e} dt {dt}: {err:e}");
    }
}

#[test]
fn kepler_position_from_velocity_equals_central_differences_of_the_universal_variable() {
    // ∂r/∂v0 in closed form (exact guidance's Jacobian) against central differences of 1e-5 km/s of
    // the other solver: truncation ~1e-10 of the derivative, rounding ~1e-9.
    let mut rng = TestRng(11);
    let mut worst = 0.0f64;
    for _ in 0..500 {
        let (a, e, s0, period) = random_ellipse(&mut rng, 0.9);
        let dt = rng.uniform(-2.5, 2.5) * period;
        let (end, jac) = kepler::propagate_with_jacobian(MU, &s0, dt, None, |_| true).unwrap();
        let jac = jac.expect("an ellipse of e < 0.95 takes the fast path");
        assert!((end.r_km - kepler::propagate(MU, &s0, dt).unwrap().r_km).norm() < 1e-9 * a);
        let h = 1e-5;
        let dv = Vec3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let at = |k: f64| {
            let s = InertialState::new(s0.r_km, s0.v_kmps + dv * (k * h));
            kepler::propagate_universal(MU, &s, dt).unwrap().r_km
        };
        let numeric = (at(1.0) - at(-1.0)) * (0.5 / h);
        let closed = jac.apply(dv);
        let err = (closed - numeric).norm() / numeric.norm();
        worst = worst.max(err);
        assert!(err < 1e-6, "a {a} e {e} dt {dt}: {err:e}");
        // The solve inverts it where the matrix is well conditioned (not near whole revolutions).
        if let Some(back) = jac.solve(closed) {
            if (dt / period - (dt / period).round()).abs() > 0.05 {
                assert!(
                    (back - dv).norm() < 1e-7 * dv.norm(),
                    "solve: {back:?} vs {dv:?}"
                );
            }
        }
    }
    assert!(worst > 0.0);
}

#[test]
fn side_by_side_coasts_equal_single_coasts_bit_for_bit() {
    // kepler::coast_lanes against kepler::coast, lane by lane: near-circular chasers with a close hint
    // (the fast path), eccentric and hyperbolic conics, spans past half a revolution, hints far off,
    // periapses below the floor, and lanes left out.
    let mut rng = TestRng(11);
    let (mut fast, mut below) = (0, 0);
    for round in 0..3000 {
        let mut s = kepler::StateLanes::default();
        let mut dt = [0.0; kepler::LANES];
        let mut hint = [kepler::AngleHint::new(0.0); kepler::LANES];
        let mut active = [true; kepler::LANES];
        for l in 0..kepler::LANES {
            let near = round % 3 != 0;
            let a = if near {
                rng.uniform(6700.0, 9000.0)
            } else {
                rng.uniform(6600.0, 40000.0)
            };
            let e = if near {
                rng.uniform(0.0, 0.1).powi(2)
            } else {
                rng.uniform(0.0, 1.2).powi(2)
            };
            let a = if e >= 1.0 { -a } else { a };
            let s0 = from_elements(
                MU,
                a,
                e,
                rng.uniform(0.0, PI),
                rng.uniform(0.0, TAU),
                rng.uniform(0.0, TAU),
                if e >= 1.0 {
                    rng.uniform(-1.0, 1.0)
                } else {
                    rng.uniform(0.0, TAU)
                },
            );
            let n = (MU / a.abs().powi(3)).sqrt();
            dt[l] = rng.uniform(0.01, if near { 0.3 } else { 4.0 }) * TAU / n;
            let off = if rng.uniform(0.0, 1.0) < 0.8 {
                1e-3
            } else {
                0.5
            };
            hint[l] = kepler::AngleHint::new(n * dt[l] * (1.0 + rng.uniform(-off, off)));
            active[l] = rng.uniform(0.0, 1.0) < 0.9;
            s.set(l, &s0);
        }
        let floor = 6378.0;
        let before = s;
        let out = kepler::coast_lanes(MU, &mut s, &dt, &hint, floor, active);
        for l in 0..kepler::LANES {
            if !active[l] {
                assert_eq!(s.get(l), before.get(l));
                continue;
            }
            let one = kepler::coast(MU, &before.get(l), dt[l], Some(hint[l]), floor);
            assert_eq!(out[l], one.map(|_| ()), "round {round} lane {l}");
            match one {
                Ok(end) => {
                    assert_eq!(s.get(l), end, "round {round} lane {l}");
                    fast += 1;
                }
                Err(_) => below += 1,
            }
        }
    }
    assert!(
        fast > 5000 && below > 100,
        "{fast} coasts, {below} failures"
    );
}

#[test]
fn leg_closest_approach_finds_a_periapsis_between_burns() {
    // An ellipse with periapsis 6000 km (below the surface) and apoapsis 8000 km, starting at apoapsis.
    let (rp, ra) = (6000.0, 8000.0);
    let a = 0.5 * (rp + ra);
    let va = (MU * (2.0 / ra - 1.0 / a)).sqrt();
    let s0 = state([ra, 0.0, 0.0], [0.0, va, 0.0]);
    let half = PI * (a * a * a / MU).sqrt();
    // Neither end is below 6378 km a quarter period either side of periapsis, but the leg dips to 6000 km.
    let start = kepler::propagate(MU, &s0, 0.6 * half).unwrap();
    let end = kepler::propagate(MU, &s0, 1.4 * half).unwrap();
    assert!(start.r_km.norm() > 6378.137 && end.r_km.norm() > 6378.137);
    assert_close(
        leg_min_radius_km(MU, &start, 0.8 * half, &end),
        rp,
        1e-6,
        "periapsis inside the leg",
    );
    // A leg that stops short of periapsis reaches its smaller end radius only.
    let mid = kepler::propagate(MU, &s0, 0.9 * half).unwrap();
    assert_close(
        leg_min_radius_km(MU, &start, 0.3 * half, &mid),
        mid.r_km.norm(),
        1e-9,
        "no periapsis",
    );
}

#[test]
fn hill_frame_round_trip_and_phase_offset() {
    let mut rng = TestRng(11);
    for _ in 0..200 {
        let target = from_elements(
            MU,
            rng.uniform(6800.0, 40000.0),
            rng.uniform(0.0, 0.5),
            rng.uniform(0.0, PI),
            rng.uniform(0.0, TAU),
            rng.uniform(0.0, TAU),
            rng.uniform(0.0, TAU),
        );
        let frame = HillFrame::of_target(target);
        let chaser = InertialState::new(
            target.r_km
                + Vec3::new(
                    rng.uniform(-50.0, 50.0),
                    rng.uniform(-50.0, 50.0),
                    rng.uniform(-50.0, 50.0),
                ),
            target.v_kmps
                + Vec3::new(
                    rng.uniform(-0.05, 0.05),
                    rng.uniform(-0.05, 0.05),
                    rng.uniform(-0.05, 0.05),
                ),
        );
        let back = frame.to_inertial(&frame.to_hill(&chaser));
        assert!((back.r_km - chaser.r_km).norm() / chaser.r_km.norm() < 1e-12);
        assert!((back.v_kmps - chaser.v_kmps).norm() / chaser.v_kmps.norm() < 1e-12);
    }
    // A chaser ahead on the target's circular orbit by theta: (-r (1 - cos θ), r sin θ, 0), at rest.
    let r = 7000.0;
    let target = CircularTarget::new(r);
    for theta in [1e-4, 0.01, 0.3, 1.0] {
        let t = 1234.5;
        let chaser = kepler::circular_state(MU, r, target.mean_motion_rad_s * t + theta);
        for frame in [target.frame_at(t), HillFrame::of_target(target.state_at(t))] {
            let h = frame.to_hill(&chaser);
            assert_vec_close(
                h.rho_km,
                Vec3::new(-r * (1.0 - theta.cos()), r * theta.sin(), 0.0),
                1e-9,
                "phase offset",
            );
            assert_vec_close(h.rhodot_kmps, Vec3::ZERO, 1e-12, "relative velocity");
        }
    }
}

#[test]
fn closed_form_circular_frame_equals_the_general_hill_frame() {
    // The general frame builds its axes from the target's r and h; the closed form turns by the phase.
    let target = CircularTarget::new(8378.0);
    for (k, t) in [0.0, 17.0, 1234.5, 5000.0, 9999.0].into_iter().enumerate() {
        let (s, c) = (target.mean_motion_rad_s * t).sin_cos();
        let fast = target.circular_frame(s, c);
        let general = HillFrame::of_target(target.state_at(t));
        let kf = k as f64;
        let hill = HillState::new(
            Vec3::new(1.5 - kf, 300.0 * kf - 400.0, 0.7 * kf),
            Vec3::new(1e-3 * kf, -2e-3, 5e-4 - 1e-4 * kf),
        );
        let (a, b) = (fast.to_inertial(&hill), general.to_inertial(&hill));
        assert_vec_close(a.r_km, b.r_km, 1e-9, "position to inertial");
        assert_vec_close(a.v_kmps, b.v_kmps, 1e-12, "velocity to inertial");
        let (a, b) = (fast.to_hill(&b), general.to_hill(&b));
        assert_vec_close(a.rho_km, b.rho_km, 1e-9, "position to Hill");
        assert_vec_close(a.rhodot_kmps, b.rhodot_kmps, 1e-12, "velocity to Hill");
        assert_vec_close(a.rho_km, hill.rho_km, 1e-9, "round trip");
        let dv = Vec3::new(0.3, -0.2, 0.1);
        assert_vec_close(
            fast.vector_to_inertial(dv),
            general.vector_to_inertial(dv),
            1e-15,
            "a burn's axes",
        );
    }
}

#[test]
fn circular_orbit_in_any_plane_turns_as_kepler_propagates_it() {
    // The closed-form frame of a circular target (Kepler truth's fast path) against Kepler's solution
    // and the general frame of its state, over many revolutions; an orbit of e = 1e-9 is not circular.
    let mut rng = TestRng(5);
    for _ in 0..50 {
        let a = rng.uniform(6600.0, 42164.0);
        let (i, raan, u) = (
            rng.uniform(0.0, PI),
            rng.uniform(0.0, TAU),
            rng.uniform(0.0, TAU),
        );
        let s0 = from_elements(MU, a, 0.0, i, raan, 0.0, u);
        let orbit = CircularOrbit::of(&s0, MU).expect("e = 0 is circular");
        assert!(CircularOrbit::of(&from_elements(MU, a, 1e-9, i, raan, 0.0, u), MU).is_none());
        let n = (MU / (a * a * a)).sqrt();
        for t in [0.0, 300.0, 5e3, 7.7e4, 1e6] {
            let (s, c) = libm::sincos(n * t);
            let fast = orbit.frame(s, c);
            let general = HillFrame::of_target(kepler::propagate(MU, &s0, t).unwrap());
            // Both carry the rounding of the phase n t (up to 1000 rad here), some ulps of it.
            let phase = 8.0 * (1.0 + n * t) * f64::EPSILON;
            let (tol_r, tol_v) = (phase * a, phase * n * a);
            assert_vec_close(fast.target().r_km, general.target().r_km, tol_r, "position");
            assert_vec_close(
                fast.target().v_kmps,
                general.target().v_kmps,
                tol_v,
                "velocity",
            );
            let hill = HillState::new(Vec3::new(1.0, -20.0, 3.0), Vec3::new(1e-3, 2e-3, -1e-3));
            let (x, y) = (fast.to_inertial(&hill), general.to_inertial(&hill));
            assert_vec_close(x.r_km, y.r_km, tol_r, "Hill to inertial");
            assert_vec_close(x.v_kmps, y.v_kmps, tol_v, "Hill velocity to inertial");
        }
    }
}

#[test]
fn cw_closed_form_equals_integrated_equations() {
    let n = 1.1e-3;
    let ode = Dop853::new(1e-13, 1e-15);
    let s0 = HillState::new(Vec3::new(1.0, -2.0, 0.5), Vec3::new(1e-3, -2e-3, 5e-4));
    for t in [10.0, 500.0, 3000.0, 12000.0] {
        let c = cw::propagate(n, &s0, t);
        let y = ode
            .integrate(
                &CwDynamics { n_rad_s: n },
                0.0,
                [1.0, -2.0, 0.5, 1e-3, -2e-3, 5e-4],
                t,
            )
            .unwrap()
            .y;
        assert_vec_close(
            c.rho_km,
            Vec3::new(y[0], y[1], y[2]),
            1e-10 * (1.0 + n * t * 10.0),
            "CW position",
        );
        assert_vec_close(
            c.rhodot_kmps,
            Vec3::new(y[3], y[4], y[5]),
            1e-13 * (1.0 + n * t * 10.0),
            "CW velocity",
        );
    }
}

#[test]
fn cw_vallado_6_14() {
    let n = 1.085410e-3;
    let s0 = HillState::new(Vec3::ZERO, Vec3::new(-0.1e-3, -0.04e-3, -0.02e-3));
    let at = |t: f64| cw::propagate(n, &s0, t).rho_km * 1e3;
    assert_vec_close(
        at(300.0),
        Vec3::new(-33.3457, -1.4736, -5.8945),
        0.5e-4,
        "Vallado 6-14 t = 300 s",
    );
    assert_vec_close(
        at(1200.0),
        Vec3::new(-143.0007, 137.2792, -17.7670),
        0.5e-4,
        "Vallado 6-14 t = 1200 s",
    );
}

#[test]
fn cw_targeting_reaches_its_point() {
    let n = 1.1e-3;
    let mut rng = TestRng(3);
    for _ in 0..500 {
        let rho0 = Vec3::new(
            rng.uniform(-100.0, 100.0),
            rng.uniform(-100.0, 100.0),
            rng.uniform(-10.0, 10.0),
        );
        let rhof = Vec3::new(
            rng.uniform(-100.0, 100.0),
            rng.uniform(-100.0, 100.0),
            rng.uniform(-10.0, 10.0),
        );
        let dt = rng.uniform(10.0, 0.45 * TAU / n);
        let v0 = cw::target_velocity(n, rho0, rhof, dt).unwrap();
        let arrived = cw::propagate(n, &HillState::new(rho0, v0), dt);
        assert!(
            (arrived.rho_km - rhof).norm() < 1e-12,
            "missed by {:e} km",
            (arrived.rho_km - rhof).norm()
        );
    }
    // A whole revolution makes the in-plane block singular; half a one the cross-track one, unless
    // the goal is the cross-track mirror point.
    assert!(CwTransfer::new(n, TAU / n).is_err());
    let half = CwTransfer::new(n, PI / n).unwrap();
    assert!(
        half.departure_velocity(Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 0.0, 0.5))
            .is_err()
    );
    assert_eq!(
        half.departure_velocity(Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 0.0, -1.0))
            .unwrap()
            .z,
        0.0
    );
}

/// Flies a Hill state for `t` over two-body truth about a circular target of radius `r`.
fn fly_unguided(r: f64, s0: HillState, t: f64) -> HillState {
    let target = CircularTarget::new(r);
    let c0 = target.frame_at(0.0).to_inertial(&s0);
    let c1 = kepler::propagate(MU, &c0, t).unwrap();
    target.frame_at(t).to_hill(&c1)
}

#[test]
fn linearization_error_scales_as_published() {
    let r = 6378.137 + 500.0;
    let target = CircularTarget::new(r);
    let (n, period) = (target.mean_motion_rad_s, target.period_s());
    // Leader-follower along the straight along-track axis drifts -6 pi y0^2 / R per orbit.
    for y0 in [1.0, 10.0] {
        let s = fly_unguided(
            r,
            HillState::new(Vec3::new(0.0, y0, 0.0), Vec3::ZERO),
            period,
        );
        let want = -6.0 * PI * y0 * y0 / r;
        assert!(
            ((s.rho_km.y - y0) / want - 1.0).abs() < 2e-3 * y0,
            "leader-follower {y0}: {} vs {want}",
            s.rho_km.y - y0
        );
    }
    // 2:1 NMC from the radial extreme drifts +3 pi d^2/R; from the along-track extreme -15 pi d^2/R.
    let mut drifts = vec![];
    for d in [0.5, 1.0, 2.0] {
        let radial = fly_unguided(
            r,
            HillState::new(Vec3::new(d, 0.0, 0.0), Vec3::new(0.0, -2.0 * n * d, 0.0)),
            period,
        );
        let along = fly_unguided(
            r,
            HillState::new(Vec3::new(0.0, 2.0 * d, 0.0), Vec3::new(n * d, 0.0, 0.0)),
            period,
        );
        let (dr, da) = (radial.rho_km.y, along.rho_km.y - 2.0 * d);
        assert!(
            (dr / (3.0 * PI * d * d / r) - 1.0).abs() < 5e-3,
            "radial-start drift {dr} at d = {d}"
        );
        assert!(
            (da / (-15.0 * PI * d * d / r) - 1.0).abs() < 5e-3,
            "along-track-start drift {da} at d = {d}"
        );
        drifts.push(dr);
    }
    // The exponent: 2 to within 0.01 from d = 0.5 to 2 km.
    let slope = (drifts[2] / drifts[0]).ln() / 4f64.ln();
    assert!((slope - 2.0).abs() < 0.01, "drift exponent {slope}");
    // Half-orbit CW rendezvous from (0, -y0, 0) flown in two-body dynamics misses by about 7.86 y0^2/R.
    for y0 in [1.0, 5.0] {
        let start = Vec3::new(0.0, -y0, 0.0);
        let v0 = cw::target_velocity(n, start, Vec3::ZERO, 0.5 * period).unwrap();
        let s = fly_unguided(r, HillState::new(start, v0), 0.5 * period);
        let miss = s.rho_km.norm();
        assert!(
            (miss / (7.86 * y0 * y0 / r) - 1.0).abs() < 0.01,
            "half-orbit rendezvous miss {miss} at y0 = {y0}"
        );
    }
}

#[test]
fn a_track_stepped_at_a_watch_s_samples_agrees_with_fresh_propagation() {
    // The watch samples a coast at T/32 by stepping Kepler's equation from the sample before; each
    // state must be the universal-variable solution from the start (an independent method), and a
    // fresh solve from the track must be propagate()'s to the bit.
    for (name, s0, period) in test_orbits() {
        let track = kepler::Track::new(MU, &s0);
        let k = 96; // three revolutions
        let mut prev = Some(track.first_step());
        let mut stepped = 0;
        for i in 1..=k {
            let dt = 3.0 * period * (i as f64 / k as f64);
            let (s, next) = match prev.and_then(|p| track.step(dt, &p)) {
                Some((s, n)) => {
                    stepped += 1;
                    (s, Some(n))
                }
                None => track.at(dt).unwrap(),
            };
            prev = next;
            let u = kepler::propagate_universal(MU, &s0, dt).unwrap();
            let rel = ((s.r_km - u.r_km).norm() / u.r_km.norm())
                .max((s.v_kmps - u.v_kmps).norm() / u.v_kmps.norm());
            assert!(rel < 1e-12, "{name} sample {i}: {rel:e}");
            let (fresh, _) = track.at(dt).unwrap();
            assert_eq!(fresh, kepler::propagate(MU, &s0, dt).unwrap(), "{name} {i}");
        }
        // The near-circular orbits step at every sample (that is the point of the track).
        if name != "Molniya" {
            assert_eq!(stepped, k, "{name}");
        }
    }
}
