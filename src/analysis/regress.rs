//! `rpod regress`: did the statistical Δv trends move between a baseline and a candidate dataset?
//!
//! Per cell: Welch's test on the mean Δv, the Brown–Forsythe test on its spread (Welch on the absolute
//! deviations from the median, robust to skewed Δv), Welch on the mean miss, and a two-proportion test
//! on the failure rate. All p values are adjusted together by Holm's method; a change is a finding only
//! when it is both significant and larger than its practical tolerance. Cells of single deterministic
//! runs compare by the tolerance alone. Per trend: a change of exponent beyond the combined 95 %
//! intervals and beyond the exponent tolerance; a crossover size that appears, vanishes or moves.

use super::stats::{holm, welch};
use super::summary::fmt_num;
use super::table::{f64s, read_parquet, strings};
use super::trends::Trend;
use crate::dataset::Dataset;
use crate::error::{InputError, Result};
use polars::prelude::*;
use statrs::distribution::{ContinuousCDF, Normal};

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

#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    pub scope: String,
    pub metric: &'static str,
    pub baseline: f64,
    pub candidate: f64,
    /// Relative change (absolute for exponents and rates).
    pub change: f64,
    /// Holm-adjusted p value (None where the comparison is deterministic or by intervals).
    pub p_adjusted: Option<f64>,
}

#[derive(Clone, Debug, Default)]
pub struct Outcome {
    pub cells: usize,
    pub tests: usize,
    pub findings: Vec<Finding>,
    pub notes: Vec<String>,
}

/// Loads a dataset's summary and trends (built from its runs where the files are missing).
pub fn load(dir: &std::path::Path) -> Result<(DataFrame, Vec<Trend>)> {
    let ds = Dataset::new(dir);
    let (m, _) = ds.stored_manifest()?.ok_or_else(|| {
        InputError::new(format!(
            "{} is not an rpod dataset (no manifest.toml)",
            dir.display()
        ))
    })?;
    let summary = if ds.summary_path().exists() {
        read_parquet(&ds.summary_path())?
    } else {
        super::summary::summary_frame(&m, &ds)?
    };
    let trends = super::trends::trends(&summary)?;
    Ok((summary, trends))
}

struct Cand {
    scope: String,
    metric: &'static str,
    b: f64,
    c: f64,
    change: f64,
    p: f64,
    matters: bool,
}

fn rel(b: f64, c: f64, floor: f64) -> f64 {
    (c - b) / b.abs().max(floor)
}

