//! `rpod report DIR [--baseline DIR]`: one self-contained HTML file a person opens (no network at
//! view time): what ran, the cells with their intervals (paged, sortable, filterable), the trends,
//! every figure `rpod plot` draws (inline SVG), the budgets, LinCov and safety where the dataset has
//! them, how to reproduce it, and with a baseline the regression's verdict at the top.

mod compare;
mod html;

use crate::error::Result;
use crate::regress::{self, Outcome, Tolerances};
use crate::{plot, trends};
use html::{TableView, esc, table};
use polars::prelude::*;
use rpod_engine::dataset::{Dataset, Layout, completeness};
use rpod_engine::manifest::Manifest;
use rpod_engine::schema;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// A report written.
pub struct Written {
    /// The file.
    pub path: PathBuf,
    /// Its size.
    pub bytes: usize,
    /// The comparison with the baseline, where one was given.
    pub outcome: Option<Outcome>,
}

/// Writes the report of the dataset at `dir` (to `out`, default `DIR/report.html`), compared with
/// `baseline` where given, as `rpod regress` compares them.
pub fn write(
    dir: &Path,
    baseline: Option<&Path>,
    out: Option<&Path>,
    tol: &Tolerances,
) -> Result<Written> {
    let path = out.map_or_else(|| dir.join("report.html"), Path::to_path_buf);
    refuse_to_overwrite(&path)?;
    // The baseline first: a wrong one fails before the work. The candidate as `rpod regress` reads
    // it (summary.parquet where present), for the table, the trends and the verdict alike.
    let base = baseline.map(regress::load).transpose()?;
    let (ds, m) = Dataset::open_sound(dir)?;
    let (summary, trend_list) = regress::load(dir)?;
    let outcome = match (&base, baseline) {
        (Some(b), Some(bdir)) => Some((
            regress::compare(b, &(summary.clone(), trend_list.clone()), tol)?,
            b.0.clone(),
            regress::version_note(bdir, dir),
        )),
        _ => None,
    };
    let figures = plot::plot_dataset(&m, &ds, &summary, &trend_list)?;
    let mut body = String::new();
    let notes = ds.stored_manifest()?.and_then(|(_, n)| n);
    let _ = write!(
        body,
        "<h1>rpod report: {}</h1>\n<p class=\"sub\">{}engine {} · <code>{}</code></p>\n",
        esc(&m.name),
        m.description
            .as_deref()
            .map(|d| format!("{} · ", esc(d)))
            .unwrap_or_default(),
        esc(&notes
            .as_ref()
            .map_or("unrecorded".to_string(), |n| n.version.clone())),
        esc(&ds.root.display().to_string())
    );
    body.push_str(&nav(&m, &ds, baseline.is_some()));
    let mut marked = Vec::new();
    if let Some((o, base_summary, note)) = &outcome {
        let (section, m2) = verdict(o, tol, base_summary, &summary, note.as_deref(), baseline)?;
        body.push_str(&section);
        marked = m2;
    }
    body.push_str(&what_ran(&m, &ds)?);
    body.push_str(&cells(&summary, marked)?);
    body.push_str(&trends_section(&trend_list)?);
    body.push_str(&extras(&m, &ds, &summary)?);
    body.push_str(&figures_section(&figures.files, &figures.notes)?);
    body.push_str(&reproduce(&ds, baseline));
    let page = html::page(&format!("rpod report: {}", m.name), &body);
    rpod_engine::dataset::write_atomic(&path, page.as_bytes())?;
    Ok(Written {
        path,
        bytes: page.len(),
        outcome: outcome.map(|(o, _, _)| o),
    })
}

/// The links to the page's sections, those it has.
fn nav(m: &Manifest, ds: &Dataset, verdict: bool) -> String {
    let mut nav = String::from("<nav>");
    let sections = [
        ("verdict", "verdict", verdict),
        ("ran", "what ran", true),
        ("cells", "cells", true),
        ("trends", "trends", true),
        ("t-budgets-h", "budgets", ds.budgets_path().exists()),
        (
            "t-sensitivity-h",
            "error budget",
            ds.sensitivity_path().exists(),
        ),
        ("t-lincov-h", "LinCov", ds.lincov_path().exists()),
        ("safety", "safety", m.scenarios.iter().any(|sc| sc.safety)),
        ("figures", "figures", true),
        ("reproduce", "reproduce", true),
    ];
    for (id, name, _) in sections.iter().filter(|s| s.2) {
        let _ = write!(nav, "<a href=\"#{id}\">{name}</a>");
    }
    nav + "</nav>\n"
}

