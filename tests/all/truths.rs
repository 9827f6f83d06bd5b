//! Every maneuver under every truth, over any target orbit: orientation does not matter under
//! two-body truth, the numerical truths meet their accuracy, every new parameter reaches the flown
//! state, and a chaser that meets the Earth fails its run while the sweep goes on.

use crate::sweep::{manifest, run_into, tmpdir};
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::record::TargetOrbit;
use rpod_engine::sweep::Shard;
use rpod_physics::Vec3;
use rpod_physics::forces::{Body, ForceModel, GravityModel};
use rpod_physics::maneuver::{self, ManeuverKind, Nominal, Perturbed, Plan};
use rpod_physics::ode::Dop853;
use rpod_physics::pair::Pair;

fn runs(text: &str, name: &str) -> DataFrame {
    let m = manifest(text);
    let out = tmpdir(name);
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let df = Dataset::new(&out).read_runs().unwrap();
    let _ = std::fs::remove_dir_all(out);
    df
}

pub(crate) fn f64s(df: &DataFrame, c: &str) -> Vec<Option<f64>> {
    df.column(c).unwrap().f64().unwrap().iter().collect()
}

fn texts(df: &DataFrame, c: &str) -> Vec<String> {
    df.column(c)
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap_or("").to_string())
        .collect()
}

#[test]
fn under_two_body_truth_the_orientation_of_the_orbit_changes_nothing() {
    // The equatorial orbit at phase zero is flown in closed form, the others by Kepler about the
    // inclined target: the same numbers to 1e-9, or to 1e-10 m/s where a 1 km NMC's few mm/s meet
    // the rounding of inertial velocities of 7.5 km/s.
    let df = runs(
        r#"
name = "orientation"
seed = 3
[[scenario]]
maneuver = ["nmc", "forced-circle"]
size_km = [1, 100]
impulses = 16
altitude_km = 700
inclination_deg = [0, 30, 98]
raan_deg = [0, 45]
arg_latitude_deg = [0, 77]
[[scenario]]
maneuver = ["intercept-cw", "intercept-line"]
start_km = [0, -10, 2]
span_s = 3000
impulses = 8
altitude_km = 700
inclination_deg = [0, 51.6]
raan_deg = [0, 200]
arg_latitude_deg = [0, -33]
"#,
        "orientation",
    );
    let (m, dv, miss) = (
        texts(&df, "maneuver"),
        f64s(&df, "dv_total_mps"),
        f64s(&df, "miss_m"),
    );
    let size = f64s(&df, "size_km");
    for i in 0..df.height() {
        let reference = (0..df.height())
            .find(|&j| m[j] == m[i] && size[j] == size[i])
            .unwrap();
        let (a, b) = (dv[i].unwrap(), dv[reference].unwrap());
        assert!(
            (a - b).abs() <= (1e-9 * b).max(1e-10),
            "run {i} ({}): {a} against {b}",
            m[i]
        );
        let (a, b) = (miss[i].unwrap(), miss[reference].unwrap());
        // Misses to 1e-9, or to 10 nm: the rounding of inertial positions of 7000 km.
        assert!(
            (a - b).abs() <= (1e-9 * b).max(1e-8),
            "miss {a} against {b}"
        );
    }
}

/// A plan flown under `gravity` (and drag) about the target on `orbit`, at the truth's own tolerance
/// and at 1e-12.
fn flown(plan: &Plan, orbit: &TargetOrbit, gravity: GravityModel, drag: bool, tight: bool) -> f64 {
    let body = Body {
        ballistic_m2_kg: 0.01,
        srp_m2_kg: 0.0,
    };
    let mut pair = Pair::earth(
        ForceModel::earth(gravity, drag),
        body,
        Body {
            ballistic_m2_kg: 0.012,
            srp_m2_kg: 0.0,
        },
    );
    if tight {
        pair.integrator = Dop853::new(1e-12, 1e-15);
    }
    let mut truth = Perturbed::new(pair, orbit.initial_state());
    maneuver::fly(plan, orbit.mean_motion_rad_s(), &mut truth, &mut Nominal)
        .unwrap()
        .dv_total_kmps
        * 1e3
}

