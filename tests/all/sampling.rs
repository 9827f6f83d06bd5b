//! Sampling: drawn values against their distributions, the Gates model, dispersions reaching the
//! flown state, and the generators' fast paths against the crates they mirror, bit for bit.

use crate::common::*;
use crate::sweep::{column_f64, manifest, run_into, tmpdir};
use rpod_engine::dataset::Dataset;
use rpod_engine::sweep::{Shard, seeds};
use rpod_physics::cw::HillStm;
use rpod_physics::maneuver::{self, Dispersed, Linear, ManeuverKind, Perturb, Plan, Sigmas};
use rpod_physics::{HillState, Vec3};

/// A run's errors as the sweep draws them for the run of seed `seed`.
fn dispersed(sig: &Sigmas, seed: u64) -> Dispersed<seeds::RunRng> {
    Dispersed::new(
        sig,
        seeds::stream(seed, seeds::Stream::Initial),
        seeds::stream(seed, seeds::Stream::Navigation),
        seeds::stream(seed, seeds::Stream::Execution),
    )
}

/// Kolmogorov–Smirnov distance of a sample from a CDF.
fn ks(x: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len() as f64;
    s.iter()
        .enumerate()
        .map(|(i, v)| {
            let c = cdf(*v);
            (c - i as f64 / n).abs().max(((i + 1) as f64 / n - c).abs())
        })
        .fold(0.0, f64::max)
}

fn normal_cdf(z: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::new(0.0, 1.0).unwrap().cdf(z)
}

#[test]
fn drawn_values_have_their_distributions() {
    let m = manifest(
        r#"
name = "draws"
seed = 99
samples = 20000
[[scenario]]
maneuver = "intercept-cw"
start_km = [0, -1, 0]
impulses = 1
altitude_km = { dist = "normal", mean = 2000.0, std = 10.0 }
span_s = { dist = "uniform", low = 1000.0, high = 3000.0 }
[[scenario]]
maneuver = "intercept-line"
start_km = [0, -1, 0]
impulses = { choice = [1, 2, 4] }
altitude_km = 800
span_s = { dist = "loguniform", low = 100.0, high = 10000.0 }
"#,
    );
    let out = tmpdir("draws");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let df = Dataset::new(&out).read_runs().unwrap();
    let s0 = crate::sweep::rows_where(&df, "scenario", 0);
    let s1 = crate::sweep::rows_where(&df, "scenario", 1);
    let n = 20000.0f64;
    // Moments within 4 standard errors, and the KS distance below its 1 % critical value 1.628 / sqrt(n).
    let crit = 1.628 / n.sqrt();
    let alt = column_f64(&s0, "altitude_km");
    let (m_a, s_a) = mean_std(&alt);
    assert!(
        (m_a - 2000.0).abs() < 4.0 * 10.0 / n.sqrt(),
        "normal mean {m_a}"
    );
    assert!(
        (s_a - 10.0).abs() < 4.0 * 10.0 / (2.0 * n).sqrt(),
        "normal std {s_a}"
    );
    assert!(ks(&alt, |x| normal_cdf((x - 2000.0) / 10.0)) < crit);
    let span = column_f64(&s0, "span_s");
    let (m_u, s_u) = mean_std(&span);
    let sd_u = 2000.0 / 12f64.sqrt();
    assert!(
        (m_u - 2000.0).abs() < 4.0 * sd_u / n.sqrt(),
        "uniform mean {m_u}"
    );
    assert!((s_u - sd_u).abs() < 0.02 * sd_u, "uniform std {s_u}");
    assert!(ks(&span, |x| ((x - 1000.0) / 2000.0).clamp(0.0, 1.0)) < crit);
    let logs: Vec<f64> = column_f64(&s1, "span_s")
        .iter()
        .map(|x| x.log10())
        .collect();
    let (m_l, _) = mean_std(&logs);
    assert!(
        (m_l - 3.0).abs() < 4.0 * (2.0 / 12f64.sqrt()) / n.sqrt(),
        "loguniform mean of log10 {m_l}"
    );
    assert!(ks(&logs, |x| ((x - 2.0) / 2.0).clamp(0.0, 1.0)) < crit);
    let imp: Vec<u32> = s1
        .column("impulses")
        .unwrap()
        .u32()
        .unwrap()
        .into_no_null_iter()
        .collect();
    for k in [1, 2, 4] {
        let share = imp.iter().filter(|&&v| v == k).count() as f64 / n;
        assert!(
            (share - 1.0 / 3.0).abs() < 4.0 * (2.0f64 / 9.0 / n).sqrt(),
            "choice share of {k}: {share}"
        );
    }
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn gates_model_sigmas_along_and_across_the_burn() {
    let sig = Sigmas {
        burn_magnitude: 0.01,
        burn_magnitude_fixed_mps: 0.002,
        burn_pointing_deg: 0.5,
        burn_pointing_fixed_mps: 0.001,
        ..Default::default()
    };
    let mut d = dispersed(&sig, 1);
    let cmd = Vec3::new(3e-3, -4e-3, 0.0); // 5 m/s
    let u = cmd.unit();
    let n = 40000;
    let (mut along, mut across) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let e = (d.execute(cmd) - cmd) * 1e3;
        along.push(e.dot(u));
        across.push((e - u * e.dot(u)).norm2());
    }
    let (m, s) = mean_std(&along);
    let want_along = (0.002f64.powi(2) + (0.01 * 5.0f64).powi(2)).sqrt();
    let want_perp = (0.001f64.powi(2) + (0.5f64.to_radians() * 5.0).powi(2)).sqrt();
    assert!(m.abs() < 4.0 * want_along / (n as f64).sqrt());
    assert!(
        (s / want_along - 1.0).abs() < 0.03,
        "along-track sigma {s} vs {want_along}"
    );
    // Two perpendicular axes: E|e_perp|^2 = 2 sigma_perp^2.
    let perp = (across.iter().sum::<f64>() / n as f64 / 2.0).sqrt();
    assert!(
        (perp / want_perp - 1.0).abs() < 0.03,
        "cross sigma {perp} vs {want_perp}"
    );
}

