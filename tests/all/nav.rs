//! The navigation filter's core against closed forms and independent methods: the update's
//! information sum, the measurement Jacobians against central differences, the CW filter's steady
//! state against the discrete Riccati equation iterated by separate code, and NEES consistency.

#![allow(clippy::needless_range_loop)] // matrix arithmetic reads best by its indices

use crate::common::{TestRng, assert_close};
use rpod_physics::Vec3;
use rpod_physics::cw::HillStm;
use rpod_physics::nav::{Cov, Ekf, Measured, STATES, Sensor, stm_of, white_acceleration};

fn diagonal(d: [f64; STATES]) -> Cov {
    let mut p = [[0.0; STATES]; STATES];
    for i in 0..STATES {
        p[i][i] = d[i];
    }
    p
}

#[test]
fn k_position_measurements_sum_their_information() {
    // A fixed position measured k times with noise σ from a prior P0 per axis: the posterior
    // variance is (1/P0 + k/σ²)⁻¹, whatever the measured values.
    let (p0, sigma) = (0.04_f64, 0.003_f64);
    let sensor = Sensor::Position { sigma_km: sigma };
    let mut f = Ekf::new(
        [0.1, -2.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
        diagonal([p0, p0, p0, 1e-6, 1e-6, 1e-6, 0.0, 0.0]),
    );
    let mut rng = TestRng(7);
    let identity = stm_of(&HillStm::new(1e-3, 0.0));
    let none = [[0.0; 6]; 6];
    for k in 1..=50 {
        f.predict(&identity, &none, 1.0, 0.0);
        let z = Measured {
            len: 3,
            values: [
                0.1 + rng.uniform(-0.01, 0.01),
                -2.0 + rng.uniform(-0.01, 0.01),
                0.3 + rng.uniform(-0.01, 0.01),
            ],
        };
        f.update(sensor, &z).unwrap();
        let want = 1.0 / (1.0 / p0 + k as f64 / (sigma * sigma));
        for i in 0..3 {
            assert_close(f.p[i][i], want, 1e-9 * want, "posterior variance");
        }
    }
}

#[test]
fn measurement_jacobians_are_central_differences() {
    let sensors = [
        Sensor::Position { sigma_km: 1e-3 },
        Sensor::RangeAngles {
            range_sigma_km: 5e-4,
            range_sigma_frac: 1e-3,
            angle_sigma_rad: 1e-3,
        },
        Sensor::Angles {
            angle_sigma_rad: 1e-3,
        },
    ];
    let mut rng = TestRng(11);
    let mut geometries: Vec<Vec3> = (0..200)
        .map(|_| {
            Vec3::new(
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
            )
        })
        .collect();
    // Near the sensor's poles (elevation ±89.9°) and on the V-bar.
    let near = 89.9_f64.to_radians();
    geometries.push(Vec3::new(near.cos() * 0.6, near.cos() * 0.8, near.sin()));
    geometries.push(Vec3::new(-near.cos(), 0.0, -near.sin()) * 3.0);
    geometries.push(Vec3::new(0.0, -0.2, 0.0));
    for s in sensors {
        for rho in &geometries {
            let h = s.jacobian(*rho);
            let m = s.measure(*rho, [0.0, 0.0]);
            let p = rho.x.hypot(rho.y);
            for axis in 0..3 {
                let step = 1e-4 * p.min(rho.norm());
                let mut unit = [0.0; 3];
                unit[axis] = step;
                let e = Vec3::from_array(unit);
                let (a, b) = (s.measure(*rho + e, [0.0; 2]), s.measure(*rho - e, [0.0; 2]));
                for k in 0..m.len {
                    let mut d = a.values[k] - b.values[k];
                    // An azimuth across its branch cut.
                    if d.abs() > 1.0 {
                        d -= std::f64::consts::TAU * d.signum();
                    }
                    let numeric = d / (2.0 * step);
                    let scale = h[k][..3].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                    assert!(
                        (numeric - h[k][axis]).abs() <= 1e-8 * scale,
                        "{s:?} at {rho:?}: row {k} axis {axis}: {numeric} against {}",
                        h[k][axis]
                    );
                }
            }
            // The biases enter the angles with unit weight.
            let biased = s.measure(*rho, [1e-3, -2e-3]);
            for k in 0..m.len {
                let db = biased.values[k] - m.values[k];
                let want = h[k][6] * 1e-3 - h[k][7] * 2e-3;
                assert!((db - want).abs() < 1e-15, "{s:?}: bias row {k}");
            }
        }
    }
}

/// A plain dense matrix, for the Riccati equation computed apart from the filter's code.
type Dense = Vec<Vec<f64>>;

fn mat_mul(a: &Dense, b: &Dense) -> Dense {
    let (n, m, p) = (a.len(), b.len(), b[0].len());
    (0..n)
        .map(|i| {
            (0..p)
                .map(|j| (0..m).map(|k| a[i][k] * b[k][j]).sum())
                .collect()
        })
        .collect()
}

fn transpose(a: &Dense) -> Dense {
    (0..a[0].len())
        .map(|j| (0..a.len()).map(|i| a[i][j]).collect())
        .collect()
}

fn add(a: &Dense, b: &Dense, sign: f64) -> Dense {
    a.iter()
        .zip(b)
        .map(|(r, s)| r.iter().zip(s).map(|(x, y)| x + sign * y).collect())
        .collect()
}

/// The inverse by Gauss–Jordan elimination with partial pivoting.
fn inverse(a: &Dense) -> Dense {
    let n = a.len();
    let mut m: Dense = a
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut row = r.clone();
            row.extend((0..n).map(|j| if i == j { 1.0 } else { 0.0 }));
            row
        })
        .collect();
    for c in 0..n {
        let piv = (c..n)
            .max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))
            .unwrap();
        m.swap(c, piv);
        let d = m[c][c];
        for v in m[c].iter_mut() {
            *v /= d;
        }
        for r in 0..n {
            if r != c {
                let f = m[r][c];
                let pivot_row = m[c].clone();
                for (v, p) in m[r].iter_mut().zip(pivot_row) {
                    *v -= f * p;
                }
            }
        }
    }
    m.into_iter().map(|r| r[n..].to_vec()).collect()
}