/// The same, the chaser flown beside the target's track (as a sweep flies a cell whose target is
/// shared by its runs).
fn flown_on_track(plan: &Plan, orbit: &TargetOrbit, gravity: GravityModel, drag: bool) -> f64 {
    use rpod_physics::pair::TargetTrack;
    let body = |b: f64| Body {
        ballistic_m2_kg: b,
        srp_m2_kg: 0.0,
    };
    let pair = Pair::earth(ForceModel::earth(gravity, drag), body(0.01), body(0.012));
    let target0 = orbit.initial_state();
    let ends: Vec<f64> = plan.schedule().map(|(t, _)| t).collect();
    let first = Perturbed::new(pair.clone(), target0).first_step_s();
    let track = std::sync::Arc::new(TargetTrack::build(&pair, target0, &ends, first));
    let mut truth = Perturbed::new(pair, target0).with_track(track);
    maneuver::fly(plan, orbit.mean_motion_rad_s(), &mut truth, &mut Nominal)
        .unwrap()
        .dv_total_kmps
        * 1e3
}

#[test]
fn numerical_truths_give_every_dv_to_1e_4_of_the_world_integrated_at_1e_12() {
    let orbits = [
        TargetOrbit {
            inclination_deg: 51.6,
            arg_latitude_deg: 20.0,
            eccentricity: 0.001,
            ..TargetOrbit::circular(400.0)
        },
        TargetOrbit {
            inclination_deg: 98.0,
            eccentricity: 0.1,
            arg_periapsis_deg: 40.0,
            arg_latitude_deg: 10.0,
            ..TargetOrbit::circular(2000.0)
        },
    ];
    for orbit in &orbits {
        let n = orbit.mean_motion_rad_s();
        let mut plans = Vec::new();
        for kind in [ManeuverKind::Nmc, ManeuverKind::ForcedCircle] {
            for (size_km, impulses) in [(1.0, 16), (10.0, 4), (10.0, 64), (100.0, 16), (300.0, 8)] {
                plans.push(Plan::circle(kind, size_km, n, impulses, 1));
            }
        }
        for kind in [ManeuverKind::InterceptCw, ManeuverKind::InterceptLine] {
            plans.push(Plan::Intercept {
                kind,
                start_km: Vec3::new(-1.0, -20.0, 0.5),
                goal_km: Vec3::ZERO,
                span_s: 3600.0,
                impulses: 8,
            });
        }
        for (gravity, drag) in [
            (GravityModel::PointMass, true),
            (GravityModel::J2, false),
            (GravityModel::J2, true),
            (GravityModel::Zonal, true),
        ] {
            for p in &plans {
                let want = flown(p, orbit, gravity, drag, true);
                for (how, got) in [
                    ("as a pair", flown(p, orbit, gravity, drag, false)),
                    (
                        "on the target's track",
                        flown_on_track(p, orbit, gravity, drag),
                    ),
                ] {
                    assert!(
                        (got - want).abs() <= (1e-4 * want).max(1e-6),
                        "{gravity:?}{} about {orbit:?}, {p:?}, {how}: {got} against {want} m/s",
                        if drag { "+drag" } else { "" },
                    );
                }
            }
        }
    }
}

const BASE: &str = r#"
name = "reach"
seed = 9
[[scenario]]
maneuver = "nmc"
size_km = 5
impulses = 16
altitude_km = 450
truth = "j2+drag"
eccentricity = 0.01
inclination_deg = 51.6
raan_deg = 10
arg_periapsis_deg = 30
arg_latitude_deg = 40
ballistic_chaser_m2_kg = 0.02
ballistic_target_m2_kg = 0.01
"#;

