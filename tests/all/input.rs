//! Bad input as users meet it: every kind of mistake in a manifest refused by `rpod run` and
//! `rpod check` with exit status 2, a message naming the file, line and key, and nothing written.

use crate::cli::{GOOD, rpod, stderr};
use crate::common::keep_case;
use crate::sweep::tmpdir;

/// Writes `text` as bad.toml in a fresh folder, runs `rpod run` and `rpod check` on it, and checks
/// exit status 2, a message naming the file, line and key, and an untouched folder. Each case is
/// also kept in target/tmp/bad-manifests, where the Python package's tests (python/tests) raise
/// the same error from `rpod.check` and `rpod.run`.
pub(crate) fn refused(name: &str, text: &str, line: Option<usize>, key: &str, what: &str) {
    let dir = tmpdir(&format!("bad-{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bad.toml"), text).unwrap();
    let mut said = String::new();
    for cmd in [
        vec!["run", "bad.toml", "--out", "out", "--quiet"],
        vec!["check", "bad.toml"],
    ] {
        let o = rpod(&cmd, &dir);
        let msg = stderr(&o);
        said.clone_from(&msg);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{name}: exit status; stderr: {msg}"
        );
        let loc = match line {
            Some(l) => format!("bad.toml:{l}:"),
            None => "bad.toml".to_string(),
        };
        assert!(
            msg.contains(&loc),
            "{name}: message names file and line `{loc}`: {msg}"
        );
        assert!(
            msg.contains(key),
            "{name}: message names key `{key}`: {msg}"
        );
        assert!(
            msg.to_lowercase().contains(what),
            "{name}: message says `{what}`: {msg}"
        );
    }
    keep_case(name, text, line, key, what, &said);
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left.len(),
        1,
        "{name}: nothing written beside the manifest: {left:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

pub(crate) fn with(line: &str, replacement: &str) -> String {
    assert!(GOOD.contains(line));
    GOOD.replace(line, replacement)
}

#[test]
fn unknown_keys_and_values() {
    refused(
        "unknown-top",
        &format!("colour = 3\n{GOOD}"),
        Some(1),
        "colour",
        "unknown key",
    );
    refused(
        "unknown-scenario-key",
        &with("impulses = 8", "impulses = 8\nsiz_km = 3"),
        Some(7),
        "scenario[1].siz_km",
        "unknown key",
    );
    refused(
        "unknown-compression",
        &format!("compression = \"gzip\"\n{GOOD}"),
        Some(1),
        "compression",
        "one of \"snappy\"",
    );
    refused(
        "unknown-maneuver",
        &with("maneuver = \"nmc\"", "maneuver = \"spiral\""),
        Some(4),
        "scenario[1].maneuver",
        "unknown value",
    );
    // A model is a name: a number is refused when the manifest is read, never flown as a default.
    refused(
        "guidance-a-number",
        &with("impulses = 8", "impulses = 8\nguidance = 3"),
        Some(7),
        "scenario[1].guidance",
        "must be one of: cw, ss, ya, exact, not an integer",
    );
    refused(
        "truth-a-list-of-numbers",
        &with("impulses = 8", "impulses = 8\ntruth = [1, 2]"),
        Some(7),
        "scenario[1].truth",
        "not an integer",
    );
    refused(
        "unknown-dispersion",
        &format!("{GOOD}[scenario.dispersion]\nburn_magnitud = 0.1\n"),
        Some(9),
        "burn_magnitud",
        "unknown dispersion",
    );
    refused(
        "misplaced-dispersion",
        &with("impulses = 8", "impulses = 8\nburn_magnitude = 0.1"),
        Some(7),
        "burn_magnitude",
        "scenario.dispersion",
    );
}

#[test]
fn wrong_types_and_values_out_of_domain() {
    refused(
        "wrong-type",
        &with("impulses = 8", "impulses = \"eight\""),
        Some(6),
        "scenario[1].impulses",
        "whole number",
    );
    refused(
        "zero-size",
        &with("size_km = [1, 10]", "size_km = [1, 0]"),
        Some(5),
        "scenario[1].size_km",
        "greater than zero",
    );
    refused(
        "negative-altitude",
        &with("altitude_km = 2000", "altitude_km = -5"),
        Some(7),
        "altitude_km",
        "greater than zero",
    );
    refused(
        "nan",
        &with("altitude_km = 2000", "altitude_km = nan"),
        Some(7),
        "altitude_km",
        "finite",
    );
    refused(
        "inf",
        &with("size_km = [1, 10]", "size_km = inf"),
        Some(5),
        "size_km",
        "finite",
    );
    refused(
        "negative-sigma",
        &format!("{GOOD}[scenario.dispersion]\nnav_position_m = -1.0\n"),
        Some(9),
        "nav_position_m",
        "negative",
    );
    refused(
        "negative-seed",
        &with("seed = 1", "seed = -4"),
        Some(2),
        "seed",
        "positive",
    );
    refused(
        "zero-samples",
        &with("seed = 1", "seed = 1\nsamples = 0"),
        Some(3),
        "samples",
        "at least 1",
    );
}

