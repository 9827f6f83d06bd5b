//! `rpod regress`: did the statistical Δv trends move between a baseline and a candidate dataset?
//!
//! Per cell: Welch's test on the mean Δv, the Brown–Forsythe test on its spread (Welch on the absolute
//! deviations from the median, robust to skewed Δv), Welch on the mean miss, and a two-proportion test
//! on the failure rate; where the summaries have them, a z test on the 95th percentile of Δv with
//! standard errors from its order-statistic intervals, and a two-proportion test on the share over
//! budget. All p values are adjusted together by Holm's method; a change is a finding only
//! when it is both significant and larger than its practical tolerance. Cells of single deterministic
//! runs compare by the tolerance alone. Per trend: a change of exponent beyond the combined 95 %
//! intervals and beyond the exponent tolerance; a crossover size that appears, vanishes or moves.

use super::summary::fmt_num;
use super::table::{f64s, f64s_if_present, read_parquet, strings};
use super::trends::Trend;
use crate::error::Result;
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::error::InputError;
use rpod_engine::schema::{runs, summary};
use rpod_engine::stats::{holm, two_proportions, two_sided_z, welch};

/// How large and how significant a change must be to count as a regression.
#[derive(Clone, Copy, Debug)]
pub struct Tolerances {
    /// Family-wise significance level after Holm's correction.
    pub alpha: f64,
    /// Relative change of a mean (Δv, miss) that matters.
    pub mean: f64,
    /// Relative change of the spread that matters.
    pub spread: f64,
    /// Absolute change of a power-law exponent that matters.
    pub exponent: f64,
    /// Change of a failure rate that matters.
    pub failure_rate: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            alpha: 0.01,
            mean: 0.01,
            spread: 0.05,
            exponent: 0.01,
            failure_rate: 0.01,
        }
    }
}

impl Tolerances {
    /// Refuses a tolerance out of range (alpha within (0, 1), the others finite and >= 0), named by
    /// the caller's keys for alpha, mean, spread and exponent.
    pub fn check(&self, keys: [&str; 4]) -> std::result::Result<(), InputError> {
        let values = [self.alpha, self.mean, self.spread, self.exponent];
        for (k, (key, v)) in keys.into_iter().zip(values).enumerate() {
            if !(v.is_finite() && v >= 0.0) || (k == 0 && !(v > 0.0 && v < 1.0)) {
                return Err(InputError::new(format!("`{v}` is out of range")).for_key(key));
            }
        }
        Ok(())
    }
}

/// "note: the baseline was written by engine X, the candidate by engine Y", where they differ.
pub fn version_note(baseline: &std::path::Path, candidate: &std::path::Path) -> Option<String> {
    let version = |dir: &std::path::Path| -> Option<String> {
        let (_, notes) = Dataset::new(dir).stored_manifest().ok()??;
        notes.map(|n| n.version)
    };
    let (vb, vc) = (version(baseline), version(candidate));
    let v = |x: Option<String>| x.unwrap_or_else(|| "an unrecorded version".into());
    (vb != vc).then(|| {
        format!(
            "note: the baseline was written by engine {}, the candidate by engine {}",
            v(vb),
            v(vc)
        )
    })
}

impl Finding {
    /// The change as the report prints it: relative in %, absolute for exponents and rates.
    pub fn change_text(&self) -> String {
        if self.metric == "exponent" || self.metric == "failure_rate" {
            format!("{:+.4}", self.change)
        } else {
            format!("{:+.2} %", self.change * 100.0)
        }
    }
}

/// A change beyond tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// Which cell or trend moved.
    pub scope: String,
    /// The cell, where a cell moved (not a trend).
    pub cell: Option<usize>,
    /// What moved (a summary or trend column).
    pub metric: &'static str,
    /// The baseline's value.
    pub baseline: f64,
    /// The candidate's value.
    pub candidate: f64,
    /// Relative change (absolute for exponents and rates).
    pub change: f64,
    /// Holm-adjusted p value (None where the comparison is deterministic or by intervals).
    pub p_adjusted: Option<f64>,
}