#[test]
fn proportional_magnitude_error_gives_the_predicted_dv_spread() {
    // One transfer burn and one braking burn in CW truth, proportional magnitude error only.
    let sigma = 0.02;
    let m = manifest(&format!(
        r#"
name = "gates"
seed = 5
samples = 20000
[[scenario]]
maneuver = "intercept-cw"
start_km = [0, -10, 0]
impulses = 1
span_s = 1800
altitude_km = 500
truth = "cw"
[scenario.dispersion]
burn_magnitude = {sigma}
"#
    ));
    let out = tmpdir("gates");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let df = Dataset::new(&out).read_runs().unwrap();
    let dv = column_f64(&df, "dv_total_mps");
    let (_, s) = mean_std(&dv);
    // First order: total = |v1| (1 + e1) + |a + (1 + e1) b| (1 + e2), a = Phi_vr rho0, b = Phi_vv v1.
    let n = rpod_physics::consts::mean_motion_rad_s(6878.137);
    let rho0 = Vec3::new(0.0, -10.0, 0.0);
    let v1 = rpod_physics::cw::target_velocity(n, rho0, Vec3::ZERO, 1800.0).unwrap();
    let stm = HillStm::new(n, 1800.0);
    let (a, b) = (stm.vr.mul_vec(rho0), stm.vv.mul_vec(v1));
    let g1 = v1.norm() + (a + b).dot(b) / (a + b).norm();
    let g2 = (a + b).norm();
    let want = sigma * (g1 * g1 + g2 * g2).sqrt() * 1e3;
    assert!(
        (s / want - 1.0).abs() < 0.03,
        "dv spread {s} vs Gates prediction {want}"
    );
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn drawn_initial_error_reaches_the_flown_state() {
    let n = 1e-3;
    let plan = Plan::circle(ManeuverKind::Nmc, 2.0, n, 8, 1);
    let sig = Sigmas {
        initial_position_m: 10.0,
        initial_velocity_mps: 0.01,
        ..Default::default()
    };
    let mut d = dispersed(&sig, 9);
    let mut t = Recorder::new(Linear::new(n));
    maneuver::fly(&plan, n, &mut t, &mut d).unwrap();
    let flown = t.initial.unwrap();
    let nominal = HillState::new(
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, -2.0 * n * 2.0, 0.0),
    );
    let e = d.drawn_initial;
    assert!(e.rho_km.norm() > 0.0 && e.rhodot_kmps.norm() > 0.0);
    assert_vec_close(
        flown.rho_km - nominal.rho_km,
        e.rho_km,
        1e-15,
        "position error",
    );
    assert_vec_close(
        flown.rhodot_kmps - nominal.rhodot_kmps,
        e.rhodot_kmps,
        1e-15,
        "velocity error",
    );
    // The same error comes back from the same stream: the recorded value is the flown one.
    let again = dispersed(&sig, 9).initial_error();
    assert_eq!(again, e);
}