#[test]
fn empty_grids_too_few_impulses_and_missing_parts() {
    refused(
        "empty-grid",
        &with("size_km = [1, 10]", "size_km = []"),
        Some(5),
        "size_km",
        "empty",
    );
    refused(
        "too-few-impulses",
        &with("impulses = 8", "impulses = [2, 8]"),
        Some(6),
        "impulses",
        "too few",
    );
    refused(
        "intercept-without-start",
        "name = \"x\"\nseed = 1\n[[scenario]]\nmaneuver = \"intercept-cw\"\nimpulses = 4\nspan_s = 3600\naltitude_km = 2000\n",
        Some(3),
        "start_km",
        "start",
    );
    refused(
        "short-vector",
        "name = \"x\"\nseed = 1\n[[scenario]]\nmaneuver = \"intercept-cw\"\nstart_km = [0, 1]\nimpulses = 4\nspan_s = 3600\naltitude_km = 2000\n",
        Some(5),
        "start_km",
        "3 components",
    );
    refused(
        "not-applicable",
        &with("impulses = 8", "impulses = 8\nspan_s = 100"),
        Some(7),
        "span_s",
        "does not apply",
    );
    refused(
        "no-scenario",
        "name = \"x\"\nseed = 1\n",
        None,
        "scenario",
        "missing",
    );
    refused(
        "no-seed",
        "name = \"x\"\n[[scenario]]\nmaneuver = \"nmc\"\n",
        None,
        "seed",
        "missing",
    );
}

#[test]
fn bad_distributions() {
    refused(
        "unknown-dist",
        &with(
            "altitude_km = 2000",
            "altitude_km = { dist = \"gamma\", mean = 1.0 }",
        ),
        Some(7),
        "altitude_km.dist",
        "unknown distribution",
    );
    refused(
        "negative-std",
        &with(
            "altitude_km = 2000",
            "altitude_km = { dist = \"normal\", mean = 2000.0, std = -1.0 }",
        ),
        Some(7),
        "altitude_km.std",
        "standard deviation",
    );
    refused(
        "low-above-high",
        &with(
            "altitude_km = 2000",
            "altitude_km = { dist = \"uniform\", low = 3000.0, high = 2000.0 }",
        ),
        Some(7),
        "altitude_km.high",
        "below low",
    );
    refused(
        "loguniform-zero",
        &with(
            "altitude_km = 2000",
            "altitude_km = { dist = \"loguniform\", low = 0.0, high = 2000.0 }",
        ),
        Some(7),
        "altitude_km.low",
        "low > 0",
    );
    refused(
        "missing-param",
        &with(
            "altitude_km = 2000",
            "altitude_km = { dist = \"normal\", mean = 2000.0 }",
        ),
        Some(7),
        "altitude_km.std",
        "missing",
    );
    refused(
        "normal-impulses",
        &with(
            "impulses = 8",
            "impulses = { dist = \"normal\", mean = 8.0, std = 1.0 }",
        ),
        Some(6),
        "impulses",
        "choice",
    );
    refused(
        "empty-choice",
        &with("impulses = 8", "impulses = { choice = [] }"),
        Some(6),
        "impulses.choice",
        "non-empty",
    );
}

