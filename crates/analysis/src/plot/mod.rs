//! Figures of a dataset: the seed paper's Figures 2–4, the mismatch cost with its fitted power laws
//! ([`figures`]), and for Monte Carlo datasets the Δv bands, histograms and running means
//! ([`monte_carlo`]), and error budgets and LinCov beside the Monte Carlo ([`budget`]).
//!
//! Each figure is one function over the summary's cells, read once into one [`Cell`] a row; cells
//! that share everything but maneuver, size and burns (a group) draw into one figure.

mod budget;
mod draw;
mod figures;
mod guidance;
mod monte_carlo;
mod navigation;
mod safety;

pub use navigation::estimate_figure;
pub use safety::flight_figure;

pub use draw::{Band, Line, Panel, label_value, save};

use super::table::{f64s, strings};
use super::trends::Trend;
use crate::error::{Error, Result};
use polars::prelude::DataFrame;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::manifest::Param;
use rpod_engine::schema::{runs, summary};
use std::path::PathBuf;

/// One summary row, as the figures read it.
#[derive(Clone, Debug)]
pub(crate) struct Cell {
    id: Option<f64>,
    maneuver: Option<String>,
    size_km: Option<f64>,
    impulses: Option<f64>,
    altitude_km: Option<f64>,
    /// An intercept's start (x, y, z), where it is known.
    start_km: [Option<f64>; 3],
    dv_mean_mps: Option<f64>,
    dv_mismatch_mean_mps: Option<f64>,
    n_ok: Option<f64>,
    /// The figure it draws into: everything that sets it apart but maneuver, size and burns.
    group: String,
    /// The group as a title shows it.
    label: String,
    /// The truth it was flown in.
    truth: Option<String>,
    /// The guidance model it was flown with.
    guidance: Option<String>,
    /// Its group but for the truth: the cells one figure compares across truths.
    world: String,
    /// Its group but for truth and guidance: the cells the guidance figures compare.
    base: String,
    /// The base as a title shows it.
    base_label: String,
}

/// The summary's cells, in order.
fn cells(summary: &DataFrame) -> Result<Vec<Cell>> {
    let column = |c: &str| f64s(summary, c);
    let (maneuver, truth) = (
        strings(summary, runs::MANEUVER.name)?,
        strings(summary, runs::TRUTH.name)?,
    );
    let guidance = strings(summary, runs::GUIDANCE.name)?;
    let (size, impulses) = (column(runs::SIZE_KM.name)?, column(runs::IMPULSES.name)?);
    let (altitude, id) = (column(runs::ALTITUDE_KM.name)?, column(summary::CELL.name)?);
    let start = [
        column(runs::START_X_KM.name)?,
        column(runs::START_Y_KM.name)?,
        column(runs::START_Z_KM.name)?,
    ];
    let (dv, mismatch, n) = (
        column(summary::DV_MEAN_MPS.name)?,
        column(summary::DV_MISMATCH_MEAN_MPS.name)?,
        column(summary::N_OK.name)?,
    );
    let mut extra: Vec<&str> = ORBIT.iter().map(|(c, _)| *c).collect();
    extra.extend(rpod_engine::manifest::Param::dispersions().map(|p| p.name()));
    extra.extend([runs::REVOLUTIONS.name, runs::SPAN_S.name]);
    let extra_values: Vec<Vec<Option<f64>>> =
        extra.iter().map(|c| column(c)).collect::<Result<_>>()?;
    Ok((0..summary.height())
        .map(|i| {
            let values: Vec<(&str, Option<f64>)> = extra
                .iter()
                .zip(&extra_values)
                .map(|(c, v)| (*c, v[i]))
                .collect();
            let g = guidance[i].as_deref();
            let (group, label) = group_of(altitude[i], truth[i].as_deref(), g, &values);
            let (world, _) = group_of(altitude[i], Some("two-body"), g, &values);
            let (base, base_label) = group_of(altitude[i], Some("two-body"), Some("cw"), &values);
            Cell {
                id: id[i],
                maneuver: maneuver[i].clone(),
                size_km: size[i],
                impulses: impulses[i],
                altitude_km: altitude[i],
                start_km: [start[0][i], start[1][i], start[2][i]],
                dv_mean_mps: dv[i],
                dv_mismatch_mean_mps: mismatch[i],
                n_ok: n[i],
                group,
                label,
                truth: truth[i].clone(),
                guidance: guidance[i].clone(),
                world,
                base,
                base_label,
            }
        })
        .collect())
}

/// The target's orbit and the ballistic coefficients, as titles name them; a title leaves a
/// parameter's default unsaid.
const ORBIT: [(&str, (&str, &str, Param)); 7] = [
    (runs::ECCENTRICITY.name, ("e ", "", Param::Eccentricity)),
    (
        runs::INCLINATION_DEG.name,
        ("i ", "°", Param::InclinationDeg),
    ),
    (runs::RAAN_DEG.name, ("node ", "°", Param::RaanDeg)),
    (
        runs::ARG_PERIAPSIS_DEG.name,
        ("ω ", "°", Param::ArgPeriapsisDeg),
    ),
    (
        runs::ARG_LATITUDE_DEG.name,
        ("u0 ", "°", Param::ArgLatitudeDeg),
    ),
    (
        runs::BALLISTIC_CHASER_M2_KG.name,
        ("chaser B ", " m²/kg", Param::BallisticChaserM2Kg),
    ),
    (
        runs::BALLISTIC_TARGET_M2_KG.name,
        ("target B ", " m²/kg", Param::BallisticTargetM2Kg),
    ),
];

