//! The guidance models (docs/conventions.md, "Guidance"): Schweighart–Sedwick's and
//! Yamanaka–Ankersen's state-transition matrices against CW where they reduce to it and against the
//! numerical integration of their own equations; YA against exact two-body motion; Lambert against
//! Vallado's example 7-5 and the Kepler truth; exact guidance hitting every waypoint.

#![allow(clippy::needless_range_loop)] // matrices are indexed as the equations write them

use crate::common::*;
use crate::sweep::{column_f64, manifest, run_into, tmpdir};
use rpod_engine::dataset::Dataset;
use rpod_engine::record::TargetOrbit;
use rpod_engine::sweep::Shard;
use rpod_physics::consts::{MU_EARTH_KM3_S2, orbit_radius_km};
use rpod_physics::cw::HillStm;
use rpod_physics::forces::{Body, ForceModel, GravityModel};
use rpod_physics::frames::CircularTarget;
use rpod_physics::lambert;
use rpod_physics::linear::{LinearModel, Ss, Ya};
use rpod_physics::maneuver::{
    self, ExactGuidance, Kepler, Linear, LinearGuidance, Log, ManeuverKind, Nominal, Perturbed,
    Plan, Truth, TwoBody,
};
use rpod_physics::ode::{Dop853, Dynamics};
use rpod_physics::pair::Pair;
use rpod_physics::{HillFrame, HillState, Vec3, kepler};

/// The 6x6 matrix of a Hill STM, rows and columns [x, y, z, ẋ, ẏ, ż].
fn full(m: &HillStm) -> [[f64; 6]; 6] {
    let mut out = [[0.0; 6]; 6];
    for (bi, bj, b) in [(0, 0, &m.rr), (0, 3, &m.rv), (3, 0, &m.vr), (3, 3, &m.vv)] {
        for i in 0..3 {
            for j in 0..3 {
                out[bi + i][bj + j] = b.0[i][j];
            }
        }
    }
    out
}

/// Each entry of `got` against `want`, relative to the largest entry of its block's scale
/// (position and velocity rows and columns differ by n).
fn assert_stm_close(got: &HillStm, want: &HillStm, n: f64, tol: f64, what: &str) {
    let (g, w) = (full(got), full(want));
    for i in 0..6 {
        for j in 0..6 {
            // Scale each entry to dimensionless units: positions in 1, velocities in n.
            let scale = match (i < 3, j < 3) {
                (true, true) | (false, false) => 1.0,
                (true, false) => 1.0 / n,
                (false, true) => n,
            };
            assert!(
                ((g[i][j] - w[i][j]) / scale).abs() <= tol,
                "{what}: entry ({i},{j}) {} vs {} (tolerance {tol} in scaled units)",
                g[i][j],
                w[i][j]
            );
        }
    }
}

#[test]
fn ya_at_zero_eccentricity_and_ss_where_s_vanishes_are_cw() {
    let a = orbit_radius_km(400.0);
    let n = (MU_EARTH_KM3_S2 / a.powi(3)).sqrt();
    // SS's s is zero where 1 + 3 cos 2i = 0: i = acos(-1/3) / 2.
    let i_zero = ((-1.0f64 / 3.0).acos() / 2.0).to_degrees();
    assert_close(i_zero, 54.7356, 1e-4, "the inclination where s = 0");
    let ss = Ss::new(n, a, i_zero);
    for nu0 in [0.0, 1.0, 2.5, -2.0] {
        let ya = Ya::new(a, 0.0, nu0);
        for t0 in [0.0, 700.0] {
            for dt in [60.0, 1000.0, 2900.0, 9000.0] {
                let cw = HillStm::new(n, dt);
                assert_stm_close(&ya.stm(t0, dt), &cw, n, 1e-10, "YA at e = 0");
                assert_stm_close(&ss.stm(t0, dt), &cw, n, 1e-10, "SS at s = 0");
            }
        }
    }
}

/// SS's constant-coefficient equations, state [x, y, z, ẋ, ẏ, ż].
struct SsEquations {
    n: f64,
    c: f64,
}

impl Dynamics<6> for SsEquations {
    fn rate(&self, _t: f64, y: &[f64; 6]) -> [f64; 6] {
        let (n, c) = (self.n, self.c);
        [
            y[3],
            y[4],
            y[5],
            2.0 * n * c * y[4] + (5.0 * c * c - 2.0) * n * n * y[0],
            -2.0 * n * c * y[3],
            -(n * c).powi(2) * y[2],
        ]
    }
}

