//! Navigation by a filter at the engine's scale: LinCov with the filter (Geller's augmented
//! covariance) against the Monte Carlo of the same manifest, the filter in the guidance model's own
//! dynamics judged by its consistency, and the error budget's view of the sensor.

use crate::budget::rows;
use crate::common::mean_std;
use crate::sweep::{column_f64, list_f64, manifest, run_into, tmpdir};
use rpod_engine::dataset::Dataset;
use rpod_engine::sweep::Shard;

const CW_TRUTH: &str = r#"
name = "lincov-nav"
seed = 31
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
[scenario.navigation]
sensor = "range-angles"
rate_s = 60
range_sigma_m = 0.5
range_sigma_frac = 0.001
angle_sigma_deg = 0.05
angle_bias_deg = 0.02
bias_tau_s = 1800
process_noise_mps2 = 1e-5
"#;

/// √(mean of the squares).
fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut k) = (0.0, 0.0);
    for v in x {
        s += v * v;
        k += 1.0;
    }
    (s / k).sqrt()
}

#[test]
fn lincov_with_the_filter_equals_the_monte_carlo_in_cw_truth() {
    // CW truth, CW guidance, the CW filter with a LIDAR-like sensor and angle biases: the first-order
    // covariance of the true dispersion and the estimation error together is the Monte Carlo's to
    // sampling error. 4000 runs give a σ to 1.1 %; 5 % is 4.4 of that.
    let m = manifest(CW_TRUTH);
    let dir = tmpdir("lincov-nav");
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    let runs = rows(&dir);
    let lc = rpod_engine::lincov::frame(&m).unwrap();
    let cells = runs.column("cell").unwrap().u32().unwrap().clone();
    let (dv, miss) = (
        column_f64(&runs, "dv_total_mps"),
        column_f64(&runs, "miss_m"),
    );
    let (burn_dv, nav_err, nav_sig3) = (
        list_f64(&runs, "burn_dv_mps"),
        list_f64(&runs, "nav_error_position_m"),
        list_f64(&runs, "nav_sigma3_position_m"),
    );
    let (lc_burn, lc_nominal, lc_nav, lc_filter) = (
        list_f64(&lc, "burn_dv_sigma_mps"),
        list_f64(&lc, "burn_dv_nominal_mps"),
        list_f64(&lc, "burn_nav_sigma_m"),
        list_f64(&lc, "burn_filter_sigma_m"),
    );
    let (lc_dv, lc_miss) = (
        column_f64(&lc, "dv_total_sigma_mps"),
        column_f64(&lc, "miss_sigma_m"),
    );
    for cell in 0..2u32 {
        let idx: Vec<usize> = (0..runs.height())
            .filter(|i| cells.get(*i) == Some(cell))
            .collect();
        assert_eq!(idx.len(), 4000);
        let c = cell as usize;
        let (_, sd) = mean_std(&idx.iter().map(|i| dv[*i]).collect::<Vec<_>>());
        let rms_miss = rms(idx.iter().map(|i| miss[*i]));
        let close = |got: f64, want: f64, what: String| {
            assert!(
                (got / want - 1.0).abs() < 0.05,
                "cell {cell}: {what}: MC {got} vs LinCov {want}"
            );
        };
        close(sd, lc_dv[c], "Δv σ".into());
        close(rms_miss, lc_miss[c], "RMS miss".into());
        // The intercept's last burn is at the target: the nominal range there is 0, where angles
        // have no linearization (the Monte Carlo's filter measures a few metres off it).
        let linear = lc_nav[c].len() - usize::from(cell == 1);
        for k in 0..linear {
            let err = rms(idx.iter().map(|i| {
                nav_err[*i][3 * k..3 * k + 3]
                    .iter()
                    .map(|e| e * e)
                    .sum::<f64>()
                    .sqrt()
            }));
            close(
                err,
                lc_nav[c][k],
                format!("burn {k}'s RMS navigation error"),
            );
            // The filter's own σ, as each run's filter holds it, is LinCov's filter's.
            let own = idx
                .iter()
                .map(|i| {
                    nav_sig3[*i][3 * k..3 * k + 3]
                        .iter()
                        .map(|s| (s / 3.0).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .sum::<f64>()
                / idx.len() as f64;
            close(own, lc_filter[c][k], format!("burn {k}'s filter σ"));
            if lc_nominal[c][k] > 0.0 {
                let (_, s) = mean_std(&idx.iter().map(|i| burn_dv[*i][k]).collect::<Vec<_>>());
                close(s, lc_burn[c][k], format!("burn {k}'s Δv σ"));
            }
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_filter_propagates_with_the_guidance_model_s_dynamics() {
    // Two-body truth about an eccentric target, a position sensor, no process noise: YA's filter
    // is the matched linear estimator to first order, so its mean NEES is 6 to sampling error
    // (three standard errors of the runs' means), while a CW filter, whose model is the wrong one
    // by e of the motion, is far from consistent. The circle is 100 m: the truth's second-order
    // acceleration, 3 n² ρ² / r, would build 9 m over a revolution at 1 km (against the filter's
    // 0.3 m σ without process noise), 0.09 m at 100 m.
    let m = manifest(
        r#"
name = "filter-dynamics"
seed = 5
samples = 200
[[scenario]]
maneuver = "nmc"
size_km = 0.1
impulses = 4
altitude_km = 500
eccentricity = 0.1
guidance = ["ya", "cw"]
truth = "two-body"
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
burn_magnitude = 0.005
burn_pointing_deg = 0.2
[scenario.navigation]
sensor = "position"
rate_s = 60
position_sigma_m = 2.0
process_noise_mps2 = 0.0
"#,
    );
    let dir = tmpdir("filter-dynamics");
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    let runs = rows(&dir);
    let guidance = runs.column("guidance").unwrap().str().unwrap().clone();
    let nees = column_f64(&runs, "nees_mean");
    let of = |g: &str| -> Vec<f64> {
        (0..runs.height())
            .filter(|i| guidance.get(*i) == Some(g))
            .map(|i| nees[i])
            .collect()
    };
    let (ya, ya_sd) = mean_std(&of("ya"));
    let se = ya_sd / 200f64.sqrt();
    assert!(
        (ya - 6.0).abs() <= 3.0 * se,
        "YA filter: mean NEES {ya} ± {se}"
    );
    let (cw, _) = mean_std(&of("cw"));
    assert!(cw > 60.0, "CW filter about e = 0.1: mean NEES {cw}");
    let _ = std::fs::remove_dir_all(dir);
}

const SENSOR_BUDGET: &str = r#"
name = "budget-sensor"
seed = 13
samples = 300
sensitivity = true
[[scenario]]
maneuver = "forced-circle"
size_km = 2
impulses = 8
altitude_km = 500
truth = "cw"
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
[scenario.navigation]
sensor = "range-angles"
rate_s = 60
range_sigma_m = 0.5
range_sigma_frac = 0.0
bias_tau_s = 20000
"#;

/// LinCov's miss variance of `text` that the sensor's noise (range and angles) adds to the
/// initial error's alone, and what its angle bias adds.
fn lincov_miss_added(text: &str, noise_deg: f64, bias_deg: f64) -> (f64, f64) {
    let var = |range_m: f64, noise: f64, bias: f64| {
        let t = format!("{text}angle_sigma_deg = {noise}\nangle_bias_deg = {bias}\n")
            .replace("range_sigma_m = 0.5", &format!("range_sigma_m = {range_m}"))
            .replace("sensitivity = true", "");
        column_f64(
            &rpod_engine::lincov::frame(&manifest(&t)).unwrap(),
            "miss_sigma_m",
        )[0]
        .powi(2)
    };
    let base = var(1e-9, 1e-9, 1e-9);
    (
        var(0.5, noise_deg, 1e-9) - base,
        var(1e-9, 1e-9, bias_deg) - base,
    )
}

#[test]
fn the_error_budget_sees_the_sensor_s_noise_and_bias() {
    // The sensor's noise and its angle bias are two sources of the budget, each on its own
    // stream. Which one drives the miss is told apart by LinCov, flying each alone: the budget
    // ranks that one first, with most of the variance.
    for (noise, bias) in [(0.3, 0.001), (0.001, 0.3)] {
        let (alone_noise, alone_bias) = lincov_miss_added(SENSOR_BUDGET, noise, bias);
        let want = if alone_noise > alone_bias {
            "navigation"
        } else {
            "sensor-bias"
        };
        let m = manifest(&format!(
            "{SENSOR_BUDGET}angle_sigma_deg = {noise}\nangle_bias_deg = {bias}\n"
        ));
        let dir = tmpdir("budget-sensor");
        run_into(&m, &dir, 2, Shard::WHOLE, false);
        let b = rpod_analysis::sensitivity::budget(&m, &Dataset::new(&dir)).unwrap();
        let sources = b.column("source").unwrap().str().unwrap().clone();
        let names: Vec<&str> = sources.iter().flatten().collect();
        for s in ["initial", "navigation", "sensor-bias"] {
            assert!(names.contains(&s), "no {s} among {names:?}");
        }
        let ranked = crate::budget::ranked(&b, "miss_m");
        assert_eq!(ranked[0].0, want, "{ranked:?}");
        assert!(ranked[0].1 > 0.5, "{ranked:?}");
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_sensor_trade_and_lincov_with_the_filter_are_drawn() {
    let m = manifest(
        r#"
name = "trade-figures"
seed = 3
samples = 40
[[scenario]]
maneuver = "nmc"
size_km = 1.0
impulses = 8
altitude_km = 2000
[scenario.dispersion]
initial_position_m = 10.0
initial_velocity_mps = 0.01
burn_magnitude = 0.0067
[scenario.navigation]
sensor = "range-angles"
angle_sigma_deg = [0.05, 0.5]
rate_s = [10.0, 60.0, 300.0]
"#,
    );
    let dir = tmpdir("trade-figures");
    run_into(&m, &dir, 2, Shard::WHOLE, false);
    rpod_engine::lincov::write(&m, &dir).unwrap();
    let ds = Dataset::new(&dir);
    let summary = rpod_analysis::summary::summary_frame(&m, &ds).unwrap();
    let files = rpod_analysis::plot::plot_dataset(&m, &ds, &summary, &[])
        .unwrap()
        .files;
    for stem in ["navigation-trade", "lincov-vs-mc", "navigation-run-0"] {
        let png = dir.join("plots").join(format!("{stem}.png"));
        assert!(files.contains(&png), "{stem}.png among {files:?}");
        assert!(
            std::fs::metadata(&png).unwrap().len() > 10_000,
            "{stem}.png has content"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}
