//! The far world: the third bodies against the gradient of their tidal potential, the indirect term,
//! the Sun and the Moon against published positions, the Earth's shadow against its cone, radiation
//! pressure's growth of a relative ellipse against Gauss's equations, the ephemeris's interpolation
//! against its series, GEO flights against the same world integrated at 1e-12, and every far-world
//! parameter reaching the flown state.

use crate::forces::C;
use crate::sweep::{manifest, run_into, tmpdir};
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Epoch;
use rpod_engine::record::TargetOrbit;
use rpod_engine::sweep::Shard;
use rpod_physics::Vec3;
use rpod_physics::consts::{R_EARTH_KM, mean_motion_rad_s};
use rpod_physics::far::{
    AU_KM, Ephemeris, FarTerms, FarWorld, MU_MOON_KM3_S2, P_SUN_N_M2, R_SUN_KM, moon_position_km,
    shadow_step_limit_s, srp_acceleration, sun_position_km, sunlit_fraction,
    third_body_acceleration,
};
use rpod_physics::forces::{Body, ForceModel, GravityModel};
use rpod_physics::frames::HillFrame;
use rpod_physics::maneuver::{self, ManeuverKind, Nominal, Perturbed, Plan};
use rpod_physics::ode::Dop853;
use rpod_physics::pair::{Pair, PairState, TargetTrack};
use std::f64::consts::TAU;
use std::sync::Arc;

/// The tidal potential of a third body at `s` on a body at `x`: μ (1/|s − x| − x·s/|s|³).
fn tidal_potential(mu: f64, s: Vec3, x: [C; 3]) -> C {
    let d = [0, 1, 2].map(|k| C(s[k], 0.0).add(x[k].scale(-1.0)));
    let dist = d[0]
        .mul(d[0])
        .add(d[1].mul(d[1]))
        .add(d[2].mul(d[2]))
        .sqrt();
    let dot = x[0].scale(s.x).add(x[1].scale(s.y)).add(x[2].scale(s.z));
    C(mu, 0.0).div(dist).add(dot.scale(-mu / s.norm().powi(3)))
}

#[test]
fn a_third_body_pulls_as_the_gradient_of_its_tidal_potential_and_not_at_all_at_the_earth() {
    // The Moon at its distance and a body at GEO, LEO and beside the Moon's line; the complex step
    // (h = 1e-30 km) differentiates the potential without cancellation.
    let moon = Vec3::new(-2.1e5, 3.0e5, 1.1e5);
    for r in [
        Vec3::new(42_164.0, 100.0, -50.0),
        Vec3::new(-3000.0, 5000.0, 3500.0),
        moon * 0.3 + Vec3::new(10.0, -20.0, 5.0),
    ] {
        let a = third_body_acceleration(MU_MOON_KM3_S2, moon, r);
        let h = 1e-30;
        for k in 0..3 {
            let mut x = [C(r.x, 0.0), C(r.y, 0.0), C(r.z, 0.0)];
            x[k].1 = h;
            let grad = tidal_potential(MU_MOON_KM3_S2, moon, x).1 / h;
            assert!(
                (a[k] - grad).abs() <= 1e-12 * a.norm(),
                "axis {k} at {r:?}: {} against {grad}",
                a[k]
            );
        }
    }
    // The indirect term: at the Earth's centre the pull is the Earth's own, so nothing is left; two
    // bodies at one point feel the same.
    assert_eq!(
        third_body_acceleration(MU_MOON_KM3_S2, moon, Vec3::ZERO),
        Vec3::ZERO
    );
}

/// TT seconds past J2000 of Julian ephemeris day `jde`.
fn tt_s(jde: f64) -> f64 {
    (jde - 2_451_545.0) * 86_400.0
}

/// Ecliptic longitude and latitude (deg) of the mean equinox and ecliptic of date, from a J2000
/// equatorial position at `t` (Montenbruck & Gill's precession in longitude, 1.3972° a century).
fn ecliptic_of_date(r: Vec3, t_tt_s: f64) -> (f64, f64) {
    let eps = 23.439_291_11_f64.to_radians();
    let (y, z) = (
        r.y * eps.cos() + r.z * eps.sin(),
        -r.y * eps.sin() + r.z * eps.cos(),
    );
    let lon = y.atan2(r.x).to_degrees() + 1.3972 * t_tt_s / (36_525.0 * 86_400.0);
    let lat = (z / r.norm()).asin().to_degrees();
    (lon.rem_euclid(360.0), lat)
}

