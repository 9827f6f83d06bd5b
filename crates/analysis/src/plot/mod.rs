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

pub use draw::{
    Band, Corner, Legend, Line, Panel, TEXT_PX, label_value, legend_place, save, text_bitmap,
};

use super::table::{f64s, strings};
use super::trends::Trend;
use crate::error::{Error, Result};
use polars::prelude::DataFrame;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::manifest::Param;
use rpod_engine::schema::{runs, summary};
use std::path::{Path, PathBuf};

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
    /// Every value the group is made of, defaults included (`two-body truth`, `eccentricity 0`):
    /// what a file name takes to tell groups apart.
    facets: Vec<String>,
    /// What else sets it apart from the dataset's other cells, beside maneuver, size, start and
    /// burns (`truth=j2`): from the labels `rpod check` and `rpod regress` print.
    apart: String,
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
    /// The world's facets.
    world_facets: Vec<String>,
    /// The base's facets.
    base_facets: Vec<String>,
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
    // The far world's coefficients are in the summaries of far-world datasets only.
    let extra_values: Vec<Vec<Option<f64>>> = extra
        .iter()
        .map(|c| match FAR_ONLY.contains(c) {
            true => crate::table::f64s_if_present(summary, c)
                .map(|v| v.unwrap_or_else(|| vec![None; summary.height()])),
            false => column(c),
        })
        .collect::<Result<_>>()?;
    let told = [
        runs::SIZE_KM.name,
        runs::IMPULSES.name,
        runs::START_X_KM.name,
        runs::START_Y_KM.name,
        runs::START_Z_KM.name,
    ];
    let apart: Vec<String> = crate::summary::cell_labels(summary)
        .iter()
        .map(|l| {
            l.split(' ')
                .filter(|p| p.contains('='))
                .filter(|p| !told.iter().any(|t| p.starts_with(&format!("{t}="))))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    Ok((0..summary.height())
        .map(|i| {
            let values: Vec<(&str, Option<f64>)> = extra
                .iter()
                .zip(&extra_values)
                .map(|(c, v)| (*c, v[i]))
                .collect();
            let g = guidance[i].as_deref();
            let (group, label, facets) = group_of(altitude[i], truth[i].as_deref(), g, &values);
            let (world, _, world_facets) = group_of(altitude[i], Some("two-body"), g, &values);
            let (base, base_label, base_facets) =
                group_of(altitude[i], Some("two-body"), Some("cw"), &values);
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
                facets,
                apart: apart[i].clone(),
                truth: truth[i].clone(),
                guidance: guidance[i].clone(),
                world,
                base,
                base_label,
                world_facets,
                base_facets,
            }
        })
        .collect())
}

/// The columns of [`ORBIT`] only a far-world summary has.
const FAR_ONLY: [&str; 2] = [
    rpod_engine::schema::far::SRP_CHASER_M2_KG.name,
    rpod_engine::schema::far::SRP_TARGET_M2_KG.name,
];

/// The target's orbit, the ballistic and radiation pressure coefficients, as titles name them; a
/// title leaves a parameter's default unsaid.
const ORBIT: [(&str, (&str, &str, Param)); 9] = [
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
    (
        FAR_ONLY[0],
        ("chaser Cr·A/m ", " m²/kg", Param::SrpChaserM2Kg),
    ),
    (
        FAR_ONLY[1],
        ("target Cr·A/m ", " m²/kg", Param::SrpTargetM2Kg),
    ),
];

/// A cell's group, its title text and its facets, from its altitude, truth, guidance (CW's left
/// unsaid), dispersions and revolutions.
fn group_of(
    altitude_km: Option<f64>,
    truth: Option<&str>,
    guidance: Option<&str>,
    extra: &[(&str, Option<f64>)],
) -> (String, String, Vec<String>) {
    let mut facets = vec![
        altitude_km.map_or("drawn altitude".into(), |a| format!("{a} km altitude")),
        format!("{} truth", truth.unwrap_or("two-body")),
        format!("{} guidance", guidance.unwrap_or("cw")),
    ];
    for (c, v) in extra {
        // An orbit's value left out of the summary is drawn run by run.
        let otherwise = match ORBIT.iter().find(|(o, _)| o == c) {
            // Null where no truth of the scenario has radiation pressure.
            Some(_) if FAR_ONLY.contains(c) => None,
            Some(_) => Some("drawn".to_string()),
            None if *c == runs::REVOLUTIONS.name => Some("1".into()),
            None if *c == runs::SPAN_S.name => None,
            None => Some("0".into()),
        };
        if let Some(x) = v.map(|x| x.to_string()).or(otherwise) {
            facets.push(format!("{c} {x}"));
        }
    }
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
    (group, label, facets)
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

/// A figure drawn for one group of cells, before it has a file name.
pub(super) struct Figure {
    /// Its name where it is drawn for one group only (`fig2-dv-vs-size`).
    kind: &'static str,
    title: String,
    panels: Vec<Panel>,
    cols: usize,
}

/// Saves each figure under its kind's name, followed, where that kind is drawn for several groups,
/// by the facets that set its group apart from the kind's other groups (`fig2-dv-vs-size-j2-truth`
/// beside `fig2-dv-vs-size-two-body-truth`), so that no figure is named both with and without a
/// suffix; plots/index.md says what each suffix stands for.
fn save_all(dir: &Path, figures: Vec<(&[String], Figure)>) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let mut told = std::collections::BTreeSet::new();
    for (facets, f) in &figures {
        let others: Vec<&[String]> = figures
            .iter()
            .filter(|(_, o)| o.kind == f.kind)
            .map(|(g, _)| *g)
            .collect();
        let mut stem = f.kind.to_string();
        if others.len() > 1 {
            let apart: Vec<&str> = facets
                .iter()
                .filter(|x| !others.iter().all(|g| g.contains(x)))
                .map(String::as_str)
                .collect();
            let suffix = format!("-{}", slug(&apart.join(" ")));
            if told.insert(suffix.clone()) {
                draw::index_line(
                    &dir.join("x"),
                    &format!(
                        "- the figures ending in `{suffix}`: the cells of {}",
                        facets.join(", ")
                    ),
                )?;
            }
            stem.push_str(&suffix);
        }
        written.extend(save(&dir.join(stem), &f.title, &f.panels, f.cols)?);
    }
    Ok(written)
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
    let mut groups: Vec<&str> = cells.iter().map(|c| c.group.as_str()).collect();
    groups.sort();
    groups.dedup();
    let mut drawn = Vec::new();
    for g in &groups {
        let in_group: Vec<&Cell> = cells.iter().filter(|c| c.group == *g).collect();
        let label = label_of(&cells, g);
        let facets = in_group[0].facets.as_slice();
        drawn.extend(
            figures::dv_against_size(&in_group, label)
                .into_iter()
                .chain(figures::intercepts(&in_group, label))
                .chain(figures::mismatch_power_laws(&in_group, label, trends))
                .map(|f| (facets, f)),
        );
    }
    let mut written = save_all(&dir, drawn)?;
    written.extend(save_all(&dir, figures::mismatch_by_truth(&cells))?);
    written.extend(save_all(&dir, guidance::guidance_figures(&cells))?);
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
