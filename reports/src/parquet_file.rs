//! A recording as Parquet: one row per row of the recording, every column under its CSV name
//! (the names carry the units), a number column as Float64, Int64 or UInt64 as the caller
//! declares it, a column with text as Utf8; each number column's unit (`unit.<column>`, and
//! `unit` in the field's own metadata) and the caller's pairs (e.g. the scenario and the end
//! record) as the file's key-value metadata. zstd level 1 (the zstd the MCAP writer uses).
//!
//! The file is written under a temporary name (`<name>.tmp`), synced and renamed, so it is
//! whole or absent. Bad input is an error naming the file, never a panic: a cell of an integer
//! column that is not a whole number within ±2^53 (the largest an f64 column holds exactly),
//! or a number column with text in it.

use crate::columns::Columns;
use crate::mcap_file::unit_of;
use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The largest whole number an f64 holds exactly (and so the largest a [`Columns`] integer
/// cell can be known to be): 2^53.
const EXACT_INTEGER_MAX: f64 = 9_007_199_254_740_992.0;

/// The Parquet (Arrow) type of a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A float (`t_s`, `y_cm`, ...); `NaN` and `inf` kept as they are.
    Float64,
    /// A signed whole number (`u_steps`).
    Int64,
    /// An unsigned whole number (`seq`, flags, bit masks).
    UInt64,
    /// Text (`health`, a flags column).
    Utf8,
}

/// What goes into the file besides the columns.
#[derive(Clone, Debug, Default)]
pub struct ParquetExtras {
    /// The type of a column by its name (the integer columns); a column not named here is
    /// Utf8 when it holds text, else Float64.
    pub kinds: Vec<(String, Kind)>,
    /// Key-value pairs of the file's metadata, after the units (e.g. `scenario`, `end.rows`).
    pub metadata: Vec<(String, String)>,
}

/// What was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ParquetStats {
    /// Rows written: every row of the recording.
    pub rows: u64,
    /// Columns written: every column of the recording.
    pub columns: usize,
    /// The file's size \[bytes\].
    pub bytes: u64,
}

/// Failure to write the Parquet file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ParquetError {
    /// The Parquet file.
    pub path: String,
    /// What went wrong (the column and row, the writer's or the file system's message).
    pub message: String,
}

/// The type column `i` of `cols` is written as.
fn kind_of(cols: &Columns, i: usize, kinds: &HashMap<&str, Kind>) -> Kind {
    match kinds.get(cols.names[i].as_str()) {
        Some(k) => *k,
        None if cols.text[i].is_some() => Kind::Utf8,
        None => Kind::Float64,
    }
}

/// Cell `v` (row `row`, 0-based) of the integer column `name` as a whole number in ±2^53, and
/// not negative unless `signed`.
fn whole(name: &str, row: usize, v: f64, signed: bool) -> Result<f64, String> {
    let fits = v.is_finite() && v.fract() == 0.0 && v.abs() <= EXACT_INTEGER_MAX;
    if fits && (signed || v >= 0.0) {
        return Ok(v);
    }
    let what = if signed {
        "an integer"
    } else {
        "an unsigned integer"
    };
    Err(format!(
        "column `{name}`, row {}: {v} is not a whole number within {} (the column is {what})",
        row + 1,
        if signed { "±2^53" } else { "0 to 2^53" }
    ))
}

/// Column `i` of `cols` as an Arrow array of `kind`.
fn array(cols: &Columns, i: usize, kind: Kind) -> Result<ArrayRef, String> {
    let name = &cols.names[i];
    let nums = &cols.data[i];
    if let (Some(text), false) = (&cols.text[i], kind == Kind::Utf8) {
        // the first cell that is not a number (`NaN` is one) names the damage
        let row = text.iter().position(|c| c.parse::<f64>().is_err());
        let row = row.unwrap_or(0);
        let cell = text.get(row).map(String::as_str).unwrap_or("");
        return Err(format!(
            "column `{name}`, row {}: `{cell}` is not a number",
            row + 1
        ));
    }
    let ints = |signed: bool| {
        nums.iter()
            .enumerate()
            .map(move |(r, v)| whole(name, r, *v, signed))
            .collect::<Result<Vec<f64>, String>>()
    };
    Ok(match kind {
        Kind::Float64 => Arc::new(Float64Array::from(nums.clone())),
        Kind::Int64 => Arc::new(Int64Array::from_iter_values(
            ints(true)?.into_iter().map(|v| v as i64),
        )),
        Kind::UInt64 => Arc::new(UInt64Array::from_iter_values(
            ints(false)?.into_iter().map(|v| v as u64),
        )),
        Kind::Utf8 => Arc::new(match &cols.text[i] {
            Some(text) => StringArray::from(text.clone()),
            // a text column whose cells all read as numbers: their numbers as text
            None => StringArray::from_iter_values(nums.iter().map(|v| v.to_string())),
        }),
    })
}

