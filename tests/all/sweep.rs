//! The sweep engine: sampling against known distributions, the Gates model, dispersions reaching the
//! flown state, and bit-for-bit determinism across threads, shards and resumes.

use crate::common::*;
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::record::{RunIds, Status};
use rpod_engine::sweep::{self, RunOptions, Shard, seeds};
use rpod_physics::cw::HillStm;
use rpod_physics::maneuver::{self, Dispersed, Linear, ManeuverKind, Perturb, Plan, Sigmas, Truth};
use rpod_physics::{HillState, Vec3};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpod-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A run's errors as the sweep draws them for the run of seed `seed`.
fn dispersed(sig: &Sigmas, seed: u64) -> Dispersed<seeds::RunRng> {
    Dispersed::new(
        sig,
        seeds::stream(seed, seeds::Stream::Initial),
        seeds::stream(seed, seeds::Stream::Navigation),
        seeds::stream(seed, seeds::Stream::Execution),
    )
}

pub fn manifest(text: &str) -> Manifest {
    Manifest::parse(Path::new("test.toml"), text).unwrap_or_else(|e| panic!("{e}"))
}

pub fn run_into(
    m: &Manifest,
    out: &Path,
    threads: usize,
    shard: Shard,
    resume: bool,
) -> sweep::Report {
    let opts = RunOptions {
        out: out.to_path_buf(),
        force: false,
        resume,
        threads: Some(threads),
        shard,
    };
    rpod_analysis::pipeline::run(m, &opts, &AtomicBool::new(false), &sweep::Silent).unwrap()
}

pub fn column_f64(df: &DataFrame, name: &str) -> Vec<f64> {
    df.column(name)
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect()
}

/// A list column's values, run by run.
pub fn list_f64(df: &DataFrame, name: &str) -> Vec<Vec<f64>> {
    df.column(name)
        .unwrap()
        .list()
        .unwrap()
        .amortized_iter()
        .map(|s| {
            s.unwrap()
                .as_ref()
                .f64()
                .unwrap()
                .into_no_null_iter()
                .collect()
        })
        .collect()
}

pub fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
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
    let s0 = df
        .clone()
        .lazy()
        .filter(col("scenario").eq(lit(0u32)))
        .collect()
        .unwrap();
    let s1 = df
        .lazy()
        .filter(col("scenario").eq(lit(1u32)))
        .collect()
        .unwrap();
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

/// Records the state a flight starts from.
struct Recorder<T: Truth> {
    inner: T,
    initial: Option<HillState>,
}

impl<T: Truth> Truth for Recorder<T> {
    fn reset(&mut self, initial: HillState) {
        self.initial = Some(initial);
        self.inner.reset(initial);
    }
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), maneuver::Failure> {
        self.inner.coast_to(t_s, leg)
    }
    fn hill(&self) -> HillState {
        self.inner.hill()
    }
    fn apply_dv(&mut self, dv: Vec3) {
        self.inner.apply_dv(dv)
    }
    fn exact_velocity(
        &self,
        rho: Vec3,
        aim: Vec3,
        dt: f64,
        leg: usize,
    ) -> Result<Vec3, maneuver::Failure> {
        self.inner.exact_velocity(rho, aim, dt, leg)
    }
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
    let mut t = Recorder {
        inner: Linear::new(n),
        initial: None,
    };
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
pub const DETERMINISM: &str = include_str!("../data/sharded.toml");

