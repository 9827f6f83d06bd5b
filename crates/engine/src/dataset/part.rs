//! A part's Parquet file, encoded column by column with the encoding each column wants. polars'
//! writer decides per column by estimating its cardinality (a HyperLogLog pass over every float and
//! text column) and then grouping by hash; a part already tells: the values a cell fixes change only
//! between cells, and a run's results are all distinct. That decision was a third of the writer's work.
//! The file reads back as the one polars would write (same schema, with its Arrow schema in the
//! metadata; same rows): dictionary pages for few-valued columns, plain pages for the rest, one row
//! group, min and max statistics for every column.

use super::list_columns;
use crate::error::Result;
use crate::record::RunRecord;
use crate::schema::{Groups, Values, runs_columns};
use polars::prelude::{ArrowField, ArrowSchema, CompatLevel, PolarsError};
use polars_arrow::array::{Array, BooleanArray, DictionaryArray, PrimitiveArray, Utf8ViewArray};
use polars_arrow::bitmap::Bitmap;
use polars_arrow::datatypes::{ArrowDataType, IntegerType};
use polars_arrow::types::NativeType;
use polars_parquet::read::ParquetError;
use polars_parquet::write::{
    CompressionOptions, Compressor, DynIter, DynStreamingIterator, Encoding,
    FallibleStreamingIterator, FileWriter, KeyValue, StatisticsOptions, Version, WriteOptions,
    array_to_columns, get_dtype_encoding, schema_to_metadata_key,
};
use std::io::Write;

/// A column with at most this many distinct values is dictionary-encoded.
const DICTIONARY_MAX: usize = 64;

/// Writes a part's records as one row group, with the column groups `groups` asks for and its
/// check `footer` under [`super::PART_KEY`] beside the Arrow schema.
pub fn write<W: Write>(
    out: W,
    records: &[RunRecord],
    groups: Groups,
    compression: CompressionOptions,
    footer: &str,
) -> Result<()> {
    let mut fields = Vec::new();
    let mut arrays: Vec<(Box<dyn Array>, Option<Encoding>, CompressionOptions)> = Vec::new();
    for (name, values) in runs_columns(records, groups) {
        let (dtype, array) = match values {
            Values::U64(v) => (ArrowDataType::UInt64, PrimitiveArray::from_vec(v).boxed()),
            Values::U32(v) => (ArrowDataType::UInt32, plain(&v)),
            Values::F64(v) => (ArrowDataType::Float64, floats(&v)),
            Values::Text(v) => (ArrowDataType::Utf8View, text(&v)),
            Values::Bool(v) => (ArrowDataType::Boolean, BooleanArray::from(v).boxed()),
        };
        fields.push(ArrowField::new(name.into(), dtype, true));
        let encoding = match array.dtype() {
            ArrowDataType::Dictionary(..) => Some(Encoding::RleDictionary),
            ArrowDataType::Float64 | ArrowDataType::Utf8View => Some(Encoding::Plain),
            // Integers: polars' own choice, by their range (cheap).
            _ => None,
        };
        // Snappy finds nothing to shorten in a run's own numbers (every float of a plain page
        // distinct, the seeds random: 1.000 of their size, measured), only time to spend on them;
        // those pages are stored as they are. zstd does shorten them (by about 8 %).
        let incompressible = (array.dtype() == &ArrowDataType::Float64 || name == "seed")
            && matches!(compression, CompressionOptions::Snappy);
        let compression = if incompressible {
            CompressionOptions::Uncompressed
        } else {
            compression
        };
        arrays.push((array, encoding, compression));
    }
    if groups.lists {
        for column in list_columns(records, groups)? {
            let series = column.as_materialized_series().rechunk();
            fields.push(series.field().to_arrow(CompatLevel::newest()));
            arrays.push((series.to_arrow(0, CompatLevel::newest()), None, compression));
        }
    }
    let schema: ArrowSchema = fields.into_iter().map(|f| (f.name.clone(), f)).collect();
    let options = WriteOptions {
        statistics: StatisticsOptions::default(),
        compression,
        version: Version::V1,
        data_page_size: None,
    };
    let metadata = vec![
        schema_to_metadata_key(&schema),
        KeyValue::new(super::PART_KEY.to_string(), footer.to_string()),
    ];
    let mut writer = FileWriter::try_new(out, schema, options)?;
    let types = writer.parquet_schema().fields().to_vec();
    let mut columns = Vec::new();
    for ((array, encoding, compression), type_) in arrays.into_iter().zip(types) {
        let encoding = match encoding {
            Some(e) => vec![e],
            None => get_dtype_encoding(array.dtype()),
        };
        for pages in array_to_columns(array, type_, options, &encoding)? {
            let pages = pages.map(|page| {
                page.map_err(|e| ParquetError::FeatureNotSupported(format!("polars: {e}")))
            });
            let compressed =
                Compressor::new_from_vec(pages, compression, vec![]).map_err(PolarsError::from);
            columns.push(Ok(DynStreamingIterator::new(compressed)));
        }
    }
    writer.write(records.len() as u64, DynIter::new(columns.into_iter()))?;
    writer.end(Some(metadata))?;
    Ok(())
}