#[test]
fn the_sun_and_the_moon_are_where_meeus_publishes_them_within_the_series_accuracy() {
    // Meeus, Astronomical Algorithms (2nd ed.), Example 25.a: 1992 October 13.0 TD, the Sun's true
    // geometric longitude 199.90988° (mean equinox of date), R = 0.99766 AU.
    let t = tt_s(2_448_908.5);
    let sun = sun_position_km(t);
    let (lon, lat) = ecliptic_of_date(sun, t);
    assert!((lon - 199.909_88).abs() < 0.03, "Sun's longitude {lon}°");
    assert!(lat.abs() < 0.01, "Sun's latitude {lat}°");
    assert!(
        (sun.norm() / AU_KM - 0.997_66).abs() < 3e-4,
        "Sun's distance {} AU",
        sun.norm() / AU_KM
    );
    // Example 47.a: 1992 April 12, 0h TD: the Moon at λ = 133.162655°, β = −3.229126°,
    // Δ = 368 409.7 km (the series: several arc-minutes, about 500 km).
    let t = tt_s(2_448_724.5);
    let moon = moon_position_km(t);
    let (lon, lat) = ecliptic_of_date(moon, t);
    assert!((lon - 133.162_655).abs() < 0.15, "Moon's longitude {lon}°");
    assert!((lat + 3.229_126).abs() < 0.1, "Moon's latitude {lat}°");
    assert!(
        (moon.norm() - 368_409.7).abs() < 600.0,
        "Moon's distance {} km",
        moon.norm()
    );
}

#[test]
fn the_ephemeris_interpolates_its_series_to_centimetres_and_reads_the_same_past_its_span() {
    let epoch = Epoch::parse("2026-03-20T12:00:00").unwrap().tt_s;
    let e = Ephemeris::analytic(epoch, 10.0 * 86_400.0);
    let short = Ephemeris::analytic(epoch, 3600.0);
    let mut rng = crate::common::TestRng(7);
    for _ in 0..200 {
        let t = rng.uniform(0.0, 10.0 * 86_400.0);
        let (sun, moon) = e.at(t);
        assert!(
            (sun - sun_position_km(epoch + t)).norm() < 1e-3,
            "Sun at {t}"
        );
        assert!(
            (moon - moon_position_km(epoch + t)).norm() < 1e-3,
            "Moon at {t}"
        );
        assert_eq!(short.at(t), (sun, moon), "past the kept span at {t}");
    }
}