#[test]
fn every_new_parameter_and_truth_term_reaches_the_flown_state() {
    let base = runs(BASE, "reach-base");
    let dv0 = f64s(&base, "dv_total_mps")[0].unwrap();
    let changes = [
        ("eccentricity = 0.01", "eccentricity = 0.02"),
        ("inclination_deg = 51.6", "inclination_deg = 60"),
        ("arg_periapsis_deg = 30", "arg_periapsis_deg = 50"),
        ("arg_latitude_deg = 40", "arg_latitude_deg = 70"),
        (
            "ballistic_chaser_m2_kg = 0.02",
            "ballistic_chaser_m2_kg = 0.03",
        ),
        (
            "ballistic_target_m2_kg = 0.01",
            "ballistic_target_m2_kg = 0.02",
        ),
        ("truth = \"j2+drag\"", "truth = \"j2\""),
        ("truth = \"j2+drag\"", "truth = \"zonal+drag\""),
        ("truth = \"j2+drag\"", "truth = \"two-body+drag\""),
    ];
    for (i, (from, to)) in changes.iter().enumerate() {
        let df = runs(&BASE.replace(from, to), &format!("reach-{i}"));
        let dv = f64s(&df, "dv_total_mps")[0].unwrap();
        assert!(
            (dv - dv0).abs() > 1e-6 * dv0,
            "{to}: the run did not change ({dv} against {dv0})"
        );
        // Nothing else moved: every input column but the one changed is as it was.
        let key = to.split(' ').next().unwrap();
        for c in base.columns() {
            let name = c.name().as_str();
            let is_result = name.starts_with("dv_")
                || name.starts_with("miss")
                || name == key
                || name == "status_detail";
            if !is_result {
                assert!(
                    df.column(name)
                        .unwrap()
                        .as_materialized_series()
                        .equals_missing(c.as_materialized_series()),
                    "{to}: column {name} changed"
                );
            }
        }
    }
    // The node: the Earth's field and atmosphere are axisymmetric about its axis, so turning the
    // orbit about that axis moves the target (its initial state) but no result, to rounding.
    let turned = runs(
        &BASE.replace("raan_deg = 10", "raan_deg = 130"),
        "reach-raan",
    );
    let dv = f64s(&turned, "dv_total_mps")[0].unwrap();
    assert!((dv - dv0).abs() <= 1e-8 * dv0, "raan: {dv} against {dv0}");
    let orbit = |raan_deg: f64| {
        TargetOrbit {
            raan_deg,
            inclination_deg: 51.6,
            ..TargetOrbit::circular(450.0)
        }
        .initial_state()
        .r_km
    };
    assert!((orbit(10.0) - orbit(130.0)).norm() > 1000.0);
}

#[test]
fn a_chaser_that_meets_the_earth_fails_its_run_and_the_sweep_goes_on() {
    let df = runs(
        r#"
name = "below"
seed = 4
[[scenario]]
maneuver = "nmc"
size_km = [10, 1000]
impulses = 8
altitude_km = 400
truth = "j2"
inclination_deg = 51.6
"#,
        "below",
    );
    let status = texts(&df, "status");
    assert_eq!(status[0], "ok");
    assert_eq!(
        status[1], "below-surface",
        "a 1000 km NMC about a 400 km orbit"
    );
}

