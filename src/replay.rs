//! `rpod replay DIR RUN`: one run flown again from its seed, every burn printed.

use crate::commands::open_dataset;
use crate::{Failed, Outcome, outln};
use rpod_engine::InputError;
use rpod_engine::error::exit;
use rpod_engine::record::SafetyRow;
use rpod_engine::record::Status;
use rpod_engine::sweep::run::Replay;
use rpod_physics::maneuver::Closest;
use std::path::Path;
use std::process::ExitCode;

/// Flies run `run` of the dataset at `dir` again and prints it; `plot`: draws its flight (and its
/// abort drifts) in the Hill frame into DIR/plots.
pub fn replay(dir: &Path, run: u64, plot: bool) -> Outcome {
    let (ds, m) = open_dataset(dir)?;
    if run >= m.run_count() {
        return Err(InputError::new(format!(
            "the dataset has runs 0 to {}",
            m.run_count().saturating_sub(1)
        ))
        .for_key("RUN")
        .into());
    }
    let at = m.locate(run);
    let sc = &m.scenarios[at.scenario];
    let failed = |e: rpod_engine::sweep::run::ResolveError| {
        Failed::new(format!("run {run}: {e}"), exit::SYSTEM)
    };
    let Replay {
        spec,
        burns,
        outcome,
        watch,
        safety,
        drifts,
        estimates,
        navigation,
    } = rpod_engine::sweep::run::replay(sc, &at, run, m.seed).map_err(failed)?;
    outln!(
        "run {run}: cell {}, scenario {}, {} {} burns at {} km altitude",
        at.cell,
        at.scenario,
        spec.maneuver.name(),
        spec.impulses,
        rpod_analysis::summary::fmt_num(spec.orbit.altitude_km)
    );
    let drawn: Vec<&str> = rpod_engine::manifest::Param::ALL
        .into_iter()
        .filter(|p| {
            matches!(
                sc.specs[p.index()],
                Some(rpod_engine::manifest::Spec::Drawn(_))
            )
        })
        .map(|p| p.name())
        .collect();
    if !drawn.is_empty() {
        let values = rpod_analysis::table::run_values(&ds, run, &drawn)?;
        let shown: Vec<String> = values.iter().map(|(c, v)| format!("{c} {v}")).collect();
        outln!("drawn: {}", shown.join(", "));
    }
    outln!(
        "{:>5} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "burn",
        "range_km",
        "nav_pos_m",
        "nav_vel_mps",
        "cmd_mps",
        "exec_mps",
        "exec_err_mps",
        "x_km"
    );
    let mut total = 0.0;
    for (k, b) in burns.iter().enumerate() {
        let e = b.executed_kmps.norm();
        total += e;
        outln!(
            "{:>5} {:>12.4} {:>12.4} {:>12.6} {:>12.6} {:>12.6} {:>12.6} {:>12.4}",
            k + 1,
            b.truth.rho_km.norm(),
            (b.estimate.rho_km - b.truth.rho_km).norm() * 1e3,
            (b.estimate.rhodot_kmps - b.truth.rhodot_kmps).norm() * 1e3,
            b.commanded_kmps.norm() * 1e3,
            e * 1e3,
            (b.executed_kmps - b.commanded_kmps).norm() * 1e3,
            b.truth.rho_km.x
        );
    }
    match outcome {
        Ok(f) => outln!(
            "dv_total {:.9} m/s, miss {:.6} m",
            f.dv_total_kmps * 1e3,
            f.miss_km * 1e3
        ),
        Err(f) => outln!("failed: {} ({f})", Status::of(&f)),
    }
    if let Some(s) = safety {
        print_safety(&s, &drifts);
    }
    if let Some(nav) = navigation {
        print_estimates(nav.sensor.name(), &estimates);
    }
    if let Some(v) = ds.run_value(run, "dv_total_mps")? {
        let same = (v - total * 1e3).abs() <= 1e-9 * v.abs().max(1e-12);
        outln!(
            "dataset row: dv_total {v:.9} m/s ({})",
            if same {
                "the same flight"
            } else {
                "DIFFERENT: was the dataset written by another rpod?"
            }
        );
    }
    if plot {
        let (_, trace) = rpod_engine::sweep::run::trace(sc, &at, run, m.seed).map_err(failed)?;
        let keep_out_km = watch.and_then(|w| w.keep_out_m).map(|m| m * 1e-3);
        let mut files = rpod_analysis::plot::flight_figure(&ds, run, &spec, keep_out_km, &trace)?;
        if let Some(nav) = navigation {
            files.extend(rpod_analysis::plot::estimate_figure(
                &ds,
                run,
                &spec,
                nav.sensor.name(),
                &estimates,
            )?);
        }
        for f in files {
            outln!("{}", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Each burn's estimation error against the filter's own σ (3σ, the norm of the per-axis σ).
fn print_estimates(sensor: &str, estimates: &[rpod_physics::maneuver::navigated::BurnEstimate]) {
    outln!("navigated by {sensor}: each burn's estimate error and the filter's 3σ (m, mm/s)");
    outln!(
        "{:>5} {:>12} {:>12} {:>12} {:>12}",
        "burn",
        "pos_err_m",
        "pos_3sigma_m",
        "vel_err_mmps",
        "vel_3sigma"
    );
    for (k, e) in estimates.iter().enumerate() {
        outln!(
            "{:>5} {:>12.4} {:>12.4} {:>12.4} {:>12.4}",
            k + 1,
            e.error_km.norm() * 1e3,
            3.0 * e.sigma_km.norm() * 1e3,
            e.error_kmps.norm() * 1e6,
            3.0 * e.sigma_kmps.norm() * 1e6
        );
    }
}

/// What the watch found, in words.
fn print_safety(s: &SafetyRow, drifts: &[Closest]) {
    let c = s.flight;
    outln!(
        "closest approach {:.3} m at t = {:.1} s; least radial/cross-track separation {:.3} m",
        c.range_km * 1e3,
        c.range_t_s,
        c.rc_km * 1e3
    );
    let zones = [
        ("keep-out sphere", c.sphere),
        ("keep-out ellipsoid", c.ellipsoid),
        ("corridor", c.corridor),
        ("speed limit", c.speed),
    ];
    let broken: Vec<&str> = zones.iter().filter(|z| z.1).map(|z| z.0).collect();
    outln!(
        "zones broken: {}",
        if broken.is_empty() {
            "none".to_string()
        } else {
            broken.join(", ")
        }
    );
    if let Some(a) = s.aborts {
        outln!(
            "aborts: the closest drift {:.3} m (burn {}), least radial/cross-track {:.3} m; a zone broken: {}",
            a.range_km * 1e3,
            a.worst_burn
                .map_or("-".to_string(), |b| (b + 1).to_string()),
            a.rc_km * 1e3,
            if a.violated { "yes" } else { "no" }
        );
        let each: Vec<String> = drifts
            .iter()
            .map(|d| format!("{:.1}", d.range_km * 1e3))
            .collect();
        outln!(
            "each burn's drift, closest approach (m): {}",
            each.join(" ")
        );
    }
}
