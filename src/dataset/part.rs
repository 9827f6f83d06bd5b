//! A part's Parquet file, encoded column by column with the encoding each column wants. polars'
//! writer decides per column by estimating its cardinality (a HyperLogLog pass over every float and
//! text column) and then grouping by hash; a part already tells: the values a cell fixes change only
//! between cells, and a run's results are all distinct. That decision was a third of the writer's work.
//! The file is the one polars would write: the same schema (with its Arrow schema in the metadata),
//! dictionary pages for few-valued columns and plain pages for the rest, one row group.

use crate::error::{Error, Result};
use polars::prelude::{ArrowSchema, CompatLevel, DataFrame, PolarsError, SchemaExt};
use polars_arrow::array::{Array, DictionaryArray, PrimitiveArray, Utf8ViewArray};
use polars_arrow::datatypes::{ArrowDataType, IntegerType, PhysicalType};
use polars_parquet::read::ParquetError;
use polars_parquet::write::{
    CompressionOptions, Compressor, DynIter, DynStreamingIterator, Encoding,
    FallibleStreamingIterator, FileWriter, StatisticsOptions, Version, WriteOptions,
    array_to_columns, get_dtype_encoding,
};
use std::io::Write;

/// A column with at most this many distinct values is dictionary-encoded.
const DICTIONARY_MAX: usize = 64;

/// Writes `df` as one row group.
pub fn write<W: Write>(out: W, df: &DataFrame, compression: CompressionOptions) -> Result<()> {
    let schema: ArrowSchema = df.schema().to_arrow(CompatLevel::newest());
    let options = WriteOptions {
        statistics: StatisticsOptions::default(),
        compression,
        version: Version::V1,
        data_page_size: None,
    };
    let encodings: Vec<Vec<Encoding>> = schema
        .iter_values()
        .map(|f| get_dtype_encoding(&f.dtype))
        .collect();
    let mut writer = FileWriter::try_new(out, schema, options).map_err(polars_error)?;
    let types = writer.parquet_schema().fields().to_vec();
    let mut columns = Vec::new();
    for ((column, type_), encoding) in df.columns().iter().zip(types).zip(&encodings) {
        let series = column.as_materialized_series().rechunk();
        let array = series.to_arrow(0, CompatLevel::newest());
        let (array, encoding) = match few_values(array.as_ref()) {
            Some(dictionary) => (dictionary, vec![Encoding::RleDictionary]),
            None if wants_plain(array.as_ref()) => (array, vec![Encoding::Plain]),
            None => (array, encoding.clone()),
        };
        for pages in array_to_columns(array, type_, options, &encoding).map_err(polars_error)? {
            let pages = pages.map(|page| {
                page.map_err(|e| ParquetError::FeatureNotSupported(format!("polars: {e}")))
            });
            let compressed = Compressor::new_from_vec(pages, options.compression, vec![])
                .map_err(PolarsError::from);
            columns.push(Ok(DynStreamingIterator::new(compressed)));
        }
    }
    writer
        .write(df.height() as u64, DynIter::new(columns.into_iter()))
        .map_err(polars_error)?;
    writer.end(None).map_err(polars_error)?;
    Ok(())
}

fn polars_error(e: PolarsError) -> Error {
    Error::from(e)
}

/// Floats and text that are not few-valued go plain: a dictionary attempt would only cost a pass.
fn wants_plain(array: &dyn Array) -> bool {
    matches!(
        array.dtype().to_physical_type(),
        PhysicalType::Primitive(polars_arrow::types::PrimitiveType::Float64)
            | PhysicalType::Utf8View
    )
}

/// The column as a dictionary array, when it is float or text with few distinct values (ignoring
/// nulls) in its first-seen order, as polars would build it; `None` otherwise.
fn few_values(array: &dyn Array) -> Option<Box<dyn Array>> {
    if array.null_count() == array.len() {
        return None;
    }
    match array.dtype() {
        ArrowDataType::Float64 => {
            let a = array.as_any().downcast_ref::<PrimitiveArray<f64>>()?;
            let (keys, distinct) =
                dictionary_keys(a.len(), |i| a.is_valid(i), |i| a.value(i).to_bits())?;
            let values: Vec<f64> = distinct.into_iter().map(f64::from_bits).collect();
            dictionary(array, keys, PrimitiveArray::from_vec(values).boxed())
        }
        ArrowDataType::Utf8View => {
            let a = array.as_any().downcast_ref::<Utf8ViewArray>()?;
            let (keys, distinct) = dictionary_keys(a.len(), |i| a.is_valid(i), |i| a.value(i))?;
            dictionary(
                array,
                keys,
                Utf8ViewArray::from_slice_values(distinct).boxed(),
            )
        }
        _ => None,
    }
}

fn dictionary(array: &dyn Array, keys: Vec<u32>, values: Box<dyn Array>) -> Option<Box<dyn Array>> {
    let dtype =
        ArrowDataType::Dictionary(IntegerType::UInt32, Box::new(array.dtype().clone()), false);
    let keys = PrimitiveArray::new(
        ArrowDataType::UInt32,
        keys.into(),
        array.validity().cloned(),
    );
    DictionaryArray::try_new(dtype, keys, values)
        .ok()
        .map(|d| d.boxed())
}

/// Keys into the distinct values (first seen first), or `None` past [`DICTIONARY_MAX`] of them.
/// Rows come in cell order, so most rows repeat the row before: that is checked first.
fn dictionary_keys<T: PartialEq + Copy>(
    len: usize,
    valid: impl Fn(usize) -> bool,
    value: impl Fn(usize) -> T,
) -> Option<(Vec<u32>, Vec<T>)> {
    let mut keys = Vec::with_capacity(len);
    let mut distinct: Vec<T> = Vec::new();
    let mut last: Option<(T, u32)> = None;
    for i in 0..len {
        if !valid(i) {
            keys.push(0);
            continue;
        }
        let v = value(i);
        let key = match last {
            Some((w, k)) if w == v => k,
            _ => {
                let k = match distinct.iter().position(|d| *d == v) {
                    Some(k) => k,
                    None if distinct.len() == DICTIONARY_MAX => return None,
                    None => {
                        distinct.push(v);
                        distinct.len() - 1
                    }
                } as u32;
                last = Some((v, k));
                k
            }
        };
        keys.push(key);
    }
    Some((keys, distinct))
}