#[test]
fn the_seed_sweeps_flown_through_the_numerical_propagator_with_point_mass_gravity_are_kepler() {
    // Every run of paper.toml, flown through the numerical pair with point-mass gravity only (at
    // 1e-13), against the same run flown over exact two-body truth, which is what the dataset holds:
    // to 1e-8, or 1e-10 m/s where a 1 km NMC's few mm/s meet the rounding of inertial velocities.
    use rpod_physics::frames::CircularTarget;
    use rpod_physics::maneuver::TwoBody;
    let top = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let m = rpod_engine::manifest::Manifest::load(&top.join("experiments/paper.toml")).unwrap();
    for run in 0..m.run_count() {
        let at = m.locate(run);
        let spec = rpod_engine::sweep::run::resolve(
            &m.scenarios[at.scenario],
            at.local_cell,
            rpod_engine::record::StreamSeeds::single(0),
        )
        .unwrap();
        let (plan, n) = (spec.plan(), spec.mean_motion_rad_s());
        let r = 6378.137 + spec.orbit.altitude_km;
        let mut kepler = TwoBody::new(CircularTarget::new(r));
        let want = maneuver::fly(&plan, n, &mut kepler, &mut Nominal);
        let mut pair = Pair::earth(
            ForceModel::earth(GravityModel::PointMass, false),
            Body::default(),
            Body::default(),
        );
        pair.integrator = Dop853::new(1e-13, 1e-15);
        let mut numerical = Perturbed::new(pair, spec.orbit.initial_state());
        let got = maneuver::fly(&plan, n, &mut numerical, &mut Nominal);
        match (got, want) {
            (Ok(g), Ok(w)) => {
                let (g, w) = (g.dv_total_kmps * 1e3, w.dv_total_kmps * 1e3);
                assert!(
                    (g - w).abs() <= (1e-8 * w).max(1e-10),
                    "run {run} ({:?}): {g} against {w} m/s",
                    plan
                );
            }
            (g, w) => assert_eq!(g.is_ok(), w.is_ok(), "run {run}: {g:?} against {w:?}"),
        }
    }
}

#[test]
fn numerical_sweeps_are_the_same_bit_for_bit_whatever_threads_shards_or_replays() {
    // The target's track is shared by a cell's runs through a cache a thread keeps: whichever thread
    // flies a run, and whichever shard, its row is the same; and replay flies it again the same.
    let text = r#"
name = "numerical-determinism"
seed = 11
samples = 4200
[[scenario]]
maneuver = ["nmc", "intercept-line"]
size_km = 10
start_km = [0, -5, 1]
span_s = 2400
impulses = 8
altitude_km = 450
inclination_deg = 51.6
truth = "j2+drag"
[scenario.dispersion]
initial_position_m = 10.0
nav_position_m = 5.0
burn_magnitude = 0.01
"#;
    let m = manifest(text);
    let df = same_whatever_threads_or_shards(&m, "numerical");
    replays_to_their_rows(&m, &df, &[0, 5555, 8399]);
}

/// Flies `m` on 1 and 3 threads and as 2 shards and finds the parts byte for byte equal; the
/// 1-thread dataset's runs.
pub(crate) fn same_whatever_threads_or_shards(
    m: &rpod_engine::manifest::Manifest,
    name: &str,
) -> DataFrame {
    let one = tmpdir(&format!("{name}-1"));
    run_into(m, &one, 1, Shard::WHOLE, false);
    let three = tmpdir(&format!("{name}-3"));
    run_into(m, &three, 3, Shard::WHOLE, false);
    let shards = tmpdir(&format!("{name}-shards"));
    for index in 1..=2 {
        run_into(m, &shards, 2, Shard { index, count: 2 }, false);
    }
    let bytes = |d: &std::path::Path| crate::sweep::part_bytes(d);
    assert_eq!(bytes(&one), bytes(&three), "1 and 3 threads");
    assert_eq!(bytes(&one), bytes(&shards), "whole and 2 shards");
    Dataset::new(&one).read_runs().unwrap()
}

/// Replays `runs` of `m` and finds each run's Δv its row's in `df`.
pub(crate) fn replays_to_their_rows(
    m: &rpod_engine::manifest::Manifest,
    df: &DataFrame,
    runs: &[u64],
) {
    let dv = f64s(df, "dv_total_mps");
    for &run in runs {
        let at = m.locate(run);
        let r =
            rpod_engine::sweep::run::replay(&m.scenarios[at.scenario], &at, run, m.seed).unwrap();
        let flown = r.outcome.unwrap().dv_total_kmps * 1e3;
        assert_eq!(flown, dv[run as usize].unwrap(), "run {run} replayed");
    }
}