#[test]
fn the_earths_shadow_at_geo_at_an_equinox_is_the_cone_of_the_closed_form() {
    // The Sun fixed at 1 AU in the equator (an equinox), a circular equatorial GEO orbit: with
    // the Sun's disc of apparent radius a and the Earth's b, the penumbra starts at an angle a + b
    // from the anti-Sun direction and the umbra at b − a (the Sun's parallax moves either by
    // under a second).
    let sun = Vec3::new(AU_KM, 0.0, 0.0);
    let r = 42_164.17;
    let n = mean_motion_rad_s(r);
    let a = (R_SUN_KM / AU_KM).asin();
    let b = (R_EARTH_KM / r).asin();
    // The spacecraft θ from the anti-Sun direction at time θ / n.
    let at = |t: f64| {
        let th = n * t;
        Vec3::new(-r * th.cos(), r * th.sin(), 0.0)
    };
    // The instant, past the anti-Sun point, at which `lit(t)` turns true.
    let edge = |lit: &dyn Fn(f64) -> bool| {
        let (mut lo, mut hi) = (0.0, 0.5 * TAU / n);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if lit(mid) { hi = mid } else { lo = mid }
        }
        hi
    };
    let umbra_exit = edge(&|t| sunlit_fraction(at(t), sun) > 0.0);
    let penumbra_exit = edge(&|t| sunlit_fraction(at(t), sun) >= 1.0);
    assert!(
        ((b - a) / n - umbra_exit).abs() < 1.0,
        "umbra: {umbra_exit} s"
    );
    assert!(
        ((a + b) / n - penumbra_exit).abs() < 1.0,
        "penumbra: {penumbra_exit} s"
    );
    // Entry to exit, about 72 minutes (the longest GEO eclipse, quoted everywhere).
    assert!((2.0 * penumbra_exit / 60.0 - 71.6).abs() < 0.5);
    // The integrator's steps land just past the edge ahead (a 32nd of the penumbra's crossing): c
    // turns at n here (the Sun's parallax aside), and from afar the steps also see the Sun move
    // along the ecliptic at a revolution a tropical year, which this orbit (clockwise seen from the
    // north) meets at n + ω cos ε; more than a twelfth of a revolution away, nine tenths of the
    // time. Moving away from both edges, nine tenths of the time to the next crossing (the umbra's
    // exit, the next revolution's entry), not the edge behind.
    let vel = |t: f64| {
        let th = n * t;
        Vec3::new(r * n * th.sin(), r * n * th.cos(), 0.0)
    };
    let limit = |t: f64| shadow_step_limit_s(at(t), vel(t), sun);
    let (outer, inner, half) = ((a + b) / n, (b - a) / n, a / n);
    let past = half / 16.0;
    let met = n / (n + TAU / (365.242_19 * 86_400.0) * (23.439_29_f64).to_radians().cos());
    for (t, want) in [
        (-outer - 10_000.0, 0.9 * 10_000.0),
        (-outer - 3600.0, 3600.0 * met + past),
        (-outer - 1.0, 1.0 + past),
        (-outer + 0.2 * half, 1.8 * half + past),
        (-inner + 60.0, 0.9 * (2.0 * inner - 60.0)),
        (inner - 600.0, 600.0 * met + past),
        (inner + 0.5 * half, 1.5 * half + past),
        (outer + 1.0, 0.9 * (TAU / n - 2.0 * outer - 1.0)),
        (outer + 3600.0, 0.9 * (TAU / n - 2.0 * outer - 3600.0)),
    ] {
        let got = limit(t);
        assert!(
            got == want || (got - want).abs() <= 1.0 + 2e-4 * want,
            "at {t} s from the anti-Sun point: a step of {got} s, not {want}"
        );
    }
    // In the umbra no pressure; in full sunlight P (A/m), away from the Sun.
    assert_eq!(srp_acceleration(at(0.0), sun, 0.02), Vec3::ZERO);
    let lit = Vec3::new(0.0, r, 0.0);
    let f = srp_acceleration(lit, sun, 0.02);
    let d = (sun - lit).norm();
    let want = P_SUN_N_M2 * (AU_KM / d).powi(2) * 0.02 * 1e-3;
    assert!((f.norm() - want).abs() <= 1e-14 * want);
    assert!(f.dot(sun - lit) < 0.0);
}

/// A GEO target's state at t = 0 (circular, equatorial).
fn geo() -> TargetOrbit {
    TargetOrbit::circular(35_786.0)
}

fn far(epoch_tt_s: f64, terms: FarTerms, days: f64) -> FarWorld {
    FarWorld {
        terms,
        ephemeris: Arc::new(Ephemeris::analytic(epoch_tt_s, days * 86_400.0)),
    }
}

fn body(ballistic: f64, srp: f64) -> Body {
    Body {
        ballistic_m2_kg: ballistic,
        srp_m2_kg: srp,
    }
}

