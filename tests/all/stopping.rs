//! Sampling that stops on precision (docs/conventions.md, "Stopping on precision"): the rule stops a
//! cell where its definition says, recomputed here from the runs of a fixed-count twin; in the batch
//! that reaches the count a known spread predicts, give or take one; and the dataset is the same bit for bit on any thread count, as shards and after
//! a resume.

use crate::common::TestRng;
use crate::sweep::{column_f64, manifest, part_bytes, run_into, tmpdir};
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Stopping;
use rpod_engine::stopping::Tally;
use rpod_engine::sweep::Shard;

/// Three dispersed NMC cells under a rule (16 burns; at 0.4 % the 1 and 10 km cells need more than
/// their 3 500 runs, the 100 km one fewer), and a fixed-count scenario beside them.
const STOP: &str = r#"name = "stop"
seed = 21
[[scenario]]
maneuver = "nmc"
size_km = [1, 10, 100]
impulses = 16
altitude_km = { dist = "uniform", low = 400.0, high = 1200.0 }
samples = SAMPLES
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
burn_magnitude = 0.0067
nav_position_m = 5.0
nav_velocity_mps = 0.005
[[scenario]]
maneuver = "forced-circle"
size_km = 10
impulses = 8
altitude_km = 500
samples = 300
[scenario.dispersion]
burn_magnitude = 0.0067
"#;

const RULE: &str = "{ ci95_rel = 0.004, batch = 250, max = 3500 }";

