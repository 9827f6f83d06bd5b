//! Reading frames into plain vectors: the analysis works on rows, polars does the scanning and grouping.

use polars::prelude::*;
use rpod_engine::error::{Error, Result};

/// A column as optional f64s (any numeric type; absent column: all null).
pub fn f64s(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>> {
    match df.column(name) {
        Ok(c) => Ok(c.cast(&DataType::Float64)?.f64()?.iter().collect()),
        Err(_) => Ok(vec![None; df.height()]),
    }
}

/// A column as optional strings (absent column: all null).
pub fn strings(df: &DataFrame, name: &str) -> Result<Vec<Option<String>>> {
    match df.column(name) {
        Ok(c) => Ok(c
            .cast(&DataType::String)?
            .str()?
            .iter()
            .map(|s| s.map(str::to_string))
            .collect()),
        Err(_) => Ok(vec![None; df.height()]),
    }
}

/// A column that must be there, as f64s.
pub fn required_f64s(df: &DataFrame, name: &str, what: &str) -> Result<Vec<Option<f64>>> {
    if df.column(name).is_err() {
        return Err(Error::Data(format!("{what} has no column `{name}`")));
    }
    f64s(df, name)
}

/// Reads a whole Parquet file.
pub fn read_parquet(path: &std::path::Path) -> Result<DataFrame> {
    Ok(
        LazyFrame::scan_parquet(PlRefPath::try_from_path(path)?, ScanArgsParquet::default())?
            .collect()?,
    )
}

/// The named columns of one Parquet file, read eagerly (a lazy scan's planning costs more than a
/// small part's columns).
pub fn read_parquet_columns(path: &std::path::Path, columns: &[&str]) -> Result<DataFrame> {
    let file = std::fs::File::open(path).map_err(|e| rpod_engine::error::Error::io(path, e))?;
    Ok(ParquetReader::new(file)
        .with_columns(Some(columns.iter().map(|c| c.to_string()).collect()))
        .finish()?)
}
