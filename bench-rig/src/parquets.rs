//! The Parquet recordings of a scenario run (`tidebench run --parquet`): `recording-<slug>.parquet`
//! beside each CSV recording, written from the CSV as read back after the run (like the MCAPs),
//! never on the control path. Every column of the CSV under its name, the recorder's integer
//! columns ([`crate::recording::INTEGER_COLUMNS`]) as Int64 or UInt64, the other numbers as
//! Float64 (a cell that is not a number is an error naming the file), `health` and a flags
//! column as Utf8; the units, the scenario, the controller and the end record (`end.rows`,
//! `end.digest`, `end.last_t_s`, `end.recording`) as the file's metadata.
//! The CLI writes them only when asked (`--parquet`).

use crate::recording::{end, INTEGER_COLUMNS};
use crate::summary::Summary;
use reports::columns::Columns;
use reports::parquet_file::{write_parquet, Kind, ParquetExtras, ParquetStats};
use std::borrow::Borrow;
use std::path::Path;

/// The Parquet recording beside the CSV recording at `csv`: `recording-X.parquet`.
pub fn parquet_path(csv: &Path) -> std::path::PathBuf {
    csv.with_extension("parquet")
}

/// The Parquet type of every column of a recording (its header `names`): the recorder's integer
/// columns as Int64 or UInt64; `health` and the flags column after it as Utf8 (every column
/// after `health` that is not an integer is a flags column, [`crate::recording`]); the rest as
/// Float64, so a cell there that is not a number is an error, not a text column.
fn kinds(names: &[String]) -> Vec<(String, Kind)> {
    let health = names
        .iter()
        .position(|n| n == "health")
        .unwrap_or(names.len());
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let integer = INTEGER_COLUMNS.iter().find(|(n, _)| n == name);
            let kind = match integer {
                Some((_, true)) => Kind::Int64,
                Some((_, false)) => Kind::UInt64,
                None if i >= health => Kind::Utf8,
                None => Kind::Float64,
            };
            (name.clone(), kind)
        })
        .collect()
}

/// The file's metadata besides the units: the run's, and the end record's, which must count
/// the rows the CSV has (else the error names the sidecar); a recording without one (cut short)
/// says `end` = `none`.
fn metadata(
    summary: &Summary,
    controller: &str,
    csv: &Path,
    rows: usize,
) -> Result<Vec<(String, String)>, String> {
    let mut m = vec![
        ("scenario".to_string(), summary.scenario.clone()),
        ("controller".to_string(), controller.to_string()),
        ("model_digest".to_string(), summary.model_digest.clone()),
        ("seed".to_string(), summary.seed.to_string()),
    ];
    let Some(e) = end::read(csv)? else {
        m.push(("end".into(), "none (no end record: cut short)".into()));
        return Ok(m);
    };
    if e.rows != rows as u64 {
        return Err(format!(
            "{}: the end record counts {} rows, {} has {rows}",
            end::end_path(csv).display(),
            e.rows,
            csv.display()
        ));
    }
    m.push(("end.recording".into(), e.recording));
    m.push(("end.rows".into(), e.rows.to_string()));
    m.push(("end.digest".into(), e.digest));
    let last = e.last_t_s.map(|t| ryu::Buffer::new().format(t).to_string());
    m.push(("end.last_t_s".into(), last.unwrap_or_else(|| "none".into())));
    Ok(m)
}

/// Writes `recording-<controller>.parquet` beside each CSV recording (`recordings`: the CSVs as
/// read by [`crate::mcaps::read_recordings`], in summary order); returns each controller's name
/// and what was written. An error names the file.
pub fn write(
    summary: &Summary,
    out_dir: &Path,
    recordings: &[impl Borrow<Columns>],
) -> Result<Vec<(String, ParquetStats)>, String> {
    let mut out = Vec::new();
    for (c, cols) in summary.controllers.iter().zip(recordings) {
        let cols: &Columns = cols.borrow();
        let csv = out_dir.join(&c.run.recording);
        let extras = ParquetExtras {
            kinds: kinds(&cols.names),
            metadata: metadata(summary, &c.run.name, &csv, cols.rows())?,
        };
        let stats = write_parquet(&parquet_path(&csv), cols, &extras).map_err(|e| e.to_string())?;
        out.push((c.run.name.clone(), stats));
    }
    Ok(out)
}