/// A report goes over an earlier report only: never over a folder or another file.
fn refuse_to_overwrite(path: &Path) -> Result<()> {
    let bad = |why: &str| -> crate::Error {
        rpod_engine::InputError::new(format!("{} {why}: choose another --out", path.display()))
            .for_key("--out")
            .into()
    };
    if path.is_dir() {
        return Err(bad("is a folder"));
    }
    if path.exists() {
        let head = std::fs::read(path).map_err(|e| crate::Error::io(path, e))?;
        let head = String::from_utf8_lossy(&head[..head.len().min(600)]).to_string();
        if !(head.starts_with("<!DOCTYPE html>") && head.contains("<title>rpod report")) {
            return Err(bad("exists and is not an rpod report"));
        }
    }
    Ok(())
}

/// The regression's verdict, its findings, and the moved cells' comparison figure; returns the
/// section and the cells to mark in the table.
fn verdict(
    o: &Outcome,
    tol: &Tolerances,
    base: &DataFrame,
    cand: &DataFrame,
    note: Option<&str>,
    baseline: Option<&Path>,
) -> Result<(String, Vec<(usize, String)>)> {
    let pass = o.findings.is_empty();
    let text = regress::report(o, tol);
    let mut s = format!(
        "<section id=\"verdict\" class=\"verdict {}\" data-exit-status=\"{}\"><strong>{}</strong> \
         against the baseline <code>{}</code> (exit status {} as <code>rpod regress</code>): {}\
         <details{}><summary>rpod regress's report</summary><pre>{}{}</pre></details></section>\n",
        if pass { "pass" } else { "fail" },
        u8::from(!pass),
        if pass {
            "Nothing moved"
        } else {
            "A regression"
        },
        esc(&baseline
            .map(|b| b.display().to_string())
            .unwrap_or_default()),
        u8::from(!pass),
        esc(text
            .lines()
            .find(|l| l.starts_with("regression:") || l.starts_with("consistent:"))
            .unwrap_or_default()),
        if text.lines().count() <= 12 {
            " open"
        } else {
            ""
        },
        note.map(|n| format!("{}\n", esc(n))).unwrap_or_default(),
        esc(&text)
    );
    let mut marked: Vec<(usize, String)> = Vec::new();
    for f in &o.findings {
        let Some(cell) = f.cell else { continue };
        let what = format!(
            "{} {}{}",
            f.metric,
            f.change_text(),
            f.p_adjusted
                .map(|p| format!(" (p = {p:.2e})"))
                .unwrap_or_default()
        );
        match marked.iter_mut().find(|(c, _)| *c == cell) {
            Some((_, w)) => {
                w.push_str("; ");
                w.push_str(&what);
            }
            None => marked.push((cell, what)),
        }
    }
    if !pass {
        let df = DataFrame::new_infer_height(vec![
            Column::new(
                "scope".into(),
                o.findings
                    .iter()
                    .map(|f| f.scope.clone())
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "metric".into(),
                o.findings.iter().map(|f| f.metric).collect::<Vec<_>>(),
            ),
            Column::new(
                "baseline".into(),
                o.findings.iter().map(|f| f.baseline).collect::<Vec<_>>(),
            ),
            Column::new(
                "candidate".into(),
                o.findings.iter().map(|f| f.candidate).collect::<Vec<_>>(),
            ),
            Column::new(
                "change".into(),
                o.findings.iter().map(|f| f.change).collect::<Vec<_>>(),
            ),
            Column::new(
                "p_adjusted".into(),
                o.findings.iter().map(|f| f.p_adjusted).collect::<Vec<_>>(),
            ),
        ])?;
        s.push_str("<h3>What moved</h3>\n");
        s.push_str(&table("t-findings", &df, &TableView::default(), &[])?);
        s.push_str(&compare::figures(base, cand, &o.findings)?);
        s.push_str(&compare::curves(base, cand, &o.findings)?);
    }
    Ok((s, marked))
}