#[test]
fn numerical_runs_flown_side_by_side_replay_alone_bit_for_bit_failed_ones_too() {
    // A sweep flies dispersed CW-guided runs under J2, J2 and drag, J2 … J6 with drag and the Sun
    // and the Moon (and radiation pressure, its steps cut at the shadow), J2 with the Moon, and the
    // point mass with radiation pressure, four at a time (physics::pair::lanes: the worlds of one
    // kind together, each lane taking the next run's first leg as its last run ends); a replay
    // flies one alone. NMCs of up to 700 km about targets 300 to 900 km up reach below the surface
    // (their radial amplitude is half their size) beside runs that do not, at 4, 8 and 16 burns.
    let text = r#"
name = "j2-lanes"
seed = 12
samples = 60
[[scenario]]
maneuver = "nmc"
size_km = { dist = "uniform", low = 1.0, high = 700.0 }
impulses = { choice = [4, 8, 16] }
altitude_km = { dist = "uniform", low = 300.0, high = 900.0 }
inclination_deg = { dist = "uniform", low = 0.0, high = 98.0 }
truth = "j2"
[scenario.dispersion]
initial_position_m = 10.0
nav_position_m = 5.0
burn_magnitude = 0.01
[[scenario]]
maneuver = "nmc"
size_km = { dist = "uniform", low = 1.0, high = 700.0 }
impulses = { choice = [4, 16] }
altitude_km = { dist = "uniform", low = 300.0, high = 900.0 }
truth = "j2+drag"
ballistic_chaser_m2_kg = { dist = "uniform", low = 0.0, high = 0.05 }
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = 0.01
[[scenario]]
maneuver = "nmc"
size_km = { dist = "uniform", low = 1.0, high = 700.0 }
impulses = { choice = [4, 8] }
altitude_km = { dist = "uniform", low = 300.0, high = 900.0 }
inclination_deg = { dist = "uniform", low = 0.0, high = 98.0 }
truth = ["zonal+drag+sun+moon", "j2+moon", "zonal+drag+sun+moon+srp", "two-body+srp"]
epoch = "2031-03-20T12:00:00"
ballistic_chaser_m2_kg = { dist = "uniform", low = 0.0, high = 0.05 }
srp_chaser_m2_kg = { dist = "uniform", low = 0.0, high = 0.03 }
srp_target_m2_kg = 0.01
[scenario.dispersion]
initial_position_m = 10.0
nav_position_m = 5.0
burn_magnitude = 0.01
"#;
    let m = manifest(text);
    let df = same_whatever_threads_or_shards(&m, "j2-lanes");
    let dv = f64s(&df, "dv_total_mps");
    let miss = f64s(&df, "miss_m");
    let status = crate::sweep::column_strings(&df, "status");
    let detail = df.column("status_detail").unwrap().str().unwrap().clone();
    let mut failed = 0;
    for run in 0..df.height() as u64 {
        let at = m.locate(run);
        let r =
            rpod_engine::sweep::run::replay(&m.scenarios[at.scenario], &at, run, m.seed).unwrap();
        let i = run as usize;
        match r.outcome {
            Ok(f) => {
                assert_eq!(Some(f.dv_total_kmps * 1e3), dv[i], "run {run}'s Δv");
                assert_eq!(Some(f.miss_km * 1e3), miss[i], "run {run}'s miss");
            }
            Err(f) => {
                failed += 1;
                assert_eq!(rpod_engine::record::Status::of(&f).as_str(), status[i]);
                assert_eq!(Some(f.to_string().as_str()), detail.get(i), "its leg");
                assert_eq!(dv[i], None);
            }
        }
    }
    assert!(
        failed > 3 && failed < df.height() / 2,
        "{failed} of {} runs failed",
        df.height()
    );
}