pub fn part_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_name().to_string_lossy().starts_with("part-"))
        .map(|e| {
            (
                e.file_name().to_string_lossy().to_string(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn same_dataset_bit_for_bit_whatever_threads_or_shards() {
    let m = manifest(DETERMINISM);
    assert_eq!(m.run_count(), 12000);
    let one = tmpdir("det-1");
    let two = tmpdir("det-2");
    let sharded = tmpdir("det-shards");
    let r1 = run_into(&m, &one, 1, Shard::WHOLE, false);
    assert!(r1.complete);
    run_into(&m, &two, 2, Shard::WHOLE, false);
    for i in 1..=3 {
        let r = run_into(&m, &sharded, 2, Shard { index: i, count: 3 }, false);
        assert_eq!(
            r.complete,
            i >= 2,
            "the shard that writes the last missing part completes the dataset"
        );
    }
    let base = part_bytes(&one);
    assert_eq!(base.len(), 2);
    assert!(base == part_bytes(&two), "1 vs 2 threads");
    assert!(base == part_bytes(&sharded), "whole vs 3 shards");
    // The summary is the same too.
    assert_eq!(
        std::fs::read(one.join("summary.parquet")).unwrap(),
        std::fs::read(sharded.join("summary.parquet")).unwrap()
    );
    // The summary, built part by part, counts and averages a cell that straddles the two parts
    // (cell 2: runs 8000 to 8999, the boundary at 8192) like one read whole.
    let summary = rpod_analysis::table::read_parquet(&one.join("summary.parquet")).unwrap();
    let n: Vec<u64> = summary
        .column("n")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert_eq!(n, [4000, 4000, 1000, 1000, 1000, 1000]);
    let runs = Dataset::new(&one).read_runs().unwrap();
    let cell2: Vec<f64> = runs
        .clone()
        .lazy()
        .filter(col("cell").eq(lit(2u32)))
        .collect()
        .unwrap()
        .column("dv_total_mps")
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let (m2, _) = mean_std(&cell2);
    let got = summary
        .column("dv_mean_mps")
        .unwrap()
        .f64()
        .unwrap()
        .get(2)
        .unwrap();
    assert!(
        (got - m2).abs() <= 1e-12 * m2,
        "straddling cell mean {got} vs {m2}"
    );
    // And the seeds differ run to run: no two runs share one.
    let df = Dataset::new(&one).read_runs().unwrap();
    let seeds = df
        .column("seed")
        .unwrap()
        .as_materialized_series()
        .n_unique()
        .unwrap();
    assert_eq!(seeds, 12000);
    for d in [one, two, sharded] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn shards_started_at_the_same_moment_all_succeed() {
    // A job array starts its tasks together into one folder: none may take a sibling's half-made
    // folder for a foreign one.
    let m = manifest(
        "name = \"race\"\nseed = 2\nsamples = 40\n[[scenario]]\nmaneuver = \"nmc\"\nsize_km = 1\nimpulses = 4\naltitude_km = 2000\n",
    );
    for round in 0..25 {
        let out = tmpdir(&format!("race-{round}"));
        let start = std::sync::Barrier::new(4);
        let results: Vec<_> = std::thread::scope(|s| {
            let tasks: Vec<_> = (1..=4)
                .map(|index| {
                    let (m, out, start) = (&m, &out, &start);
                    s.spawn(move || {
                        let opts = RunOptions {
                            out: out.clone(),
                            force: false,
                            resume: true,
                            threads: Some(1),
                            shard: Shard { index, count: 4 },
                        };
                        start.wait();
                        rpod_analysis::pipeline::run(
                            m,
                            &opts,
                            &AtomicBool::new(false),
                            &sweep::Silent,
                        )
                        .map(|_| ())
                    })
                })
                .collect();
            tasks.into_iter().map(|t| t.join().unwrap()).collect()
        });
        for (i, r) in results.iter().enumerate() {
            if let Err(e) = r {
                panic!("round {round}, shard {}/4: {e}", i + 1);
            }
        }
        assert!(Dataset::new(&out).is_complete());
        let _ = std::fs::remove_dir_all(out);
    }
}

#[test]
fn a_resumed_dataset_equals_a_whole_one() {
    let m = manifest(DETERMINISM);
    let whole = tmpdir("res-whole");
    let part = tmpdir("res-part");
    run_into(&m, &whole, 2, Shard::WHOLE, false);
    // Simulate an interrupted run: only the first of the two parts got written, plus a half-written temp.
    run_into(&m, &part, 2, Shard { index: 1, count: 2 }, false);
    std::fs::write(part.join("runs/.tmp-000001-1"), b"half a part").unwrap();
    assert!(!Dataset::new(&part).is_complete());
    let r = run_into(&m, &part, 1, Shard::WHOLE, true);
    assert_eq!(r.runs_skipped, 8192);
    assert_eq!(r.runs_done, 12000 - 8192);
    assert!(r.complete);
    assert!(part_bytes(&whole) == part_bytes(&part));
    for d in [whole, part] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn failed_runs_are_recorded_and_the_sweep_goes_on() {
    let m = manifest(
        r#"
name = "fail"
seed = 1
[[scenario]]
maneuver = "nmc"
size_km = [10, 1000]
impulses = 16
altitude_km = 500
"#,
    );
    let out = tmpdir("fail");
    let r = run_into(&m, &out, 2, Shard::WHOLE, false);
    assert!(r.complete);
    assert_eq!(r.failed, 1);
    let df = Dataset::new(&out).read_runs().unwrap();
    let status: Vec<&str> = df
        .column("status")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap())
        .collect();
    assert_eq!(status, ["ok", "below-surface"]);
    let detail = df
        .column("status_detail")
        .unwrap()
        .str()
        .unwrap()
        .get(1)
        .unwrap()
        .to_string();
    assert!(detail.contains("below the surface"), "{detail}");
    assert!(
        df.column("dv_total_mps")
            .unwrap()
            .f64()
            .unwrap()
            .get(1)
            .is_none()
    );
    let summary = polars::prelude::LazyFrame::scan_parquet(
        PlRefPath::try_from_path(&out.join("summary.parquet")).unwrap(),
        Default::default(),
    )
    .unwrap()
    .collect()
    .unwrap();
    let failed: Vec<u64> = summary
        .column("n_failed")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert_eq!(failed, [0, 1]);
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn dispatched_flights_equal_portable_flights_bit_for_bit() {
    // simulate_many runs the flights compiled for AVX2 and FMA where the core has them, and flies
    // dispersed two-body runs side by side (grouped by burn count across cells of different burn
    // counts); simulate flies each run alone, portable. Dispersed and nominal runs, circles that dip
    // below the surface at 500 km, intercepts with drawn starts (no coast before the first burn, long
    // legs), and CW truth: every row is the same.
    let m = manifest(
        r#"
name = "dispatch"
seed = 5
samples = 7
[[scenario]]
maneuver = ["nmc", "forced-circle"]
size_km = [3, 1000]
impulses = [4, 13]
altitude_km = { dist = "uniform", low = 400.0, high = 2500.0 }
[scenario.dispersion]
nav_position_m = 5.0
burn_magnitude = 0.01
[[scenario]]
maneuver = ["intercept-cw", "intercept-line"]
start_km = { dist = "normal", mean = [0, -20, 0], std = [5, 5, 1] }
impulses = [1, 5]
span_s = 3600
altitude_km = 2000
[scenario.dispersion]
initial_position_m = 10.0
nav_velocity_mps = 0.005
burn_pointing_deg = 0.5
[[scenario]]
maneuver = ["intercept-cw", "intercept-line"]
start_km = [[0, -20, 0]]
impulses = 2
span_s = 3600
altitude_km = 2000
[[scenario]]
maneuver = "nmc"
size_km = 10
impulses = 8
altitude_km = 2000
truth = "cw"
"#,
    );
    let runs: Vec<_> = (0..m.run_count())
        .map(|r| {
            let at = m.locate(r);
            sweep::run::RunJob {
                scenario: &m.scenarios[at.scenario],
                local_cell: at.local_cell,
                ids: RunIds::at(&at, r),
            }
        })
        .collect();
    let many = sweep::run::simulate_many(&runs, m.seed, false);
    let solo: Vec<_> = runs
        .iter()
        .map(|j| sweep::run::simulate(j.scenario, j.local_cell, j.ids, m.seed, false))
        .collect();
    assert_eq!(many.len(), solo.len());
    let below = solo
        .iter()
        .filter(|r| r.status == Status::BelowSurface)
        .count();
    assert!(
        below > 0 && below < solo.len(),
        "{below} runs below the surface"
    );
    for (a, b) in many.iter().zip(&solo) {
        assert_eq!(a, b, "run {}", b.ids.run);
    }
}

#[test]
fn replay_gives_the_recorded_flight_and_its_per_burn_draws() {
    let m = manifest(DETERMINISM);
    let out = tmpdir("replay");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let df = Dataset::new(&out).read_runs().unwrap();
    for run in [0u64, 4321, 11999] {
        let at = m.locate(run);
        let replay = sweep::run::replay(&m.scenarios[at.scenario], &at, run, m.seed);
        let sweep::run::Replay { burns, outcome, .. } = replay.unwrap();
        let flight = outcome.unwrap();
        let row = df
            .clone()
            .lazy()
            .filter(col("run").eq(lit(run)))
            .collect()
            .unwrap();
        let dv = row
            .column("dv_total_mps")
            .unwrap()
            .f64()
            .unwrap()
            .get(0)
            .unwrap();
        assert_eq!(
            dv,
            flight.dv_total_kmps * 1e3,
            "run {run}: replay equals the row bit for bit"
        );
        let exec: f64 = burns
            .iter()
            .map(|b| (b.executed_kmps - b.commanded_kmps).norm())
            .sum::<f64>()
            * 1e3;
        if let Some(recorded) = row.column("burn_error_mps").unwrap().f64().unwrap().get(0) {
            assert!(
                (exec - recorded).abs() <= 1e-12 * recorded.max(1e-9),
                "run {run}: burn errors {exec} vs {recorded}"
            );
        }
        assert_eq!(
            burns.len() as u32,
            row.column("burns").unwrap().u32().unwrap().get(0).unwrap()
        );
    }
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn dataset_ideal_cost_of_the_forced_circle_is_its_published_value() {
    // The engine takes a circle's ideal from CW's scale invariance (n b times a number); the published
    // values at 500 km, b = 1 km, hold for it, and scale with b.
    let m = manifest(
        r#"
name = "ideal"
seed = 1
[[scenario]]
maneuver = "forced-circle"
size_km = [1.0, 3.0]
impulses = [4, 16, 64]
altitude_km = 500.0
"#,
    );
    let out = tmpdir("ideal");
    run_into(&m, &out, 1, Shard::WHOLE, false);
    let df = Dataset::new(&out).read_runs().unwrap();
    let ideal = column_f64(&df, "dv_ideal_mps");
    let want = [4.03983, 10.06062, 10.68006];
    for (i, w) in want.iter().enumerate() {
        assert!(
            (ideal[i] - w).abs() < 0.6e-5,
            "b = 1 km, cell {i}: {} vs {w}",
            ideal[i]
        );
        assert!(
            (ideal[3 + i] - 3.0 * w).abs() < 2e-5,
            "b = 3 km, cell {}: {} vs {}",
            3 + i,
            ideal[3 + i],
            3.0 * w
        );
    }
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn recorded_burns_hold_every_draw_and_change_nothing_else() {
    let text = r#"
name = "burns"
seed = 8
samples = 2000
[[scenario]]
maneuver = "nmc"
size_km = 10
impulses = 4
altitude_km = 2000
[scenario.dispersion]
nav_position_m = 5.0
nav_velocity_mps = 0.005
burn_magnitude = 0.01
"#;
    let with = tmpdir("burns-with");
    let without = tmpdir("burns-without");
    run_into(
        &manifest(&format!("record_burns = true\n{text}")),
        &with,
        2,
        Shard::WHOLE,
        false,
    );
    run_into(&manifest(text), &without, 2, Shard::WHOLE, false);
    let a = Dataset::new(&with).read_runs().unwrap();
    let b = Dataset::new(&without).read_runs().unwrap();
    assert_eq!(
        column_f64(&a, "dv_total_mps"),
        column_f64(&b, "dv_total_mps"),
        "recording does not change a flight"
    );
    assert!(
        b.column("burn_dv_mps").is_err(),
        "without record_burns there are no list columns"
    );
    let dv = column_f64(&a, "dv_total_mps");
    let exec_total = column_f64(&a, "burn_error_mps");
    let lists = |name: &str| list_f64(&a, name);
    let (burn_dv, nav_p, nav_v, exec) = (
        lists("burn_dv_mps"),
        lists("nav_error_position_m"),
        lists("nav_error_velocity_mps"),
        lists("burn_execution_error_mps"),
    );
    let mut all_p = Vec::new();
    let mut all_v = Vec::new();
    for i in 0..a.height() {
        assert_eq!(burn_dv[i].len(), 4);
        assert_eq!(nav_p[i].len(), 12);
        assert!((burn_dv[i].iter().sum::<f64>() - dv[i]).abs() <= 1e-12 * dv[i]);
        let e: f64 = exec[i]
            .chunks(3)
            .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
            .sum();
        assert!((e - exec_total[i]).abs() <= 1e-12 * exec_total[i].max(1e-12));
        all_p.extend(&nav_p[i]);
        all_v.extend(&nav_v[i]);
    }
    // 24 000 draws a quantity: the sample sigma is within 3 % of the manifest's.
    let (mp, sp) = mean_std(&all_p);
    let (_, sv) = mean_std(&all_v);
    assert!(mp.abs() < 4.0 * 5.0 / (all_p.len() as f64).sqrt());
    assert!(
        (sp / 5.0 - 1.0).abs() < 0.03 && (sv / 0.005 - 1.0).abs() < 0.03,
        "nav sigmas {sp} m, {sv} m/s"
    );
    for d in [with, without] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn every_compression_reads_back_the_same_rows() {
    // The codec changes the bytes on disk, never a value: each dataset reads back equal to the
    // default (snappy) one, nulls, strings and all.
    let base = tmpdir("codec-snappy");
    run_into(&manifest(DETERMINISM), &base, 2, Shard::WHOLE, false);
    let want = Dataset::new(&base).read_runs().unwrap();
    assert!(want.height() > 100);
    for codec in ["zstd", "lz4", "none"] {
        let out = tmpdir(&format!("codec-{codec}"));
        let m = manifest(&format!("compression = \"{codec}\"\n{DETERMINISM}"));
        run_into(&m, &out, 2, Shard::WHOLE, false);
        let got = Dataset::new(&out).read_runs().unwrap();
        assert!(got.equals_missing(&want), "{codec}: rows differ");
        let part = std::fs::read(Dataset::new(&out).part_path(0)).unwrap();
        let snappy = std::fs::read(Dataset::new(&base).part_path(0)).unwrap();
        assert_ne!(part, snappy, "{codec}: the same bytes as snappy");
    }
}

#[test]
fn parts_read_back_the_rows_polars_own_writer_writes() {
    // Parts choose each column's encoding themselves (dictionary for few values, plain for many);
    // polars' writer, which decides by estimating cardinality, is the independent reference. The
    // sweep has nulls (intercepts have no size), failed runs (text detail, null results), drawn
    // values (all distinct), a grid of 70 sizes (past the dictionary's 64 values) and one of 20.
    let grid = |n: usize, step: f64| {
        let v: Vec<String> = (1..=n).map(|i| format!("{}", i as f64 * step)).collect();
        format!("[{}]", v.join(", "))
    };
    let text = format!(
        r#"
name = "encodings"
seed = 5
samples = 3
[[scenario]]
maneuver = "nmc"
size_km = {{ dist = "loguniform", low = 1.0, high = 300.0 }}
impulses = 8
altitude_km = {{ dist = "normal", mean = 1000.0, std = 50.0 }}
[scenario.dispersion]
nav_position_m = 5.0
[[scenario]]
maneuver = "forced-circle"
size_km = {}
impulses = 4
altitude_km = 700
[[scenario]]
maneuver = "nmc"
size_km = {}
impulses = 16
altitude_km = 500
[[scenario]]
maneuver = "intercept-line"
start_km = [[0, -10, 0], [-10, 0, 0]]
impulses = [1, 8]
span_s = 3600
altitude_km = 2000
"#,
        grid(70, 1.0),
        grid(20, 100.0)
    );
    // With and without the per-burn list columns.
    for lists in [false, true] {
        let m = manifest(&format!("record_burns = {lists}\n{text}"));
        same_rows_as_polars_writer(&m, lists);
    }
}

fn same_rows_as_polars_writer(m: &Manifest, lists: bool) {
    let spans = m.spans();
    let records = sweep::compute_runs(m, &spans, 0..m.run_count(), &sweep::Silent);
    assert!(records.iter().any(|r| !r.ok()), "the sweep has failed runs");
    let dir = tmpdir(&format!("encodings-{lists}"));
    let ds = Dataset::new(&dir);
    std::fs::create_dir_all(ds.runs_dir()).unwrap();
    ds.write_part(
        0,
        &records,
        lists,
        rpod_engine::manifest::Compression::Snappy,
    )
    .unwrap();
    let reference = dir.join("reference.parquet");
    rpod_engine::dataset::write_frame(
        &reference,
        &mut rpod_engine::dataset::runs_frame(&records, lists).unwrap(),
    )
    .unwrap();
    let read = |p: &Path| {
        LazyFrame::scan_parquet(PlRefPath::try_from_path(p).unwrap(), Default::default())
            .unwrap()
            .collect()
            .unwrap()
    };
    let got = read(&ds.part_path(0));
    let want = read(&reference);
    assert_eq!(got.height(), m.run_count() as usize);
    assert_eq!(got.schema(), want.schema());
    // The columns docs/conventions.md lists: 53, and 4 list columns with record_burns.
    assert_eq!(got.width(), if lists { 57 } else { 53 });
    assert!(
        got.equals_missing(&want),
        "rows differ from polars' own writer (lists: {lists})"
    );
    let _ = std::fs::remove_dir_all(dir);
}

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

/// Every column of `want` is in `got` with the same values, bit for bit (floats by their bits),
/// except the columns `skip` names.
fn same_columns(got: &DataFrame, want: &DataFrame, skip: &[&str], what: &str) {
    assert_eq!(got.height(), want.height(), "{what}: rows");
    for c in want.columns() {
        let name = c.name().as_str();
        if skip.contains(&name) {
            continue;
        }
        let g = got
            .column(name)
            .unwrap_or_else(|_| panic!("{what}: no column {name}"));
        match (c.f64(), g.f64()) {
            (Ok(w), Ok(g)) => {
                let bits = |x: Option<f64>| x.map(f64::to_bits);
                let differ = w.iter().zip(g.iter()).position(|(a, b)| bits(a) != bits(b));
                assert!(differ.is_none(), "{what}: {name} differs at row {differ:?}");
            }
            _ => assert!(
                g.as_materialized_series()
                    .equals_missing(c.as_materialized_series()),
                "{what}: {name} differs"
            ),
        }
    }
}

#[test]
fn the_default_experiment_keeps_the_committed_baseline_bit_for_bit() {
    // data/baselines/paper holds the default experiment as the engine before the target's orbit, the
    // force models and the intercepts' span axis wrote it. Every value it has must come out the same,
    // bit for bit: the new parameters' defaults are that world, and its 60-minute intercepts are
    // among today's spans (their runs, cells and seeds numbered afresh). A change that moves a bit of
    // it is a defect, or is made on purpose with the baseline refreshed (docs/fast-paths.md, rule 7).
    let top = Path::new(env!("CARGO_MANIFEST_DIR"));
    let m = Manifest::load(&top.join("experiments/paper.toml")).unwrap();
    let out = tmpdir("paper-baseline");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let baseline = top.join("data/baselines/paper");
    let read = |dir: &Path, file: &str| {
        rpod_analysis::table::read_parquet(&dir.join(file)).unwrap_or_else(|e| panic!("{e}"))
    };
    let sixty_minutes = |df: DataFrame| {
        df.lazy()
            .filter(col("span_s").is_null().or(col("span_s").eq(lit(3600.0))))
            .collect()
            .unwrap()
    };
    let renumbered = ["run", "cell", "seed"];
    for file in ["runs/part-000000.parquet", "summary.parquet"] {
        let got = sixty_minutes(read(&out, file));
        same_columns(&got, &read(&baseline, file), &renumbered, file);
    }
    let stored = Dataset::new(&baseline).stored_manifest().unwrap().unwrap();
    assert_eq!(stored.0.name, m.name, "the baseline is of paper.toml");
}