#[test]
fn syntax_errors_and_missing_files() {
    refused(
        "syntax",
        &with("impulses = 8", "impulses = = 8"),
        Some(6),
        "TOML",
        "syntax",
    );
    let dir = tmpdir("missing-file");
    std::fs::create_dir_all(&dir).unwrap();
    let o = rpod(&["run", "nowhere.toml", "--out", "out", "--quiet"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("nowhere.toml") && stderr(&o).contains("cannot read"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("out").exists());
    for args in [
        vec!["run", "--shard", "3/2"],
        vec!["run", "--threads", "0"],
        vec!["run", "--shard", "x"],
        vec!["frobnicate"],
    ] {
        let o = rpod(&args, &dir);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "usage errors write nothing"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_budgets() {
    refused(
        "negative-budget",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ndv_budget_mps = -1.0",
        ),
        Some(8),
        "scenario[1].dv_budget_mps",
        "must not be negative",
    );
    refused(
        "drawn-budget",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ndv_budget_mps = { dist = \"uniform\", low = 1, high = 2 }",
        ),
        Some(8),
        "scenario[1].dv_budget_mps",
        "not drawn",
    );
    refused(
        "unknown-preset",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ndispersion = \"pessimistic\"",
        ),
        Some(8),
        "scenario[1].dispersion",
        "unknown dispersion preset \"pessimistic\" (expected one of: realistic)",
    );
}

#[test]
fn bad_guidance_models() {
    refused(
        "unknown-guidance",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\nguidance = \"lqr\"",
        ),
        Some(8),
        "scenario[1].guidance",
        "unknown guidance model `lqr`",
    );
    refused(
        "unknown-guidance-in-grid",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\nguidance = [\"cw\", \"ya\", \"hcw\"]",
        ),
        Some(8),
        "scenario[1].guidance",
        "unknown guidance model `hcw`",
    );
    // Lambert's solver takes at most 32 revolutions: a 3-day intercept at 400 km is 47 of them.
    refused(
        "exact-too-many-revolutions",
        r#"name = "bad"
seed = 1
[[scenario]]
maneuver = "intercept-cw"
start_km = [0, -10, 0]
span_s = 259200
impulses = 1
altitude_km = 400
guidance = ["cw", "exact"]
"#,
        Some(9),
        "scenario[1].guidance",
        "lambert's solver takes at most 32",
    );
}

#[test]
fn bad_target_orbits_and_truths() {
    refused(
        "unknown-truth-term",
        &with("altitude_km = 2000", "altitude_km = 2000\ntruth = \"j3\""),
        Some(8),
        "scenario[1].truth",
        "unknown truth term `j3`",
    );
    refused(
        "unknown-truth-extra",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\ntruth = \"j2+wind\"",
        ),
        Some(8),
        "scenario[1].truth",
        "unknown truth term `wind`",
    );
    refused(
        "negative-ballistic",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\nballistic_chaser_m2_kg = -0.01",
        ),
        Some(8),
        "scenario[1].ballistic_chaser_m2_kg",
        "must not be negative",
    );
    for e in ["1.0", "-0.1", "[0.1, 1.5]"] {
        refused(
            &format!("eccentricity-{e}"),
            &with(
                "altitude_km = 2000",
                &format!("altitude_km = 2000\neccentricity = {e}"),
            ),
            Some(8),
            "scenario[1].eccentricity",
            "below 1",
        );
    }
    refused(
        "periapsis-below-surface",
        &with("altitude_km = 2000", "altitude_km = -50"),
        Some(7),
        "scenario[1].altitude_km",
        "periapsis",
    );
    refused(
        "drawn-eccentricity-normal",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\nballistic_target_m2_kg = { dist = \"normal\", mean = 0.01, std = -1 }",
        ),
        Some(8),
        "ballistic_target_m2_kg.std",
        "must not be negative",
    );
}

#[test]
fn bad_stopping_rules() {
    let rule = |r: &str| with("seed = 1", &format!("seed = 1\nsamples = {r}"));
    for (name, r, key, what) in [
        (
            "zero-rel",
            "{ ci95_rel = 0.0, batch = 100, max = 1000 }",
            "samples.ci95_rel",
            "must be above 0",
        ),
        (
            "negative-rel",
            "{ ci95_rel = -0.01, batch = 100, max = 1000 }",
            "samples.ci95_rel",
            "must be above 0",
        ),
        (
            "fractional-batch",
            "{ ci95_rel = 0.01, batch = 2.5, max = 1000 }",
            "samples.batch",
            "must be a whole number",
        ),
        (
            "zero-batch",
            "{ ci95_rel = 0.01, batch = 0, max = 1000 }",
            "samples.batch",
            "must be at least 1",
        ),
        (
            "negative-max",
            "{ ci95_rel = 0.01, batch = 100, max = -5 }",
            "samples.max",
            "must be at least 1",
        ),
        (
            "max-below-batch",
            "{ ci95_rel = 0.01, batch = 100, max = 50 }",
            "samples.max",
            "must be at least the batch, 100",
        ),
        (
            "missing-max",
            "{ ci95_rel = 0.01, batch = 100 }",
            "samples.max",
            "missing",
        ),
        (
            "unknown-key",
            "{ ci95_rel = 0.01, batch = 100, max = 1000, min = 10 }",
            "samples.min",
            "unknown key",
        ),
    ] {
        refused(name, &rule(r), Some(3), key, what);
    }
    // The same rule in a scenario names the scenario's key.
    refused(
        "scenario-max-below-batch",
        &with(
            "altitude_km = 2000",
            "altitude_km = 2000\nsamples = { ci95_rel = 0.01, batch = 100, max = 50 }",
        ),
        Some(8),
        "scenario[1].samples.max",
        "must be at least the batch",
    );
}

