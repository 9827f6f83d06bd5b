//! Trends across cells: the power law of Δv against size for every maneuver and burn count (and every
//! other grid value), with confidence intervals; a joint fit over size and orbit radius where a dataset
//! has several altitudes; and the size at which the forced circle becomes cheaper than the NMC.

use super::table::{f64s, f64s_if_present, strings};
use crate::error::Result;
use polars::prelude::*;
use rpod_engine::schema::{runs, summary};
use rpod_engine::stats::least_squares;
use std::collections::BTreeMap;

/// The cell values that identify a family of cells along the size axis: truth, altitude, revolutions,
/// span, burns, and every dispersion.
fn key_columns() -> Vec<&'static str> {
    let mut k = vec![
        runs::TRUTH.name,
        runs::ALTITUDE_KM.name,
        runs::REVOLUTIONS.name,
        runs::SPAN_S.name,
        runs::IMPULSES.name,
    ];
    k.extend(rpod_engine::manifest::Param::dispersions().map(|p| p.name()));
    k.extend(rpod_engine::manifest::Param::orbit().map(|p| p.name()));
    k
}

/// One fitted trend.
#[derive(Clone, Debug, PartialEq)]
pub struct Trend {
    /// `power-law`, `power-law-size-radius` or `crossover`.
    pub kind: &'static str,
    /// The maneuver fitted (for a crossover, the pair).
    pub maneuver: String,
    /// For intercepts: the start direction ("V-bar", "R-bar", or the unit vector).
    pub direction: Option<String>,
    /// The family's other cell values, as `name=value` pairs, in [`key_columns`] order.
    pub key: String,
    /// The burn count of the family, where it is one.
    pub impulses: Option<f64>,
    /// The altitude of the family, where it is one.
    pub altitude_km: Option<f64>,
    /// The summary column fitted.
    pub metric: &'static str,
    /// Cells in the fit.
    pub n_points: usize,
    /// The smallest size fitted.
    pub size_min_km: f64,
    /// The largest size fitted.
    pub size_max_km: f64,
    /// The power of size.
    pub exponent: f64,
    /// The 95 % half-width of the exponent.
    pub exponent_ci95: f64,
    /// Δv at 1 km (m/s), and the 95 % interval of its log10.
    pub coefficient_mps: f64,
    /// The 95 % half-width of log10 of the coefficient.
    pub log10_coefficient_ci95: f64,
    /// The power of the orbit radius, in a joint fit over altitudes.
    pub altitude_exponent: Option<f64>,
    /// Its 95 % half-width.
    pub altitude_exponent_ci95: Option<f64>,
    /// The fit's coefficient of determination (in log-log).
    pub r2: f64,
    /// For a crossover: the size above which the forced circle is cheaper than the NMC.
    pub crossover_size_km: Option<f64>,
}

/// A family: maneuver, start direction (intercepts), and the other cell values.
type FamilyKey = (String, Option<String>, String);
type Families = BTreeMap<FamilyKey, Vec<Point>>;
/// A family's burn count and altitude.
type Meta = BTreeMap<FamilyKey, (Option<f64>, Option<f64>)>;

struct Point {
    size_km: f64,
    dv_mean: Option<f64>,
    dv_mismatch: Option<f64>,
    radius_km: f64,
}

fn fmt_key(v: &Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_else(|| "-".into())
}

fn direction_of(x: f64, y: f64, z: f64) -> String {
    let n = (x * x + y * y + z * z).sqrt();
    let (ux, uy, uz) = (x / n, y / n, z / n);
    if (uy.abs() - 1.0).abs() < 1e-9 {
        "V-bar".into()
    } else if (ux.abs() - 1.0).abs() < 1e-9 {
        "R-bar".into()
    } else {
        format!("[{ux:.3}, {uy:.3}, {uz:.3}]")
    }
}

fn fit(
    points: &[(f64, f64, f64)],
    with_radius: bool,
) -> Option<(rpod_engine::stats::LinearFit, f64)> {
    let rows: Vec<Vec<f64>> = points
        .iter()
        .map(|(s, _, r)| {
            if with_radius {
                vec![1.0, s.ln(), r.ln()]
            } else {
                vec![1.0, s.ln()]
            }
        })
        .collect();
    let y: Vec<f64> = points.iter().map(|(_, d, _)| d.ln()).collect();
    let f = least_squares(&rows, &y)?;
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let tot: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let res: f64 = rows
        .iter()
        .zip(&y)
        .map(|(r, v)| (v - r.iter().zip(&f.beta).map(|(a, b)| a * b).sum::<f64>()).powi(2))
        .sum();
    let r2 = if tot > 0.0 { 1.0 - res / tot } else { 1.0 };
    Some((f, r2))
}