/// The linearized relative motion about a Keplerian target in the time domain (Tschauner–Hempel's
/// equations before the change of variable), integrated with the target's own polar motion:
/// state [x, y, z, ẋ, ẏ, ż, r, ṙ, θ, θ̇].
struct EccentricEquations;

impl Dynamics<10> for EccentricEquations {
    fn rate(&self, _t: f64, s: &[f64; 10]) -> [f64; 10] {
        let mu = MU_EARTH_KM3_S2;
        let (r, rd, w) = (s[6], s[7], s[9]);
        let wd = -2.0 * rd * w / r;
        let k = mu / r.powi(3);
        [
            s[3],
            s[4],
            s[5],
            2.0 * w * s[4] + wd * s[1] + w * w * s[0] + 2.0 * k * s[0],
            -2.0 * w * s[3] - wd * s[0] + w * w * s[1] - k * s[1],
            -k * s[2],
            rd,
            r * w * w - mu / (r * r),
            w,
            wd,
        ]
    }
    fn magnitudes(&self, y: &[f64; 10]) -> [f64; 10] {
        let mut m = [1.0; 10];
        m[6] = y[6];
        m[7] = 1.0;
        m[8] = 1.0;
        m
    }
}

#[test]
fn ss_and_ya_matrices_equal_the_integration_of_their_own_equations() {
    let ode = Dop853::new(1e-14, 1e-16);
    let a = orbit_radius_km(400.0);
    let n = (MU_EARTH_KM3_S2 / a.powi(3)).sqrt();
    // Columns of the STM from unit initial states, each integrated.
    let unit = |j: usize, scale: f64| {
        let mut y = [0.0; 6];
        y[j] = scale;
        y
    };
    for inc in [0.0, 51.6, 98.0] {
        let ss = Ss::new(n, a, inc);
        // J2's s is of order 1e-3: the test would not see a wrong c, so it runs also at an
        // exaggerated s, where the equations still hold and a wrong coefficient shows.
        for model in [ss, Ss { c: 1.05, ..ss }] {
            for dt in [500.0, 3000.0, 11000.0] {
                let stm = full(&model.stm(0.0, dt));
                let f = SsEquations { n, c: model.c };
                for j in 0..6 {
                    let s = if j < 3 { 1.0 } else { n };
                    let end = ode.integrate(&f, 0.0, unit(j, s), dt).unwrap().y;
                    for i in 0..6 {
                        let scale = if i < 3 { 1.0 } else { n };
                        let want = end[i] / scale;
                        let got = stm[i][j] * s / scale;
                        assert_close(
                            got,
                            want,
                            1e-9,
                            &format!("SS i={inc} c={} ({i},{j})", model.c),
                        );
                    }
                }
            }
        }
    }
    for e in [0.1, 0.7] {
        let a = orbit_radius_km(500.0) / (1.0 - e);
        let p = a * (1.0 - e * e);
        let h = (MU_EARTH_KM3_S2 * p).sqrt();
        let k2 = h / (p * p);
        let n = (MU_EARTH_KM3_S2 / a.powi(3)).sqrt();
        let period = std::f64::consts::TAU / n;
        for nu0 in [0.0, 45f64.to_radians(), 200f64.to_radians()] {
            let ya = Ya::new(a, e, nu0);
            let r0 = p / (1.0 + e * nu0.cos());
            let rd0 = MU_EARTH_KM3_S2 / h * e * nu0.sin();
            for dt in [600.0, 0.5 * period, 1.7 * period] {
                let stm = full(&ya.stm(0.0, dt));
                // The target's true anomaly after dt, from the Kepler truth in its orbit's plane.
                let t0 = common_state(
                    Vec3::new(r0 * nu0.cos(), r0 * nu0.sin(), 0.0),
                    Vec3::new(
                        -(MU_EARTH_KM3_S2 / p).sqrt() * nu0.sin(),
                        (MU_EARTH_KM3_S2 / p).sqrt() * (e + nu0.cos()),
                        0.0,
                    ),
                );
                let t1 = kepler::propagate(MU_EARTH_KM3_S2, &t0, dt).unwrap();
                let turned = (t1.r_km.y.atan2(t1.r_km.x) - nu0).rem_euclid(std::f64::consts::TAU);
                let nu1 = nu0 + turned + std::f64::consts::TAU * (dt / period).floor();
                for j in 0..6 {
                    let s = if j < 3 { 1.0 } else { n };
                    // In time, with the target's polar motion (well conditioned at e = 0.1).
                    if e < 0.5 {
                        let mut y0 = [0.0; 10];
                        y0[..6].copy_from_slice(&unit(j, s));
                        y0[6..].copy_from_slice(&[r0, rd0, nu0, h / (r0 * r0)]);
                        let end = ode.integrate(&EccentricEquations, 0.0, y0, dt).unwrap().y;
                        for i in 0..6 {
                            let scale = if i < 3 { 1.0 } else { n };
                            assert_close(
                                stm[i][j] * s / scale,
                                end[i] / scale,
                                1e-9,
                                &format!("YA (time) e={e} nu0={nu0:.2} dt={dt:.0} ({i},{j})"),
                            );
                        }
                    }
                    // In the true anomaly, Tschauner–Hempel's transformed equations.
                    let end = theta_domain(e, k2, nu0, nu1, unit(j, s), &ode);
                    for i in 0..6 {
                        let scale = if i < 3 { 1.0 } else { n };
                        assert_close(
                            stm[i][j] * s / scale,
                            end[i] / scale,
                            1e-9,
                            &format!("YA (anomaly) e={e} nu0={nu0:.2} dt={dt:.0} ({i},{j})"),
                        );
                    }
                }
            }
        }
    }
}

