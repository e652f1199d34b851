//! The end record of a finished recording, in a sidecar file beside it: `recording-X.end.json`
//! next to `recording-X.csv`, holding `{"recording", "rows", "last_t_s", "digest"}`.
//!
//! The CSV itself holds nothing but its header and data rows, so pandas, polars or a
//! spreadsheet read it with their default options. The sidecar is written only after the last
//! row is flushed and synced to disk, and by rename, so it exists whole or not at all: a
//! recording without it was cut short (a killed process, a failed disk). A recorder removes a
//! stale sidecar before it creates its CSV, so a reused folder cannot pass a new, cut-short
//! recording off as a finished one.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a finished recording's sidecar says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct End {
    /// The recording's file name (not its path: the folder may move).
    pub recording: String,
    /// Data rows in the recording (the header not counted).
    pub rows: u64,
    /// `t_s` of the last data row \[s\]; `None` for a recording of no row.
    pub last_t_s: Option<f64>,
    /// FNV-1a over the bytes of every data row (16 hex digits), as summary.json's `digest`.
    pub digest: String,
}

/// The sidecar of the recording at `csv`: `recording-X.csv` -> `recording-X.end.json`.
pub fn end_path(csv: &Path) -> PathBuf {
    csv.with_extension("end.json")
}

/// Writes `end` as the sidecar of `csv`: a temporary file, synced, then renamed into place.
pub fn write(csv: &Path, end: &End) -> std::io::Result<()> {
    use std::io::Write;
    let path = end_path(csv);
    let tmp = path.with_extension("json.tmp");
    let json = serde_json::to_string_pretty(end).map_err(std::io::Error::other)?;
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(json.as_bytes())?;
    f.write_all(b"\n")?;
    f.sync_all()?;
    std::fs::rename(&tmp, &path)
}

/// Removes the sidecar of `csv` if there is one (before a recorder creates `csv`).
pub fn remove_stale(csv: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(end_path(csv)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// The sidecar of `csv`: `Ok(None)` when there is none; an error naming the sidecar and the
/// field when it does not parse.
pub fn read(csv: &Path) -> Result<Option<End>, String> {
    let path = end_path(csv);
    let bytes = match intake::read(&path, intake::RUN_JSON) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    serde_json::from_slice(&bytes).map(Some).map_err(|e| {
        format!(
            "{}:{}:{}: not a recording's end record: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })
}
