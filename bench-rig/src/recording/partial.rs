//! A run that did not finish is kept, not overwritten: before a run writes into a folder that
//! holds one (a killed run's folder, reused), its files are moved into a sub-folder
//! `partial-<stamp>/` of that folder.
//!
//! A folder holds a run that did not finish when one of its recordings (`recording-*.csv`) has no
//! end record ([`ends_complete`]: its sidecar, or for a recording made before the sidecar an end
//! marker in the file's last bytes), or it has recordings but no `summary.json` (a run killed
//! between two controllers). The files moved
//! are those a run writes ([`is_run_file`]): the recordings (CSV and MCAP), `summary.json`,
//! `report.html` and the figures (`*.svg`, `*.png`); anything else in the folder stays.

use super::END_MARKER;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Bytes read from a recording's end to find its end marker (the marker line is under 100).
const TAIL_BYTES: u64 = 4096;

/// Whether the recording at `path` has its end record: a sidecar ([`super::end`]), or an
/// end-marker line (recordings made before the sidecar; only the file's last bytes are read).
pub fn ends_complete(path: &Path) -> std::io::Result<bool> {
    if super::end::end_path(path).is_file() {
        return Ok(true);
    }
    let mut f = std::fs::File::open(path)?;
    let len = f.metadata()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(TAIL_BYTES)))?;
    let mut tail = Vec::with_capacity(TAIL_BYTES as usize);
    f.take(TAIL_BYTES).read_to_end(&mut tail)?;
    let Some(body) = tail.strip_suffix(b"\n") else {
        return Ok(false); // a cut line, or nothing at all
    };
    let last = match body.iter().rposition(|&b| b == b'\n') {
        Some(i) => &body[i + 1..],
        None => body,
    };
    Ok(last.starts_with(END_MARKER.as_bytes()))
}

/// Whether `name` is a file a run writes into its folder.
pub fn is_run_file(name: &str) -> bool {
    name.starts_with("recording-")
        || name == "summary.json"
        || name == "report.html"
        || name == crate::foxglove::LAYOUT_FILE
        || name.ends_with(".svg")
        || name.ends_with(".png")
}

/// What [`keep_aside`] moved, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeptAside {
    /// The sub-folder the files went to.
    pub to: PathBuf,
    /// The names of the files moved.
    pub files: Vec<String>,
    /// Why the run is taken as unfinished (the first recording without its end marker, or the
    /// missing summary).
    pub why: String,
}

/// Why the run in `dir` did not finish, or None when it did (or there is none).
pub fn unfinished(dir: &Path) -> std::io::Result<Option<String>> {
    let mut recordings: Vec<String> = names_in(dir)?
        .into_iter()
        .filter(|n| n.starts_with("recording-") && n.ends_with(".csv"))
        .collect();
    recordings.sort();
    for r in &recordings {
        if !ends_complete(&dir.join(r))? {
            return Ok(Some(format!("{r} has no end record")));
        }
    }
    if !recordings.is_empty() && !dir.join("summary.json").is_file() {
        return Ok(Some(format!(
            "{} has no summary.json",
            recordings.join(", ")
        )));
    }
    Ok(None)
}

/// Moves the files of a run in `dir` that did not finish into `dir/partial-<stamp>[-n]/` (the
/// caller gives the stamp: the library reads no clock); None when there is nothing to keep.
pub fn keep_aside(dir: &Path, stamp: &str) -> std::io::Result<Option<KeptAside>> {
    if !dir.is_dir() {
        return Ok(None);
    }
    let Some(why) = unfinished(dir)? else {
        return Ok(None);
    };
    let mut to = dir.join(format!("partial-{stamp}"));
    let mut n = 1;
    while let Err(e) = std::fs::create_dir(&to) {
        if e.kind() != std::io::ErrorKind::AlreadyExists {
            return Err(e);
        }
        n += 1;
        to = dir.join(format!("partial-{stamp}-{n}"));
    }
    let mut files: Vec<String> = names_in(dir)?
        .into_iter()
        .filter(|n| is_run_file(n) && dir.join(n).is_file())
        .collect();
    files.sort();
    for f in &files {
        std::fs::rename(dir.join(f), to.join(f))?;
    }
    Ok(Some(KeptAside { to, files, why }))
}

/// The names of the entries of `dir` (UTF-8 ones; a run writes no other).
fn names_in(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir)? {
        if let Ok(name) = e?.file_name().into_string() {
            out.push(name);
        }
    }
    Ok(out)
}
