//! Summaries, trends, regression tests and figures, against independent computations and known truths.

use crate::common::mean_std;
use crate::sweep::{column_f64, manifest, run_into, tmpdir};
use polars::prelude::*;
use rpod_analysis::regress::{self, Tolerances};
use rpod_analysis::trends::trends;
use rpod_engine::dataset::Dataset;
use rpod_engine::sweep::Shard;

const SMALL: &str = r#"
name = "small"
seed = SEED
samples = 300
[[scenario]]
maneuver = ["nmc", "forced-circle"]
size_km = [1, 10, 100]
impulses = [4, 16]
altitude_km = ALT
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = BURN
burn_pointing_deg = 0.5
nav_position_m = 5.0
nav_velocity_mps = 0.005
"#;

fn small(seed: u64, alt: f64, burn: f64, tag: &str) -> std::path::PathBuf {
    let text = SMALL
        .replace("SEED", &seed.to_string())
        .replace("ALT", &format!("{alt:?}"))
        .replace("BURN", &format!("{burn:?}"));
    let out = tmpdir(&format!("small-{tag}-{seed}"));
    run_into(&manifest(&text), &out, 2, Shard::WHOLE, false);
    out
}

#[test]
fn regress_false_alarm_rate_is_within_alpha_and_real_changes_are_found() {
    let tol = Tolerances::default();
    let pairs = 20;
    let mut alarms = 0;
    let mut tests = 0;
    let mut dirs = Vec::new();
    for k in 0..pairs {
        let a = small(1000 + 2 * k, 2000.0, 0.0067, "fa");
        let b = small(1001 + 2 * k, 2000.0, 0.0067, "fa");
        let o = regress::compare(
            &regress::load(&a).unwrap(),
            &regress::load(&b).unwrap(),
            &tol,
        )
        .unwrap();
        tests = o.tests;
        if !o.findings.is_empty() {
            alarms += 1;
        }
        dirs.extend([a, b]);
    }
    // With a family-wise alpha of 0.01 the expected number of alarms in 20 pairs is 0.2; P(>= 2) < 2 %.
    eprintln!("false alarms: {alarms} of {pairs} seed pairs ({tests} tests a pair)");
    assert!(alarms <= 1, "{alarms} false alarms in {pairs} seed pairs");
    let base = dirs[0].clone();
    let tripled = small(7, 2000.0, 3.0 * 0.0067, "burn");
    let o = regress::compare(
        &regress::load(&base).unwrap(),
        &regress::load(&tripled).unwrap(),
        &tol,
    )
    .unwrap();
    assert!(
        o.findings.iter().any(|f| f.metric == "dv_spread_mps"),
        "tripled burn error found: {:?}",
        o.findings
    );
    // The tail moves with it: the 95th percentile's test, from its order-statistic intervals.
    assert!(
        o.findings.iter().any(|f| f.metric == "dv_p95_mps"),
        "tripled burn error moves the 95th percentile: {:?}",
        o.findings
    );
    let shifted = small(7, 2100.0, 0.0067, "alt");
    let o = regress::compare(
        &regress::load(&base).unwrap(),
        &regress::load(&shifted).unwrap(),
        &tol,
    )
    .unwrap();
    assert!(
        o.findings.iter().any(|f| f.metric == "dv_mean_mps"),
        "altitude shift found: {:?}",
        o.findings
    );
    for d in dirs.into_iter().chain([tripled, shifted]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn regress_exit_status_through_the_command_line() {
    let a = small(1, 2000.0, 0.0067, "cli");
    let b = small(2, 2000.0, 0.0201, "cli");
    let bin = env!("CARGO_BIN_EXE_rpod");
    let run = |x: &std::path::Path, y: &std::path::Path| {
        std::process::Command::new(bin)
            .arg("regress")
            .arg(x)
            .arg(y)
            .output()
            .unwrap()
    };
    let same = run(&a, &a);
    assert_eq!(
        same.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&same.stdout)
    );
    assert!(String::from_utf8_lossy(&same.stdout).contains("consistent"));
    let moved = run(&a, &b);
    assert_eq!(moved.status.code(), Some(1));
    let text = String::from_utf8_lossy(&moved.stdout);
    assert!(
        text.contains("regression") && text.contains("dv_spread_mps") && text.contains("p (Holm)"),
        "{text}"
    );
    let missing = run(&a, std::path::Path::new("/nonexistent/rpod"));
    assert_eq!(missing.status.code(), Some(2));
    // `rpod report B --baseline A` exits as `rpod regress A B`, each moved cell of its findings
    // marked in the page's table (tests/report checks the rest in a browser).
    let report = |x: &std::path::Path, y: &std::path::Path| {
        let o = std::process::Command::new(bin)
            .arg("report")
            .arg(y)
            .arg("--baseline")
            .arg(x)
            .output()
            .unwrap();
        let page = std::fs::read_to_string(y.join("report.html")).unwrap();
        let cells = page.split("id=\"t-cells-data\">").nth(1).unwrap();
        let cells = cells.split("</script>").next().unwrap().to_string();
        (o.status.code(), page, cells)
    };
    let (code, page, cells) = report(&a, &a);
    assert_eq!(code, Some(0));
    assert!(page.contains("class=\"verdict pass\"") && cells.ends_with("\"marked\":{}}"));
    let (code, page, cells) = report(&a, &b);
    assert_eq!(code, Some(1));
    let marked: std::collections::BTreeSet<String> = text
        .lines()
        .filter_map(|l| {
            l.strip_prefix("cell ")?
                .split_once(' ')
                .map(|(c, _)| format!("\"{c}\":"))
        })
        .collect();
    assert!(!marked.is_empty() && page.contains("class=\"verdict fail\""));
    let listed = cells.rsplit("\"marked\":{").next().unwrap();
    assert_eq!(listed.matches("\":").count(), marked.len(), "{listed}");
    for m in &marked {
        assert!(listed.contains(m), "cell {m} marked in the report");
    }
    let paper = tmpdir("cli-paper");
    run_into(
        &manifest(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/experiments/paper.toml"
            ))
            .unwrap(),
        ),
        &paper,
        2,
        Shard::WHOLE,
        false,
    );
    let grids = run(&a, &paper);
    assert_eq!(
        grids.status.code(),
        Some(2),
        "different grids are bad input"
    );
    for d in [a, b, paper] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A summary of cells `rows` (maneuver, size, burns, mean Δv as mean and mismatch), every other