/// A dispersed experiment of two parts (shared with tests/slurm.sh).

#[test]
fn run_seeds_are_rand_chachas_chacha8_first_outputs() {
    // Run seeds are one block of ChaCha8 computed in place; rand_chacha's ChaCha8Rng (keyed by the
    // master seed, on the run's stream, first output) is the reference, across the stream's high
    // word and the whole key space the masters reach.
    use rand::{Rng, SeedableRng};
    let mut pick = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
    let masters: Vec<u64> = (0..20).map(|_| pick.next_u64()).collect();
    for master in [0, 1, 77, 424_242, u64::MAX].into_iter().chain(masters) {
        let seeds = seeds::RunSeeds::new(master);
        let drawn: Vec<u64> = (0..50).map(|_| pick.next_u64()).collect();
        for run in [0, 1, 2, 1 << 32, (1 << 32) + 5, u64::MAX]
            .into_iter()
            .chain(drawn)
        {
            let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(master);
            g.set_stream(run);
            assert_eq!(seeds.seed(run), g.next_u64(), "master {master}, run {run}");
        }
    }
}

#[test]
fn dispersion_draws_are_rand_distrs_standard_normals_bit_for_bit() {
    // Dispersions take the ziggurat's fast path three draws at a time and fall back to rand_distr's
    // StandardNormal; StandardNormal drawing from a copy of the same stream is the reference. Sigmas
    // of 1000 m and 1000 m/s are 1 km and 1 km/s: the draws come out unscaled. 600 000 draws leave the
    // fast path some 7 000 times (the tail and the wedges).
    use rand_distr::{Distribution, StandardNormal};
    let sig = Sigmas {
        initial_position_m: 1000.0,
        initial_velocity_mps: 1000.0,
        nav_position_m: 1000.0,
        nav_velocity_mps: 1000.0,
        ..Default::default()
    };
    let (mut slow, mut tails) = (0, 0);
    for seed in 0..50_000u64 {
        let mut d = dispersed(&sig, seed);
        let mut initial = seeds::stream(seed, seeds::Stream::Initial);
        let mut nav = seeds::stream(seed, seeds::Stream::Navigation);
        let mut want = |rng: &mut seeds::RunRng| -> Vec3 {
            let z: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(&mut *rng));
            slow += z.iter().any(|x| x.abs() > 2.2) as u32;
            tails += z.iter().any(|x| x.abs() > 3.65) as u32;
            Vec3::new(z[0], z[1], z[2])
        };
        let e = d.initial_error();
        assert_eq!(e.rho_km, want(&mut initial), "seed {seed}");
        assert_eq!(e.rhodot_kmps, want(&mut initial), "seed {seed}");
        for _ in 0..4 {
            let n = d.navigate(HillState::default());
            assert_eq!(n.rho_km, want(&mut nav), "seed {seed}");
            assert_eq!(n.rhodot_kmps, want(&mut nav), "seed {seed}");
        }
    }
    // Draws past 2.2 reach the outer layers, where the wedges are; past 3.65, the tail.
    assert!(
        slow > 1000 && tails > 10,
        "{slow} outer, {tails} tail draws"
    );
}
