//! Bounded reads of the files a user hands tidebench: a scenario, a model, a recording, a run's
//! JSON. Each kind has a stated cap ([`Cap`]: [`SCENARIO`], [`MODEL`], [`RECORDING`],
//! [`RUN_JSON`]); a file beyond it is refused with its size, before anything is parsed. The cap is
//! checked while reading, not only on the file's metadata: `/dev/zero` or a FIFO has no size, so
//! at most `max_bytes + 1` bytes are ever read and held.
//!
//! A long read reports how far it got ([`Progress`], every [`PROGRESS_EVERY_BYTES`]) to a
//! callback; the library reads no clock, the caller decides what to print.
//!
//! Architecture invariant: knows files and byte counts, nothing of what they hold (checked:
//! `testkit/tests/it/layers.rs`, it depends on nothing).

use std::fmt;
use std::io::{self, Read};
use std::path::Path;

/// The most bytes one kind of file may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cap {
    /// What the file is, for the message: `scenario file`, `model file`, ...
    pub what: &'static str,
    /// The constant's name, for the message: `intake::SCENARIO`.
    pub name: &'static str,
    /// The largest size accepted, bytes.
    pub max_bytes: u64,
}

const MIB: u64 = 1 << 20;

/// A scenario file: at most 1 MiB (the shipped ones are a few KiB; the text is copied into
/// summary.json, report.html and every MCAP).
pub const SCENARIO: Cap = Cap {
    what: "scenario file",
    name: "intake::SCENARIO",
    max_bytes: MIB,
};

/// A model file: at most 1 MiB (the shipped ones are a few KiB).
pub const MODEL: Cap = Cap {
    what: "model file",
    name: "intake::MODEL",
    max_bytes: MIB,
};

/// A recording CSV (or a gauge record): at most 1 GiB, which is read whole and parsed into
/// columns of about the same size again.
pub const RECORDING: Cap = Cap {
    what: "recording",
    name: "intake::RECORDING",
    max_bytes: 1024 * MIB,
};

/// A run's JSON (summary.json, a sweep's part file): at most 256 MiB.
pub const RUN_JSON: Cap = Cap {
    what: "run's JSON file",
    name: "intake::RUN_JSON",
    max_bytes: 256 * MIB,
};

/// A read reports its progress after every this many bytes (and once at its end, if it
/// reported before).
pub const PROGRESS_EVERY_BYTES: u64 = 32 * MIB;

/// How far a read got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Bytes read so far.
    pub done_bytes: u64,
    /// The file's size, when it has one (a regular file).
    pub total_bytes: Option<u64>,
}

/// Why a file is refused: more bytes than its [`Cap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooLarge {
    /// The cap it broke.
    pub cap: Cap,
    /// Its size on disk, when it has one; otherwise the reading stopped after `max_bytes + 1`.
    pub size_bytes: Option<u64>,
}

impl fmt::Display for TooLarge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.cap;
        match self.size_bytes {
            Some(n) => write!(
                f,
                "{n} bytes, more than the {} bytes a {} may have ({}): refused",
                c.max_bytes, c.what, c.name
            ),
            None => write!(
                f,
                "more than the {} bytes a {} may have ({}; it states no size, read up to the cap): refused",
                c.max_bytes, c.what, c.name
            ),
        }
    }
}

impl std::error::Error for TooLarge {}

/// The error of a read: `ErrorKind::FileTooLarge` with a [`TooLarge`] inside for a file beyond
/// its cap (its message names the size and the cap), the file system's error otherwise.
fn too_large(cap: Cap, size_bytes: Option<u64>) -> io::Error {
    io::Error::new(io::ErrorKind::FileTooLarge, TooLarge { cap, size_bytes })
}

/// The bytes of the file at `path`, at most `cap.max_bytes` of them; see the crate doc.
pub fn read(path: &Path, cap: Cap) -> io::Result<Vec<u8>> {
    read_with(path, cap, &mut |_| {})
}

/// [`read`], calling `progress` every [`PROGRESS_EVERY_BYTES`].
pub fn read_with(path: &Path, cap: Cap, progress: &mut dyn FnMut(Progress)) -> io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    let total_bytes = meta.is_file().then_some(meta.len());
    if let Some(n) = total_bytes.filter(|&n| n > cap.max_bytes) {
        return Err(too_large(cap, Some(n)));
    }
    // What the file says it holds, within the cap (it may grow while it is read: the cap holds).
    let mut buf = Vec::with_capacity(total_bytes.unwrap_or(0) as usize + 1);
    let mut limited = file.take(cap.max_bytes + 1);
    let mut reported_at = None;
    loop {
        let got = (&mut limited)
            .take(PROGRESS_EVERY_BYTES)
            .read_to_end(&mut buf)?;
        if got == 0 {
            break;
        }
        if buf.len() as u64 > cap.max_bytes {
            return Err(too_large(cap, total_bytes.filter(|&n| n > cap.max_bytes)));
        }
        if got as u64 == PROGRESS_EVERY_BYTES {
            reported_at = Some(buf.len());
            progress(Progress {
                done_bytes: buf.len() as u64,
                total_bytes,
            });
        }
    }
    if reported_at.is_some_and(|at| at != buf.len()) {
        progress(Progress {
            done_bytes: buf.len() as u64,
            total_bytes,
        });
    }
    Ok(buf)
}

/// The text of the file at `path`, at most `cap.max_bytes`; not UTF-8 is `InvalidData`.
pub fn read_to_string(path: &Path, cap: Cap) -> io::Result<String> {
    read_to_string_with(path, cap, &mut |_| {})
}

/// [`read_to_string`], calling `progress` every [`PROGRESS_EVERY_BYTES`].
pub fn read_to_string_with(
    path: &Path,
    cap: Cap,
    progress: &mut dyn FnMut(Progress),
) -> io::Result<String> {
    let bytes = read_with(path, cap, progress)?;
    String::from_utf8(bytes).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("not UTF-8 text ({})", e.utf8_error()),
        )
    })
}