/// A float column: a dictionary when it has few values (by their bits, so NaN is one value and 0.0
/// and -0.0 two), else plain.
fn floats(v: &[Option<f64>]) -> Box<dyn Array> {
    match dictionary_keys(v.len(), |i| v[i].map(f64::to_bits)) {
        Some((keys, distinct)) => {
            let values: Vec<f64> = distinct.into_iter().map(f64::from_bits).collect();
            dictionary(keys, v, PrimitiveArray::from_vec(values).boxed())
        }
        None => plain(v),
    }
}

/// A numeric column as it is, without a validity mask when it has no nulls.
fn plain<T: NativeType>(v: &[Option<T>]) -> Box<dyn Array> {
    if v.iter().all(Option::is_some) {
        PrimitiveArray::from_vec(v.iter().flatten().copied().collect()).boxed()
    } else {
        PrimitiveArray::<T>::from(v).boxed()
    }
}

fn text(v: &[Option<&str>]) -> Box<dyn Array> {
    match dictionary_keys(v.len(), |i| v[i]) {
        Some((keys, distinct)) => {
            dictionary(keys, v, Utf8ViewArray::from_slice_values(distinct).boxed())
        }
        None => Utf8ViewArray::from_slice(v).boxed(),
    }
}

/// The dictionary array of `keys` into `values`, null where `v` is.
fn dictionary<T>(keys: Vec<u32>, v: &[Option<T>], values: Box<dyn Array>) -> Box<dyn Array> {
    let dtype =
        ArrowDataType::Dictionary(IntegerType::UInt32, Box::new(values.dtype().clone()), false);
    let validity = v
        .iter()
        .any(Option::is_none)
        .then(|| Bitmap::from_iter(v.iter().map(Option::is_some)));
    let keys = PrimitiveArray::new(ArrowDataType::UInt32, keys.into(), validity);
    DictionaryArray::try_new(dtype, keys, values)
        .expect("keys index the distinct values")
        .boxed()
}

/// Keys into the distinct values (first seen first), or `None` past [`DICTIONARY_MAX`] of them.
/// Rows come in cell order, so most rows repeat the row before: that is checked first.
fn dictionary_keys<T: PartialEq + Copy>(
    len: usize,
    value: impl Fn(usize) -> Option<T>,
) -> Option<(Vec<u32>, Vec<T>)> {
    let mut keys = Vec::with_capacity(len);
    let mut distinct: Vec<T> = Vec::new();
    let mut last: Option<(T, u32)> = None;
    for i in 0..len {
        let Some(v) = value(i) else {
            keys.push(0);
            continue;
        };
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
    // A column of nulls only is no dictionary: plain pages hold it in its definition levels.
    (!distinct.is_empty()).then_some((keys, distinct))
}