#[test]
fn a_cw_filter_at_a_fixed_rate_settles_where_the_riccati_equation_does() {
    // Position measurements every 10 s about a 2000 km orbit with white acceleration noise: the
    // filter's covariance after its update converges to the steady state of the discrete Riccati
    // equation, here iterated in its prior form M' = Φ (M − M Hᵀ (H M Hᵀ + R)⁻¹ H M) Φᵀ + Q by
    // separate dense code, the posterior then being M − M Hᵀ (H M Hᵀ + R)⁻¹ H M.
    let n = (398600.4418_f64 / (6378.137_f64 + 2000.0).powi(3)).sqrt();
    let dt = 10.0;
    let sigma = 2e-3;
    // Large enough that both settle within a few hundred steps (km²/s³).
    let q = 1e-10;
    let phi6 = stm_of(&HillStm::new(n, dt));
    let q6 = white_acceleration(q, dt);
    let sensor = Sensor::Position { sigma_km: sigma };
    let mut f = Ekf::new(
        [0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        diagonal([1e-2, 1e-2, 1e-2, 1e-8, 1e-8, 1e-8, 0.0, 0.0]),
    );
    for _ in 0..3000 {
        f.predict(&phi6, &q6, 1.0, 0.0);
        // The measured value does not enter the covariance; the truth's position will do.
        let z = Measured {
            len: 3,
            values: [f.x[0], f.x[1], f.x[2]],
        };
        f.update(sensor, &z).unwrap();
    }
    let phi: Dense = phi6.iter().map(|r| r.to_vec()).collect();
    let qd: Dense = q6.iter().map(|r| r.to_vec()).collect();
    let h: Dense = (0..3)
        .map(|i| (0..6).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    let r: Dense = (0..3)
        .map(|i| {
            (0..3)
                .map(|j| if i == j { sigma * sigma } else { 0.0 })
                .collect()
        })
        .collect();
    let posterior = |m: &Dense| {
        let mh = mat_mul(m, &transpose(&h));
        let s = add(&mat_mul(&h, &mh), &r, 1.0);
        add(
            m,
            &mat_mul(&mat_mul(&mh, &inverse(&s)), &transpose(&mh)),
            -1.0,
        )
    };
    let mut m: Dense = (0..6)
        .map(|i| (0..6).map(|j| if i == j { 1e-2 } else { 0.0 }).collect())
        .collect();
    for _ in 0..5000 {
        // Symmetrized at each step: the plain form's round-off is not.
        let mt = transpose(&m);
        m = add(&m, &mt, 1.0)
            .iter()
            .map(|r| r.iter().map(|v| 0.5 * v).collect())
            .collect();
        m = add(
            &mat_mul(&mat_mul(&phi, &posterior(&m)), &transpose(&phi)),
            &qd,
            1.0,
        );
    }
    let steady = posterior(&m);
    for i in 0..6 {
        for j in 0..6 {
            let scale = (steady[i][i] * steady[j][j]).sqrt();
            assert!(
                (f.p[i][j] - steady[i][j]).abs() <= 1e-6 * scale,
                "P[{i}][{j}]: filter {:e}, Riccati {:e}",
                f.p[i][j],
                steady[i][j]
            );
        }
    }
}

#[test]
fn a_matched_linear_filter_is_consistent() {
    // CW truth, CW filter, position sensor, white acceleration noise in both: the mean NEES over
    // 2000 runs lies within its two-sided 95 % chi-square bounds at the end (6 degrees of freedom
    // a run: 6 ± 1.96 √(12 / 2000), to the normal approximation of the chi-square's mean).
    let n = (398600.4418_f64 / (6378.137_f64 + 2000.0).powi(3)).sqrt();
    let dt = 10.0;
    let sigma = 2e-3;
    let qa = 1e-9_f64; // km/s² / √Hz
    let q = qa * qa;
    let phi6 = stm_of(&HillStm::new(n, dt));
    let q6 = white_acceleration(q, dt);
    let sensor = Sensor::Position { sigma_km: sigma };
    let p0: [f64; 6] = [1e-4, 1e-4, 1e-4, 1e-10, 1e-10, 1e-10];
    let mut rng = TestRng(2024);
    let mut normal = || {
        // Box–Muller from the test's own generator.
        let (u, v) = (rng.uniform(1e-300, 1.0), rng.uniform(0.0, 1.0));
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let runs = 2000;
    let mut total = 0.0;
    for _ in 0..runs {
        let mut truth = [0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        let est = truth;
        for i in 0..6 {
            truth[i] += p0[i].sqrt() * normal();
        }
        let mut p = [[0.0; STATES]; STATES];
        for i in 0..6 {
            p[i][i] = p0[i];
        }
        let mut x = [0.0; STATES];
        x[..6].copy_from_slice(&est);
        let mut f = Ekf::new(x, p);
        for _ in 0..60 {
            // The truth: Φ x plus the process noise drawn with Q's own Cholesky factor per axis.
            let mut next = [0.0; 6];
            for i in 0..6 {
                next[i] = (0..6).map(|j| phi6[i][j] * truth[j]).sum();
            }
            let (pp, pv, vv) = (q6[0][0], q6[0][3], q6[3][3]);
            let l11 = pp.sqrt();
            let l21 = pv / l11;
            let l22 = (vv - l21 * l21).sqrt();
            for a in 0..3 {
                let (w1, w2) = (normal(), normal());
                next[a] += l11 * w1;
                next[a + 3] += l21 * w1 + l22 * w2;
            }
            truth = next;
            f.predict(&phi6, &q6, 1.0, 0.0);
            let z = Measured {
                len: 3,
                values: [
                    truth[0] + sigma * normal(),
                    truth[1] + sigma * normal(),
                    truth[2] + sigma * normal(),
                ],
            };
            f.update(sensor, &z).unwrap();
        }
        total += f
            .nees(
                Vec3::new(truth[0], truth[1], truth[2]),
                Vec3::new(truth[3], truth[4], truth[5]),
            )
            .unwrap();
    }
    let mean = total / runs as f64;
    let half = 1.96 * (12.0 / runs as f64).sqrt();
    assert!(
        (mean - 6.0).abs() <= half,
        "mean NEES {mean} outside 6 ± {half}"
    );
}

/// A 1 km NMC of 4 burns in CW truth, navigated by the matched CW filter with a position sensor
/// every 60 s, realistic initial and execution errors: run `seed`.
fn filtered_nmc(seed: u64, sensor: Sensor) -> rpod_physics::maneuver::Filtered<RunRng> {
    use rpod_physics::linear::Cw;
    use rpod_physics::maneuver::navigated::FilterDynamics;
    use rpod_physics::maneuver::{self, Filtered, Linear, ManeuverKind, NavSpec, Plan, Sigmas};
    let n = (398600.4418_f64 / (6378.137_f64 + 2000.0).powi(3)).sqrt();
    let plan = Plan::circle(ManeuverKind::Nmc, 1.0, n, 4, 1);
    let sigmas = Sigmas {
        initial_position_m: 10.0,
        initial_velocity_mps: 0.01,
        burn_magnitude: 0.0067,
        burn_magnitude_fixed_mps: 0.001,
        burn_pointing_deg: 0.5,
        burn_pointing_fixed_mps: 0.001,
        ..Sigmas::default()
    };
    let spec = NavSpec {
        sensor,
        rate_s: 60.0,
        angle_bias_rad: 0.0,
        bias_tau_s: 1.0,
        process_noise_kmps2: 0.0,
        max_range_km: 100.0,
    };
    let mut f = Filtered::new(
        &sigmas,
        spec,
        FilterDynamics::Cw(Cw { n_rad_s: n }),
        seeds::stream(seed, seeds::Stream::Initial),
        seeds::stream(seed, seeds::Stream::Navigation),
        seeds::stream(seed, seeds::Stream::SensorBias),
        seeds::stream(seed, seeds::Stream::Execution),
    )
    .keeping_burns();
    maneuver::fly(&plan, n, &mut Linear::new(n), &mut f).unwrap();
    f
}

use rpod_engine::sweep::seeds::{self, RunRng};

#[test]
fn a_matched_filter_in_the_loop_is_consistent_and_its_covariance_is_the_monte_carlo_s() {
    // CW truth, CW filter, a position sensor, no process noise: the filter is the exact linear
    // estimator, so each run's mean NEES has expectation 6, and at each burn the Monte Carlo's
    // spread of the estimate's error is the filter's own σ (to sampling error: 2000 runs give σ
    // to 1.6 %, and 5 % is three of that).
    let sensor = Sensor::Position { sigma_km: 2e-3 };
    let runs: Vec<_> = (0..2000u64)
        .map(|s| filtered_nmc(1000 + s, sensor))
        .collect();
    let means: Vec<f64> = runs
        .iter()
        .map(|f| f.tally.nees_sum / f.tally.nees_count as f64)
        .collect();
    let (m, sd) = crate::common::mean_std(&means);
    let se = sd / (means.len() as f64).sqrt();
    eprintln!("mean NEES {m} ± {se}");
    assert!((m - 6.0).abs() <= 3.0 * se, "mean NEES {m} ± {se}");
    assert!(runs.iter().all(|f| f.tally.measurements > 100));
    let burns = runs[0].burns.as_ref().unwrap().len();
    for j in 1..burns {
        for axis in 0..3 {
            let e: Vec<f64> = runs
                .iter()
                .map(|f| f.burns.as_ref().unwrap()[j].error_km[axis])
                .collect();
            let (_, spread) = crate::common::mean_std(&e);
            let sigma = runs
                .iter()
                .map(|f| f.burns.as_ref().unwrap()[j].sigma_km[axis])
                .sum::<f64>()
                / runs.len() as f64;
            assert!(
                (spread / sigma - 1.0).abs() <= 0.05,
                "burn {j} axis {axis}: Monte Carlo σ {spread:e} against the filter's {sigma:e}"
            );
        }
    }
}

const NAVIGATED: &str = r#"
name = "navigated"
seed = 9
samples = 300
[[scenario]]
maneuver = ["nmc", "intercept-cw"]
size_km = 1.0
start_km = [0.0, -5.0, 0.0]
span_s = 3600
impulses = 8
altitude_km = 2000
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
burn_magnitude = 0.0067
burn_pointing_deg = 0.5
[scenario.navigation]
sensor = ["position", "range-angles", "angles"]
rate_s = 30.0
angle_bias_deg = { dist = "uniform", low = 0.0, high = 0.02 }
process_noise_mps2 = 1e-6
"#;

#[test]
fn navigated_sweeps_are_the_same_bit_for_bit_on_threads_and_shards_and_replay_their_rows() {
    use crate::sweep::{manifest, part_bytes, run_into, tmpdir};
    use rpod_engine::sweep::Shard;
    let m = manifest(NAVIGATED);
    let (one, two, sharded) = (tmpdir("nav-1"), tmpdir("nav-2"), tmpdir("nav-shards"));
    run_into(&m, &one, 1, Shard::WHOLE, false);
    run_into(&m, &two, 2, Shard::WHOLE, false);
    for i in 1..=2 {
        run_into(&m, &sharded, 2, Shard { index: i, count: 2 }, false);
    }
    let base = part_bytes(&one);
    assert!(base == part_bytes(&two), "1 vs 2 threads");
    assert!(base == part_bytes(&sharded), "whole vs 2 shards");
    let runs = rpod_engine::dataset::Dataset::new(&one)
        .read_runs()
        .unwrap();
    let col = |c: &str| crate::sweep::column_f64(&runs, c);
    let (nees, dv) = (col("nees_mean"), col("dv_total_mps"));
    assert!(nees.iter().all(|x| x.is_finite() && *x > 0.0));
    assert!(dv.iter().all(|x| x.is_finite()));
    // Any run flown again alone is its row.
    for run in [0u64, 457, 1799] {
        let at = m.locate(run);
        let r =
            rpod_engine::sweep::run::replay(&m.scenarios[at.scenario], &at, run, m.seed).unwrap();
        let flown = r.outcome.unwrap().dv_total_kmps * 1e3;
        assert_eq!(flown, dv[run as usize], "run {run}");
    }
    for d in [one, two, sharded] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn angles_alone_do_not_observe_range_at_a_hold_and_do_once_the_chaser_maneuvers() {
    // In CW dynamics a relative state scaled by any factor gives the same angles for ever: at rest
    // on the V-bar, angles leave the range unobserved (its variance stays the prior's), and a known
    // burn breaks the scaling (Woffinden & Geller 2009), after which the range is observed. (An
    // estimate off the line of sight is not an equilibrium; linearized along its own drift an EKF
    // then believes it observes the range: a known failing of the EKF with angles alone.)
    let n = (398600.4418_f64 / (6378.137_f64 + 2000.0).powi(3)).sqrt();
    let sensor = Sensor::Angles {
        angle_sigma_rad: 1e-4,
    };
    let dt = 10.0;
    let stm = HillStm::new(n, dt);
    let phi = stm_of(&stm);
    let none = [[0.0; 6]; 6];
    let fly = |burn: Option<Vec3>| {
        let mut truth = rpod_physics::HillState::new(Vec3::new(0.0, -0.2, 0.0), Vec3::ZERO);
        let mut p = diagonal([1e-4, 1e-4, 1e-4, 1e-10, 1e-10, 1e-10, 0.0, 0.0]);
        p[6][6] = 0.0;
        // Off along the line of sight: the estimate is a scaled truth, as angles leave it.
        let mut f = Ekf::new([0.0, -0.21, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], p);
        let steps = (std::f64::consts::TAU / n / dt) as usize;
        for k in 0..steps {
            if k == steps / 4 {
                if let Some(dv) = burn {
                    truth.rhodot_kmps += dv;
                    f.burn(dv, &[[0.0; 3]; 3]);
                }
            }
            truth = stm.propagate(&truth);
            f.predict(&phi, &none, 1.0, 0.0);
            let z = sensor.measure(truth.rho_km, [0.0, 0.0]);
            f.update(sensor, &z).unwrap();
        }
        f.p[1][1] / 1e-4
    };
    let hold = fly(None);
    let approach = fly(Some(Vec3::new(0.0005, 0.0, 0.0)));
    assert!(
        hold > 0.98,
        "at the hold the range variance fell to {hold} of the prior's"
    );
    assert!(
        approach < 0.1,
        "after the burn it is still {approach} of the prior's"
    );
}
