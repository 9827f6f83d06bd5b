//! Reading frames into plain vectors: polars reads the parts' columns, the analysis reduces them.
//! A column that is not there is an error that names it ([`f64s`], [`strings`]); a column that only
//! some datasets have (one an older engine did not write) is read with [`f64s_if_present`].

use crate::error::{Error, Result};
use polars::prelude::*;

fn missing(name: &str) -> Error {
    Error::missing_column(name, "")
}

/// A column as optional f64s (any numeric type), or an error naming it where the frame lacks it.
pub fn f64s(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>> {
    let c = df.column(name).map_err(|_| missing(name))?;
    Ok(c.cast(&DataType::Float64)?.f64()?.iter().collect())
}

/// A column as optional f64s where the frame has it.
pub fn f64s_if_present(df: &DataFrame, name: &str) -> Result<Option<Vec<Option<f64>>>> {
    if df.column(name).is_err() {
        return Ok(None);
    }
    f64s(df, name).map(Some)
}

/// A column as optional strings, or an error naming it where the frame lacks it.
pub fn strings(df: &DataFrame, name: &str) -> Result<Vec<Option<String>>> {
    let c = df.column(name).map_err(|_| missing(name))?;
    Ok(c.cast(&DataType::String)?
        .str()?
        .iter()
        .map(|s| s.map(str::to_string))
        .collect())
}

/// A column that must be there, as f64s, named with what holds it in the error.
pub fn required_f64s(df: &DataFrame, name: &str, what: &str) -> Result<Vec<Option<f64>>> {
    if df.column(name).is_err() {
        return Err(Error::missing_column(name, what));
    }
    f64s(df, name)
}

/// Reads a whole Parquet file.
pub fn read_parquet(path: &std::path::Path) -> Result<DataFrame> {
    Ok(rpod_engine::dataset::read_parquet(path, None)?)
}

/// The named columns of one Parquet file.
pub fn read_parquet_columns(path: &std::path::Path, columns: &[&str]) -> Result<DataFrame> {
    Ok(rpod_engine::dataset::read_parquet(path, Some(columns))?)
}

/// Each part's runs, their columns `names`, part by part in run order (an error where the dataset
/// holds no runs).
pub fn each_part(
    ds: &rpod_engine::dataset::Dataset,
    names: &[&str],
    mut each: impl FnMut(&DataFrame) -> Result<()>,
) -> Result<()> {
    read_each(ds.run_parts()?, names, &mut each)
}

fn read_each(
    parts: impl IntoIterator<Item = std::path::PathBuf>,
    names: &[&str],
    each: &mut impl FnMut(&DataFrame) -> Result<()>,
) -> Result<()> {
    for p in parts {
        each(&read_parquet_columns(&p, names)?)?;
    }
    Ok(())
}

/// Each part's ok runs, their columns `names`, part by part in run order, the filter a mask (none
/// where the dataset holds no runs).
pub fn each_ok_part(
    ds: &rpod_engine::dataset::Dataset,
    names: &[&str],
    mut each: impl FnMut(&DataFrame) -> Result<()>,
) -> Result<()> {
    use rpod_engine::schema::runs::STATUS;
    let mut wanted = names.to_vec();
    if !wanted.contains(&STATUS.name) {
        wanted.push(STATUS.name);
    }
    let parts = ds.sound_chunks()?.into_iter().map(|c| ds.part_path(c));
    read_each(parts, &wanted, &mut |part| {
        let ok: Vec<bool> = strings(part, STATUS.name)?
            .iter()
            .map(|s| s.as_deref() == Some(rpod_engine::record::Status::Ok.as_str()))
            .collect();
        each(&part.filter(&BooleanChunked::from_slice("ok".into(), &ok))?)
    })
}

/// Run `run`'s values of the columns `names` as its row has them, as text (a vector parameter by
/// its three components' columns).
pub fn run_values(
    ds: &rpod_engine::dataset::Dataset,
    run: u64,
    names: &[&str],
) -> Result<Vec<(String, String)>> {
    let Some(df) = ds.run_row(run)? else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for n in names {
        let cols: Vec<String> = if df.column(n).is_ok() {
            vec![n.to_string()]
        } else {
            ["x", "y", "z"]
                .iter()
                .map(|a| n.replace("_km", &format!("_{a}_km")))
                .collect()
        };
        for c in cols {
            let Ok(v) = df
                .column(&c)
                .and_then(|c| c.get(0).map(|v| v.into_static()))
            else {
                continue;
            };
            let text = match v {
                AnyValue::Float64(x) => crate::summary::fmt_num(x),
                other => other.to_string(),
            };
            out.push((c, text));
        }
    }
    Ok(out)
}

/// `left` joined with `right` on their `key` columns (integers, unique in `right`): left's columns,
/// then right's but the key. `Inner` keeps left's rows that match, ordered by key; otherwise every
/// row of left in its order, null where right has no match.
pub fn join_on(left: &DataFrame, right: &DataFrame, key: &str, inner: bool) -> Result<DataFrame> {
    let keys = |df: &DataFrame| -> Result<Vec<Option<u64>>> {
        let c = df.column(key).map_err(|_| missing(key))?;
        Ok(c.cast(&DataType::UInt64)?.u64()?.iter().collect())
    };
    let right_keys = keys(right)?;
    let at: std::collections::HashMap<u64, IdxSize> = right_keys
        .iter()
        .enumerate()
        .filter_map(|(i, k)| Some(((*k)?, i as IdxSize)))
        .collect();
    if at.len() != right_keys.iter().flatten().count() {
        return Err(Error::Polars(PolarsError::Duplicate(
            format!("`{key}` repeats a value in the frame joined on it").into(),
        )));
    }
    let mut pairs: Vec<(Option<u64>, IdxSize, Option<IdxSize>)> = keys(left)?
        .into_iter()
        .enumerate()
        .map(|(i, k)| (k, i as IdxSize, k.and_then(|k| at.get(&k).copied())))
        .filter(|(_, _, r)| !inner || r.is_some())
        .collect();
    if inner {
        pairs.sort_by_key(|(k, i, _)| (*k, *i));
    }
    let l = IdxCa::from_vec("l".into(), pairs.iter().map(|p| p.1).collect());
    let r: IdxCa = pairs.iter().map(|p| p.2).collect();
    let rest = right.drop(key)?.take(&r)?;
    Ok(left.take(&l)?.hstack(rest.columns())?)
}
