//! Watched sweeps as users meet them: every safety parameter reaching the flight, the summary's
//! shares equal to the runs' flags with their Clopper–Pearson intervals, a stopping rule on a share
//! that stops where its recomputed interval says, bit for bit on any thread count and as shards.

use crate::sweep::{manifest, part_bytes, run_into, tmpdir};
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::stats::clopper_pearson;
use rpod_engine::sweep::Shard;

/// NMCs of 250 m in CW dynamics, dispersed, held out of a sphere of 240 m and an ellipsoid: some
/// runs break them; abort drifts of half a revolution.
const WATCHED: &str = r#"name = "watched"
seed = 77
samples = SAMPLES
[[scenario]]
maneuver = "nmc"
size_km = [0.25, 0.3]
impulses = 8
altitude_km = 500
truth = "cw"
cross_track_km = 0.1
[scenario.safety]
keep_out_m = 240.0
keep_out_ellipsoid_m = [245.0, 480.0, 200.0]
abort_revs = 0.5
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
nav_position_m = 5.0
burn_magnitude = 0.01
"#;

fn bools(df: &DataFrame, name: &str) -> Vec<Option<bool>> {
    df.column(name).unwrap().bool().unwrap().iter().collect()
}

#[test]
fn the_summary_shares_are_the_runs_flags_with_their_clopper_pearson_intervals() {
    let dir = tmpdir("watched-shares");
    run_into(
        &manifest(&WATCHED.replace("SAMPLES", "600")),
        &dir,
        2,
        Shard::WHOLE,
        false,
    );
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
    for (flag, share) in [
        ("keep_out_violation", "p_keep_out_violation"),
        ("ellipsoid_violation", "p_ellipsoid_violation"),
        ("abort_violation", "p_abort_violation"),
    ] {
        let f = bools(&runs, flag);
        for cell in 0..2u32 {
            let of: Vec<bool> = cells
                .iter()
                .zip(&f)
                .filter(|(c, _)| **c == cell)
                .filter_map(|(_, b)| *b)
                .collect();
            let k = of.iter().filter(|b| **b).count() as u64;
            let n = of.len() as u64;
            assert_eq!(n, 600, "{flag}: every run of cell {cell} has the zone");
            let col = |c: &str| summary.column(c).unwrap().f64().unwrap().get(cell as usize);
            assert_eq!(
                col(share),
                Some(k as f64 / n as f64),
                "{share} of cell {cell}"
            );
            let (lo, hi) = clopper_pearson(k, n).unwrap();
            assert_eq!(col(&format!("{share}_ci95_low")), Some(lo));
            assert_eq!(col(&format!("{share}_ci95_high")), Some(hi));
        }
        let any = f.iter().flatten().filter(|b| **b).count();
        assert!(
            any > 0 && any < 1200,
            "{flag}: some runs break the zone, not all ({any})"
        );
    }
    // Each parameter reaches the flight: the rows carry the values, and the cross-track motion
    // moves the chaser out of the orbit's plane.
    let col = |c: &str| runs.column(c).unwrap().f64().unwrap().get(0).unwrap();
    assert_eq!(col("keep_out_m"), 240.0);
    assert_eq!(col("keep_out_ellipsoid_y_m"), 480.0);
    assert_eq!(col("abort_revs"), 0.5);
    assert_eq!(col("cross_track_km"), 0.1);
    let rc: Vec<f64> = runs
        .column("rc_separation_min_m")
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    // min(b, c) = 100 m for the safety ellipse, give or take the dispersions' few metres; without
    // the cross-track motion the chaser would cross the along-track axis (0 m).
    assert!(
        rc.iter().all(|r| (80.0..=120.0).contains(r)),
        "{:?}",
        &rc[..5]
    );
}