/// Student's t 0.975 quantile by its Cornish–Fisher expansion in 1/ν (Abramowitz & Stegun 26.7.5),
/// within 1e-7 for ν ≥ 100: independent of the engine's statrs.
fn t975(nu: f64) -> f64 {
    let z: f64 = 1.959_963_984_540_054;
    let g1 = (z.powi(3) + z) / 4.0;
    let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
    let g3 = (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / 384.0;
    z + g1 / nu + g2 / (nu * nu) + g3 / nu.powi(3)
}

/// Where the rule stops a cell whose runs, in order, have Δv `dv`: the first whole batch from the
/// second on where t s / √n ≤ rel |mean| (two-pass mean and deviation), else `max`.
fn stop_at(dv: &[f64], rule: &Stopping) -> usize {
    let mut n = 2 * rule.batch as usize;
    while n < rule.max as usize && n <= dv.len() {
        let x = &dv[..n];
        let mean = x.iter().sum::<f64>() / n as f64;
        let s = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        if t975((n - 1) as f64) * s / (n as f64).sqrt() <= rule.ci95_rel * mean.abs() {
            return n;
        }
        n += rule.batch as usize;
    }
    rule.max as usize
}

fn by_cell(df: &DataFrame, cell: u32) -> DataFrame {
    crate::sweep::rows_where(df, "cell", cell as u64)
        .sort(["sample"], Default::default())
        .unwrap()
}

#[test]
fn cells_stop_where_the_rule_says_and_a_known_spread_predicts() {
    let rule = Stopping::on_mean(0.004, 250, 3500);
    let (stop, fixed) = (tmpdir("stop-rule"), tmpdir("stop-fixed"));
    let r = run_into(
        &manifest(&STOP.replace("SAMPLES", RULE)),
        &stop,
        2,
        Shard::WHOLE,
        false,
    );
    assert!(r.complete && r.runs_bounded);
    // The same cells at the rule's most: the same run numbers, so the same runs.
    run_into(
        &manifest(&STOP.replace("SAMPLES", "3500")),
        &fixed,
        2,
        Shard::WHOLE,
        false,
    );
    let (a, b) = (
        Dataset::new(&stop).read_runs().unwrap(),
        Dataset::new(&fixed).read_runs().unwrap(),
    );
    let summary = polars::prelude::ParquetReader::new(
        std::fs::File::open(Dataset::new(&stop).summary_path()).unwrap(),
    )
    .finish()
    .unwrap();
    let converged: Vec<Option<bool>> = summary
        .column("converged")
        .unwrap()
        .bool()
        .unwrap()
        .iter()
        .collect();
    let n_summary: Vec<u64> = summary
        .column("n")
        .unwrap()
        .cast(&DataType::UInt64)
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let (mut stopped_early, mut at_max) = (0, 0);
    for cell in 0..3u32 {
        let (mine, twin) = (by_cell(&a, cell), by_cell(&b, cell));
        let dv_twin = column_f64(&twin, "dv_total_mps");
        let n = mine.height();
        let want = stop_at(&dv_twin, &rule);
        assert_eq!(n, want, "cell {cell}: stopped at {n}, the rule says {want}");
        assert_eq!(n_summary[cell as usize], n as u64);
        assert_eq!(
            column_f64(&mine, "dv_total_mps"),
            dv_twin[..n].to_vec(),
            "cell {cell}: its runs are the twin's first {n}"
        );
        assert_eq!(converged[cell as usize], Some(n < 3500), "cell {cell}");
        // The spread of all 3 500 runs predicts the count: (t s / (rel mean))², within a batch.
        let mean = dv_twin.iter().sum::<f64>() / dv_twin.len() as f64;
        let s = (dv_twin.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
            / (dv_twin.len() - 1) as f64)
            .sqrt();
        let predicted = (1.96 * s / (rule.ci95_rel * mean)).powi(2);
        if predicted < 3000.0 {
            stopped_early += 1;
            // The batch that reaches n*, give or take one.
            let boundary = (predicted / 250.0).ceil() * 250.0;
            assert!(
                (n as f64 - boundary).abs() <= 250.0,
                "cell {cell}: stopped at {n}, predicted {predicted:.0}"
            );
        } else if predicted > 3800.0 {
            at_max += 1;
            assert_eq!(n, 3500, "cell {cell}: predicted {predicted:.0}");
        }
    }
    assert!(
        stopped_early >= 1 && at_max >= 1,
        "{stopped_early} {at_max}"
    );
    // The fixed-count scenario is untouched by the rule beside it.
    assert_eq!(by_cell(&a, 3).height(), 300);
    assert_eq!(converged[3], None);
    for d in [stop, fixed] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Box–Muller normals from the test generator.
fn normal(rng: &mut TestRng) -> f64 {
    let (u1, u2) = (rng.uniform(f64::EPSILON, 1.0), rng.uniform(0.0, 1.0));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[test]
fn a_known_distribution_stops_where_its_spread_predicts_within_a_batch() {
    // Normal(10, 2) and log-normal(μ 0, σ 0.5) at 1 %: n* = (1.96 σ / (0.01 mean))².
    let ln_mean = (0.125f64).exp();
    let ln_sd = ((0.25f64).exp() - 1.0).sqrt() * ln_mean;
    type Draw = fn(&mut TestRng) -> f64;
    let cases: [(&str, f64, f64, Draw); 2] = [
        ("normal", 10.0, 2.0, |r| 10.0 + 2.0 * normal(r)),
        ("log-normal", ln_mean, ln_sd, |r| (0.5 * normal(r)).exp()),
    ];
    for (name, mean, sd, draw) in cases {
        let rule = Stopping::on_mean(0.01, 200, 100_000);
        let predicted = (1.96 * sd / (0.01 * mean)).powi(2);
        for seed in 0..10 {
            let mut rng = TestRng(seed);
            let mut t = Tally::default();
            while !t.finished(&rule) {
                t.add_batch((0..rule.batch).map(|_| draw(&mut rng)));
            }
            let n = t.dv.n as f64;
            assert!(t.converged(&rule));
            // The batch that reaches n*, give or take one.
            let boundary = (predicted / rule.batch as f64).ceil() * rule.batch as f64;
            assert!(
                (n - boundary).abs() <= rule.batch as f64,
                "{name}, seed {seed}: stopped at {n}, predicted {predicted:.0}"
            );
        }
    }
}

#[test]
fn stopped_datasets_are_the_same_whatever_threads_shards_or_resume() {
    let m = manifest(&STOP.replace("SAMPLES", RULE));
    let one = tmpdir("stop-1");
    run_into(&m, &one, 1, Shard::WHOLE, false);
    let base = part_bytes(&one);
    let two = tmpdir("stop-2");
    run_into(&m, &two, 2, Shard::WHOLE, false);
    assert!(base == part_bytes(&two), "1 vs 2 threads");
    for count in [2, 3] {
        let d = tmpdir(&format!("stop-shards-{count}"));
        for index in 1..=count {
            let r = run_into(&m, &d, 2, Shard { index, count }, false);
            assert_eq!(r.complete, index == count, "{index}/{count}");
        }
        assert!(base == part_bytes(&d), "whole vs {count} shards");
        let _ = std::fs::remove_dir_all(d);
    }
    // Killed mid-cell: the last batches of the first cell and the fixed scenario's part are gone.
    let runs = one.join("runs");
    let mut parts: Vec<String> = base.iter().map(|(n, _)| n.clone()).collect();
    parts.sort();
    for name in [&parts[5], &parts[6], &parts[7], parts.last().unwrap()] {
        std::fs::remove_file(runs.join(name)).unwrap();
    }
    std::fs::remove_file(one.join("COMPLETE")).unwrap();
    assert!(!Dataset::new(&one).is_complete());
    let r = run_into(&m, &one, 2, Shard::WHOLE, true);
    assert!(r.complete && r.runs_done > 0 && r.runs_skipped > 0);
    assert!(base == part_bytes(&one), "whole vs resumed");
    for d in [one, two] {
        let _ = std::fs::remove_dir_all(d);
    }
}
