//! Micro-benchmarks of the hot paths, shared by `cargo bench` and `rpod bench` (so that the peer
//! comparison script can run them from the release binary). Each reports the median over batches.

use crate::manifest::Manifest;
use crate::record::{GuidanceModel, RunIds, RunSpec, Shape, TargetOrbit, TruthModel};
use crate::sweep::{run, seeds};
use rpod_physics::consts::{MU_EARTH_KM3_S2, mean_motion_rad_s, orbit_radius_km};
use rpod_physics::cw::CwTransfer;
use rpod_physics::far::{Ephemeris, FarTerms, FarWorld};
use rpod_physics::forces::{Body, ForceModel, GravityModel};
use rpod_physics::frames::CircularTarget;
use rpod_physics::kepler;
use rpod_physics::kepler::LANES;
use rpod_physics::maneuver::{
    self, Dispersed, Linear, ManeuverKind, Nominal, Perturbed, Plan, Sigmas, TwoBody,
};
use rpod_physics::pair::{Pair, PairState};
use rpod_physics::{InertialState, Vec3};
use std::hint::black_box;
use std::time::Instant;

/// One micro-benchmark's result.
#[derive(Clone, Debug)]
pub struct Measure {
    /// The benchmark's name.
    pub name: &'static str,
    /// Nanoseconds per operation (median of the batches).
    pub ns: f64,
    /// What one operation is.
    pub unit: &'static str,
    /// Legs per operation, where an operation flies several.
    pub legs: f64,
}

