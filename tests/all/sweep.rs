//! The sweep engine: bit-for-bit determinism across threads, shards and resumes, failed runs recorded,
//! replays, recorded burns, the part writer against polars' own, and the committed baseline.

use crate::common::mean_std;
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::record::{RunIds, Status};
use rpod_engine::sweep::{self, RunOptions, Shard};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpod-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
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

/// The rows of `df` whose integer column `name` holds `value`, in their order.
pub fn rows_where(df: &DataFrame, name: &str, value: u64) -> DataFrame {
    let c = df.column(name).unwrap().cast(&DataType::UInt64).unwrap();
    let mask: BooleanChunked = c.u64().unwrap().iter().map(|v| v == Some(value)).collect();
    df.filter(&mask).unwrap()
}

pub fn column_f64(df: &DataFrame, name: &str) -> Vec<f64> {
    df.column(name)
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect()
}

/// A text column without nulls, as strings.
pub fn column_strings(df: &DataFrame, name: &str) -> Vec<String> {
    df.column(name)
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap().to_string())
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
    let cell2: Vec<f64> = rows_where(&runs, "cell", 2)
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
    let summary = rpod_engine::dataset::read_parquet(&out.join("summary.parquet"), None).unwrap();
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
        let row = rows_where(&df, "run", run);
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
    let groups = rpod_engine::schema::Groups {
        lists,
        ..rpod_engine::schema::groups_of(m)
    };
    ds.write_part(
        0,
        &records,
        groups,
        rpod_engine::manifest::Compression::Snappy,
        &m.fingerprint(),
    )
    .unwrap();
    let reference = dir.join("reference.parquet");
    rpod_engine::dataset::write_frame(
        &reference,
        &mut rpod_engine::dataset::runs_frame(&records, groups).unwrap(),
    )
    .unwrap();
    let read = |p: &Path| rpod_engine::dataset::read_parquet(p, None).unwrap();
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
    // data/baselines/paper holds the default experiment as this engine wrote it (its manifest says
    // which version; `committed_baselines_stand_for_their_manifests_and_this_engine` holds it to
    // both). Every value must come out the same, bit for bit: a change that moves a bit of it is a
    // defect, or is made on purpose with the baseline refreshed (docs/fast-paths.md, rule 7). Earlier
    // baselines held the 478 cells of engine 0.2.0, which today's 982 reproduced bit for bit.
    let top = Path::new(env!("CARGO_MANIFEST_DIR"));
    let m = Manifest::load(&top.join("experiments/paper.toml")).unwrap();
    let out = tmpdir("paper-baseline");
    run_into(&m, &out, 2, Shard::WHOLE, false);
    let baseline = top.join("data/baselines/paper");
    let read = |dir: &Path, file: &str| {
        rpod_analysis::table::read_parquet(&dir.join(file)).unwrap_or_else(|e| panic!("{e}"))
    };
    for file in ["runs/part-000000.parquet", "summary.parquet"] {
        same_columns(&read(&out, file), &read(&baseline, file), &[], file);
    }
    let stored = Dataset::new(&baseline).stored_manifest().unwrap().unwrap();
    assert_eq!(stored.0.name, m.name, "the baseline is of paper.toml");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn committed_baselines_stand_for_their_manifests_and_this_engine() {
    // A committed baseline records the manifest and the engine version it came from; it is stale
    // (and its regression tests would run short or not at all) when either no longer matches, or its
    // summary lacks a column regress's tests read.
    let top = Path::new(env!("CARGO_MANIFEST_DIR"));
    let load = |name: &str| Manifest::load(&top.join(format!("experiments/{name}.toml"))).unwrap();
    for name in ["nightly", "paper"] {
        let problems = rpod_analysis::regress::baseline_problems(
            &top.join(format!("data/baselines/{name}")),
            &load(name),
        )
        .unwrap();
        assert!(problems.is_empty(), "data/baselines/{name}: {problems:?}");
    }
    // Fed a baseline of another engine version, and one of another manifest: both caught.
    let copy = tmpdir("stale-baseline");
    std::fs::create_dir_all(&copy).unwrap();
    for f in ["manifest.toml", "summary.parquet"] {
        std::fs::copy(top.join("data/baselines/nightly").join(f), copy.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(copy.join("manifest.toml")).unwrap();
    let old = text.replace(
        &format!("version = \"{}\"", rpod_engine::VERSION),
        "version = \"0.0.1\"",
    );
    std::fs::write(copy.join("manifest.toml"), old).unwrap();
    let p = rpod_analysis::regress::baseline_problems(&copy, &load("nightly")).unwrap();
    assert!(
        p.iter().any(|x| x.contains("engine 0.0.1")),
        "another version: {p:?}"
    );
    let p = rpod_analysis::regress::baseline_problems(&copy, &load("paper")).unwrap();
    assert!(
        p.iter().any(|x| x.contains("manifest is not")) && p.iter().any(|x| x.contains("cells")),
        "another manifest: {p:?}"
    );
    let _ = std::fs::remove_dir_all(copy);
}