/// Tschauner–Hempel's equations in the true anomaly θ, in x̃ = ρ x (ρ = 1 + e cos θ):
/// x̃'' = 3 x̃ / ρ + 2 ỹ', ỹ'' = −2 x̃', z̃'' = −z̃; state [x̃, ỹ, z̃, x̃', ỹ', z̃'].
struct AnomalyEquations {
    e: f64,
}

impl Dynamics<6> for AnomalyEquations {
    fn rate(&self, theta: f64, y: &[f64; 6]) -> [f64; 6] {
        let rho = 1.0 + self.e * theta.cos();
        [
            y[3],
            y[4],
            y[5],
            3.0 * y[0] / rho + 2.0 * y[4],
            -2.0 * y[3],
            -y[2],
        ]
    }
}

/// A Hill state [x, y, z, ẋ, ẏ, ż] carried from anomaly `nu0` to `nu1` by [`AnomalyEquations`],
/// through the change of variables x̃ = ρ x, x̃' = −e sin θ x + ẋ / (k² ρ) and back.
fn theta_domain(e: f64, k2: f64, nu0: f64, nu1: f64, s: [f64; 6], ode: &Dop853) -> [f64; 6] {
    let rho0 = 1.0 + e * nu0.cos();
    let mut y = [0.0; 6];
    for i in 0..3 {
        y[i] = rho0 * s[i];
        y[i + 3] = -e * nu0.sin() * s[i] + s[i + 3] / (k2 * rho0);
    }
    let end = ode
        .integrate(&AnomalyEquations { e }, nu0, y, nu1)
        .unwrap()
        .y;
    let rho1 = 1.0 + e * nu1.cos();
    let mut out = [0.0; 6];
    for i in 0..3 {
        out[i] = end[i] / rho1;
        out[i + 3] = k2 * (e * nu1.sin() * end[i] + rho1 * end[i + 3]);
    }
    out
}

#[test]
fn ya_predicts_exact_two_body_motion_to_second_order_in_the_separation() {
    // The published case: perigee altitude 500 km, i = 30°, ν0 = 45°, x0 = [100, 10, 10] m,
    // v0 = [0.1, 0.1, 0.1] m/s, over two periods, at e = 0.1 and 0.7.
    for e in [0.1, 0.7] {
        let orbit = TargetOrbit {
            eccentricity: e,
            inclination_deg: 30.0,
            arg_latitude_deg: 45.0,
            ..TargetOrbit::circular(500.0)
        };
        let a = orbit.semi_major_axis_km();
        let ya = Ya::new(a, e, 45f64.to_radians());
        let span = 2.0 * std::f64::consts::TAU / orbit.mean_motion_rad_s();
        let error = |scale: f64| {
            let s0 = HillState::new(
                Vec3::new(0.100, 0.010, 0.010) * scale,
                Vec3::new(1e-4, 1e-4, 1e-4) * scale,
            );
            let mut truth = Kepler::new(orbit.initial_state());
            truth.reset(s0);
            truth.coast_to(span, 0).unwrap();
            let exact = truth.hill().rho_km;
            let linear = ya.stm(0.0, span).propagate(&s0).rho_km;
            ((linear - exact).norm(), exact.norm())
        };
        let (big, sep) = error(1.0);
        let (small, _) = error(0.1);
        assert!(
            big < 2e-2 * sep,
            "e = {e}: YA's error {big:e} km against a separation of {sep} km"
        );
        let ratio = big / small;
        assert!(
            (90.0..110.0).contains(&ratio),
            "e = {e}: the error shrinks as the separation squared (x100), by {ratio}"
        );
    }
}