pub fn compare(
    base: &(DataFrame, Vec<Trend>),
    cand: &(DataFrame, Vec<Trend>),
    tol: &Tolerances,
) -> Result<Outcome> {
    let (bs, bt) = base;
    let (cs, ct) = cand;
    if bs.height() != cs.height() {
        return Err(InputError::new(format!(
            "the datasets have {} and {} cells: regress compares two runs of one experiment's grid",
            bs.height(),
            cs.height()
        ))
        .into());
    }
    let (bm, cm) = (strings(bs, "maneuver")?, strings(cs, "maneuver")?);
    if let Some(i) = (0..bm.len()).find(|&i| bm[i] != cm[i]) {
        return Err(InputError::new(format!(
            "cell {i} is {} in the baseline and {} in the candidate: the grids differ",
            bm[i].clone().unwrap_or_default(),
            cm[i].clone().unwrap_or_default()
        ))
        .into());
    }
    let g = |df: &DataFrame, c: &str| f64s(df, c);
    let (bn, cn) = (g(bs, "n_ok")?, g(cs, "n_ok")?);
    let (bmean, cmean) = (g(bs, "dv_mean_mps")?, g(cs, "dv_mean_mps")?);
    let (bstd, cstd) = (g(bs, "dv_std_mps")?, g(cs, "dv_std_mps")?);
    let (bad, cad) = (g(bs, "dv_absdev_mean_mps")?, g(cs, "dv_absdev_mean_mps")?);
    let (bads, cads) = (g(bs, "dv_absdev_std_mps")?, g(cs, "dv_absdev_std_mps")?);
    let (bmiss, cmiss) = (g(bs, "miss_mean_m")?, g(cs, "miss_mean_m")?);
    let (bmisss, cmisss) = (g(bs, "miss_std_m")?, g(cs, "miss_std_m")?);
    let (bnall, cnall) = (g(bs, "n")?, g(cs, "n")?);
    let (bfail, cfail) = (g(bs, "n_failed")?, g(cs, "n_failed")?);
    let sizes = g(bs, "size_km")?;
    let imp = g(bs, "impulses")?;
    let mut cands: Vec<Cand> = Vec::new();
    let unit = Normal::new(0.0, 1.0).expect("unit normal");
    for i in 0..bs.height() {
        let scope = format!(
            "cell {i} {}{}{}",
            bm[i].clone().unwrap_or_default(),
            sizes[i]
                .map(|s| format!(" {} km", fmt_num(s)))
                .unwrap_or_default(),
            imp[i].map(|k| format!(" {k} burns")).unwrap_or_default()
        );
        let (n1, n2) = (bn[i].unwrap_or(0.0), cn[i].unwrap_or(0.0));
        let mut push = |metric,
                        b: Option<f64>,
                        s1: Option<f64>,
                        c: Option<f64>,
                        s2: Option<f64>,
                        tol_rel: f64,
                        floor: f64| {
            let (Some(b), Some(c)) = (b, c) else { return };
            let change = rel(b, c, floor);
            let (s1, s2) = (s1.unwrap_or(0.0), s2.unwrap_or(0.0));
            let p = if n1 >= 2.0 && n2 >= 2.0 && (s1 > 0.0 || s2 > 0.0) {
                welch(b, s1, n1, c, s2, n2).1
            } else if b == c {
                1.0
            } else {
                0.0 // deterministic cells: any difference is real; the tolerance decides
            };
            cands.push(Cand {
                scope: scope.clone(),
                metric,
                b,
                c,
                change,
                p,
                matters: change.abs() > tol_rel,
            });
        };
        push(
            "dv_mean_mps",
            bmean[i],
            bstd[i],
            cmean[i],
            cstd[i],
            tol.mean,
            1e-9,
        );
        if n1 >= 2.0 && n2 >= 2.0 {
            push(
                "dv_spread_mps",
                bad[i],
                bads[i],
                cad[i],
                cads[i],
                tol.spread,
                1e-9,
            );
        }
        push(
            "miss_mean_m",
            bmiss[i],
            bmisss[i],
            cmiss[i],
            cmisss[i],
            tol.mean,
            1e-3,
        );
        if let (Some(na), Some(nb), Some(fa), Some(fb)) = (bnall[i], cnall[i], bfail[i], cfail[i]) {
            let (ra, rb) = (fa / na, fb / nb);
            let pooled = (fa + fb) / (na + nb);
            let se = (pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb)).sqrt();
            let p = if se > 0.0 {
                2.0 * unit.cdf(-((rb - ra) / se).abs())
            } else if ra == rb {
                1.0
            } else {
                0.0
            };
            cands.push(Cand {
                scope: scope.clone(),
                metric: "failure_rate",
                b: ra,
                c: rb,
                change: rb - ra,
                p,
                matters: (rb - ra).abs() > tol.failure_rate,
            });
        }
    }
    let adjusted = holm(&cands.iter().map(|c| c.p).collect::<Vec<_>>());
    let mut out = Outcome {
        cells: bs.height(),
        tests: cands.len(),
        ..Default::default()
    };
    for (c, p) in cands.iter().zip(&adjusted) {
        if c.matters && *p < tol.alpha {
            out.findings.push(Finding {
                scope: c.scope.clone(),
                metric: c.metric,
                baseline: c.b,
                candidate: c.c,
                change: c.change,
                p_adjusted: Some(*p),
            });
        }
    }
    // Trends: matched by kind, maneuver, direction, burns and metric, in order of appearance.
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
            let moved = match (b.crossover_size_km, c.crossover_size_km) {
                (Some(x), Some(y)) => (y / x).ln().abs() > 5.0 * tol.mean,
                (None, None) => false,
                _ => true,
            };
            if moved {
                out.findings.push(Finding {
                    scope,
                    metric: "crossover_size_km",
                    baseline: b.crossover_size_km.unwrap_or(f64::NAN),
                    candidate: c.crossover_size_km.unwrap_or(f64::NAN),
                    change: match (b.crossover_size_km, c.crossover_size_km) {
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
                scope: format!("{scope} {}", b.metric),
                metric: "exponent",
                baseline: b.exponent,
                candidate: c.exponent,
                change: d,
                p_adjusted: None,
            });
        }
    }
    Ok(out)
}

pub fn print(o: &Outcome, tol: &Tolerances) {
    use std::io::Write;
    let mut w = std::io::stdout().lock();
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
        return;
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
            let change = if f.metric == "exponent" || f.metric == "failure_rate" {
                format!("{:+.4}", f.change)
            } else {
                format!("{:+.2} %", f.change * 100.0)
            };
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
}
