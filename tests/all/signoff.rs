//! The statistics a sign-off needs (docs/conventions.md, "The dataset"): Clopper–Pearson intervals
//! against published values and an independent computation, the order-statistic intervals of
//! quantiles against their coverage on synthetic draws, and both as the summary writes them.

use crate::common::*;
use crate::sweep::{column_f64, manifest, run_into, tmpdir};
use rpod_engine::dataset::Dataset;
use rpod_engine::stats::{clopper_pearson, quantile_ci_ranks};
use rpod_engine::sweep::Shard;

/// P(B <= k) for B ~ Binomial(n, p), summed term by term in logs (independent of statrs).
fn binom_cdf(k: i64, n: u64, p: f64) -> f64 {
    if k < 0 {
        return 0.0;
    }
    let ln_fact = |m: u64| (1..=m).map(|i| (i as f64).ln()).sum::<f64>();
    let (lf_n, lp, lq) = (ln_fact(n), p.ln(), (1.0 - p).ln());
    (0..=(k as u64).min(n))
        .map(|j| {
            let ln = lf_n - ln_fact(j) - ln_fact(n - j) + j as f64 * lp + (n - j) as f64 * lq;
            ln.exp()
        })
        .sum()
}

/// The p where `f(p)` crosses `target`, f decreasing in p, by bisection.
fn bisect(f: impl Fn(f64) -> f64, target: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > target { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn clopper_pearson_matches_published_values_and_its_definition() {
    // docs/reference-cases.md: 0, 5 and 10 successes of 10.
    for (k, lo, hi) in [(0, 0.0, 0.3085), (5, 0.1871, 0.8129), (10, 0.6915, 1.0)] {
        let (l, h) = clopper_pearson(k, 10).unwrap();
        assert_close(l, lo, 1e-4, &format!("{k}/10 low"));
        assert_close(h, hi, 1e-4, &format!("{k}/10 high"));
    }
    // Its definition: P(B >= k; p_low) = 0.025 and P(B <= k; p_high) = 0.025.
    let mut rng = TestRng(3);
    for _ in 0..40 {
        let n = 1 + (rng.next_u64() % 200);
        let k = rng.next_u64() % (n + 1);
        let (l, h) = clopper_pearson(k, n).unwrap();
        let want_h = if k == n {
            1.0
        } else {
            bisect(|p| binom_cdf(k as i64, n, p), 0.025)
        };
        let want_l = if k == 0 {
            0.0
        } else {
            // P(B >= k) = 1 - F(k - 1) increases in p: bisect on F(k - 1) = 0.975.
            bisect(|p| binom_cdf(k as i64 - 1, n, p), 0.975)
        };
        assert_close(l, want_l, 1e-9, &format!("{k}/{n} low"));
        assert_close(h, want_h, 1e-9, &format!("{k}/{n} high"));
    }
    assert!(clopper_pearson(0, 0).is_none());
}

/// A standard normal draw (Box–Muller) from the test's own generator.
fn normal(rng: &mut TestRng) -> f64 {
    let (u, v) = (rng.uniform(1e-300, 1.0), rng.uniform(0.0, 1.0));
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

#[test]
fn order_statistic_intervals_cover_the_true_quantile_95_percent_of_the_time() {
    // Normal and log-normal (skewed) samples of 100 and 400; the true quantiles are known.
    let z = |q: f64| -> f64 {
        match q {
            0.05 => -1.6448536269514722,
            0.5 => 0.0,
            _ => 1.6448536269514722,
        }
    };
    let trials = 3000;
    let mut rng = TestRng(17);
    for n in [100u64, 400] {
        for q in [0.05, 0.5, 0.95] {
            let (r, s) = quantile_ci_ranks(n, q);
            let (r, s) = (r.unwrap(), s.unwrap());
            // The exact coverage of [X(r), X(s)]: P(r <= B <= s - 1), B ~ Binomial(n, q).
            let exact = binom_cdf(s as i64 - 1, n, q) - binom_cdf(r as i64 - 1, n, q);
            assert!(exact >= 0.95, "n {n} q {q}: coverage {exact} below 95 %");
            // Equal tails: neither side may be widened by one rank and keep its tail under 2.5 %.
            assert!(
                binom_cdf(r as i64, n, q) > 0.025,
                "n {n} q {q}: lower rank too low"
            );
            assert!(
                1.0 - binom_cdf(s as i64 - 2, n, q) > 0.025,
                "n {n} q {q}: upper too high"
            );
            for skewed in [false, true] {
                let truth = if skewed { z(q).exp() } else { z(q) };
                let mut hits = 0;
                for _ in 0..trials {
                    let mut x: Vec<f64> = (0..n)
                        .map(|_| {
                            let v = normal(&mut rng);
                            if skewed { v.exp() } else { v }
                        })
                        .collect();
                    x.sort_by(f64::total_cmp);
                    if x[r as usize - 1] <= truth && truth <= x[s as usize - 1] {
                        hits += 1;
                    }
                }
                let got = hits as f64 / trials as f64;
                let sigma = (exact * (1.0 - exact) / trials as f64).sqrt();
                assert!(
                    (got - exact).abs() < 4.0 * sigma,
                    "n {n} q {q} skewed {skewed}: covered {got}, expected {exact} ± {sigma}"
                );
            }
        }
    }
    // Too few samples bound no side of an extreme quantile: 20 samples cannot bound p05 from below.
    assert_eq!(quantile_ci_ranks(20, 0.05).0, None);
}

const BUDGETED: &str = r#"name = "budget"
seed = 9
samples = 300
[[scenario]]
maneuver = "nmc"
size_km = 5
impulses = 16
altitude_km = 500
dv_budget_mps = [0.9, 1.1]
[scenario.dispersion]
initial_position_m = 10.0
nav_position_m = 5.0
burn_magnitude = 0.01
"#;

#[test]
fn budgets_are_held_against_the_same_runs_and_the_summary_gives_their_intervals() {
    // A list of budgets is evaluated on one set of runs, not flown again for each: the dataset of
    // [0.9, 1.1] is the dataset without a budget, and each budget's share over it and its
    // Clopper–Pearson interval come from those runs.
    let m = manifest(BUDGETED);
    let plain = manifest(&BUDGETED.replace("dv_budget_mps = [0.9, 1.1]\n", ""));
    assert_eq!(m.run_count(), plain.run_count());
    let (out, bare) = (tmpdir("budget"), tmpdir("budget-none"));
    run_into(&m, &out, 2, Shard::WHOLE, false);
    run_into(&plain, &bare, 2, Shard::WHOLE, false);
    let runs = Dataset::new(&out).read_runs().unwrap();
    let dv = column_f64(&runs, "dv_total_mps");
    assert_eq!(
        dv,
        column_f64(&Dataset::new(&bare).read_runs().unwrap(), "dv_total_mps")
    );
    let summary = rpod_analysis::table::read_parquet(&out.join("summary.parquet")).unwrap();
    let budgets = rpod_analysis::table::read_parquet(&out.join("budgets.parquet")).unwrap();
    assert_eq!(summary.height(), 1);
    assert_eq!(budgets.height(), 2);
    // With several budgets the summary's own share is null: budgets.parquet holds each.
    assert!(
        summary
            .column("p_over_budget")
            .unwrap()
            .f64()
            .unwrap()
            .get(0)
            .is_none()
    );
    let col = |c: &str| column_f64(&budgets, c);
    let mut x: Vec<f64> = dv.clone();
    for (i, budget) in [0.9, 1.1].into_iter().enumerate() {
        assert_eq!(col("dv_budget_mps")[i], budget);
        let k = x.iter().filter(|v| **v > budget).count() as u64;
        assert!(
            k > 10 && k < 290,
            "budget {budget}: {k} over, a test that could not fail"
        );
        assert_close(
            col("p_over_budget")[i],
            k as f64 / 300.0,
            1e-15,
            "p_over_budget",
        );
        let (lo, hi) = clopper_pearson(k, 300).unwrap();
        assert_close(col("p_over_budget_ci95_low")[i], lo, 1e-15, "CP low");
        assert_close(col("p_over_budget_ci95_high")[i], hi, 1e-15, "CP high");
    }
    x.sort_by(f64::total_cmp);
    let scol = |c: &str| column_f64(&summary, c);
    for (q, name) in [(0.05, "dv_p05"), (0.5, "dv_p50"), (0.95, "dv_p95")] {
        let (r, s) = quantile_ci_ranks(300, q);
        let (lo, hi) = (x[r.unwrap() as usize - 1], x[s.unwrap() as usize - 1]);
        assert_eq!(scol(&format!("{name}_ci95_low_mps"))[0], lo, "{name} low");
        assert_eq!(scol(&format!("{name}_ci95_high_mps"))[0], hi, "{name} high");
        let p = scol(&format!("{name}_mps"))[0];
        assert!(lo <= p && p <= hi, "{name} = {p} within [{lo}, {hi}]");
    }
    // One budget: the summary's own columns hold it.
    let one = manifest(&BUDGETED.replace("[0.9, 1.1]", "1.1"));
    let single = tmpdir("budget-one");
    run_into(&one, &single, 2, Shard::WHOLE, false);
    let s1 = rpod_analysis::table::read_parquet(&single.join("summary.parquet")).unwrap();
    assert_eq!(column_f64(&s1, "p_over_budget")[0], col("p_over_budget")[1]);
    // A list of one budget is that budget.
    let listed = manifest(&BUDGETED.replace("[0.9, 1.1]", "[1.1]"));
    let cells = rpod_analysis::summary::cells_frame(&listed).unwrap();
    assert_eq!(column_f64(&cells, "dv_budget_mps"), vec![1.1]);
    for d in [out, bare, single] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn large_cells_are_summarized_in_passes_to_the_same_numbers() {
    // The passes that keep a large cell's memory flat (a histogram, then the wanted bins' values)
    // must give every statistic the one-pass, all-in-memory summary gives: forced here on small cells
    // by saying they are large. Skewed dispersed cells, a cell of one value repeated (every sample in
    // one bin), and failed runs among ok ones.
    let m = manifest(
        r#"name = "passes"
seed = 9
samples = 3000
[[scenario]]
maneuver = "nmc"
size_km = [1, 100, 1000]
impulses = 4
altitude_km = { dist = "uniform", low = 300.0, high = 1200.0 }
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = 0.0067
nav_position_m = 5.0
[[scenario]]
maneuver = "forced-circle"
size_km = 10
impulses = 8
altitude_km = 500
"#,
    );
    let out = tmpdir("passes");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let ds = Dataset::new(&out);
    let chunks: Vec<u64> = ds.present_chunks().unwrap().into_iter().collect();
    let budget = |_| vec![20.0];
    let small = rpod_analysis::cellstats::cell_stats(&ds, &chunks, budget, |_| 3000).unwrap();
    let large = rpod_analysis::cellstats::cell_stats(&ds, &chunks, budget, |_| u64::MAX).unwrap();
    assert_eq!(small.height(), 4);
    assert_eq!(small.get_column_names(), large.get_column_names());
    let n_failed = small.column("n_failed").unwrap().u64().unwrap().clone();
    assert!(
        n_failed.get(2).unwrap() > 0,
        "the 1000 km cell dips below the surface"
    );
    for c in small.columns() {
        let other = large.column(c.name()).unwrap();
        assert!(
            c.as_materialized_series()
                .equals_missing(other.as_materialized_series()),
            "{}: {c:?} vs {other:?}",
            c.name()
        );
    }
    // The repeated value's quantiles are that value.
    let p95 = column_f64(&large, "dv_p95_mps");
    let min = column_f64(&large, "dv_min_mps");
    assert_eq!(p95[3], min[3]);
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn the_first_hour_s_sign_off_manifest_plots_and_prints_its_sign_off_numbers() {
    // experiments/signoff.toml is the manifest of the first-hour review (a truth grid, a drawn
    // argument of latitude, the realistic preset, four budgets): as many runs as without the
    // budgets, every figure written under a name of at most 150 characters and listed in
    // plots/index.md, and the summary's p95 upper bound and each budget's interval printed.
    let top = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(top.join("experiments/signoff.toml"))
        .unwrap()
        .replace("samples = 1000", "samples = 120");
    let m = manifest(&text);
    let without = manifest(&text.replace("dv_budget_mps = [1.0, 1.5, 2.0, 3.0]\n", ""));
    assert_eq!(m.run_count(), without.run_count());
    assert_eq!(m.run_count(), 240, "two truths x 120 samples");
    let out = tmpdir("signoff");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let ds = Dataset::new(&out);
    let summary = rpod_analysis::summary::summary_frame(&m, &ds).unwrap();
    let files = rpod_analysis::plot::plot_dataset(&m, &ds, &summary, &[])
        .unwrap()
        .files;
    assert!(files.len() >= 4, "{files:?}");
    // The two truths' Figure 2s are named by what sets them apart, and no figure is named both
    // with and without a suffix.
    let stems: Vec<String> = files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
        .map(|f| f.file_stem().unwrap().to_string_lossy().to_string())
        .collect();
    for name in ["fig2-dv-vs-size-two-body-truth", "fig2-dv-vs-size-j2-truth"] {
        assert!(stems.iter().any(|s| s == name), "{name} in {stems:?}");
    }
    for a in &stems {
        let longer = stems.iter().find(|b| b.starts_with(&format!("{a}-")));
        assert!(longer.is_none(), "{a} beside {longer:?}");
    }
    let index = std::fs::read_to_string(out.join("plots/index.md")).unwrap();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        assert!(name.len() <= 150, "{name}: {} characters", name.len());
        assert!(
            std::fs::metadata(f).unwrap().len() > 1000,
            "{name} rendered"
        );
        if name.ends_with(".png") {
            let line = index
                .lines()
                .find(|l| l.contains(&format!("`{name}`")))
                .unwrap_or_else(|| panic!("{name} in plots/index.md"));
            assert!(
                !line.trim_end().ends_with(':'),
                "{name} is described: {line}"
            );
        }
    }
    // The Monte Carlo figures' panels, a cell each, say what sets their cells apart (the truth).
    for name in ["dv-histograms.svg", "mc-convergence.svg"] {
        let svg = std::fs::read_to_string(out.join("plots").join(name)).unwrap();
        let mut titles: Vec<&str> = svg.lines().filter(|l| l.starts_with("cell ")).collect();
        assert_eq!(titles.len(), 2, "{name}: {titles:?}");
        titles.dedup();
        assert_eq!(titles.len(), 2, "{name}'s panels read alike: {titles:?}");
    }
    let table = rpod_analysis::summary::table_text(&summary);
    assert!(table.contains("dv_p95_ci95_high_mps"), "{table}");
    let budgets = rpod_analysis::table::read_parquet(&out.join("budgets.parquet")).unwrap();
    assert_eq!(budgets.height(), 2 * 4, "cells x budgets");
    let p = column_f64(&budgets, "p_over_budget");
    let (lo, hi) = (
        column_f64(&budgets, "p_over_budget_ci95_low"),
        column_f64(&budgets, "p_over_budget_ci95_high"),
    );
    for i in 0..8 {
        assert!(
            lo[i] <= p[i] && p[i] <= hi[i],
            "row {i}: {} in [{}, {}]",
            p[i],
            lo[i],
            hi[i]
        );
    }
    // A larger budget is exceeded no more often, on the same runs.
    for c in 0..2 {
        for k in 1..4 {
            assert!(p[4 * c + k] <= p[4 * c + k - 1]);
        }
    }
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn every_line_summarize_and_check_print_is_its_own() {
    // The default and the fidelity experiments: no two lines of `rpod summarize`, `rpod check` or
    // `rpod regress` read alike (a label that drops what tells cells or fits apart makes two).
    let top = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for name in ["paper", "fidelity"] {
        let m =
            rpod_engine::manifest::Manifest::load(&top.join(format!("experiments/{name}.toml")))
                .unwrap();
        let out = tmpdir(&format!("unique-{name}"));
        run_into(&m, &out, 2, Shard::WHOLE, false);
        let ds = Dataset::new(&out);
        let (summary, trends, _) = rpod_analysis::finalize(&m, &ds).unwrap();
        let cells = rpod_analysis::summary::cells_frame(&m).unwrap();
        // A candidate whose every cell costs 5 % more: regress names every cell in a line of its own.
        let mut dearer = summary.clone();
        let mean = summary.column("dv_mean_mps").unwrap() * 1.05;
        dearer.with_column(mean).unwrap();
        let tol = rpod_analysis::regress::Tolerances::default();
        let moved = rpod_analysis::regress::compare(
            &(summary.clone(), trends.clone()),
            &(dearer, trends.clone()),
            &tol,
        )
        .unwrap();
        // (a cell of no Δv, or none flown, cannot move).
        assert!(
            10 * moved.findings.len() >= 9 * summary.height(),
            "{} findings over {} cells",
            moved.findings.len(),
            summary.height()
        );
        for (what, text) in [
            (
                "summarize",
                rpod_analysis::summary::table_text(&summary)
                    + &rpod_analysis::trends::trends_text(&trends),
            ),
            ("check", rpod_analysis::summary::cells_text(&m, &cells)),
            ("regress", rpod_analysis::regress::report(&moved, &tol)),
        ] {
            let mut seen = std::collections::HashSet::new();
            for line in text.lines().filter(|l| !l.trim().is_empty()) {
                assert!(seen.insert(line), "{name} {what}: the line {line:?} twice");
            }
        }
        let _ = std::fs::remove_dir_all(out);
    }
}