#[test]
fn lambert_matches_vallado_7_5_and_the_kepler_truth() {
    let (r1, r2) = (
        Vec3::new(15945.34, 0.0, 0.0),
        Vec3::new(12214.83899, 10249.46731, 0.0),
    );
    let dt = 76.0 * 60.0;
    let z = Vec3::new(0.0, 0.0, 1.0);
    let v1 = lambert::departure_velocity(MU_EARTH_KM3_S2, r1, r2, dt, z, 1e9, Vec3::ZERO).unwrap();
    assert_vec_close(
        v1,
        Vec3::new(2.058913, 2.915965, 0.0),
        1e-6,
        "Vallado 7-5 v1",
    );
    let end = kepler::propagate(MU_EARTH_KM3_S2, &common_state(r1, v1), dt).unwrap();
    assert_vec_close(end.r_km, r2, 1e-6, "Vallado 7-5 arrival");
    assert_vec_close(
        end.v_kmps,
        Vec3::new(-3.451565, 0.910315, 0.0),
        1e-6,
        "Vallado 7-5 v2",
    );

    // Random prograde transfers, short and long way and over more than one revolution, arrive
    // within a millimetre when flown by the Kepler truth.
    let mut rng = TestRng(7);
    for _ in 0..200 {
        let a = rng.uniform(6800.0, 9000.0);
        let s0 = from_elements(
            MU_EARTH_KM3_S2,
            a,
            rng.uniform(0.0, 0.2),
            rng.uniform(0.0, 3.0),
            rng.uniform(0.0, std::f64::consts::TAU),
            rng.uniform(0.0, std::f64::consts::TAU),
            rng.uniform(0.0, std::f64::consts::TAU),
        );
        let period = std::f64::consts::TAU * (a.powi(3) / MU_EARTH_KM3_S2).sqrt();
        let dt = rng.uniform(0.05, 2.5) * period;
        let target = kepler::propagate(MU_EARTH_KM3_S2, &s0, dt).unwrap();
        let offset = Vec3::new(
            rng.uniform(-50.0, 50.0),
            rng.uniform(-50.0, 50.0),
            rng.uniform(-50.0, 50.0),
        );
        let r2 = target.r_km + offset;
        let pole = s0.angular_momentum();
        let Ok(v1) =
            lambert::departure_velocity(MU_EARTH_KM3_S2, s0.r_km, r2, dt, pole, period, s0.v_kmps)
        else {
            continue; // a transfer of 0 or 180 degrees
        };
        let end = kepler::propagate(MU_EARTH_KM3_S2, &common_state(s0.r_km, v1), dt).unwrap();
        assert!(
            (end.r_km - r2).norm() < 1e-6,
            "arrives {} m from the aim",
            (end.r_km - r2).norm() * 1e3
        );
        assert!(s0.r_km.cross(v1).dot(pole) > 0.0, "prograde");
    }
}

fn common_state(r: Vec3, v: Vec3) -> rpod_physics::InertialState {
    rpod_physics::InertialState::new(r, v)
}

fn circle(kind: ManeuverKind, size_km: f64, impulses: u32, n: f64) -> Plan {
    Plan::circle(kind, size_km, n, impulses, 1)
}