/// A cell's group and its title text, from its altitude, truth, guidance (CW's left unsaid),
/// dispersions and revolutions.
fn group_of(
    altitude_km: Option<f64>,
    truth: Option<&str>,
    guidance: Option<&str>,
    extra: &[(&str, Option<f64>)],
) -> (String, String) {
    let mut group = format!(
        "{} altitude{}{}",
        altitude_km
            .map(|a| format!("{a} km"))
            .unwrap_or("drawn".into()),
        match truth {
            Some("two-body") | None => String::new(),
            Some(t) => format!(", {t} truth"),
        },
        match guidance {
            Some("cw") | None => String::new(),
            Some(g) => format!(", {g} guidance"),
        }
    );
    let mut label = group.clone();
    let mut dispersed = false;
    for (c, v) in extra {
        if let Some((_, (name, unit, p))) = ORBIT.iter().find(|(o, _)| o == c) {
            if let Some(x) = v.filter(|x| Some(*x) != p.default_real()) {
                group.push_str(&format!(", {c} {x}"));
                label.push_str(&format!(", {name}{x}{unit}"));
            }
            continue;
        }
        if *c == runs::SPAN_S.name {
            // Intercepts of different spans draw into figures of their own.
            if let Some(x) = v {
                group.push_str(&format!(", {c} {x}"));
                label.push_str(&format!(", {} min", x / 60.0));
            }
            continue;
        }
        if let Some(x) = v.filter(|x| *x != 0.0) {
            if *c != runs::REVOLUTIONS.name || x != 1.0 {
                group.push_str(&format!(", {c} {x}"));
                if *c == runs::REVOLUTIONS.name {
                    label.push_str(&format!(", {x} revolutions"));
                } else {
                    dispersed = true;
                }
            }
        }
    }
    // Titles name the dispersions only as such: eight sigmas do not fit a title's line (the
    // manifest and the file name tell them apart).
    if dispersed {
        label.push_str(", dispersed");
    }
    (group, label)
}

/// The title text of group `g`.
fn label_of<'a>(cells: &'a [Cell], g: &'a str) -> &'a str {
    cells
        .iter()
        .find(|c| c.group == g)
        .map(|c| c.label.as_str())
        .unwrap_or(g)
}

fn slug(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    while out.contains("--") {
        out = out.replace("--", "-");
    }
    let out = out.trim_matches('-').to_string();
    // A group of many dispersion keys makes a name longer than file systems allow (255 bytes): keep
    // its start and tell the rest apart by a hash of the whole (FNV-1a: stable across runs).
    const KEEP: usize = 80;
    if out.len() <= KEEP {
        return out;
    }
    let hash = out.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    format!("{}-{:08x}", out[..KEEP].trim_end_matches('-'), hash as u32)
}

/// The figures [`plot_dataset`] wrote, and what it has to say about those it did not.
#[derive(Clone, Debug, Default)]
pub struct Figures {
    /// The files written, PNG and SVG.
    pub files: Vec<PathBuf>,
    /// Why a figure that might have been drawn was not.
    pub notes: Vec<String>,
}

/// Writes every figure the dataset supports into `DIR/plots`; returns the files written.
pub fn plot_dataset(
    m: &Manifest,
    ds: &Dataset,
    summary: &DataFrame,
    trends: &[Trend],
) -> Result<Figures> {
    let dir = ds.plots_dir();
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let index = dir.join("index.md");
    if index.exists() {
        std::fs::remove_file(&index).map_err(|e| Error::io(&index, e))?;
    }
    let cells = cells(summary)?;
    let mut written = Vec::new();
    let mut groups: Vec<&str> = cells.iter().map(|c| c.group.as_str()).collect();
    groups.sort();
    groups.dedup();
    for g in &groups {
        let suffix = if groups.len() > 1 {
            format!("-{}", slug(g))
        } else {
            String::new()
        };
        let in_group: Vec<&Cell> = cells.iter().filter(|c| c.group == *g).collect();
        let label = label_of(&cells, g);
        if !suffix.is_empty() {
            draw::index_line(
                &dir.join("x"),
                &format!("- the figures ending in `{suffix}`: the cells of {g}"),
            )?;
        }
        let stem = |name: &str| dir.join(format!("{name}{suffix}"));
        written.extend(figures::dv_against_size(&in_group, label, &stem)?);
        written.extend(figures::intercepts(&in_group, label, &stem)?);
        written.extend(figures::mismatch_power_laws(
            &in_group, label, trends, &stem,
        )?);
    }
    written.extend(figures::mismatch_by_truth(&cells, &dir)?);
    written.extend(guidance::guidance_figures(&cells, &dir)?);
    let n_max = cells.iter().filter_map(|c| c.n_ok).fold(0.0, f64::max);
    if n_max >= 10.0 {
        written.extend(monte_carlo::bands(ds)?);
        written.extend(monte_carlo::histograms(ds, &cells)?);
        written.extend(monte_carlo::convergence(ds, &cells)?);
    }
    if rpod_engine::schema::groups_of(m).safety {
        written.extend(safety::closest_approach(ds)?);
        written.extend(safety::abort_violations(ds, summary)?);
        written.extend(safety::worst_flights(m, ds)?);
    }
    if rpod_engine::schema::groups_of(m).navigation {
        written.extend(navigation::navigated_runs(m, ds)?);
        written.extend(navigation::sensor_trade(ds, summary)?);
    }
    written.extend(budget::sensitivity(ds)?);
    let mut notes = Vec::new();
    written.extend(budget::lincov_vs_mc(ds, summary, &mut notes)?);
    Ok(Figures {
        files: written,
        notes,
    })
}