/// What a comparison found.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Cells compared.
    pub cells: usize,
    /// Tests made, cells' and trends'.
    pub tests: usize,
    /// The changes beyond tolerance.
    pub findings: Vec<Finding>,
    /// What could not be compared.
    pub notes: Vec<String>,
}

/// The summary columns whose tests regress runs only where both datasets have them (older engines'
/// summaries may lack them), and the test each one feeds.
pub const OPTIONAL_COLUMNS: [(&str, &str); 3] = [
    (
        summary::DV_P95_CI95_LOW_MPS.name,
        "the 95th percentile's interval test",
    ),
    (
        summary::DV_P95_CI95_HIGH_MPS.name,
        "the 95th percentile's interval test",
    ),
    (summary::P_OVER_BUDGET.name, "the budget test"),
];

/// What keeps a committed baseline at `dir` from standing for `m` run by this engine: a different
/// manifest (its fingerprint or its cells), another engine version, or a column regress's tests
/// read that its summary lacks. Empty where it stands.
pub fn baseline_problems(
    dir: &std::path::Path,
    m: &rpod_engine::manifest::Manifest,
) -> Result<Vec<String>> {
    let ds = Dataset::new(dir);
    let mut out = Vec::new();
    let Some((stored, notes)) = ds.stored_manifest()? else {
        return Ok(vec![format!("{} holds no manifest.toml", dir.display())]);
    };
    if stored.fingerprint() != m.fingerprint() {
        out.push(format!(
            "its manifest is not {} ({} cells against {})",
            m.path.display(),
            stored.cell_count(),
            m.cell_count()
        ));
    }
    match notes.map(|n| n.version) {
        Some(v) if v == rpod_engine::VERSION => {}
        Some(v) => out.push(format!(
            "written by engine {v}, this is engine {}",
            rpod_engine::VERSION
        )),
        None => out.push("it records no engine version".into()),
    }
    let summary = read_parquet(&ds.summary_path())?;
    if summary.height() as u64 != m.cell_count() {
        out.push(format!(
            "its summary has {} cells, {} has {}",
            summary.height(),
            m.path.display(),
            m.cell_count()
        ));
    }
    for (c, test) in OPTIONAL_COLUMNS {
        if c != summary::P_OVER_BUDGET.name && summary.column(c).is_err() {
            out.push(format!("its summary lacks {c}, so {test} cannot run"));
        }
    }
    Ok(out)
}

/// Loads a dataset's summary and trends (built from its runs where the files are missing), its
/// parts verified where it has them.
pub fn load(dir: &std::path::Path) -> Result<(DataFrame, Vec<Trend>)> {
    // A summary written before a part was damaged would vouch for data that no longer reads.
    let (ds, m) = Dataset::open_sound(dir)?;
    let summary = if ds.summary_path().exists() {
        read_parquet(&ds.summary_path())?
    } else {
        super::summary::summary_frame(&m, &ds)?
    };
    let trends = super::trends::trends(&summary)?;
    Ok((summary, trends))
}

/// One test before Holm's adjustment.
struct Candidate {
    scope: String,
    metric: &'static str,
    baseline: f64,
    candidate: f64,
    change: f64,
    p: f64,
    matters: bool,
}

fn rel(b: f64, c: f64, floor: f64) -> f64 {
    (c - b) / b.abs().max(floor)
}

/// A mean with its standard deviation.
#[derive(Clone, Copy, Debug)]
struct Moment {
    mean: Option<f64>,
    std: Option<f64>,
}