/// Every burn's true state is at its waypoint, within a millimetre.
fn hits_every_waypoint<T: Truth>(plan: &Plan, truth: &mut T, what: &str) -> f64 {
    let mut log = Log::new(Nominal);
    let flight = maneuver::fly_with(plan, &mut ExactGuidance, truth, &mut log)
        .unwrap_or_else(|f| panic!("{what}: {f}"));
    let points: Vec<Vec3> = match plan {
        Plan::Circle { impulses, .. } => (1..=*impulses as usize)
            .map(|k| plan.waypoint_km(k))
            .collect(),
        Plan::Intercept { .. } => vec![],
    };
    for (k, (b, p)) in log.burns.iter().zip(&points).enumerate() {
        let off = (b.truth.rho_km - *p).norm();
        assert!(
            off < 1e-6,
            "{what}: burn {} is {} m from its waypoint",
            k + 1,
            off * 1e3
        );
    }
    assert!(
        flight.miss_km < 1e-6,
        "{what}: miss {} m",
        flight.miss_km * 1e3
    );
    flight.dv_total_kmps
}

#[test]
fn exact_guidance_hits_every_waypoint_in_every_truth() {
    let orbit = TargetOrbit {
        eccentricity: 0.1,
        inclination_deg: 51.6,
        arg_latitude_deg: 30.0,
        ..TargetOrbit::circular(400.0)
    };
    let circular = TargetOrbit::circular(400.0);
    for kind in [ManeuverKind::Nmc, ManeuverKind::ForcedCircle] {
        for (size, impulses) in [(1.0, 8), (100.0, 32), (10.0, 4)] {
            let n0 = circular.mean_motion_rad_s();
            let plan = circle(kind, size, impulses, n0);
            let what = format!("{} {size} km {impulses} burns", kind.name());
            let r = orbit_radius_km(400.0);
            hits_every_waypoint(&plan, &mut TwoBody::new(CircularTarget::new(r)), &what);
            let plan_e = circle(kind, size, impulses, orbit.mean_motion_rad_s());
            hits_every_waypoint(&plan_e, &mut Kepler::new(orbit.initial_state()), &what);
            for (gravity, drag) in [(GravityModel::J2, false), (GravityModel::J2, true)] {
                let body = Body {
                    ballistic_m2_kg: 0.01,
                    srp_m2_kg: 0.0,
                };
                let chaser = Body {
                    ballistic_m2_kg: 0.02,
                    srp_m2_kg: 0.0,
                };
                let pair = Pair::earth(ForceModel::earth(gravity, drag), body, chaser);
                let mut t = Perturbed::new(pair, orbit.initial_state());
                hits_every_waypoint(&plan_e, &mut t, &format!("{what}, J2 drag={drag}"));
            }
        }
    }
}

#[test]
fn exact_guidance_in_cw_dynamics_is_cw_guidance() {
    let n = TargetOrbit::circular(2000.0).mean_motion_rad_s();
    for kind in [ManeuverKind::Nmc, ManeuverKind::ForcedCircle] {
        for impulses in [4, 16, 64] {
            let plan = circle(kind, 10.0, impulses, n);
            let cw = maneuver::fly(&plan, n, &mut Linear::new(n), &mut Nominal).unwrap();
            let exact =
                maneuver::fly_with(&plan, &mut ExactGuidance, &mut Linear::new(n), &mut Nominal)
                    .unwrap();
            assert_eq!(cw, exact, "{} {impulses}", kind.name());
        }
    }
}

#[test]
fn ya_guidance_on_an_eccentric_target_lies_near_the_exact_cost() {
    // A 1 km NMC with 8 burns about a target of e = 0.1, under two-body truth.
    let orbit = TargetOrbit {
        eccentricity: 0.1,
        ..TargetOrbit::circular(400.0)
    };
    let n = orbit.mean_motion_rad_s();
    let plan = circle(ManeuverKind::Nmc, 1.0, 8, n);
    let truth = || Kepler::new(orbit.initial_state());
    let exact = hits_every_waypoint(&plan, &mut truth(), "exact");
    let cw = maneuver::fly(&plan, n, &mut truth(), &mut Nominal)
        .unwrap()
        .dv_total_kmps;
    let ya_model = Ya::new(orbit.semi_major_axis_km(), 0.1, 0.0);
    let ya = maneuver::fly_with(
        &plan,
        &mut LinearGuidance::new(ya_model),
        &mut truth(),
        &mut Nominal,
    )
    .unwrap()
    .dv_total_kmps;
    assert!(
        (ya - exact).abs() * 20.0 < (cw - exact).abs(),
        "YA {ya} and CW {cw} against exact {exact} km/s"
    );
}