#[test]
fn a_rule_on_a_share_stops_where_its_interval_says_bit_for_bit_on_threads_and_shards() {
    let rule = "{ on = \"p_keep_out_violation\", ci95_rel = 0.25, batch = 200, max = 3000 }";
    let m = manifest(&WATCHED.replace("SAMPLES", rule));
    let (one, two, sharded) = (tmpdir("share-1"), tmpdir("share-2"), tmpdir("share-shards"));
    run_into(&m, &one, 1, Shard::WHOLE, false);
    run_into(&m, &two, 2, Shard::WHOLE, false);
    for i in 1..=2 {
        run_into(&m, &sharded, 2, Shard::new(i, 2).unwrap(), false);
    }
    assert!(part_bytes(&one) == part_bytes(&two), "1 vs 2 threads");
    assert!(
        part_bytes(&one) == part_bytes(&sharded),
        "whole vs 2 shards"
    );
    let runs = Dataset::new(&one).read_runs().unwrap();
    let cells: Vec<u32> = runs
        .column("cell")
        .unwrap()
        .u32()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let f = bools(&runs, "keep_out_violation");
    for cell in 0..2u32 {
        let flags: Vec<bool> = cells
            .iter()
            .zip(&f)
            .filter(|(c, _)| **c == cell)
            .filter_map(|(_, b)| *b)
            .collect();
        // Recomputed: the first whole batch from the second on whose interval's half-width is
        // within a quarter of the share.
        let mut want = 3000;
        for n in (400..=3000).step_by(200) {
            let k = flags[..n.min(flags.len())].iter().filter(|b| **b).count() as u64;
            let (lo, hi) = clopper_pearson(k, n as u64).unwrap();
            let p = k as f64 / n as f64;
            if p > 0.0 && 0.5 * (hi - lo) <= 0.25 * p {
                want = n;
                break;
            }
        }
        assert_eq!(
            flags.len(),
            want,
            "cell {cell} stopped at {} runs",
            flags.len()
        );
    }
}

#[test]
fn a_watched_dataset_draws_its_safety_figures_and_replays_a_flight_with_its_drifts() {
    let dir = tmpdir("watched-figures");
    let m = manifest(&WATCHED.replace("SAMPLES", "50"));
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    let ds = Dataset::new(&dir);
    let summary = rpod_analysis::summary::summary_frame(&m, &ds).unwrap();
    let files = rpod_analysis::plot::plot_dataset(&m, &ds, &summary, &[])
        .unwrap()
        .files;
    for stem in ["closest-approach", "abort-violations"] {
        let png = dir.join("plots").join(format!("{stem}.png"));
        assert!(files.contains(&png), "{stem}.png among {files:?}");
        assert!(
            std::fs::metadata(&png).unwrap().len() > 10_000,
            "{stem}.png has content"
        );
    }
    let flights = files.iter().filter(|f| {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        name.starts_with("flight-run-") && name.ends_with(".png")
    });
    assert_eq!(
        flights.count(),
        2,
        "a flight picture for each of the two cells"
    );
    // The trace is the replayed flight: its burns are the replay's, its drifts one a burn.
    let at = m.locate(7);
    let sc = &m.scenarios[at.scenario];
    let (replay, trace) = rpod_engine::sweep::run::trace(sc, &at, 7, m.seed).unwrap();
    assert_eq!(trace.burns.len(), replay.burns.len());
    assert_eq!(trace.drifts.len(), replay.burns.len());
    for (b, p) in replay.burns.iter().zip(&trace.burns) {
        assert_eq!(b.truth.rho_km, *p, "the trace's burns are the flight's");
    }
    let row = rpod_engine::sweep::run::replay(sc, &at, 7, m.seed).unwrap();
    let dv = ds.run_value(7, "dv_total_mps").unwrap().unwrap();
    assert_eq!(
        row.outcome.unwrap().dv_total_kmps * 1e3,
        dv,
        "replay flies the dataset's run"
    );
    let abort = ds.run_value(7, "abort_range_min_m").unwrap().unwrap();
    assert_eq!(row.safety.unwrap().aborts.unwrap().range_km * 1e3, abort);
}

/// Watched, dispersed runs in numerical worlds: NMCs of 250 to 300 m about targets 400 to 800 km up
/// (J2, and every far term), straight-line approaches into a keep-out sphere (J2 and drag), and NMCs
/// of up to 700 km about targets 200 to 500 km up, some of whose coasts and drifts meet the Earth.
const WATCHED_LANES: &str = r#"name = "watched-lanes"
seed = 78
samples = 24
[[scenario]]
maneuver = "nmc"
size_km = { dist = "uniform", low = 0.25, high = 0.3 }
impulses = { choice = [4, 8] }
altitude_km = { dist = "uniform", low = 400.0, high = 800.0 }
inclination_deg = { dist = "uniform", low = 0.0, high = 98.0 }
cross_track_km = 0.1
truth = ["j2", "zonal+drag+sun+moon+srp"]
epoch = "2031-03-20T12:00:00"
ballistic_chaser_m2_kg = 0.02
srp_chaser_m2_kg = 0.02
srp_target_m2_kg = 0.01
[scenario.safety]
keep_out_m = 240.0
keep_out_ellipsoid_m = [245.0, 480.0, 200.0]
abort_revs = 0.5
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
burn_magnitude = 0.01
[[scenario]]
maneuver = "intercept-line"
start_km = [0.0, -1.0, 0.0]
goal_km = [0.0, -0.05, 0.0]
span_s = 3000
impulses = [4, 16]
altitude_km = 500
truth = "j2+drag"
ballistic_chaser_m2_kg = 0.02
[scenario.safety]
keep_out_m = 100.0
abort_revs = 0.5
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = 0.01
[[scenario]]
maneuver = "nmc"
size_km = { dist = "uniform", low = 1.0, high = 700.0 }
impulses = 4
altitude_km = { dist = "uniform", low = 200.0, high = 500.0 }
truth = "j2"
[scenario.safety]
keep_out_m = 240.0
abort_revs = 0.1
[scenario.dispersion]
initial_position_m = 10.0
"#;