/// The Arrow type of `kind`.
fn data_type(kind: Kind) -> DataType {
    match kind {
        Kind::Float64 => DataType::Float64,
        Kind::Int64 => DataType::Int64,
        Kind::UInt64 => DataType::UInt64,
        Kind::Utf8 => DataType::Utf8,
    }
}

/// `cols` as one record batch, with each number column's unit in its field's metadata.
fn batch(cols: &Columns, extras: &ParquetExtras) -> Result<RecordBatch, String> {
    let kinds: HashMap<&str, Kind> = extras.kinds.iter().map(|(n, k)| (n.as_str(), *k)).collect();
    let mut fields = Vec::with_capacity(cols.names.len());
    let mut arrays = Vec::with_capacity(cols.names.len());
    for (i, name) in cols.names.iter().enumerate() {
        let kind = kind_of(cols, i, &kinds);
        let mut field = Field::new(name, data_type(kind), false);
        if kind != Kind::Utf8 {
            let unit = HashMap::from([("unit".to_string(), unit_of(name).to_string())]);
            field = field.with_metadata(unit);
        }
        fields.push(field);
        arrays.push(array(cols, i, kind)?);
    }
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays).map_err(|e| e.to_string())
}

/// The file's key-value metadata: `unit.<column>` of every number column, then `extras`'.
fn key_values(batch: &RecordBatch, extras: &ParquetExtras) -> Vec<KeyValue> {
    let schema = batch.schema();
    let units = schema.fields().iter().filter_map(|f| {
        let unit = f.metadata().get("unit")?;
        Some(KeyValue::new(format!("unit.{}", f.name()), unit.clone()))
    });
    let pairs = extras
        .metadata
        .iter()
        .map(|(k, v)| KeyValue::new(k.clone(), v.clone()));
    units.chain(pairs).collect()
}

/// `<path>.tmp`, the name the file is written under before it is renamed to `path`.
fn temporary(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".tmp");
    PathBuf::from(name)
}

/// Writes `batch` with `props` to `tmp`, synced to disk; returns the file's size.
fn write_synced(tmp: &Path, batch: &RecordBatch, props: WriterProperties) -> Result<u64, String> {
    let file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
    let mut w =
        ArrowWriter::try_new(file, batch.schema(), Some(props)).map_err(|e| e.to_string())?;
    w.write(batch).map_err(|e| e.to_string())?;
    let file = w.into_inner().map_err(|e| e.to_string())?;
    file.sync_all().map_err(|e| e.to_string())?;
    Ok(file.metadata().map_err(|e| e.to_string())?.len())
}