#[test]
fn guidance_models_in_a_sweep_record_their_own_ideal() {
    let m = manifest(
        r#"name = "guidance"
seed = 3
[[scenario]]
maneuver = "nmc"
size_km = [1, 10]
impulses = 8
altitude_km = 400
inclination_deg = 51.6
eccentricity = 0.05
guidance = ["cw", "ss", "ya", "exact"]
truth = ["two-body", "j2"]
"#,
    );
    let out = tmpdir("guidance-sweep");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let runs = Dataset::new(&out).read_runs().unwrap();
    let g = runs.column("guidance").unwrap().str().unwrap().clone();
    let mismatch = column_f64(&runs, "dv_mismatch_mps");
    let status = runs.column("status").unwrap().str().unwrap().clone();
    for i in 0..runs.height() {
        assert_eq!(status.get(i), Some("ok"));
        if g.get(i) == Some("exact") {
            // Its ideal is the truth itself: no mismatch, to the shooting tolerance.
            assert!(mismatch[i].abs() < 1e-6, "exact mismatch {}", mismatch[i]);
        }
    }
    // SS's ideal is the plan in SS's dynamics: for an NMC, SS's natural motion is not CW's
    // ellipse, so its ideal is a small non-zero cost, of order n b (c - 1) per burn.
    let ideal = column_f64(&runs, "dv_ideal_mps");
    for i in 0..runs.height() {
        if g.get(i) == Some("ss") {
            assert!(ideal[i] > 0.0 && ideal[i] < 0.1, "SS ideal {}", ideal[i]);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn guided_sweeps_are_the_same_bit_for_bit_whatever_threads_or_shards() {
    // Every guidance model, drawn run by run, dispersed, under two-body and J2 truth (exact shooting
    // on a shared target track): 9 000 runs in two parts.
    let m = manifest(
        r#"name = "guided"
seed = 11
samples = 1500
[[scenario]]
maneuver = "nmc"
size_km = [1, 10, 100]
impulses = 8
altitude_km = 500
inclination_deg = 51.6
eccentricity = 0.05
guidance = { choice = ["cw", "ss", "ya", "exact"] }
truth = ["two-body", "j2"]
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = 0.01
nav_position_m = 5.0
"#,
    );
    let (one, two, sharded) = (tmpdir("g-det-1"), tmpdir("g-det-2"), tmpdir("g-det-s"));
    run_into(&m, &one, 1, Shard::WHOLE, false);
    run_into(&m, &two, 2, Shard::WHOLE, false);
    for index in 1..=2 {
        run_into(&m, &sharded, 2, Shard { index, count: 2 }, false);
    }
    let base = crate::sweep::part_bytes(&one);
    assert_eq!(base.len(), 2);
    assert!(base == crate::sweep::part_bytes(&two), "1 vs 2 threads");
    assert!(
        base == crate::sweep::part_bytes(&sharded),
        "whole vs 2 shards"
    );
    let runs = Dataset::new(&one).read_runs().unwrap();
    let g = runs.column("guidance").unwrap().str().unwrap().clone();
    for model in ["cw", "ss", "ya", "exact"] {
        let k = (0..runs.height())
            .filter(|&i| g.get(i) == Some(model))
            .count();
        assert!(k > 1800, "{model} drawn {k} times of 9000");
    }
    for d in [one, two, sharded] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A relative position for the Lambert comparisons, in a box of 2 × 4 × 1 times `scale` (km).
fn hill_offset(rng: &mut TestRng, scale: f64) -> Vec3 {
    Vec3::new(
        rng.uniform(-1.0, 1.0),
        rng.uniform(-2.0, 2.0),
        rng.uniform(-0.5, 0.5),
    ) * scale
}

/// Izzo's solution (the lambert_izzo crate) as a relative velocity in `now`: from `rho` in `now` to
/// `aim` in `then` over `dt_s`, prograde about the target, with the revolutions of a target of
/// `period_s`.
fn izzo_in_hill(
    now: &HillFrame,
    then: &HillFrame,
    rho: Vec3,
    aim: Vec3,
    dt_s: f64,
    period_s: f64,
) -> Vec3 {
    let r1 = now.to_inertial(&HillState::new(rho, Vec3::ZERO)).r_km;
    let r2 = then.to_inertial(&HillState::new(aim, Vec3::ZERO)).r_km;
    let pole = now.target().angular_momentum();
    let v1 = lambert::departure_velocity(MU_EARTH_KM3_S2, r1, r2, dt_s, pole, period_s, Vec3::ZERO)
        .unwrap();
    now.to_hill(&common_state(r1, v1)).rhodot_kmps
}

#[test]
fn exact_guidance_about_eccentric_inclined_targets_is_lambert_s_solution() {
    // The Kepler truth's shot (its own Jacobian where CW's guess misses by more than 10 cm) against
    // Izzo's solver about targets of e = 0 to 0.5 in random planes, started anywhere on the orbit: 200
    // legs from 10 m to 100 km over 1/64 to 1/4 of a revolution, and 100 from 100 to 3000 km over up to
    // 0.45 of one (among them aims so far behind that the shot's transfer is retrograde: Lambert's
    // prograde answer goes the long way round, and the truth takes it). The arrival is the target's
    // state then by the other Kepler solver, its Hill frame built afresh.
    let mut rng = TestRng(67);
    for i in 0..300 {
        let near = i < 200;
        let e = [0.0, 0.01, 0.1, 0.5][i % 4];
        let rp = orbit_radius_km(rng.uniform(400.0, 1500.0));
        let a = rp / (1.0 - e);
        let target0 = from_elements(
            MU_EARTH_KM3_S2,
            a,
            e,
            rng.uniform(0.0, std::f64::consts::PI),
            rng.uniform(0.0, std::f64::consts::TAU),
            rng.uniform(0.0, std::f64::consts::TAU),
            rng.uniform(0.0, std::f64::consts::TAU),
        );
        let period = std::f64::consts::TAU * (a * a * a / MU_EARTH_KM3_S2).sqrt();
        let scale = 10f64.powf(if near {
            rng.uniform(-2.0, 2.0)
        } else {
            rng.uniform(2.0, 3.5)
        });
        let (rho, aim) = (hill_offset(&mut rng, scale), hill_offset(&mut rng, scale));
        let dt = rng.uniform(1.0 / 64.0, if near { 0.25 } else { 0.45 }) * period;
        let mut truth = Kepler::new(target0);
        truth.reset(HillState::new(rho, Vec3::ZERO));
        let got = truth.exact_velocity(rho, aim, dt, 0).unwrap();
        let then = kepler::propagate_universal(MU_EARTH_KM3_S2, &target0, dt).unwrap();
        let (now, then) = (HillFrame::of_target(target0), HillFrame::of_target(then));
        let want = izzo_in_hill(&now, &then, rho, aim, dt, period);
        // 10 µm at the aim over legs of 90 s or more is 1e-10 km/s; the aim's own rounding through the
        // two solvers (1e-12 of the radius) adds less.
        assert_vec_close(
            got,
            want,
            2e-10,
            &format!("leg {i} (e {e}, {scale:.3} km, {dt:.0} s)"),
        );
    }
}

#[test]
fn exact_guidance_by_kepler_shooting_is_lambert_s_solution() {
    // Exact guidance under two-body truth shoots through Kepler's propagation from CW's guess; where
    // that does not converge, Lambert's solver answers. Either way the single-revolution transfer is
    // unique, so it must be Lambert's: compared here against Izzo's solver on 300 random legs from
    // 10 m to 300 km of the circular equatorial target (its closed-form truth), over 1/64 to 1/3 of a
    // revolution.
    let target = CircularTarget::new(orbit_radius_km(500.0));
    let n = target.mean_motion_rad_s;
    let mut rng = TestRng(61);
    for i in 0..300 {
        let scale = 10f64.powf(rng.uniform(-2.0, 2.5));
        let (rho, aim) = (hill_offset(&mut rng, scale), hill_offset(&mut rng, scale));
        let dt = rng.uniform(1.0 / 64.0, 1.0 / 3.0) * std::f64::consts::TAU / n;
        let mut truth = TwoBody::new(target);
        truth.reset(HillState::new(rho, Vec3::ZERO));
        let got = truth.exact_velocity(rho, aim, dt, 0).unwrap();
        let (now, then) = (target.frame_at(0.0), target.frame_at(dt));
        let want = izzo_in_hill(&now, &then, rho, aim, dt, target.period_s());
        // 1e-10 km/s: well inside what 10 µm at the aim allows over these legs (1e-8 km / 90 s).
        assert_vec_close(
            got,
            want,
            1e-10,
            &format!("leg {i} ({scale:.3} km, {dt:.0} s)"),
        );
    }
}