/// Each family's power laws of mean Δv and of the mean mismatch against size, where the metric is
/// positive at three sizes or more.
fn power_laws(families: &Families, family_meta: &Meta) -> Vec<Trend> {
    let mut out = Vec::new();
    for ((m, direction, key), pts) in families {
        let (impulses, altitude) = family_meta[&(m.clone(), direction.clone(), key.clone())];
        for (metric, get) in [
            (
                summary::DV_MEAN_MPS.name,
                (|p: &Point| p.dv_mean) as fn(&Point) -> Option<f64>,
            ),
            (summary::DV_MISMATCH_MEAN_MPS.name, |p: &Point| {
                p.dv_mismatch
            }),
        ] {
            // Failed cells (no value) drop out; a metric not positive everywhere has no power law.
            let data: Vec<(f64, f64, f64)> = pts
                .iter()
                .filter_map(|p| get(p).map(|v| (p.size_km, v, p.radius_km)))
                .collect();
            if data.iter().any(|d| !(d.1 > 0.0 && d.0 > 0.0)) {
                continue;
            }
            let mut sizes: Vec<f64> = data.iter().map(|d| d.0).collect();
            sizes.sort_by(f64::total_cmp);
            sizes.dedup();
            if sizes.len() < 3 {
                continue;
            }
            let Some((f, r2)) = fit(&data, false) else {
                continue;
            };
            out.push(Trend {
                kind: "power-law",
                maneuver: m.clone(),
                direction: direction.clone(),
                key: key.clone(),
                impulses,
                altitude_km: altitude,
                metric,
                n_points: data.len(),
                size_min_km: sizes[0],
                size_max_km: *sizes.last().unwrap(),
                exponent: f.beta[1],
                exponent_ci95: f.ci95(1),
                coefficient_mps: f.beta[0].exp(),
                log10_coefficient_ci95: f.ci95(0) / std::f64::consts::LN_10,
                altitude_exponent: None,
                altitude_exponent_ci95: None,
                r2,
                crossover_size_km: None,
            });
        }
    }
    out
}