/// Writes `cols` as Parquet at `path` (see the module doc): every row, every column.
pub fn write_parquet(
    path: &Path,
    cols: &Columns,
    extras: &ParquetExtras,
) -> Result<ParquetStats, ParquetError> {
    let err = |message: String| ParquetError {
        path: path.display().to_string(),
        message,
    };
    let batch = batch(cols, extras).map_err(err)?;
    let level = ZstdLevel::try_new(1).map_err(|e| err(e.to_string()))?;
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(level))
        .set_key_value_metadata(Some(key_values(&batch, extras)))
        .build();
    let tmp = temporary(path);
    let written = write_synced(&tmp, &batch, props).and_then(|bytes| {
        std::fs::rename(&tmp, path)
            .map(|_| bytes)
            .map_err(|e| e.to_string())
    });
    let bytes = written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e)
    })?;
    Ok(ParquetStats {
        rows: batch.num_rows() as u64,
        columns: batch.num_columns(),
        bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    fn extras() -> ParquetExtras {
        ParquetExtras {
            kinds: vec![
                ("seq".into(), Kind::UInt64),
                ("u_steps".into(), Kind::Int64),
                ("y_cm".into(), Kind::Float64),
            ],
            metadata: vec![("scenario".into(), "unit test".into())],
        }
    }

    fn tmp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("tidebench-parquet-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn written_file_reads_back_with_every_column_its_type_and_the_metadata() {
        let cols = Columns::parse(
            "t_s,seq,y_cm,u_steps,health\n0,0,1.5,-10,ok\n0.1,1,NaN,11,non_finite:y\n0.2,2,-0.0,12,ok\n",
            "x",
        )
        .unwrap();
        let path = tmp("ok.parquet");
        let stats = write_parquet(&path, &cols, &extras()).unwrap();
        assert_eq!((stats.rows, stats.columns), (3, 5));
        assert!(!temporary(&path).exists(), "the temporary name is gone");
        let file = std::fs::File::open(&path).unwrap();
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
        let kv = builder
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .unwrap();
        let meta = |k: &str| kv.iter().find(|p| p.key == k).and_then(|p| p.value.clone());
        assert_eq!(meta("unit.y_cm").as_deref(), Some("cm"));
        assert_eq!(meta("unit.u_steps").as_deref(), Some("steps"));
        assert_eq!(meta("unit.health"), None, "text has no unit");
        assert_eq!(meta("scenario").as_deref(), Some("unit test"));
        let batches: Vec<RecordBatch> = builder.build().unwrap().map(Result::unwrap).collect();
        assert_eq!(batches.len(), 1);
        let b = &batches[0];
        let types: Vec<&DataType> = b
            .schema_ref()
            .fields()
            .iter()
            .map(|f| f.data_type())
            .collect();
        use DataType::*;
        assert_eq!(types, [&Float64, &UInt64, &Float64, &Int64, &Utf8]);
        let col = |i: usize| b.column(i).as_ref();
        let y = col(2).as_any().downcast_ref::<Float64Array>().unwrap();
        assert_eq!(y.value(0).to_bits(), 1.5f64.to_bits());
        assert!(y.value(1).is_nan());
        assert_eq!(
            y.value(2).to_bits(),
            (-0.0f64).to_bits(),
            "the sign of zero is kept"
        );
        let u = col(3).as_any().downcast_ref::<Int64Array>().unwrap();
        assert_eq!(u.values().to_vec(), vec![-10, 11, 12]);
        let h = col(4).as_any().downcast_ref::<StringArray>().unwrap();
        assert_eq!(h.value(1), "non_finite:y");
        assert_eq!(
            b.schema_ref().field(2).metadata().get("unit").unwrap(),
            "cm"
        );
    }

    #[test]
    fn a_cell_that_does_not_fit_its_column_is_an_error_naming_the_file_column_and_row() {
        let cases = [
            ("t_s,seq\n0,0\n0.1,1.5\n", "column `seq`, row 2: 1.5"),
            ("t_s,seq\n0,-1\n", "column `seq`, row 1: -1"),
            ("t_s,u_steps\n0,1e300\n", "column `u_steps`, row 1"),
            ("t_s,seq\n0,x\n", "column `seq`, row 1: `x` is not a number"),
            (
                "t_s,y_cm\n0,NaN\n0.1,?\n",
                "column `y_cm`, row 2: `?` is not a number",
            ),
        ];
        for (i, (csv, said)) in cases.iter().enumerate() {
            let cols = Columns::parse(csv, "x").unwrap();
            let path = tmp(&format!("bad-{i}.parquet"));
            let e = write_parquet(&path, &cols, &extras())
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&path.display().to_string()), "{e}");
            assert!(e.contains(said), "{e}");
            assert!(
                !path.exists() && !temporary(&path).exists(),
                "nothing is left"
            );
        }
    }

    #[test]
    fn an_unwritable_folder_is_an_error_naming_the_file() {
        let cols = Columns::parse("t_s\n0\n", "x").unwrap();
        let path = tmp("no-such-folder").join("r.parquet");
        let e = write_parquet(&path, &cols, &extras()).unwrap_err();
        assert_eq!(e.path, path.display().to_string());
        assert!(!path.exists());
    }
}