/// What regress reads of one cell of a summary.
#[derive(Clone, Debug)]
struct CellStats {
    maneuver: Option<String>,
    /// Runs flown to the end.
    n_ok: f64,
    /// All runs, and those that failed.
    n: Option<f64>,
    n_failed: Option<f64>,
    dv: Moment,
    /// The absolute deviations of Δv from the cell's median (Brown–Forsythe).
    dv_absdev: Moment,
    miss: Moment,
    /// The 95th percentile of Δv with its order-statistic 95 % interval.
    dv_p95: Option<(f64, f64, f64)>,
    /// The share of flown runs over the cell's budget.
    p_over_budget: Option<f64>,
    /// What tells the cell apart ([`crate::summary::cell_labels`]).
    label: String,
}

impl CellStats {
    /// Every cell of a summary, in order.
    fn read(df: &DataFrame) -> Result<Vec<CellStats>> {
        let g = |c: &str| f64s(df, c);
        // Columns a summary of an older engine may lack: their tests are not run (see `compare`).
        let maybe = |c: &str| -> Result<Vec<Option<f64>>> {
            Ok(f64s_if_present(df, c)?.unwrap_or_else(|| vec![None; df.height()]))
        };
        let moment = |m: &str, s: &str| -> Result<Vec<Moment>> {
            let (mean, std) = (g(m)?, g(s)?);
            Ok(mean
                .into_iter()
                .zip(std)
                .map(|(mean, std)| Moment { mean, std })
                .collect())
        };
        let maneuver = strings(df, runs::MANEUVER.name)?;
        let n_ok = g(summary::N_OK.name)?;
        let (n, n_failed) = (g(summary::N.name)?, g(summary::N_FAILED.name)?);
        let dv = moment(summary::DV_MEAN_MPS.name, summary::DV_STD_MPS.name)?;
        let absdev = moment(
            summary::DV_ABSDEV_MEAN_MPS.name,
            summary::DV_ABSDEV_STD_MPS.name,
        )?;
        let miss = moment(summary::MISS_MEAN_M.name, summary::MISS_STD_M.name)?;
        let p95 = (
            g(summary::DV_P95_MPS.name)?,
            maybe(summary::DV_P95_CI95_LOW_MPS.name)?,
            maybe(summary::DV_P95_CI95_HIGH_MPS.name)?,
        );
        let over = maybe(summary::P_OVER_BUDGET.name)?;
        let labels = crate::summary::cell_labels(df);
        Ok((0..df.height())
            .map(|i| CellStats {
                label: labels[i].clone(),
                maneuver: maneuver[i].clone(),
                n_ok: n_ok[i].unwrap_or(0.0),
                n: n[i],
                n_failed: n_failed[i],
                dv: dv[i],
                dv_absdev: absdev[i],
                miss: miss[i],
                dv_p95: match (p95.0[i], p95.1[i], p95.2[i]) {
                    (Some(v), Some(lo), Some(hi)) => Some((v, lo, hi)),
                    _ => None,
                },
                p_over_budget: over[i],
            })
            .collect())
    }

    /// How findings name the cell: its number and what tells it apart from the others.
    fn scope(&self, i: usize) -> String {
        format!("cell {i} ({})", self.label)
    }
}

/// Welch's test of two cells' means of one metric (by the tolerance alone where a cell is one
/// deterministic run); `None` where either has no value.
fn compare_moments(
    scope: &str,
    metric: &'static str,
    (b, nb): (Moment, f64),
    (c, nc): (Moment, f64),
    tol_rel: f64,
    floor: f64,
) -> Option<Candidate> {
    let (bm, cm) = (b.mean?, c.mean?);
    let change = rel(bm, cm, floor);
    let (s1, s2) = (b.std.unwrap_or(0.0), c.std.unwrap_or(0.0));
    let p = if nb >= 2.0 && nc >= 2.0 && (s1 > 0.0 || s2 > 0.0) {
        welch(bm, s1, nb, cm, s2, nc).1
    } else if bm == cm {
        1.0
    } else {
        0.0 // deterministic cells: any difference is real; the tolerance decides
    };
    Some(Candidate {
        scope: scope.to_string(),
        metric,
        baseline: bm,
        candidate: cm,
        change,
        p,
        matters: change.abs() > tol_rel,
    })
}