/// Fits every family of a summary frame.
pub fn trends(summary: &DataFrame) -> Result<Vec<Trend>> {
    let maneuver = strings(summary, runs::MANEUVER.name)?;
    let size = f64s(summary, runs::SIZE_KM.name)?;
    let (sx, sy, sz) = (
        f64s(summary, runs::START_X_KM.name)?,
        f64s(summary, runs::START_Y_KM.name)?,
        f64s(summary, runs::START_Z_KM.name)?,
    );
    let (gx, gy, gz) = (
        f64s(summary, runs::GOAL_X_KM.name)?,
        f64s(summary, runs::GOAL_Y_KM.name)?,
        f64s(summary, runs::GOAL_Z_KM.name)?,
    );
    let dv = f64s(summary, summary::DV_MEAN_MPS.name)?;
    let mis = f64s(summary, summary::DV_MISMATCH_MEAN_MPS.name)?;
    let truth = strings(summary, runs::TRUTH.name)?;
    let guidance = strings(summary, runs::GUIDANCE.name)?;
    let key_names = key_columns();
    let keys: Vec<Vec<Option<f64>>> = key_names
        .iter()
        .skip(1)
        // A summary of an older engine may lack the target orbit's columns: they are the defaults.
        .map(|c| Ok(f64s_if_present(summary, c)?.unwrap_or_else(|| vec![None; summary.height()])))
        .collect::<Result<_>>()?;
    // family -> points
    let mut families: Families = BTreeMap::new();
    let mut family_meta: Meta = BTreeMap::new();
    for i in 0..summary.height() {
        let Some(m) = maneuver[i].clone() else {
            continue;
        };
        let (size_km, direction) = match (size[i], sx[i], sy[i], sz[i]) {
            (Some(s), _, _, _) => (s, None),
            (None, Some(x), Some(y), Some(z)) => {
                let d = (
                    x - gx[i].unwrap_or(0.0),
                    y - gy[i].unwrap_or(0.0),
                    z - gz[i].unwrap_or(0.0),
                );
                (
                    (d.0 * d.0 + d.1 * d.1 + d.2 * d.2).sqrt(),
                    Some(direction_of(d.0, d.1, d.2)),
                )
            }
            _ => continue,
        };
        let mut key = format!("truth={}", truth[i].clone().unwrap_or_default());
        // CW guidance is left unsaid, so that the keys of CW-guided datasets stay as they were.
        if let Some(g) = guidance[i].as_deref().filter(|g| *g != "cw") {
            key.push_str(&format!(" guidance={g}"));
        }
        for (c, v) in key_names.iter().skip(1).zip(&keys) {
            key.push_str(&format!(" {c}={}", fmt_key(&v[i])));
        }
        let altitude = keys[0][i];
        let impulses = keys[3][i];
        let k = (m, direction, key);
        family_meta.insert(k.clone(), (impulses, altitude));
        families.entry(k).or_default().push(Point {
            size_km,
            dv_mean: dv[i],
            dv_mismatch: mis[i],
            radius_km: 6378.137 + altitude.unwrap_or(f64::NAN),
        });
    }
    let mut out = power_laws(&families, &family_meta);
    out.extend(joint_altitude_fits(&families, &family_meta));
    out.extend(crossovers(&families, &family_meta));
    let rank = |k: &str| {
        ["power-law", "power-law-size-radius", "crossover"]
            .iter()
            .position(|x| *x == k)
    };
    out.sort_by(|a, b| {
        (rank(a.kind), &a.maneuver, &a.direction, a.metric)
            .cmp(&(rank(b.kind), &b.maneuver, &b.direction, b.metric))
            .then(
                a.impulses
                    .unwrap_or(0.0)
                    .total_cmp(&b.impulses.unwrap_or(0.0)),
            )
            .then(
                a.altitude_km
                    .unwrap_or(0.0)
                    .total_cmp(&b.altitude_km.unwrap_or(0.0)),
            )
    });
    Ok(out)
}

/// Where families differ only in altitude: log Δv_mismatch = a + p log size + q log r.
fn joint_altitude_fits(families: &Families, meta: &Meta) -> Vec<Trend> {
    let mut groups: BTreeMap<(String, Option<String>, String), Vec<&Point>> = BTreeMap::new();
    let mut impulses_of = BTreeMap::new();
    for ((m, d, key), pts) in families {
        let without_alt: String = key
            .split(' ')
            .filter(|kv| !kv.starts_with("altitude_km="))
            .collect::<Vec<_>>()
            .join(" ");
        let k = (m.clone(), d.clone(), without_alt);
        impulses_of.insert(k.clone(), meta[&(m.clone(), d.clone(), key.clone())].0);
        groups.entry(k).or_default().extend(pts.iter());
    }
    let mut out = Vec::new();
    for ((m, d, key), pts) in groups {
        let impulses = impulses_of
            .get(&(m.clone(), d.clone(), key.clone()))
            .copied()
            .flatten();
        let mut radii: Vec<f64> = pts
            .iter()
            .map(|p| p.radius_km)
            .filter(|r| r.is_finite())
            .collect();
        radii.sort_by(f64::total_cmp);
        radii.dedup();
        if radii.len() < 2 {
            continue;
        }
        let data: Vec<(f64, f64, f64)> = pts
            .iter()
            .filter_map(|p| p.dv_mismatch.map(|v| (p.size_km, v, p.radius_km)))
            .collect();
        if data.iter().any(|d| !(d.1 > 0.0)) || data.len() < 4 {
            continue;
        }
        let Some((f, r2)) = fit(&data, true) else {
            continue;
        };
        let sizes: Vec<f64> = data.iter().map(|x| x.0).collect();
        out.push(Trend {
            kind: "power-law-size-radius",
            maneuver: m,
            direction: d,
            key,
            impulses,
            altitude_km: None,
            metric: summary::DV_MISMATCH_MEAN_MPS.name,
            n_points: data.len(),
            size_min_km: sizes.iter().cloned().fold(f64::INFINITY, f64::min),
            size_max_km: sizes.iter().cloned().fold(0.0, f64::max),
            exponent: f.beta[1],
            exponent_ci95: f.ci95(1),
            // Δv at 1 km about an orbit of radius 1 km is meaningless: quote it at r = 7000 km.
            coefficient_mps: (f.beta[0] + f.beta[2] * 7000f64.ln()).exp(),
            log10_coefficient_ci95: f.ci95(0) / std::f64::consts::LN_10,
            altitude_exponent: Some(f.beta[2]),
            altitude_exponent_ci95: Some(f.ci95(2)),
            r2,
            crossover_size_km: None,
        });
    }
    out
}

