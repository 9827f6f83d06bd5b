//! Error budgets and linear covariance (docs/conventions.md, "Error budgets" and "Linear
//! covariance"): the Sobol estimators against the Ishigami function's published indices and an
//! additive model's closed form; the Saltelli design's rows really swap one source's stream; budgets
//! that rank the dominant source first; LinCov against the Monte Carlo in CW truth, and the
//! dispersions the Monte Carlo draws against the ones LinCov assumes.

use crate::common::*;
use crate::sweep::{column_f64, list_f64 as lists, manifest, run_into, tmpdir};
use polars::prelude::*;
use rpod_analysis::sensitivity::{RESAMPLES, budget, sobol};
use rpod_engine::dataset::Dataset;
use rpod_engine::sweep::Shard;
use std::f64::consts::PI;

/// A, B and the AB_i matrices' outputs of `f` over `n` base samples of `k` inputs drawn by `draw`.
fn design(
    n: usize,
    k: usize,
    rng: &mut TestRng,
    draw: impl Fn(&mut TestRng) -> f64,
    f: impl Fn(&[f64]) -> f64,
) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let (mut fa, mut fb, mut fab) = (Vec::new(), Vec::new(), vec![Vec::new(); k]);
    for _ in 0..n {
        let a: Vec<f64> = (0..k).map(|_| draw(rng)).collect();
        let b: Vec<f64> = (0..k).map(|_| draw(rng)).collect();
        fa.push(f(&a));
        fb.push(f(&b));
        for (i, out) in fab.iter_mut().enumerate() {
            let mut x = a.clone();
            x[i] = b[i];
            out.push(f(&x));
        }
    }
    (fa, fb, fab)
}

/// How far an estimate may lie from the truth, in its 95 % half-widths: 1.5 of them is a 99.7 %
/// interval for a normal estimator, so that a test's six to eight checks together fail by chance
/// less than 3 % of the time (each at 95 % would fail a third of the time).
const WIDEN: f64 = 1.5;

#[test]
fn sobol_indices_of_the_ishigami_function() {
    // Ishigami & Homma (1990), a = 7, b = 0.1, inputs uniform on [-π, π]: first order 0.314, 0.442,
    // 0; total 0.558, 0.442, 0.244 (docs/reference-cases.md).
    let (a, b) = (7.0, 0.1);
    let f = |x: &[f64]| x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin();
    let mut rng = TestRng(11);
    let (fa, fb, fab) = design(20_000, 3, &mut rng, |r| r.uniform(-PI, PI), f);
    let ix = sobol(&fa, &fb, &fab, RESAMPLES, 5);
    let want = [(0.314, 0.558), (0.442, 0.442), (0.0, 0.244)];
    for (i, (got, (s1, st))) in ix.iter().zip(want).enumerate() {
        for (what, est, half, truth) in [
            ("first order", got.first_order, got.first_order_ci95, s1),
            ("total", got.total, got.total_ci95, st),
        ] {
            // The published values are rounded to 3 digits.
            assert!(
                (est - truth).abs() <= WIDEN * half + 5e-4,
                "x{} {what}: {est} ± {half}, published {truth}",
                i + 1
            );
            assert!(
                half > 0.0 && half < 0.04,
                "x{} {what}: interval ±{half}",
                i + 1
            );
        }
    }
}

#[test]
fn sobol_indices_of_an_additive_model_are_its_variance_shares() {
    // f = Σ c_i x_i with x_i standard normal: S_i = ST_i = c_i² / Σ c².
    let c = [1.0, 2.0, 3.0, 0.5];
    let total: f64 = c.iter().map(|x| x * x).sum();
    let normal = |r: &mut TestRng| {
        let (u1, u2) = (r.uniform(1e-12, 1.0), r.uniform(0.0, 1.0));
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    };
    let mut rng = TestRng(29);
    let (fa, fb, fab) = design(10_000, 4, &mut rng, normal, |x| {
        x.iter().zip(c).map(|(x, c)| x * c).sum()
    });
    for (i, ix) in sobol(&fa, &fb, &fab, RESAMPLES, 9).iter().enumerate() {
        let share = c[i] * c[i] / total;
        assert!(
            (ix.first_order - share).abs() <= WIDEN * ix.first_order_ci95,
            "x{i} first order {} ± {}, share {share}",
            ix.first_order,
            ix.first_order_ci95
        );
        assert!(
            (ix.total - share).abs() <= WIDEN * ix.total_ci95,
            "x{i} total {} ± {}, share {share}",
            ix.total,
            ix.total_ci95
        );
    }
}