/// The two-proportion test of the cells' failure rates.
fn compare_failures(
    scope: &str,
    b: &CellStats,
    c: &CellStats,
    tol: &Tolerances,
) -> Option<Candidate> {
    let (na, nb, fa, fb) = (b.n?, c.n?, b.n_failed?, c.n_failed?);
    let (ra, rb) = (fa / na, fb / nb);
    let p = two_proportions(fa, na, fb, nb);
    Some(Candidate {
        scope: scope.to_string(),
        metric: "failure_rate",
        baseline: ra,
        candidate: rb,
        change: rb - ra,
        p,
        matters: (rb - ra).abs() > tol.failure_rate,
    })
}

/// The test of the cells' 95th percentiles of Δv: a z test whose standard errors come from the
/// order-statistic 95 % intervals (half their width over 1.96), so that a tail that moves while the
/// mean holds is found. Where either cell has no interval (too few runs), no test.
fn compare_p95(scope: &str, b: &CellStats, c: &CellStats, tol: &Tolerances) -> Option<Candidate> {
    let ((bv, bl, bh), (cv, cl, ch)) = (b.dv_p95?, c.dv_p95?);
    let se = (((bh - bl) / 3.92).powi(2) + ((ch - cl) / 3.92).powi(2)).sqrt();
    let p = two_sided_z(cv - bv, se);
    let change = rel(bv, cv, 1e-9);
    Some(Candidate {
        scope: scope.to_string(),
        metric: summary::DV_P95_MPS.name,
        baseline: bv,
        candidate: cv,
        change,
        p,
        matters: change.abs() > tol.mean,
    })
}

/// The two-proportion test of the cells' shares over budget.
fn compare_budget(
    scope: &str,
    b: &CellStats,
    c: &CellStats,
    tol: &Tolerances,
) -> Option<Candidate> {
    let (ra, rb, na, nb) = (b.p_over_budget?, c.p_over_budget?, b.n_ok, c.n_ok);
    let p = two_proportions(ra * na, na, rb * nb, nb);
    Some(Candidate {
        scope: scope.to_string(),
        metric: summary::P_OVER_BUDGET.name,
        baseline: ra,
        candidate: rb,
        change: rb - ra,
        p,
        matters: (rb - ra).abs() > tol.failure_rate,
    })
}

/// The tests of one cell: mean Δv, its spread (where both cells have several runs), mean miss and
/// failure rate.
fn cell_tests(i: usize, b: &CellStats, c: &CellStats, tol: &Tolerances) -> Vec<Candidate> {
    let scope = b.scope(i);
    let (nb, nc) = (b.n_ok, c.n_ok);
    let mut out = Vec::new();
    out.extend(compare_moments(
        &scope,
        summary::DV_MEAN_MPS.name,
        (b.dv, nb),
        (c.dv, nc),
        tol.mean,
        1e-9,
    ));
    if nb >= 2.0 && nc >= 2.0 {
        out.extend(compare_moments(
            &scope,
            "dv_spread_mps",
            (b.dv_absdev, nb),
            (c.dv_absdev, nc),
            tol.spread,
            1e-9,
        ));
    }
    out.extend(compare_moments(
        &scope,
        summary::MISS_MEAN_M.name,
        (b.miss, nb),
        (c.miss, nc),
        tol.mean,
        1e-3,
    ));
    out.extend(compare_failures(&scope, b, c, tol));
    out.extend(compare_p95(&scope, b, c, tol));
    out.extend(compare_budget(&scope, b, c, tol));
    out
}