/// Times `f`, which does one operation a call, over batches lasting about `budget_s` in all.
pub fn time<F: FnMut()>(budget_s: f64, mut f: F) -> f64 {
    let mut reps = 1u64;
    loop {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        if t.elapsed().as_secs_f64() > 0.01 {
            break;
        }
        reps *= 2;
    }
    let batches = ((budget_s / 0.01) as usize).clamp(5, 50);
    let mut v: Vec<f64> = (0..batches)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_secs_f64() * 1e9 / reps as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The peers' leg: a 700 km circular-ish orbit propagated over T/16.
pub fn peer_leg_state() -> (InertialState, f64) {
    let r = orbit_radius_km(700.0);
    let v = (MU_EARTH_KM3_S2 / r).sqrt();
    let s = InertialState::new(Vec3::new(r, 0.0, 0.0), Vec3::new(0.0, v * 1.001, 0.01));
    let period = std::f64::consts::TAU / mean_motion_rad_s(r);
    (s, period / 16.0)
}

fn run_spec(maneuver: ManeuverKind, dispersed: bool) -> RunSpec {
    let circle = maneuver.is_circumnavigation();
    RunSpec {
        maneuver,
        orbit: TargetOrbit::circular(2000.0),
        shape: if circle {
            Shape::Circle {
                size_km: 10.0,
                revolutions: 1,
                cross_track: Default::default(),
            }
        } else {
            Shape::Intercept {
                start_km: Vec3::new(0.0, -10.0, 0.0),
                goal_km: Vec3::ZERO,
                span_s: 3600.0,
            }
        },
        impulses: 16,
        truth: TruthModel::TwoBody,
        guidance: GuidanceModel::Cw,
        ballistic_chaser_m2_kg: 0.01,
        ballistic_target_m2_kg: 0.01,
        sigmas: if dispersed {
            realistic()
        } else {
            Sigmas::default()
        },
        far: Default::default(),
    }
}

/// The dispersions of `experiments/monte-carlo.toml`: realistic errors for the benchmarks.
pub fn realistic() -> Sigmas {
    Sigmas {
        initial_position_m: 10.0,
        initial_velocity_mps: 0.01,
        burn_magnitude: 0.0067,
        burn_magnitude_fixed_mps: 0.001,
        burn_pointing_deg: 0.5,
        burn_pointing_fixed_mps: 0.001,
        nav_position_m: 5.0,
        nav_velocity_mps: 0.005,
    }
}

/// Every micro-benchmark, about `budget_s` seconds each.
pub fn run_all(budget_s: f64) -> Vec<Measure> {
    let mut out = Vec::new();
    let (s0, dt) = peer_leg_state();
    out.push(Measure {
        name: "kepler_propagate",
        ns: time(budget_s, || {
            black_box(kepler::propagate(MU_EARTH_KM3_S2, black_box(&s0), black_box(dt)).ok());
        }),
        unit: "one Kepler propagation (700 km orbit, T/16)",
        legs: 1.0,
    });
    out.push(Measure {
        name: "kepler_universal",
        ns: time(budget_s, || {
            black_box(
                kepler::propagate_universal(MU_EARTH_KM3_S2, black_box(&s0), black_box(dt)).ok(),
            );
        }),
        unit: "the same by the universal variable",
        legs: 1.0,
    });
    let n = mean_motion_rad_s(orbit_radius_km(2000.0));
    out.push(Measure {
        name: "cw_targeting",
        ns: time(budget_s, || {
            let t = CwTransfer::new(n, black_box(477.0)).unwrap();
            black_box(
                t.departure_velocity(
                    black_box(Vec3::new(10.0, 0.0, 0.0)),
                    Vec3::new(9.0, -7.6, 0.0),
                )
                .ok(),
            );
        }),
        unit: "one CW targeting solve (transfer matrix and inverse)",
        legs: 1.0,
    });
    out.extend(numerical_legs(budget_s));
    // One leg as flown: coast both spacecraft, form the Hill state, target, burn (over a 64-burn NMC).
    let plan = Plan::circle(ManeuverKind::Nmc, 10.0, n, 64, 1);
    let target = CircularTarget::new(orbit_radius_km(2000.0));
    let ns = time(budget_s, || {
        let mut t = TwoBody::new(target);
        black_box(maneuver::fly(black_box(&plan), n, &mut t, &mut Nominal).ok());
    });
    out.push(Measure {
        name: "leg",
        ns: ns / 64.0,
        unit: "one leg: coast, Hill state, CW target, burn",
        legs: 1.0,
    });
    let mut k = 0u64;
    let ns = time(budget_s, || {
        k += 1;
        let s = seeds::run_seed(1, k);
        let sig = realistic();
        let mut d = Dispersed::new(
            &sig,
            seeds::stream(s, seeds::Stream::Initial),
            seeds::stream(s, seeds::Stream::Navigation),
            seeds::stream(s, seeds::Stream::Execution),
        );
        let mut t = TwoBody::new(target);
        black_box(maneuver::fly(black_box(&plan), n, &mut t, &mut d).ok());
    });
    out.push(Measure {
        name: "leg_dispersed",
        ns: ns / 64.0,
        unit: "one leg with navigation and Gates burn errors",
        legs: 1.0,
    });
    let ns = time(budget_s, || {
        black_box(maneuver::fly(black_box(&plan), n, &mut Linear::new(n), &mut Nominal).ok());
    });
    out.push(Measure {
        name: "leg_cw_ideal",
        ns: ns / 64.0,
        unit: "one leg of the CW ideal flight",
        legs: 1.0,
    });
    for (name, m) in [
        ("run_nmc", ManeuverKind::Nmc),
        ("run_forced_circle", ManeuverKind::ForcedCircle),
        ("run_intercept_cw", ManeuverKind::InterceptCw),
        ("run_intercept_line", ManeuverKind::InterceptLine),
    ] {
        let spec = run_spec(m, true);
        let legs = spec.plan().burn_count() as f64;
        let manifest = bench_manifest(&spec);
        let sc = &manifest.scenarios[0];
        // Sweeps fly dispersed runs side by side, a worker keeping what the runs of a cell share:
        // time a full set of lanes, and count per run.
        let mut r = 0u64;
        let mut worker = run::Worker::default();
        let ns = time(budget_s, || {
            let jobs: [run::RunJob<'_>; LANES] = std::array::from_fn(|i| {
                let id = r + i as u64;
                run::RunJob {
                    scenario: sc,
                    local_cell: 0,
                    ids: RunIds {
                        run: id,
                        cell: 0,
                        scenario: 0,
                        sample: id,
                    },
                }
            });
            r += LANES as u64;
            black_box(worker.simulate_many(&jobs, 7, false));
        }) / LANES as f64;
        out.push(Measure {
            name,
            ns,
            unit: "one dispersed run, 16 burns, ideal included (as sweeps fly it, 8 side by side)",
            legs,
        });
    }
    out
}