/// A forced circle's manifest under the design with the given dispersion lines.
fn budget_manifest(name: &str, dispersion: &str, drawn: &str) -> String {
    format!(
        r#"
name = "{name}"
seed = 17
samples = 400
sensitivity = true
[[scenario]]
maneuver = "forced-circle"
size_km = 10
impulses = 16
{drawn}
[scenario.dispersion]
{dispersion}
"#
    )
}

/// The rows of the dataset at `dir`, sorted by run.
pub fn rows(dir: &std::path::Path) -> DataFrame {
    Dataset::new(dir)
        .read_runs()
        .unwrap()
        .sort(["run"], Default::default())
        .unwrap()
}

#[test]
fn the_design_swaps_one_source_stream_and_nothing_else() {
    let text = budget_manifest(
        "design-rows",
        "initial_position_m = 10\nnav_position_m = 5\nburn_magnitude = 0.01",
        "altitude_km = { dist = \"uniform\", low = 500, high = 900 }",
    );
    let m = manifest(&text);
    let d = m.scenarios[0].design.clone().expect("a design");
    let names: Vec<&str> = d.sources.iter().map(|s| s.name()).collect();
    assert_eq!(
        names,
        ["initial", "navigation", "execution", "altitude_km"],
        "the sources: the three error kinds and the drawn value"
    );
    assert_eq!(m.run_count(), 400 * 6, "N (k + 2) runs");
    let dir = tmpdir("design-rows");
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    let df = rows(&dir);
    let (alt, x0) = (
        column_f64(&df, "altitude_km"),
        column_f64(&df, "initial_error_x_m"),
    );
    let nav = column_f64(&df, "nav_error_position_rms_m");
    let exec = column_f64(&df, "burn_error_mps");
    let matrix = crate::sweep::column_strings(&df, "sobol_matrix");
    let sample = df.column("sobol_sample").unwrap().u32().unwrap().clone();
    // Each source's value in a row: where it comes from A or from B.
    let of = |i: usize| [alt[i], x0[i], nav[i]];
    for j in 0..400 {
        let r = j * 6;
        assert_eq!(sample.get(r), Some(j as u32));
        assert_eq!(
            &matrix[r..r + 6],
            [
                "A",
                "B",
                "initial",
                "navigation",
                "execution",
                "altitude_km"
            ]
        );
        let (a, b) = (of(r), of(r + 1));
        assert!(a.iter().zip(&b).all(|(x, y)| x != y), "A and B draw apart");
        let want = [
            [a[0], b[1], a[2]], // initial from B
            [a[0], a[1], b[2]], // navigation from B
            [a[0], a[1], a[2]], // execution from B (its draws are not among these)
            [b[0], a[1], a[2]], // altitude from B
        ];
        for (i, w) in want.iter().enumerate() {
            assert_eq!(&of(r + 2 + i), w, "sample {j}, row {}", matrix[r + 2 + i]);
        }
        assert_ne!(
            exec[r + 4],
            exec[r],
            "sample {j}: execution's row draws B's errors"
        );
    }
    // The summary is of the A and B rows alone, the independent ones.
    let dv = column_f64(&df, "dv_total_mps");
    let ab: Vec<f64> = (0..df.height())
        .filter(|i| matrix[*i] == "A" || matrix[*i] == "B")
        .map(|i| dv[i])
        .collect();
    let (mean, sd) = mean_std(&ab);
    let summary = rpod_analysis::table::read_parquet(&dir.join("summary.parquet")).unwrap();
    assert_eq!(
        summary.column("n").unwrap().u64().unwrap().get(0),
        Some(800)
    );
    assert_close(
        column_f64(&summary, "dv_mean_mps")[0],
        mean,
        1e-12 * mean,
        "mean of A and B",
    );
    assert_close(
        column_f64(&summary, "dv_std_mps")[0],
        sd,
        1e-9 * sd,
        "std of A and B",
    );
    // A cell summarized in passes (as one past 2^18 samples is) leaves out the same rows.
    let ds = Dataset::new(&dir);
    let chunks: Vec<u64> = ds.present_chunks().unwrap().into_iter().collect();
    let stats = |samples: u64| {
        rpod_analysis::cellstats::cell_stats_of(
            &ds,
            &chunks,
            |_| Vec::new(),
            |_| samples,
            true,
            Default::default(),
        )
        .unwrap()
    };
    assert!(stats(3000).equals_missing(&stats(u64::MAX)));
    let _ = std::fs::remove_dir_all(dir);
}