/// For each family key that has both an NMC and a forced circle: the sizes where the circle's mean Δv
/// crosses below the NMC's (log-log interpolation between neighbouring sizes).
fn crossovers(families: &Families, meta: &Meta) -> Vec<Trend> {
    let mut out = Vec::new();
    for ((m, d, key), nmc) in families {
        if m != "nmc" {
            continue;
        }
        let Some(circle) = families.get(&("forced-circle".to_string(), d.clone(), key.clone()))
        else {
            continue;
        };
        let mut pairs: Vec<(f64, f64)> = nmc
            .iter()
            .filter_map(|p| {
                let c = circle.iter().find(|q| q.size_km == p.size_km)?;
                Some((p.size_km, (c.dv_mean? / p.dv_mean?).ln()))
            })
            .filter(|(_, r)| r.is_finite())
            .collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (impulses, altitude) = meta[&(m.clone(), d.clone(), key.clone())];
        let mut found = None;
        for w in pairs.windows(2) {
            let ((s0, r0), (s1, r1)) = (w[0], w[1]);
            if r0 >= 0.0 && r1 < 0.0 {
                let t = r0 / (r0 - r1);
                found = Some((s0.ln() + t * (s1.ln() - s0.ln())).exp());
                break;
            }
        }
        if pairs.len() < 2 {
            continue;
        }
        out.push(Trend {
            kind: "crossover",
            maneuver: "forced-circle vs nmc".into(),
            direction: d.clone(),
            key: key.clone(),
            impulses,
            altitude_km: altitude,
            metric: summary::DV_MEAN_MPS.name,
            n_points: pairs.len(),
            size_min_km: pairs[0].0,
            size_max_km: pairs.last().unwrap().0,
            exponent: f64::NAN,
            exponent_ci95: f64::NAN,
            coefficient_mps: f64::NAN,
            log10_coefficient_ci95: f64::NAN,
            altitude_exponent: None,
            altitude_exponent_ci95: None,
            r2: f64::NAN,
            crossover_size_km: found,
        });
    }
    out
}