#[test]
fn watched_numerical_runs_flown_side_by_side_replay_alone_bit_for_bit() {
    // A sweep flies watched, dispersed NMCs of 250 to 300 m under J2, and under J2 … J6 with drag,
    // the Sun, the Moon and radiation pressure, four at a time (physics::pair::lanes: each coast kept
    // step by step and watched, each burn's abort drift a leg of its own); a replay flies each alone
    // through the world's own dense path; straight-line approaches under J2 and drag end inside
    // their keep-out sphere (their last coast and drift not charged against it); NMCs of up to
    // 700 km about low targets reach below the surface, some on a coast, some on a drift. Every
    // safety figure of a row is its replay's, and every failure's words.
    let m = manifest(WATCHED_LANES);
    let df = crate::truths::same_whatever_threads_or_shards(&m, "watched-lanes");
    let figures = [
        "dv_total_mps",
        "range_min_m",
        "range_min_time_s",
        "rc_separation_min_m",
        "abort_range_min_m",
        "abort_rc_separation_min_m",
    ]
    .map(|c| crate::truths::f64s(&df, c));
    let flags = [
        "keep_out_violation",
        "ellipsoid_violation",
        "abort_violation",
    ]
    .map(|c| bools(&df, c));
    let worst: Vec<Option<u32>> = df
        .column("abort_worst_burn")
        .unwrap()
        .u32()
        .unwrap()
        .iter()
        .collect();
    let status = crate::sweep::column_strings(&df, "status");
    let detail = df.column("status_detail").unwrap().str().unwrap().clone();
    let (mut violated, mut coasts_failed, mut drifts_failed) = (0, 0, 0);
    for run in 0..df.height() as u64 {
        let at = m.locate(run);
        let sc = &m.scenarios[at.scenario];
        let r = rpod_engine::sweep::run::replay(sc, &at, run, m.seed).unwrap();
        let i = run as usize;
        let flight = match r.outcome {
            Ok(flight) => flight,
            Err(e) => {
                // A failure names its leg, or the abort drift it was, as the replay does.
                assert_eq!(rpod_engine::record::Status::of(&e).as_str(), status[i]);
                assert_eq!(
                    Some(e.to_string().as_str()),
                    detail.get(i),
                    "run {run}'s failure"
                );
                let drift = e.to_string().starts_with("an abort drift");
                (drifts_failed, coasts_failed) = (
                    drifts_failed + usize::from(drift),
                    coasts_failed + usize::from(!drift),
                );
                assert!(
                    figures.iter().all(|c| c[i].is_none()),
                    "run {run} has no figures"
                );
                continue;
            }
        };
        let s = r.safety.expect("a watched run's figures");
        let a = s.aborts.expect("abort drifts");
        let want = [
            flight.dv_total_kmps * 1e3,
            s.flight.range_km * 1e3,
            s.flight.range_t_s,
            s.flight.rc_km * 1e3,
            a.range_km * 1e3,
            a.rc_km * 1e3,
        ];
        for (k, w) in want.iter().enumerate() {
            assert_eq!(Some(*w), figures[k][i], "run {run}'s figure {k}");
        }
        // Only the first scenario has an ellipsoid.
        let ellipsoid = (at.scenario == 0).then_some(s.flight.ellipsoid);
        let want = [Some(s.flight.sphere), ellipsoid, Some(a.violated)];
        for (k, w) in want.iter().enumerate() {
            assert_eq!(*w, flags[k][i], "run {run}'s flag {k}");
        }
        assert_eq!(
            a.worst_burn.map(|b| b as u32),
            worst[i],
            "run {run}'s worst abort"
        );
        violated += usize::from(a.violated);
    }
    assert!(
        violated > 0 && violated < df.height() / 2,
        "{violated} of {} runs' aborts broke a zone",
        df.height()
    );
    assert!(
        coasts_failed > 0 && drifts_failed > 0,
        "{coasts_failed} coasts and {drifts_failed} drifts failed"
    );
}