/// column of the summary's schema null.
fn frame(rows: &[(&str, f64, u32, f64)]) -> DataFrame {
    let n = rows.len();
    let given = df!(
        "maneuver" => rows.iter().map(|r| r.0).collect::<Vec<_>>(),
        "size_km" => rows.iter().map(|r| r.1).collect::<Vec<_>>(),
        "impulses" => rows.iter().map(|r| r.2).collect::<Vec<_>>(),
        "altitude_km" => rows.iter().map(|_| 500.0).collect::<Vec<_>>(),
        "dv_mean_mps" => rows.iter().map(|r| r.3).collect::<Vec<_>>(),
        "dv_mismatch_mean_mps" => rows.iter().map(|r| r.3).collect::<Vec<_>>(),
    )
    .unwrap();
    let columns = rpod_engine::schema::summary_columns(Default::default())
        .into_iter()
        .map(|c| match given.column(c.name) {
            Ok(col) => col.clone(),
            Err(_) => Column::full_null(c.name.into(), n, &DataType::Float64),
        })
        .collect();
    DataFrame::new(n, columns).unwrap()
}

#[test]
fn power_laws_and_crossovers_of_known_curves() {
    // NMC Δv = s^2 / 500 and circle Δv = 2 s: the circle is cheaper above s = 1000 km.
    let sizes = [100.0, 300.0, 900.0, 1100.0, 3000.0];
    let mut rows = vec![];
    for s in sizes {
        rows.push(("nmc", s, 8, s * s / 500.0));
        rows.push(("forced-circle", s, 8, 2.0 * s));
    }
    let t = trends(&frame(&rows)).unwrap();
    let nmc = t
        .iter()
        .find(|x| x.kind == "power-law" && x.maneuver == "nmc" && x.metric == "dv_mean_mps")
        .unwrap();
    assert!((nmc.exponent - 2.0).abs() < 1e-12 && nmc.exponent_ci95 < 1e-9);
    assert!((nmc.coefficient_mps - 1.0 / 500.0).abs() < 1e-12);
    let circle = t
        .iter()
        .find(|x| {
            x.kind == "power-law" && x.maneuver == "forced-circle" && x.metric == "dv_mean_mps"
        })
        .unwrap();
    assert!((circle.exponent - 1.0).abs() < 1e-12 && (circle.coefficient_mps - 2.0).abs() < 1e-12);
    let cross = t.iter().find(|x| x.kind == "crossover").unwrap();
    // ln(ratio) = ln(1000/s) is linear in ln s, so log-log interpolation is exact.
    assert!(
        (cross.crossover_size_km.unwrap() - 1000.0).abs() < 1e-9,
        "{:?}",
        cross.crossover_size_km
    );
    // Noisy data: the interval of the exponent covers the truth and shrinks with more points.
    let noisy: Vec<_> = (0..40)
        .map(|i| {
            let s = 10f64.powf(i as f64 / 13.0);
            (
                "nmc",
                s,
                4,
                0.003 * s.powi(2) * (1.0 + 0.05 * ((i * 7919) % 13) as f64 / 13.0 - 0.025),
            )
        })
        .collect();
    let t = trends(&frame(&noisy)).unwrap();
    let f = t.iter().find(|x| x.metric == "dv_mean_mps").unwrap();
    assert!((f.exponent - 2.0).abs() < f.exponent_ci95 + 1e-3 && f.exponent_ci95 < 0.01);
}