#[test]
fn radiation_pressure_on_one_of_two_grows_their_relative_ellipse_as_gausss_equations_say() {
    // A chaser with Cr·A/m 0.013 m²/kg beside a target with none, together at GEO at the June
    // solstice (no eclipse): the differential force f, its part f cos δ in the orbit plane, turns
    // the relative motion's radial amplitude up at 1.5 f cos δ / n (|de/dt| = 3 f / (2 n a)).
    let epoch = Epoch::parse("2026-06-21T08:00:00").unwrap().tt_s;
    let srp = FarTerms {
        srp: true,
        ..FarTerms::default()
    };
    let forces = ForceModel::earth(GravityModel::PointMass, false).with_far(far(epoch, srp, 3.0));
    let mut pair = Pair::earth(forces, body(0.0, 0.0), body(0.0, 0.013));
    pair.integrator = Dop853::new(1e-12, 1e-15);
    let target0 = geo().initial_state();
    let n = geo().mean_motion_rad_s();
    let sun = sun_position_km(epoch);
    let f = P_SUN_N_M2
        * (AU_KM / sun.norm()).powi(2)
        * 0.013
        * 1e-3
        * (sun.z / sun.norm()).asin().cos();
    let mut s = PairState {
        target: target0,
        ..Default::default()
    };
    // The envelope's slope, from each revolution's largest radial excursion: the bounded part of
    // the motion (which depends on where the Sun stands) is the same every revolution and drops out.
    let period = TAU / n;
    let steps = 64;
    let mut peaks = [(0.0_f64, 0.0_f64); 4];
    for k in 0..4 * steps {
        pair.t0_s = k as f64 * period / steps as f64;
        s = pair.propagate(&s, period / steps as f64).unwrap();
        let frame = HillFrame::of_target(s.target);
        let x = frame
            .offset_to_hill(s.offset_r_km, s.offset_v_kmps)
            .rho_km
            .x;
        let rev = k / steps;
        if x.abs() > peaks[rev].0 {
            peaks[rev] = (x.abs(), (k + 1) as f64 * period / steps as f64);
        }
    }
    let slope = (peaks[3].0 - peaks[1].0) / (peaks[3].1 - peaks[1].1);
    let want = 1.5 * f / n;
    assert!(
        (slope - want).abs() < 0.03 * want,
        "the radial amplitude grows at {slope} km/s against {want} ({peaks:?})"
    );
}

/// How a test flight is integrated: at 1e-12, at the truth's tolerance, or at that tolerance with
/// the chaser beside the target's track (as a sweep flies a cell whose target its runs share).
#[derive(Clone, Copy, PartialEq)]
enum Flown {
    Tight,
    Loose,
    OnTrack,
}

/// A plan flown about `orbit` in the far world `terms` (over J2 and drag).
fn flown_far(plan: &Plan, orbit: &TargetOrbit, terms: FarTerms, how: Flown) -> f64 {
    let epoch = Epoch::parse(Epoch::DEFAULT_TEXT).unwrap().tt_s;
    let forces = ForceModel::earth(GravityModel::J2, true).with_far(far(epoch, terms, 3.0));
    let mut pair = Pair::earth(forces, body(0.01, 0.01), body(0.02, 0.03));
    if how == Flown::Tight {
        pair.integrator = Dop853::new(1e-12, 1e-15);
    }
    let target0 = orbit.initial_state();
    let mut truth = Perturbed::new(pair.clone(), target0);
    if how == Flown::OnTrack {
        let ends: Vec<f64> = plan.schedule().map(|(t, _)| t).collect();
        let track = TargetTrack::build(&pair, target0, &ends, truth.first_step_s());
        truth = truth.with_track(Arc::new(track));
    }
    maneuver::fly(plan, orbit.mean_motion_rad_s(), &mut truth, &mut Nominal)
        .unwrap()
        .dv_total_kmps
        * 1e3
}