fn what_ran(m: &Manifest, ds: &Dataset) -> Result<String> {
    let c = completeness(ds, &Layout::of(m))?;
    let mut s = String::from("<h2 id=\"ran\">What ran</h2>\n<dl class=\"facts\">\n");
    let mut fact = |k: &str, v: String| {
        let _ = writeln!(s, "<dt>{}</dt><dd>{}</dd>", esc(k), esc(&v));
    };
    fact("dataset", m.name.clone());
    fact("seed", m.seed.to_string());
    fact(
        "runs",
        format!(
            "{}{} in {} cells of {} scenarios",
            if m.scenarios.iter().any(|s| s.stopping.is_some()) {
                "at most "
            } else {
                ""
            },
            m.run_count(),
            m.cell_count(),
            m.scenarios.len()
        ),
    );
    fact(
        "state",
        if c.complete() {
            "complete: every part verified".into()
        } else {
            format!("partial: {}", c.describe())
        },
    );
    s.push_str("</dl>\n");
    if ds.runs_dir().is_dir() && ds.present_chunks()?.iter().next().is_some() {
        let mut counts = std::collections::BTreeMap::<String, IdxSize>::new();
        crate::table::each_part(ds, &[schema::runs::STATUS.name], |part| {
            for s in crate::table::strings(part, schema::runs::STATUS.name)? {
                *counts.entry(s.unwrap_or_default()).or_default() += 1;
            }
            Ok(())
        })?;
        let (names, runs): (Vec<String>, Vec<IdxSize>) = counts.into_iter().unzip();
        let status = DataFrame::new_infer_height(vec![
            Column::new(schema::runs::STATUS.name.into(), names),
            Column::new("runs".into(), runs),
        ])?;
        s.push_str("<h3>Runs by status</h3>\n");
        s.push_str(&table(
            "t-status",
            &status,
            &TableView::default(),
            schema::runs::ALL,
        )?);
    }
    let _ = writeln!(
        s,
        "<details><summary>The manifest</summary><pre>{}</pre></details>",
        esc(&m.text)
    );
    Ok(s)
}

/// The identity columns that tell cells apart, and the results a reader looks for first.
const RESULTS: [&str; 18] = [
    "n",
    "n_failed",
    "dv_mean_mps",
    "dv_mean_ci95_mps",
    "dv_std_mps",
    "dv_p05_mps",
    "dv_p50_mps",
    "dv_p95_mps",
    "dv_p95_ci95_high_mps",
    "dv_mismatch_mean_mps",
    "miss_mean_m",
    "miss_p95_m",
    "p_over_budget",
    "p_keep_out_violation",
    "p_abort_violation",
    "range_min_p05_m",
    "abort_range_min_p05_m",
    "converged",
];

fn cells(summary: &DataFrame, marked: Vec<(usize, String)>) -> Result<String> {
    let varying: Vec<&str> = summary
        .columns()
        .iter()
        .filter(|c| {
            schema::CELL_VALUES
                .iter()
                .chain(&schema::SAFETY_CELL_VALUES)
                .chain(&schema::NAVIGATION_CELL_VALUES)
                .chain(&schema::FAR_CELL_VALUES)
                .any(|v| v.column.name == c.name().as_str())
                && c.as_materialized_series().n_unique().is_ok_and(|n| n > 1)
        })
        .map(|c| c.name().as_str())
        .collect();
    let mut shown = vec!["cell"];
    shown.extend(varying);
    for r in RESULTS {
        if summary.column(r).is_ok_and(|c| c.null_count() < c.len()) {
            shown.push(r);
        }
    }
    let view = TableView {
        shown,
        choices: vec!["maneuver", "truth", "guidance", "impulses"],
        range: Some("size_km"),
        marked,
    };
    let all = schema::summary_columns(schema::Groups {
        safety: true,
        navigation: true,
        far: true,
        lists: false,
    });
    Ok(format!(
        "<h2 id=\"cells\">Cells</h2>\n<p class=\"sub\">Every column of summary.parquet is here (tick \
         \"every column\"); hover a header for its meaning. Intervals are 95 %.</p>\n{}",
        table("t-cells", summary, &view, &all)?
    ))
}