/// The budget's rows for `output`, ranked by total index: (source, first order, total).
pub fn ranked(df: &DataFrame, output: &str) -> Vec<(String, f64, f64)> {
    let mask: BooleanChunked = df
        .column("output")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|o| o == Some(output))
        .collect();
    let d = df
        .filter(&mask)
        .unwrap()
        .sort(
            ["total"],
            SortMultipleOptions::default().with_order_descending(true),
        )
        .unwrap();
    let source = d.column("source").unwrap().str().unwrap().clone();
    let (s1, st) = (column_f64(&d, "first_order"), column_f64(&d, "total"));
    (0..d.height())
        .map(|i| (source.get(i).unwrap().to_string(), s1[i], st[i]))
        .collect()
}

#[test]
fn the_budget_ranks_the_dominant_source_first() {
    for (name, dispersion, first) in [
        (
            "budget-execution",
            "initial_position_m = 0.5\nnav_position_m = 0.5\nburn_magnitude = 0.05",
            "execution",
        ),
        (
            "budget-navigation",
            "initial_position_m = 0.5\nnav_position_m = 30\nnav_velocity_mps = 0.03\nburn_magnitude = 0.001",
            "navigation",
        ),
    ] {
        let m = manifest(&budget_manifest(name, dispersion, "altitude_km = 500"));
        let dir = tmpdir(name);
        run_into(&m, &dir, 2, Shard::WHOLE, false);
        let b = budget(&m, &Dataset::new(&dir)).unwrap();
        let r = ranked(&b, "dv_total_mps");
        assert_eq!(r[0].0, first, "{name}: {r:?}");
        assert!(r[0].1 > 0.6, "{name}: first-order index of {first}: {r:?}");
        let _ = std::fs::remove_dir_all(dir);
    }
}

const CW_TRUTH: &str = r#"
name = "lincov-mc"
seed = 23
samples = 4000
record_burns = true
[[scenario]]
maneuver = ["forced-circle", "intercept-line"]
size_km = 2.0
start_km = [0, -5, 1]
span_s = 3000
impulses = 8
altitude_km = 500
truth = "cw"
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
burn_magnitude = 0.01
burn_magnitude_fixed_mps = 0.002
burn_pointing_deg = 0.5
burn_pointing_fixed_mps = 0.001
nav_position_m = 5.0
nav_velocity_mps = 0.005
"#;