#[test]
fn cw_guided_flights_in_the_far_world_give_their_dv_to_1e_4_of_it_integrated_at_1e_12() {
    // At the March equinox: GEO and the LEO orbit pass through the Earth's shadow every revolution.
    let orbits = [
        geo(),
        TargetOrbit {
            inclination_deg: 51.6,
            arg_latitude_deg: 200.0,
            ..TargetOrbit::circular(500.0)
        },
        TargetOrbit {
            eccentricity: 0.3,
            inclination_deg: 10.0,
            arg_periapsis_deg: 180.0,
            ..TargetOrbit::circular(20_000.0)
        },
    ];
    let all = FarTerms {
        sun: true,
        moon: true,
        srp: true,
    };
    for orbit in &orbits {
        let n = orbit.mean_motion_rad_s();
        for kind in [ManeuverKind::Nmc, ManeuverKind::ForcedCircle] {
            for (size_km, impulses) in [(1.0, 16), (10.0, 8), (100.0, 4)] {
                let p = Plan::circle(kind, size_km, n, impulses, 2);
                let want = flown_far(&p, orbit, all, Flown::Tight);
                let got = flown_far(&p, orbit, all, Flown::Loose);
                assert!(
                    (got - want).abs() <= (1e-4 * want).max(1e-6),
                    "{kind:?} {size_km} km {impulses} burns about {orbit:?}: {got} against {want} m/s"
                );
                // Without radiation pressure a sweep flies a cell's chasers beside its target's
                // track (under it each flies as a pair, the target's steps not resolving the
                // chaser's penumbra).
                let near = FarTerms { srp: false, ..all };
                let near_want = flown_far(&p, orbit, near, Flown::Tight);
                let on_track = flown_far(&p, orbit, near, Flown::OnTrack);
                assert!(
                    (on_track - near_want).abs() <= (1e-4 * near_want).max(1e-6),
                    "{kind:?} {size_km} km {impulses} burns about {orbit:?} on the track: {on_track} against {near_want} m/s"
                );
                // The far terms' increment over J2 and drag alone, within 2 % of the tight world's,
                // where it is more than the total's own tolerance (at LEO it is a part in 1e5).
                if orbit.altitude_km < 10_000.0 {
                    continue;
                }
                let none = FarTerms::default();
                let inc_want = want - flown_far(&p, orbit, none, Flown::Tight);
                let inc_got = got - flown_far(&p, orbit, none, Flown::Loose);
                assert!(
                    (inc_got - inc_want).abs() <= 0.02 * inc_want.abs() + 1e-6,
                    "{kind:?} {size_km} km about {orbit:?}: increment {inc_got} against {inc_want} m/s"
                );
            }
        }
    }
}

fn runs(text: &str, name: &str) -> DataFrame {
    let m = manifest(text);
    let out = tmpdir(name);
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let df = Dataset::new(&out).read_runs().unwrap();
    let _ = std::fs::remove_dir_all(out);
    df
}

const FAR: &str = r#"
name = "far-reach"
seed = 9
[[scenario]]
maneuver = "nmc"
size_km = 5
impulses = 8
revolutions = 2
altitude_km = 35786
truth = "j2+sun+moon+srp"
epoch = "2026-03-20T12:00:00"
srp_chaser_m2_kg = 0.02
srp_target_m2_kg = 0.01
"#;

#[test]
fn every_far_world_parameter_and_term_reaches_the_flown_state() {
    let base = runs(FAR, "far-reach-base");
    let dv = |df: &DataFrame| {
        df.column("dv_total_mps")
            .unwrap()
            .f64()
            .unwrap()
            .get(0)
            .unwrap()
    };
    let dv0 = dv(&base);
    let epoch = base
        .column("epoch")
        .unwrap()
        .str()
        .unwrap()
        .get(0)
        .map(str::to_string);
    assert_eq!(epoch.as_deref(), Some("2026-03-20T12:00:00"));
    let per_rev = base
        .column("dv_per_rev_mps")
        .unwrap()
        .f64()
        .unwrap()
        .get(0)
        .unwrap();
    assert!((per_rev - dv0 / 2.0).abs() <= 1e-15 * dv0);
    for (i, (from, to)) in [
        (
            "epoch = \"2026-03-20T12:00:00\"",
            "epoch = \"2026-06-21T12:00:00\"",
        ),
        ("srp_chaser_m2_kg = 0.02", "srp_chaser_m2_kg = 0.03"),
        ("srp_target_m2_kg = 0.01", "srp_target_m2_kg = 0.02"),
        ("j2+sun+moon+srp", "j2+moon+srp"),
        ("j2+sun+moon+srp", "j2+sun+srp"),
    ]
    .iter()
    .enumerate()
    {
        let got = dv(&runs(&FAR.replace(from, to), &format!("far-reach-{i}")));
        assert!((got - dv0).abs() > 1e-6 * dv0, "{to}: {got} against {dv0}");
    }
    // Without radiation pressure its coefficients are not set, and neither are their columns.
    let text = FAR
        .replace("j2+sun+moon+srp", "j2+sun+moon")
        .replace("srp_chaser_m2_kg = 0.02\n", "")
        .replace("srp_target_m2_kg = 0.01\n", "");
    let df = runs(&text, "far-reach-no-srp");
    assert_eq!(df.column("srp_chaser_m2_kg").unwrap().null_count(), 1);
    // The terms in another order are the same truth.
    let swapped = runs(
        &FAR.replace("j2+sun+moon+srp", "j2+srp+moon+sun"),
        "far-reach-order",
    );
    assert_eq!(dv(&swapped), dv0);
    assert_eq!(
        swapped.column("truth").unwrap().str().unwrap().get(0),
        Some("j2+sun+moon+srp")
    );
}