#[test]
fn bad_error_budgets_and_lincov_cells() {
    let dispersed = with(
        "altitude_km = 2000",
        "altitude_km = 2000\n[scenario.dispersion]\nnav_position_m = 5",
    );
    refused(
        "sensitivity-not-bool",
        &dispersed.replace("seed = 1", "seed = 1\nsensitivity = \"yes\""),
        Some(3),
        "sensitivity",
        "true or false",
    );
    refused(
        "sensitivity-nothing-random",
        &GOOD.replace("seed = 1", "seed = 1\nsensitivity = true"),
        Some(3),
        "sensitivity",
        "no scenario has a random input",
    );
    refused(
        "sensitivity-stopping-rule",
        &dispersed.replace(
            "seed = 1",
            "seed = 1\nsensitivity = true\nsamples = { ci95_rel = 0.01, batch = 100, max = 1000 }",
        ),
        Some(3),
        "sensitivity",
        "not a stopping rule",
    );
    refused(
        "sensitivity-one-sample",
        &dispersed.replace("seed = 1", "seed = 1\nsensitivity = true"),
        Some(3),
        "sensitivity",
        "at least 2 base samples",
    );

    // LinCov refuses the cells it cannot linearize, naming them, and writes nothing.
    for (name, text, says) in [
        (
            "lincov-ss",
            with("impulses = 8", "impulses = 8\nguidance = [\"cw\", \"ss\"]"),
            "cell 2 (scenario[1], line 3) is guided by ss",
        ),
        (
            "lincov-drawn-impulses",
            with("impulses = 8", "impulses = { choice = [8, 16] }"),
            "draws impulses",
        ),
    ] {
        let dir = tmpdir(&format!("bad-{name}"));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("bad.toml"), &text).unwrap();
        let o = rpod(&["lincov", "bad.toml", "--out", "out"], &dir);
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {msg}");
        assert!(
            msg.contains("bad.toml") && msg.contains(says),
            "{name}: {msg}"
        );
        assert!(!dir.join("out").exists(), "{name}: nothing written");
        let _ = std::fs::remove_dir_all(dir);
    }

    // `rpod sensitivity` on a dataset without the design says so.
    let dir = tmpdir("bad-sensitivity-dataset");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("good.toml"), GOOD).unwrap();
    assert!(
        rpod(&["run", "good.toml", "--out", "ds", "--quiet"], &dir)
            .status
            .success()
    );
    let o = rpod(&["sensitivity", "ds"], &dir);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("sensitivity = true"), "{msg}");
    assert!(!dir.join("ds/sensitivity.parquet").exists());
    // LinCov may come first: the run then takes the folder that holds only lincov.parquet.
    let o = rpod(&["lincov", "good.toml", "--out", "first"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = rpod(&["run", "good.toml", "--out", "first", "--quiet"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("first/lincov.parquet").exists() && dir.join("first/COMPLETE").exists());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_safety_tables() {
    let safety = |table: &str| format!("{GOOD}[scenario.safety]\n{table}\n");
    refused(
        "keep-out-zero",
        &safety("keep_out_m = 0.0"),
        Some(9),
        "scenario[1].safety.keep_out_m",
        "must be greater than zero",
    );
    refused(
        "abort-negative",
        &safety("abort_revs = -1.0"),
        Some(9),
        "scenario[1].safety.abort_revs",
        "must not be negative",
    );
    refused(
        "ellipsoid-flat",
        &safety("keep_out_ellipsoid_m = [1000.0, 0.0, 1000.0]"),
        Some(9),
        "scenario[1].safety.keep_out_ellipsoid_m",
        "every semi-axis must be greater than zero",
    );
    refused(
        "corridor-right-angle",
        &safety(
            "corridor_axis = [0, -1, 0]\ncorridor_half_angle_deg = 90.0\ncorridor_range_m = 200",
        ),
        Some(10),
        "scenario[1].safety.corridor_half_angle_deg",
        "above 0 and below 90",
    );
    refused(
        "corridor-without-range",
        &safety("corridor_axis = [0, -1, 0]\ncorridor_half_angle_deg = 10.0"),
        Some(9),
        "scenario[1].safety.corridor_axis",
        "corridor_range_m is missing",
    );
    refused(
        "cross-track-negative",
        &with("impulses = 8", "impulses = 8\ncross_track_km = -0.5"),
        Some(7),
        "scenario[1].cross_track_km",
        "must not be negative",
    );
    refused(
        "unknown-safety-key",
        &safety("keep_out_km = 1.0"),
        Some(9),
        "scenario[1].safety.keep_out_km",
        "unknown safety key",
    );
    refused(
        "stop-on-an-absent-zone",
        &format!(
            "{GOOD}samples = {{ on = \"p_abort_violation\", below = 0.001, batch = 100, max = 1000 }}\n"
        ),
        None,
        "samples",
        "sets no abort_revs",
    );
}

#[test]
fn bad_navigation_tables() {
    let navigation = |table: &str| format!("{GOOD}[scenario.navigation]\n{table}\n");
    refused(
        "unknown-sensor",
        &navigation("sensor = \"radar\""),
        Some(9),
        "scenario[1].navigation.sensor",
        "unknown sensor `radar`",
    );
    refused(
        "unknown-filter",
        &navigation("filter = \"ukf\""),
        Some(9),
        "scenario[1].navigation.filter",
        "unknown filter `ukf`",
    );
    refused(
        "rate-zero",
        &navigation("rate_s = 0.0"),
        Some(9),
        "scenario[1].navigation.rate_s",
        "must be greater than zero",
    );
    refused(
        "noise-negative",
        &navigation("angle_sigma_deg = -0.01"),
        Some(9),
        "scenario[1].navigation.angle_sigma_deg",
        "must not be negative",
    );
    refused(
        "correlation-time-zero",
        &navigation("bias_tau_s = 0"),
        Some(9),
        "scenario[1].navigation.bias_tau_s",
        "must be greater than zero",
    );
    refused(
        "unknown-navigation-key",
        &navigation("rate_hz = 1.0"),
        Some(9),
        "scenario[1].navigation.rate_hz",
        "unknown navigation key",
    );
    refused(
        "white-errors-and-a-filter",
        &format!(
            "{GOOD}[scenario.dispersion]\nnav_position_m = 5.0\n[scenario.navigation]\nrate_s = 10.0\n"
        ),
        Some(9),
        "scenario[1].dispersion.nav_position_m",
        "replaces the white navigation errors",
    );
}

#[test]
fn the_realistic_preset_sets_the_documented_errors_and_keys_override_it() {
    // docs/conventions.md, "The realistic preset": the errors of experiments/monte-carlo.toml.
    let base = "name = \"p\"\nseed = 1\nsamples = 2\n[[scenario]]\nmaneuver = \"nmc\"\nsize_km = 1\nimpulses = 4\naltitude_km = 500\n";
    let sigmas = |text: &str| {
        let m = rpod_engine::manifest::Manifest::parse(std::path::Path::new("p.toml"), text)
            .unwrap_or_else(|e| panic!("{e}"));
        rpod_engine::sweep::run::resolve(
            &m.scenarios[0],
            0,
            rpod_engine::record::StreamSeeds::single(0),
        )
        .unwrap()
        .sigmas
    };
    let mc = std::fs::read_to_string("experiments/monte-carlo.toml").unwrap();
    let table = &mc[mc.find("[scenario.dispersion]").unwrap()..];
    let table = &table[..table.find("\n\n").unwrap_or(table.len())];
    let want = sigmas(&format!("{base}{table}\n"));
    assert!(want.any_nav() && want.any_execution() && want.any_initial());
    assert_eq!(sigmas(&format!("{base}dispersion = \"realistic\"\n")), want);
    let over = sigmas(&format!(
        "{base}[scenario.dispersion]\npreset = \"realistic\"\nburn_magnitude = 0.02\n"
    ));
    assert_eq!(over.burn_magnitude, 0.02);
    assert_eq!(over.nav_position_m, want.nav_position_m);
    // With a filter the white navigation errors stay out (they would be refused beside it).
    let filtered = sigmas(&format!(
        "{base}dispersion = \"realistic\"\n[scenario.navigation]\nsensor = \"position\"\n"
    ));
    assert_eq!(filtered.nav_position_m, 0.0);
    assert_eq!(filtered.burn_magnitude, want.burn_magnitude);
}