#[test]
fn lincov_equals_the_monte_carlo_in_cw_truth() {
    let m = manifest(CW_TRUTH);
    let dir = tmpdir("lincov-mc");
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    let runs = rows(&dir);
    let lc = rpod_engine::lincov::frame(&m).unwrap();
    let cells = runs.column("cell").unwrap().u32().unwrap().clone();
    let (dv, miss) = (
        column_f64(&runs, "dv_total_mps"),
        column_f64(&runs, "miss_m"),
    );
    let burn_dv = lists(&runs, "burn_dv_mps");
    let burn_sigma = lists(&lc, "burn_dv_sigma_mps");
    let (lc_dv, lc_miss) = (
        column_f64(&lc, "dv_total_sigma_mps"),
        column_f64(&lc, "miss_sigma_m"),
    );
    for cell in 0..2u32 {
        let idx: Vec<usize> = (0..runs.height())
            .filter(|i| cells.get(*i) == Some(cell))
            .collect();
        assert_eq!(idx.len(), 4000);
        let (_, sd) = mean_std(&idx.iter().map(|i| dv[*i]).collect::<Vec<_>>());
        let rms = (idx.iter().map(|i| miss[*i].powi(2)).sum::<f64>() / 4000.0).sqrt();
        let c = cell as usize;
        assert!(
            (sd / lc_dv[c] - 1.0).abs() < 0.05,
            "cell {cell}: Δv σ MC {sd} vs LinCov {}",
            lc_dv[c]
        );
        assert!(
            (rms / lc_miss[c] - 1.0).abs() < 0.05,
            "cell {cell}: RMS miss MC {rms} vs LinCov {}",
            lc_miss[c]
        );
        for (k, want) in burn_sigma[c].iter().enumerate() {
            let (_, s) = mean_std(&idx.iter().map(|i| burn_dv[*i][k]).collect::<Vec<_>>());
            assert!(
                (s / want - 1.0).abs() < 0.05,
                "cell {cell} burn {k}: σ MC {s} vs LinCov {want}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// The sample covariance of 3-vectors.
fn covariance(v: &[[f64; 3]]) -> [[f64; 3]; 3] {
    let n = v.len() as f64;
    let mean: [f64; 3] = std::array::from_fn(|a| v.iter().map(|x| x[a]).sum::<f64>() / n);
    std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            v.iter()
                .map(|x| (x[a] - mean[a]) * (x[b] - mean[b]))
                .sum::<f64>()
                / (n - 1.0)
        })
    })
}

/// `got` equals `want` to sampling error for n = 4000 normal draws: each entry within five standard
/// errors, sqrt((w_aa w_bb + w_ab²) / n).
fn same_covariance(got: [[f64; 3]; 3], want: [[f64; 3]; 3], what: &str) {
    for a in 0..3 {
        for b in 0..3 {
            let se = ((want[a][a] * want[b][b] + want[a][b].powi(2)) / 4000.0).sqrt();
            assert!(
                (got[a][b] - want[a][b]).abs() <= 5.0 * se,
                "{what} [{a}][{b}]: drawn {} vs assumed {} (se {se})",
                got[a][b],
                want[a][b]
            );
        }
    }
}