#[test]
fn bad_far_world_input_is_refused_with_its_file_line_and_key() {
    use crate::input::{refused, with};
    refused(
        "unknown-far-term",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"two-body+sun+venus\"",
        ),
        Some(8),
        "scenario[1].truth",
        "unknown truth term `venus`",
    );
    refused(
        "far-term-twice",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"j2+moon+sun+moon\"",
        ),
        Some(8),
        "scenario[1].truth",
        "`+moon` twice",
    );
    refused(
        "unparsable-epoch",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"two-body+sun\"\nepoch = \"2026-13-40T25:00:00\"",
        ),
        Some(9),
        "scenario[1].epoch",
        "not a date and time",
    );
    refused(
        "epoch-not-text",
        &with("altitude_km = 2000", "altitude_km = 2000\nepoch = 2026"),
        Some(8),
        "scenario[1].epoch",
        "iso 8601",
    );
    refused(
        "missing-ephemeris-file",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"two-body+moon\"\nephemeris = \"no-such-de440s.bsp\"",
        ),
        Some(9),
        "scenario[1].ephemeris",
        "no ephemeris file at",
    );
    refused(
        "ephemeris-not-spk",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"two-body+moon\"\nephemeris = \"bad.toml\"",
        ),
        Some(9),
        "scenario[1].ephemeris",
        "not an ephemeris file",
    );
    if let Some(path) = de421() {
        refused(
            "epoch-outside-ephemeris",
            &with(
                "altitude_km = 2000",
                &format!(
                    "altitude_km = 2000\ntruth = \"two-body+moon\"\nepoch = \"2060-01-01T00:00:00\"\nephemeris = \"{path}\""
                ),
            ),
            Some(10),
            "scenario[1].ephemeris",
            "must lie inside",
        );
    }
    refused(
        "negative-area-to-mass",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"two-body+srp\"\nsrp_chaser_m2_kg = -0.02",
        ),
        Some(9),
        "scenario[1].srp_chaser_m2_kg",
        "must not be negative",
    );
    refused(
        "area-to-mass-without-srp",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"two-body+sun\"\nsrp_target_m2_kg = 0.02",
        ),
        Some(9),
        "scenario[1].srp_target_m2_kg",
        "no truth of the scenario has +srp",
    );
}

/// JPL's DE421 (PyPI's skyfield-data ships it): `RPOD_DE421`, else target/tmp/de421.bsp; `None`, with
/// a message saying how to run the test, where neither is there.
fn de421() -> Option<String> {
    let path = std::env::var("RPOD_DE421")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/target/tmp/de421.bsp").into());
    if std::path::Path::new(&path).is_file() {
        return Some(path);
    }
    eprintln!(
        "skipped: no DE421 at {path}; `pip install skyfield-data` and set RPOD_DE421 to its \
         skyfield_data/data/de421.bsp (.ci/run does) to run this test"
    );
    None
}

#[test]
fn a_jpl_ephemeris_file_puts_the_moon_where_meeus_does_and_the_series_within_its_accuracy() {
    let Some(path) = de421() else { return };
    let file = rpod_engine::ephemeris::open(&path).unwrap();
    let states = file.states();
    // Meeus, Example 47.a (ELP-2000/82, to about 10″): 1992 April 12, 0h TD.
    let t = tt_s(2_448_724.5);
    let ((_, _), (moon, _)) = states.sun_moon(t);
    let (lon, lat) = ecliptic_of_date(moon, t);
    assert!((lon - 133.162_655).abs() < 0.01, "DE421's Moon at {lon}°");
    assert!(
        (lat + 3.229_126).abs() < 0.01,
        "DE421's Moon at {lat}° of latitude"
    );
    assert!(
        (moon.norm() - 368_409.7).abs() < 30.0,
        "DE421's Moon at {} km",
        moon.norm()
    );
    // The series against the file, at epochs from 2000 to 2048, within the accuracy docs/conventions.md
    // states (the book's: the Sun to about 1′, the Moon to several arc-minutes and 500 km).
    for year in (0..50).step_by(4) {
        let t = year as f64 * 365.25 * 86_400.0 + 1.0e6;
        let ((sun, _), (moon, _)) = states.sun_moon(t);
        let angle = |a: Vec3, b: Vec3| {
            (a.dot(b) / (a.norm() * b.norm()))
                .min(1.0)
                .acos()
                .to_degrees()
        };
        assert!(
            angle(sun, sun_position_km(t)) < 0.01,
            "the Sun, {year} years past J2000"
        );
        assert!((sun.norm() - sun_position_km(t).norm()).abs() < 1e-4 * AU_KM);
        assert!(
            angle(moon, moon_position_km(t)) < 0.1,
            "the Moon, {year} years past J2000"
        );
        assert!((moon.norm() - moon_position_km(t).norm()).abs() < 500.0);
    }
}