/// The trends as a frame (`trends.parquet`).
pub fn trends_frame(t: &[Trend]) -> Result<DataFrame> {
    let nan_none = |x: f64| if x.is_finite() { Some(x) } else { None };
    let cols = vec![
        Column::new("kind".into(), t.iter().map(|x| x.kind).collect::<Vec<_>>()),
        Column::new(
            runs::MANEUVER.name.into(),
            t.iter().map(|x| x.maneuver.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "direction".into(),
            t.iter().map(|x| x.direction.as_deref()).collect::<Vec<_>>(),
        ),
        Column::new(
            runs::IMPULSES.name.into(),
            t.iter()
                .map(|x| x.impulses.map(|v| v as u32))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            runs::ALTITUDE_KM.name.into(),
            t.iter().map(|x| x.altitude_km).collect::<Vec<_>>(),
        ),
        Column::new(
            "family".into(),
            t.iter().map(|x| x.key.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "metric".into(),
            t.iter().map(|x| x.metric).collect::<Vec<_>>(),
        ),
        Column::new(
            "n_points".into(),
            t.iter().map(|x| x.n_points as u32).collect::<Vec<_>>(),
        ),
        Column::new(
            "size_min_km".into(),
            t.iter().map(|x| x.size_min_km).collect::<Vec<_>>(),
        ),
        Column::new(
            "size_max_km".into(),
            t.iter().map(|x| x.size_max_km).collect::<Vec<_>>(),
        ),
        Column::new(
            "exponent".into(),
            t.iter().map(|x| nan_none(x.exponent)).collect::<Vec<_>>(),
        ),
        Column::new(
            "exponent_ci95".into(),
            t.iter()
                .map(|x| nan_none(x.exponent_ci95))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "coefficient_mps".into(),
            t.iter()
                .map(|x| nan_none(x.coefficient_mps))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "log10_coefficient_ci95".into(),
            t.iter()
                .map(|x| nan_none(x.log10_coefficient_ci95))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "altitude_exponent".into(),
            t.iter().map(|x| x.altitude_exponent).collect::<Vec<_>>(),
        ),
        Column::new(
            "altitude_exponent_ci95".into(),
            t.iter()
                .map(|x| x.altitude_exponent_ci95)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "r2".into(),
            t.iter().map(|x| nan_none(x.r2)).collect::<Vec<_>>(),
        ),
        Column::new(
            "crossover_size_km".into(),
            t.iter().map(|x| x.crossover_size_km).collect::<Vec<_>>(),
        ),
    ];
    Ok(DataFrame::new(t.len(), cols)?)
}

/// Each trend's label in the printout: its family's maneuver, start, burns and altitude, and where
/// that does not tell it apart from another trend of its kind and metric, the values of its family
/// key that differ (a truth, an orbit, a span).
fn labels(t: &[Trend], fam: impl Fn(&Trend) -> String) -> Vec<String> {
    let short: Vec<String> = t.iter().map(&fam).collect();
    let pairs = |j: usize| t[j].key.split(' ').collect::<Vec<&str>>();
    (0..t.len())
        .map(|i| {
            let same: Vec<usize> = (0..t.len())
                .filter(|&j| {
                    short[j] == short[i] && t[j].kind == t[i].kind && t[j].metric == t[i].metric
                })
                .collect();
            if same.len() < 2 {
                return short[i].clone();
            }
            let differing: Vec<&str> = pairs(i)
                .into_iter()
                .filter(|p| !same.iter().all(|&j| pairs(j).contains(p)))
                .collect();
            if differing.is_empty() {
                short[i].clone()
            } else {
                format!("{}, {}", short[i], differing.join(" "))
            }
        })
        .collect()
}

/// The trends as lines for the terminal.
pub fn trends_text(t: &[Trend]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let fam = |x: &Trend| {
        let mut s = x.maneuver.clone();
        if let Some(d) = &x.direction {
            s.push_str(&format!(" from {d}"));
        }
        if let Some(i) = x.impulses {
            s.push_str(&format!(", {i} burns"));
        }
        if let Some(a) = x.altitude_km {
            s.push_str(&format!(", {a} km altitude"));
        }
        s
    };
    let label = labels(t, fam);
    let w = label
        .iter()
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(0)
        .max(20);
    if t.iter().any(|x| x.kind != "crossover") {
        let _ = writeln!(
            out,
            "\nTrends (power laws of Δv against size, 95 % intervals):"
        );
    }
    for (x, l) in t.iter().zip(&label).filter(|(x, _)| x.kind == "power-law") {
        let _ = writeln!(
            out,
            "  {l:<w$} {:<22} ∝ size^{:.4} ± {:.4}   at 1 km {} m/s   r² {:.5}   ({}–{} km, {} sizes)",
            x.metric,
            x.exponent,
            x.exponent_ci95,
            super::summary::fmt_num(x.coefficient_mps),
            x.r2,
            super::summary::fmt_num(x.size_min_km),
            super::summary::fmt_num(x.size_max_km),
            x.n_points
        );
    }
    for (x, l) in t
        .iter()
        .zip(&label)
        .filter(|(x, _)| x.kind == "power-law-size-radius")
    {
        let _ = writeln!(
            out,
            "  {l:<w$} {:<22} ∝ size^{:.4} ± {:.4} · r^{:.3} ± {:.3}   r² {:.5}",
            x.metric,
            x.exponent,
            x.exponent_ci95,
            x.altitude_exponent.unwrap_or(f64::NAN),
            x.altitude_exponent_ci95.unwrap_or(f64::NAN),
            x.r2
        );
    }
    let cross: Vec<(&Trend, &String)> = t
        .iter()
        .zip(&label)
        .filter(|(x, _)| x.kind == "crossover")
        .collect();
    if !cross.is_empty() {
        let _ = writeln!(
            out,
            "\nWhere the forced circle becomes cheaper than the NMC:"
        );
        for (x, l) in cross {
            let what = match x.crossover_size_km {
                Some(s) => format!("above {} km", super::summary::fmt_num(s)),
                None => format!(
                    "never between {} and {} km",
                    super::summary::fmt_num(x.size_min_km),
                    super::summary::fmt_num(x.size_max_km)
                ),
            };
            let _ = writeln!(out, "  {l:<w$} {what}");
        }
    }
    out
}