/// What differs between two summaries of different grids: the cell counts and the cells each has
/// that the other does not, by what tells them apart.
fn grids_differ(bs: &DataFrame, cs: &DataFrame) -> String {
    let (bl, cl) = (
        crate::summary::cell_labels(bs),
        crate::summary::cell_labels(cs),
    );
    let only = |a: &[String], b: &[String]| -> Vec<String> {
        let v: Vec<String> = a.iter().filter(|x| !b.contains(x)).cloned().collect();
        let n = v.len();
        let mut shown: Vec<String> = v.into_iter().take(3).collect();
        if n > 3 {
            shown.push(format!("and {} more", n - 3));
        }
        shown
    };
    let (ob, oc) = (only(&bl, &cl), only(&cl, &bl));
    let mut msg = format!(
        "the datasets have {} and {} cells: regress compares two runs of one experiment's grid",
        bs.height(),
        cs.height()
    );
    if !ob.is_empty() {
        msg.push_str(&format!("; only the baseline has {}", ob.join(", ")));
    }
    if !oc.is_empty() {
        msg.push_str(&format!("; only the candidate has {}", oc.join(", ")));
    }
    msg
}

/// Compares a candidate dataset's summary and trends with a baseline's.
pub fn compare(
    base: &(DataFrame, Vec<Trend>),
    cand: &(DataFrame, Vec<Trend>),
    tol: &Tolerances,
) -> Result<Outcome> {
    let (bs, bt) = base;
    let (cs, ct) = cand;
    if bs.height() != cs.height() {
        return Err(InputError::new(grids_differ(bs, cs)).into());
    }
    let (bcells, ccells) = (CellStats::read(bs)?, CellStats::read(cs)?);
    if let Some(i) = (0..bcells.len()).find(|&i| bcells[i].maneuver != ccells[i].maneuver) {
        return Err(InputError::new(format!(
            "cell {i} is {} in the baseline and {} in the candidate: the grids differ",
            bcells[i].maneuver.clone().unwrap_or_default(),
            ccells[i].maneuver.clone().unwrap_or_default()
        ))
        .into());
    }
    let tests: Vec<(usize, Candidate)> = bcells
        .iter()
        .zip(&ccells)
        .enumerate()
        .flat_map(|(i, (b, c))| cell_tests(i, b, c, tol).into_iter().map(move |t| (i, t)))
        .collect();
    let adjusted = holm(&tests.iter().map(|(_, c)| c.p).collect::<Vec<_>>());
    let mut out = Outcome {
        cells: bs.height(),
        tests: tests.len(),
        ..Default::default()
    };
    let mut skipped: Vec<&str> = Vec::new();
    for (c, test) in OPTIONAL_COLUMNS {
        let (inb, inc) = (bs.column(c).is_ok(), cs.column(c).is_ok());
        if inb != inc && !skipped.contains(&test) {
            skipped.push(test);
            out.notes.push(format!(
                "not run: {test}: {} lacks {c} (refresh it with this engine)",
                if inb { "the candidate" } else { "the baseline" }
            ));
        }
    }
    for ((cell, c), p) in tests.iter().zip(&adjusted) {
        if c.matters && *p < tol.alpha {
            out.findings.push(Finding {
                scope: c.scope.clone(),
                cell: Some(*cell),
                metric: c.metric,
                baseline: c.baseline,
                candidate: c.candidate,
                change: c.change,
                p_adjusted: Some(*p),
            });
        }
    }
    compare_trends(bt, ct, tol, &mut out);
    Ok(out)
}