fn bench_manifest(spec: &RunSpec) -> Manifest {
    let m = spec.maneuver.name();
    let s = realistic();
    let shape = if spec.maneuver.is_circumnavigation() {
        "size_km = 10.0".to_string()
    } else {
        "start_km = [0, -10, 0]\nspan_s = 3600".to_string()
    };
    let text = format!(
        "name = \"bench\"\nseed = 7\n[[scenario]]\nmaneuver = \"{m}\"\n{shape}\nimpulses = 16\naltitude_km = 2000\n[scenario.dispersion]\ninitial_position_m = {}\ninitial_velocity_mps = {}\nburn_magnitude = {}\nburn_magnitude_fixed_mps = {}\nburn_pointing_deg = {}\nburn_pointing_fixed_mps = {}\nnav_position_m = {}\nnav_velocity_mps = {}\n",
        s.initial_position_m,
        s.initial_velocity_mps,
        s.burn_magnitude,
        s.burn_magnitude_fixed_mps,
        s.burn_pointing_deg,
        s.burn_pointing_fixed_mps,
        s.nav_position_m,
        s.nav_velocity_mps
    );
    Manifest::parse(std::path::Path::new("bench.toml"), &text).expect("valid bench manifest")
}

/// The numerical truths' legs: target and chaser 10 km apart integrated together over T/16 of the
/// peers' 700 km orbit (as a sweep does, each leg starting from the last one's step), under J2 and
/// under J2 and drag; and a whole 16-burn NMC flown under J2, per leg.
fn numerical_legs(budget_s: f64) -> Vec<Measure> {
    let (s0, dt) = peer_leg_state();
    let state = PairState {
        target: s0,
        offset_r_km: Vec3::new(10.0, 0.0, 0.0),
        offset_v_kmps: Vec3::new(0.0, -0.02, 0.0),
    };
    let body = Body {
        ballistic_m2_kg: 0.01,
        srp_m2_kg: 0.0,
    };
    let mut out = Vec::new();
    for (name, lanes_name, drag, unit) in [
        (
            "pair_leg_j2",
            "pair_leg_j2_lanes",
            false,
            "one leg of target and chaser under J2 (700 km, T/16, tolerance 1e-7)",
        ),
        (
            "pair_leg_j2_drag",
            "pair_leg_j2_drag_lanes",
            true,
            "the same under J2 and drag",
        ),
        (
            "pair_leg_far",
            "pair_leg_far_lanes",
            true,
            "the same under J2 … J6, drag, the Sun, the Moon and radiation pressure",
        ),
    ] {
        let mut forces = ForceModel::earth(GravityModel::J2, drag);
        if name == "pair_leg_far" {
            let all = FarTerms {
                sun: true,
                moon: true,
                srp: true,
            };
            forces = ForceModel::earth(GravityModel::Zonal, true).with_far(FarWorld {
                terms: all,
                ephemeris: std::sync::Arc::new(Ephemeris::analytic(0.0, 86_400.0)),
            });
        }
        let body = Body {
            srp_m2_kg: 0.01,
            ..body
        };
        let pair = Pair::earth(forces, body, body);
        let step = pair.propagate_from(&state, dt, None).map(|(_, h)| h).ok();
        out.push(Measure {
            name,
            ns: time(budget_s, || {
                black_box(pair.propagate_from(black_box(&state), dt, step).ok());
            }),
            unit,
            legs: 1.0,
        });
        if pair.flies_in_lanes() {
            // Four legs a lane, each lane taking its next as its last ends (as sweeps fly them).
            let legs = [(&pair, state, dt, step); 4 * rpod_physics::pair::lanes::LANES];
            out.push(Measure {
                name: lanes_name,
                ns: time(budget_s, || {
                    black_box(Pair::propagate_lanes(black_box(&legs)));
                }) / legs.len() as f64,
                unit: "the same, four pairs side by side (a leg)",
                legs: 1.0,
            });
        }
    }
    let orbit = TargetOrbit {
        inclination_deg: 51.6,
        ..TargetOrbit::circular(700.0)
    };
    let plan = Plan::circle(ManeuverKind::Nmc, 10.0, orbit.mean_motion_rad_s(), 16, 1);
    let pair = Pair::earth(ForceModel::earth(GravityModel::J2, false), body, body);
    let ns = time(budget_s, || {
        let mut t = Perturbed::new(pair.clone(), orbit.initial_state());
        black_box(maneuver::fly(black_box(&plan), plan_n(&plan), &mut t, &mut Nominal).ok());
    });
    out.push(Measure {
        name: "leg_j2",
        ns: ns / 16.0,
        unit: "one leg of a 16-burn NMC flown under J2 (700 km, 51.6°): coast, Hill frame, CW target, burn",
        legs: 1.0,
    });
    out
}

fn plan_n(plan: &Plan) -> f64 {
    match plan {
        Plan::Circle { n_rad_s, .. } => *n_rad_s,
        Plan::Intercept { .. } => f64::NAN,
    }
}