fn trends_section(t: &[trends::Trend]) -> Result<String> {
    let mut s = String::from("<h2 id=\"trends\">Trends and crossovers</h2>\n");
    if t.is_empty() {
        s.push_str("<p>No family of cells to fit.</p>\n");
        return Ok(s);
    }
    let _ = writeln!(s, "<pre>{}</pre>", esc(&trends::trends_text(t)));
    let df = trends::trends_frame(t)?;
    s.push_str(&table("t-trends", &df, &TableView::default(), &[])?);
    Ok(s)
}

/// The budgets, the error budget, LinCov and safety, where the dataset has them.
fn extras(m: &Manifest, ds: &Dataset, summary: &DataFrame) -> Result<String> {
    let mut s = String::new();
    let none: &[schema::Column] = &[];
    for (id, title, path, declared) in [
        (
            "t-budgets",
            "Budgets, each held against the cell's same runs",
            ds.budgets_path(),
            &schema::BUDGET_COLUMNS[..],
        ),
        (
            "t-sensitivity",
            "Error budget (Sobol indices, rpod sensitivity)",
            ds.sensitivity_path(),
            none,
        ),
        (
            "t-lincov",
            "Linear covariance beside the Monte Carlo (rpod lincov)",
            ds.lincov_path(),
            none,
        ),
    ] {
        if path.exists() {
            let df = crate::table::read_parquet(&path)?;
            let _ = writeln!(s, "<h2 id=\"{id}-h\">{}</h2>", esc(title));
            s.push_str(&table(id, &df, &TableView::default(), declared)?);
        }
    }
    if m.scenarios.iter().any(|sc| sc.safety) {
        let names: Vec<&str> = std::iter::once("cell")
            .chain(schema::summary_safety::ALL.iter().map(|c| c.name))
            .filter(|n| summary.column(n).is_ok())
            .collect();
        let df = summary.select(names)?;
        s.push_str("<h2 id=\"safety\">Safety</h2>\n");
        s.push_str(&table(
            "t-safety",
            &df,
            &TableView::default(),
            schema::summary_safety::ALL,
        )?);
    }
    Ok(s)
}

fn figures_section(files: &[PathBuf], notes: &[String]) -> Result<String> {
    let mut s = String::from("<h2 id=\"figures\">Figures</h2>\n");
    for n in notes {
        let _ = writeln!(s, "<p class=\"sub\">({})</p>", esc(n));
    }
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
    {
        let svg = std::fs::read_to_string(f).map_err(|e| crate::Error::io(f, e))?;
        let svg = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let name = f
            .file_stem()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "<figure data-figure=\"{0}\">{svg}<figcaption>{0}</figcaption></figure>",
            esc(&name)
        );
    }
    Ok(s)
}

fn reproduce(ds: &Dataset, baseline: Option<&Path>) -> String {
    let dir = ds.root.display().to_string();
    let mut cmds = format!(
        "rpod check {0}/manifest.toml\nrpod run {0}/manifest.toml --out AGAIN   # the same runs, bit for bit:\n\
         rpod regress {0} AGAIN                      # consistent, every test\nrpod summarize {0}\n\
         rpod plot {0}\nrpod report {0}",
        dir
    );
    if let Some(b) = baseline {
        let _ = write!(
            cmds,
            " --baseline {0}\nrpod regress {0} {1}",
            b.display(),
            dir
        );
    }
    format!(
        "<h2 id=\"reproduce\">How to reproduce</h2>\n<pre>{}</pre>\n<p class=\"sub\">The manifest as run \
         is <code>{}/manifest.toml</code>; any run is flown again with <code>rpod replay {} RUN</code>.</p>\n",
        esc(&cmds),
        esc(&dir),
        esc(&dir)
    )
}