#[test]
fn a_relative_ephemeris_path_finds_its_file_from_the_dataset_on_replay_and_resume() {
    let Some(path) = de421() else { return };
    use crate::cli::{rpod, stderr};
    let root = tmpdir("far-relative-kernel");
    let folder = root.join("experiment");
    std::fs::create_dir_all(folder.join("kernels")).unwrap();
    std::os::unix::fs::symlink(&path, folder.join("kernels/de421.bsp")).unwrap();
    let text = FAR.replace(
        "epoch = \"2026-03-20T12:00:00\"",
        "epoch = \"2026-03-20T12:00:00\"\nephemeris = \"kernels/de421.bsp\"",
    );
    std::fs::write(folder.join("far.toml"), text).unwrap();
    // Run from the folder above, the dataset kept elsewhere: the path is the manifest's folder's.
    let run = ["run", "experiment/far.toml", "--out", "runs/far", "--quiet"];
    let o = rpod(&run, &root);
    assert!(o.status.success(), "{}", stderr(&o));
    let df = Dataset::new(root.join("runs/far")).read_runs().unwrap();
    let named = folder.join("kernels/de421.bsp");
    assert_eq!(
        df.column("ephemeris").unwrap().str().unwrap().get(0),
        Some(named.to_str().unwrap())
    );
    // The dataset's copy of the manifest names the same file from its own folder and from any other.
    let ds = root.join("runs/far");
    let r = rpod(&["replay", ds.to_str().unwrap(), "0"], &ds);
    assert!(r.status.success(), "{}", stderr(&r));
    let mut resume = run.to_vec();
    resume.push("--resume");
    let again = rpod(&resume, &root);
    assert!(again.status.success(), "{}", stderr(&again));
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn a_geo_flight_reads_its_sun_and_moon_from_the_file_it_names() {
    let Some(path) = de421() else { return };
    let text = FAR.replace(
        "epoch = \"2026-03-20T12:00:00\"",
        &format!("epoch = \"2026-03-20T12:00:00\"\nephemeris = \"{path}\""),
    );
    let with_file = runs(&text, "far-de421");
    let series = runs(FAR, "far-de421-series");
    assert_eq!(
        with_file.column("ephemeris").unwrap().str().unwrap().get(0),
        Some(path.as_str())
    );
    assert_eq!(series.column("ephemeris").unwrap().null_count(), 1);
    let dv = |df: &DataFrame| {
        df.column("dv_total_mps")
            .unwrap()
            .f64()
            .unwrap()
            .get(0)
            .unwrap()
    };
    assert!(dv(&with_file) != dv(&series), "the file changed nothing");
    // The Sun's and the Moon's pull on a chaser 100 km from its target over a day at GEO (at 1e-12),
    // by the file and by the series: the series' few hundredths of a degree move it by a part in a
    // hundred at most.
    let epoch = Epoch::parse(Epoch::DEFAULT_TEXT).unwrap().tt_s;
    let file = rpod_engine::ephemeris::open(&path).unwrap();
    let third = FarTerms {
        sun: true,
        moon: true,
        srp: false,
    };
    // The chaser's offset after a day, with the far world's Sun and Moon where `world` gives them.
    let drift = |world: Option<FarWorld>| {
        let mut forces = ForceModel::earth(GravityModel::PointMass, false);
        if let Some(w) = world {
            forces = forces.with_far(w);
        }
        let mut pair = Pair::earth(forces, body(0.0, 0.0), body(0.0, 0.0));
        pair.integrator = Dop853::new(1e-12, 1e-15);
        let s = PairState {
            target: geo().initial_state(),
            offset_r_km: Vec3::new(0.0, 100.0, 0.0),
            offset_v_kmps: Vec3::ZERO,
        };
        pair.propagate(&s, 86_400.0).unwrap().offset_r_km
    };
    let from = |source| FarWorld {
        terms: third,
        ephemeris: Arc::new(Ephemeris::of(source, epoch, 86_400.0)),
    };
    let kepler = drift(None);
    let (by_file, by_series) = (
        drift(Some(from(Some(file.states())))) - kepler,
        drift(Some(from(None))) - kepler,
    );
    assert!(
        by_series.norm() > 1e-4,
        "the pull moves the chaser {} km",
        by_series.norm()
    );
    assert!(
        (by_file - by_series).norm() < 0.01 * by_series.norm(),
        "{by_file:?} against {by_series:?} km"
    );
}

#[test]
fn an_epoch_is_tt_seconds_past_j2000_with_the_leap_seconds_of_its_date() {
    // J2000 is 2000-01-01 12:00 TT, 11:58:55.816 UTC (TT − UTC = 32.184 s + 32 leap seconds then);
    // 2017-01-01 00:00 UTC, after the last leap second (37), is 6 209.5 days (JD 2 457 754.5) later plus
    // TT − UTC = 69.184 s (IERS Bulletin C).
    let at = |s: &str| Epoch::parse(s).unwrap().tt_s;
    assert!(at("2000-01-01T11:58:55.816").abs() < 1e-6);
    assert!((at("2017-01-01T00:00:00") - (536_500_800.0 + 69.184)).abs() < 1e-6);
    assert!((at("2016-12-31T23:59:59") - (536_500_800.0 + 69.184 - 2.0)).abs() < 1e-6);
}

const FAR_SWEEP: &str = r#"
name = "far-determinism"
seed = 12
samples = 300
[[scenario]]
maneuver = "nmc"
size_km = [1, 10]
impulses = 8
revolutions = 2
altitude_km = 20000
truth = ["two-body+sun+moon", "j2+sun+moon+srp"]
epoch = "2026-03-20T12:00:00"
srp_chaser_m2_kg = { dist = "normal", mean = 0.02, std = 0.002 }
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = 0.01
[[scenario]]
maneuver = "nmc"
size_km = [1, 10]
impulses = 8
revolutions = 2
altitude_km = 20000
truth = "two-body+sun+moon"
epoch = "2026-09-23T00:00:00"
[scenario.dispersion]
initial_position_m = 10.0
[[scenario]]
maneuver = "nmc"
size_km = 1
impulses = 8
altitude_km = 20000
truth = { choice = ["j2", "j2+sun+moon+srp"] }
[scenario.safety]
keep_out_m = 100.0
abort_revs = 1.0
"#;

#[test]
fn far_world_sweeps_are_the_same_bit_for_bit_whatever_threads_shards_worker_history_or_replay() {
    // Two epochs in one sweep (a worker's ephemeris and target track switch between them), radiation
    // pressure drawn per run, a drawn truth, watched flights with aborts.
    let m = manifest(FAR_SWEEP);
    let df = crate::truths::same_whatever_threads_or_shards(&m, "far");
    let truth = df.column("truth").unwrap().str().unwrap();
    // The drawn truth's +srp runs feel the pressure: their coefficient and epoch are the defaults.
    let srp = df.column("srp_chaser_m2_kg").unwrap().f64().unwrap();
    let epoch = df.column("epoch").unwrap().str().unwrap();
    let last = df.height() - 1;
    let drawn_srp = (1200..=last)
        .find(|&i| truth.get(i) == Some("j2+sun+moon+srp"))
        .unwrap();
    assert_eq!(srp.get(drawn_srp), Some(0.01));
    assert_eq!(epoch.get(drawn_srp), Some(Epoch::DEFAULT_TEXT));
    assert!(
        df.column("abort_range_min_m")
            .unwrap()
            .f64()
            .unwrap()
            .get(last)
            .is_some()
    );
    crate::truths::replays_to_their_rows(&m, &df, &[0, 350, 1150, drawn_srp as u64, last as u64]);
}