#[test]
fn summary_statistics_equal_an_independent_computation_from_the_runs() {
    let dir = small(3, 2000.0, 0.0067, "summary");
    let ds = Dataset::new(&dir);
    let runs = ds.read_runs().unwrap();
    let summary = rpod_analysis::table::read_parquet(&ds.summary_path()).unwrap();
    let cells: Vec<u32> = runs
        .column("cell")
        .unwrap()
        .u32()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let dv = column_f64(&runs, "dv_total_mps");
    let mean = summary
        .column("dv_mean_mps")
        .unwrap()
        .f64()
        .unwrap()
        .clone();
    let std = summary.column("dv_std_mps").unwrap().f64().unwrap().clone();
    let p95 = summary.column("dv_p95_mps").unwrap().f64().unwrap().clone();
    let ci = summary
        .column("dv_mean_ci95_mps")
        .unwrap()
        .f64()
        .unwrap()
        .clone();
    for c in 0..summary.height() {
        let mut x: Vec<f64> = cells
            .iter()
            .zip(&dv)
            .filter(|(k, _)| **k == c as u32)
            .map(|(_, v)| *v)
            .collect();
        let n = x.len() as f64;
        let (m, s) = mean_std(&x);
        x.sort_by(f64::total_cmp);
        let pos = 0.95 * (n - 1.0);
        let q = x[pos.floor() as usize]
            + (x[pos.ceil() as usize] - x[pos.floor() as usize]) * pos.fract();
        assert!((mean.get(c).unwrap() - m).abs() <= 1e-12 * m.abs());
        assert!((std.get(c).unwrap() - s).abs() <= 1e-9 * s);
        assert!((p95.get(c).unwrap() - q).abs() <= 1e-12 * q.abs());
        // Student t, 299 degrees of freedom: t_0.975 = 1.967929 (tables).
        assert!((ci.get(c).unwrap() - 1.967929 * s / n.sqrt()).abs() <= 1e-5 * s / n.sqrt());
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn figures_are_written_as_png_and_svg() {
    let dir = small(4, 2000.0, 0.0067, "plot");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rpod"))
        .arg("plot")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in [
        "fig2-dv-vs-size",
        "mc-bands",
        "dv-histograms",
        "mc-convergence",
        "mismatch-power-law",
    ] {
        let png = std::fs::read(dir.join("plots").join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is a PNG");
        let svg = std::fs::read_to_string(dir.join("plots").join(format!("{stem}.svg"))).unwrap();
        let axis = match stem {
            "dv-histograms" => "runs",
            "mc-convergence" => "mean total Δv (m/s)",
            _ => "size (km)",
        };
        assert!(
            svg.contains("<svg") && svg.contains(axis),
            "{stem}.svg has its axis label"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn figures_of_groups_with_many_keys_get_names_a_file_system_takes() {
    // Two groups told apart by a dozen dispersion keys: the name that spells them all out is longer
    // than the 255 bytes a file name may have, and plotting once stopped at it.
    let text = r#"
name = "long-names"
seed = 3
samples = 4
[[scenario]]
maneuver = "intercept-cw"
start_km = [0.0, -10.0, 0.0]
span_s = 3600
impulses = [2, 4]
altitude_km = 400
inclination_deg = 51.6
[[scenario]]
maneuver = "intercept-cw"
start_km = [0.0, -10.0, 0.0]
span_s = 3600
impulses = [2, 4]
altitude_km = 400
inclination_deg = 51.6
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
burn_magnitude = 0.0067
burn_magnitude_fixed_mps = 0.001
burn_pointing_deg = 0.5
burn_pointing_fixed_mps = 0.001
nav_position_m = 5.0
nav_velocity_mps = 0.005
"#;
    let dir = tmpdir("long-names");
    run_into(&manifest(text), &dir, 2, Shard::WHOLE, false);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rpod"))
        .arg("plot")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names: Vec<String> = std::fs::read_dir(dir.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    let intercepts: Vec<&String> = names.iter().filter(|n| n.starts_with("fig4-")).collect();
    // Each group's PNG and SVG, and the two groups apart.
    assert_eq!(intercepts.len(), 4, "{names:?}");
    assert!(names.iter().all(|n| n.len() <= 255), "{names:?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_clear_legend_takes_a_corner_free_of_points_or_rises_above_them() {
    use rpod_analysis::plot::{Corner, Legend, Line, Panel, TEXT_PX, legend_place};
    let line = |label: &str, points: Vec<(f64, f64)>| Line {
        label: Some(label.into()),
        points,
        ..Default::default()
    };
    // Shares against size as the abort figure draws them: one curve at 1 at the smallest size, the
    // rest at 0 from the second size on, so that the upper left and both lower corners hold points.
    let mut p = Panel {
        log_x: true,
        legend: Legend::Clear,
        ..Default::default()
    };
    p.lines.push(line(
        "nmc, 8 burns, cross-track 500 m at 90°, dispersed, j2",
        vec![(1.0, 1.0), (3.2, 0.0), (10.0, 0.0), (100.0, 0.0)],
    ));
    for k in 0..6 {
        let label = format!("forced-circle, {k} burns, dispersed, two-body");
        p.lines.push(line(
            &label,
            vec![(1.0, 0.05 * f64::from(k)), (3.2, 0.0), (100.0, 0.0)],
        ));
    }
    let (corner, top) = legend_place(&p, (560, 420));
    assert_eq!(corner, Corner::UpperRight);
    assert!(top < 1.1, "the range raised to {top} with a corner free");
    // Points in all four corners: the legend at the upper left, and the range raised so that its
    // rows (at least a line of the legend's text each) lie above the highest point.
    let mut q = Panel {
        legend: Legend::Clear,
        ..Default::default()
    };
    q.lines.push(line(
        "corners",
        vec![(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0)],
    ));
    q.lines.push(line("middle", vec![(0.5, 0.5)]));
    let (corner, top) = legend_place(&q, (560, 420));
    assert_eq!(corner, Corner::UpperLeft);
    let plot_px = 420.0 - 92.0;
    let clear_px = (top - 1.0) / (top - (-0.04)) * plot_px;
    assert!(
        clear_px >= 2.0 * f64::from(TEXT_PX[2]),
        "{clear_px} px above the highest point for two rows"
    );
}

#[test]
fn tick_labels_tell_a_narrow_axis_s_ticks_apart() {
    // A running mean converging on 168.3 m/s: ticks 0.05 apart must not all read "168".
    use rpod_analysis::plot::label_value;
    let ticks: Vec<String> = (0..5)
        .map(|k| label_value(168.2 + 0.05 * f64::from(k), false, 0.25))
        .collect();
    let mut unique = ticks.clone();
    unique.dedup();
    assert_eq!(unique.len(), 5, "{ticks:?}");
    // The same on a log axis: a mismatch between 1.19 and 1.32 m/s (a tenth of a decade) must not
    // read "1.3, 1.3, 1.2, 1.2".
    let (lo, hi) = (1.19f64.log10(), 1.32f64.log10());
    let ticks: Vec<String> = (0..5)
        .map(|k| label_value(lo + (hi - lo) * f64::from(k) / 4.0, true, hi - lo))
        .collect();
    let mut unique = ticks.clone();
    unique.dedup();
    assert_eq!(unique.len(), 5, "{ticks:?}");
    // A wide axis keeps its short labels; a log axis labels the value, not its logarithm.
    assert_eq!(label_value(150.0, false, 300.0), "150");
    assert_eq!(label_value(2.0, true, 3.0), "100");
    assert_eq!(label_value(0.0, false, 10.0), "0");
}

#[test]
fn a_decimal_point_sits_on_the_digits_baseline() {
    // plotters' built-in font cuts each glyph's offset to a whole pixel: at the sizes figures once
    // used (13 px) the point of "1.5" rose a pixel above the digits and the first-hour review read
    // "1·5". Every size a figure draws text at (titles fit to any even size from 10 up) keeps it down.
    use rpod_analysis::plot::{TEXT_PX, text_bitmap};
    let bottom = |t: &str, px: u32| {
        text_bitmap(t, px)
            .iter()
            .rposition(|r| r.iter().any(|&c| c > 96))
            .unwrap()
    };
    for px in TEXT_PX.into_iter().chain((10..=22).step_by(2)) {
        assert_eq!(bottom(".", px), bottom("1", px), "at {px} px");
        assert_eq!(bottom("1.5", px), bottom("15", px), "at {px} px");
    }
}