/// Trends matched by kind, maneuver, direction, burns and metric, in order of appearance: an
/// exponent that moved beyond the combined 95 % intervals and the tolerance, or a crossover size
/// that appeared, vanished or moved.
fn compare_trends(bt: &[Trend], ct: &[Trend], tol: &Tolerances, out: &mut Outcome) {
    let key = |t: &Trend| {
        (
            t.kind,
            t.maneuver.clone(),
            t.direction.clone(),
            t.impulses.map(|v| v as u64),
            t.metric,
        )
    };
    let mut used = vec![false; ct.len()];
    for b in bt {
        let Some(j) = (0..ct.len()).find(|&j| !used[j] && key(&ct[j]) == key(b)) else {
            out.notes.push(format!(
                "trend {} {} {:?} has no match in the candidate",
                b.kind, b.maneuver, b.impulses
            ));
            continue;
        };
        used[j] = true;
        let c = &ct[j];
        let scope = format!(
            "trend {}{}{}",
            b.maneuver,
            b.direction
                .as_ref()
                .map(|d| format!(" from {d}"))
                .unwrap_or_default(),
            b.impulses
                .map(|k| format!(" {k} burns"))
                .unwrap_or_default()
        );
        out.tests += 1;
        if b.kind == "crossover" {
            let (x, y) = (b.crossover_size_km, c.crossover_size_km);
            let moved = match (x, y) {
                (Some(x), Some(y)) => (y / x).ln().abs() > 5.0 * tol.mean,
                (None, None) => false,
                _ => true,
            };
            if moved {
                out.findings.push(Finding {
                    cell: None,
                    scope,
                    metric: "crossover_size_km",
                    baseline: x.unwrap_or(f64::NAN),
                    candidate: y.unwrap_or(f64::NAN),
                    change: match (x, y) {
                        (Some(x), Some(y)) => y / x - 1.0,
                        _ => f64::NAN,
                    },
                    p_adjusted: None,
                });
            }
            continue;
        }
        let d = c.exponent - b.exponent;
        let band = (b.exponent_ci95.powi(2) + c.exponent_ci95.powi(2)).sqrt();
        if d.abs() > tol.exponent && !(d.abs() <= band) {
            out.findings.push(Finding {
                cell: None,
                scope: format!("{scope} {}", b.metric),
                metric: "exponent",
                baseline: b.exponent,
                candidate: c.exponent,
                change: d,
                p_adjusted: None,
            });
        }
    }
}

/// The outcome in words: one line when consistent, else a table of what moved.
pub fn report(o: &Outcome, tol: &Tolerances) -> String {
    use std::fmt::Write;
    let mut w = String::new();
    for n in &o.notes {
        let _ = writeln!(w, "note: {n}");
    }
    if o.findings.is_empty() {
        let _ = writeln!(
            w,
            "consistent: {} tests over {} cells and their trends; nothing moved beyond tolerance (alpha {} after Holm; means {} %, spread {} %, exponents {})",
            o.tests,
            o.cells,
            tol.alpha,
            tol.mean * 100.0,
            tol.spread * 100.0,
            tol.exponent
        );
        return w;
    }
    let _ = writeln!(
        w,
        "regression: {} of {} tests moved beyond tolerance",
        o.findings.len(),
        o.tests
    );
    let rows: Vec<[String; 6]> = o
        .findings
        .iter()
        .map(|f| {
            let change = f.change_text();
            [
                f.scope.clone(),
                f.metric.to_string(),
                fmt_num(f.baseline),
                fmt_num(f.candidate),
                change,
                f.p_adjusted
                    .map(|p| format!("{p:.2e}"))
                    .unwrap_or_else(|| "-".into()),
            ]
        })
        .collect();
    let head = [
        "where",
        "what",
        "baseline",
        "candidate",
        "change",
        "p (Holm)",
    ];
    let widths: Vec<usize> = (0..6)
        .map(|j| {
            rows.iter()
                .map(|r| r[j].len())
                .chain([head[j].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |r: &[String]| {
        r.iter()
            .zip(&widths)
            .map(|(s, wd)| format!("{s:<wd$}"))
            .collect::<Vec<_>>()
            .join("  ")
    };
    let _ = writeln!(w, "{}", line(&head.map(String::from)));
    for r in &rows {
        let _ = writeln!(w, "{}", line(r));
    }
    w
}