#[test]
fn the_monte_carlo_draws_the_dispersions_lincov_assumes() {
    let m = manifest(
        &CW_TRUTH
            .replace(
                "maneuver = [\"forced-circle\", \"intercept-line\"]",
                "maneuver = \"forced-circle\"",
            )
            .replace("start_km = [0, -5, 1]\nspan_s = 3000\n", ""),
    );
    let dir = tmpdir("lincov-draws");
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    let runs = rows(&dir);
    let sig = rpod_engine::sweep::run::resolve(
        &m.scenarios[0],
        0,
        rpod_engine::record::StreamSeeds::single(0),
    )
    .unwrap()
    .sigmas;
    let diag =
        |s: f64| std::array::from_fn(|a| std::array::from_fn(|b| if a == b { s * s } else { 0.0 }));
    let axis = |p: &str| column_f64(&runs, p);
    let (x, y, z) = (
        axis("initial_error_x_m"),
        axis("initial_error_y_m"),
        axis("initial_error_z_m"),
    );
    let (vx, vy, vz) = (
        axis("initial_error_vx_mps"),
        axis("initial_error_vy_mps"),
        axis("initial_error_vz_mps"),
    );
    let n = runs.height();
    same_covariance(
        covariance(&(0..n).map(|i| [x[i], y[i], z[i]]).collect::<Vec<_>>()),
        diag(10.0),
        "initial position (m²)",
    );
    same_covariance(
        covariance(&(0..n).map(|i| [vx[i], vy[i], vz[i]]).collect::<Vec<_>>()),
        diag(0.01),
        "initial velocity",
    );
    let (np, nv, ex) = (
        lists(&runs, "nav_error_position_m"),
        lists(&runs, "nav_error_velocity_mps"),
        lists(&runs, "burn_execution_error_mps"),
    );
    let lc = rpod_engine::lincov::frame(&m).unwrap();
    let nominal = lists(&lc, "burn_dv_nominal_mps")[0].clone();
    let plan = rpod_engine::sweep::run::resolve(
        &m.scenarios[0],
        0,
        rpod_engine::record::StreamSeeds::single(0),
    )
    .unwrap();
    for k in [0, 3, 7] {
        let three = |l: &Vec<Vec<f64>>| -> Vec<[f64; 3]> {
            l.iter()
                .map(|r| [r[3 * k], r[3 * k + 1], r[3 * k + 2]])
                .collect()
        };
        same_covariance(
            covariance(&three(&np)),
            diag(5.0),
            &format!("burn {k} navigation position"),
        );
        same_covariance(
            covariance(&three(&nv)),
            diag(0.005),
            &format!("burn {k} navigation velocity"),
        );
        // Execution about the nominal burn (CW truth: the flown burns scatter little about it).
        let burn = nominal_burn(&plan, k);
        assert_close(
            burn.norm() * 1e3,
            nominal[k],
            1e-9,
            "the nominal burn's magnitude",
        );
        let want = sig.gates_covariance(burn);
        let want_m: [[f64; 3]; 3] =
            std::array::from_fn(|a| std::array::from_fn(|b| want[a][b] * 1e6));
        same_covariance(
            covariance(&three(&ex)),
            want_m,
            &format!("burn {k} execution"),
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// Burn k's nominal Δv (km/s), flown by the engine in CW truth without errors.
fn nominal_burn(spec: &rpod_engine::record::RunSpec, k: usize) -> rpod_physics::Vec3 {
    let plan = spec.plan();
    let mut log = rpod_physics::maneuver::Log::new(rpod_physics::maneuver::Nominal);
    let n = spec.mean_motion_rad_s();
    rpod_physics::maneuver::fly(
        &plan,
        n,
        &mut rpod_physics::maneuver::Linear::new(n),
        &mut log,
    )
    .unwrap();
    log.burns[k].executed_kmps
}

#[test]
fn a_design_is_the_same_dataset_on_any_thread_count_and_as_shards() {
    let m = manifest(&budget_manifest(
        "design-shards",
        "initial_position_m = 10\nnav_position_m = 5\nburn_magnitude = 0.01",
        "altitude_km = { dist = \"uniform\", low = 500, high = 900 }\nsamples = 3000",
    ));
    assert!(m.run_count() > 2 * 8192, "more than two parts");
    let (one, shards) = (tmpdir("design-one"), tmpdir("design-shards"));
    run_into(&m, &one, 1, Shard::WHOLE, false);
    for i in 1..=2 {
        run_into(&m, &shards, 2, Shard { index: i, count: 2 }, false);
    }
    assert_eq!(
        crate::sweep::part_bytes(&one),
        crate::sweep::part_bytes(&shards)
    );
    let _ = std::fs::remove_dir_all(one);
    let _ = std::fs::remove_dir_all(shards);
}

#[test]
fn the_budget_and_lincov_are_drawn() {
    let m = manifest(
        &budget_manifest(
            "budget-figures",
            "initial_position_m = 10\nnav_position_m = 5\nburn_magnitude = 0.01",
            "altitude_km = 500\nsize_km = [1, 10, 100]\nmaneuver = [\"nmc\", \"forced-circle\"]",
        )
        .replace("maneuver = \"forced-circle\"\nsize_km = 10\n", "")
        .replace("samples = 400", "samples = 50"),
    );
    let dir = tmpdir("budget-figures");
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    let ds = Dataset::new(&dir);
    let b = rpod_analysis::sensitivity::write_budget(&m, &ds).unwrap();
    assert_eq!(b.height(), 6 * 2 * 3, "cells × outputs × sources");
    rpod_engine::lincov::write(&m, &dir).unwrap();
    let summary = rpod_analysis::summary::summary_frame(&m, &ds).unwrap();
    let files = rpod_analysis::plot::plot_dataset(&m, &ds, &summary, &[])
        .unwrap()
        .files;
    for stem in [
        "sensitivity-dv_total_mps",
        "sensitivity-miss_m",
        "error-budget",
        "lincov-vs-mc",
    ] {
        let png = dir.join("plots").join(format!("{stem}.png"));
        assert!(files.contains(&png), "{stem}.png among {files:?}");
        assert!(
            std::fs::metadata(&png).unwrap().len() > 10_000,
            "{stem}.png has content"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}
