//! Where a command writes: the output folder it is told, or a fresh one under `reports/runs/`
//! named for the scenario and the UTC time (the CLI, not the library, reads the wall clock);
//! held by one writer at a time; and the progress lines.
//!
//! One writer per folder: [`claim`] creates the folder and takes an OS advisory lock (flock, via
//! `fs4`) on its [`LOCK_FILE`], with this process's pid written inside; a second command writing
//! there is refused (exit 2, naming the folder and the pid) while the first runs. The lock ends
//! with the process however it ends (a SIGKILLed run leaves no lock behind, only the file). A run
//! that did not finish in the folder (a killed run's recordings) is moved aside into
//! `partial-<stamp>/` ([`bench_rig::recording::partial`]) with a line on stderr, never
//! overwritten. A command whose output is one file (`tune`, `conceal`) locks that file
//! ([`claim_file`]).

use crate::error::CliError;
use fs4::{FileExt, TryLockError};
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file in every output folder (it stays after the run; the lock does not).
pub const LOCK_FILE: &str = ".tidebench-lock";

/// An output folder this process holds until the value is dropped.
pub struct OutDir {
    path: PathBuf,
    _lock: std::fs::File,
}

impl OutDir {
    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// `out`, or a fresh `reports/runs/<name>-<UTC time>` under the current folder: created, locked
/// and cleared of a run that did not finish (see the module doc).
pub fn claim(out: Option<PathBuf>, name: &str) -> Result<OutDir, CliError> {
    let path = match out {
        Some(p) => p,
        None => fresh_dir(Path::new("."), name)?,
    };
    claim_dir(path)
}

/// [`claim`] of the folder `path`.
pub fn claim_dir(path: PathBuf) -> Result<OutDir, CliError> {
    std::fs::create_dir_all(&path)
        .map_err(|e| CliError::io(&path, format!("cannot create the output folder: {e}")))?;
    let lock = lock(&path.join(LOCK_FILE), &path, "output folder")?;
    let stamp = utc_stamp(now_s());
    let kept = bench_rig::recording::partial::keep_aside(&path, &stamp)
        .map_err(|e| CliError::io(&path, format!("cannot move a partial run aside: {e}")))?;
    if let Some(k) = kept {
        eprintln!(
            "tidebench: {} held a run that did not finish ({}): moved its {} files to {}/",
            path.display(),
            k.why,
            k.files.len(),
            k.to.display()
        );
    }
    Ok(OutDir { path, _lock: lock })
}

/// Opens `file` (created if need be) and locks it; `what` at `shown` names it when it is in use.
fn lock(file: &Path, shown: &Path, what: &str) -> Result<std::fs::File, CliError> {
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(file)
        .map_err(|e| {
            let whose = if file == shown {
                ""
            } else {
                " (its lock file)"
            };
            CliError::io(
                file,
                format!("cannot write a file in the {what}{whose}: {e}"),
            )
        })?;
    match FileExt::try_lock(&f) {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let pid = std::fs::read_to_string(file)
                .ok()
                .and_then(|t| t.trim().parse::<u32>().ok())
                .map(|p| format!(" (pid {p})"))
                .unwrap_or_default();
            return Err(CliError::Input(format!(
                "{}: the {what} is in use by another tidebench{pid}; wait for it to end or \
                 write elsewhere",
                shown.display()
            )));
        }
        Err(TryLockError::Error(e)) => {
            return Err(CliError::io(file, format!("cannot lock: {e}")));
        }
    }
    if file != shown {
        // the folder's lock file holds the pid of its holder; a locked output file is the output
        let _ = f.set_len(0);
        let _ = writeln!(f, "{}", std::process::id());
        let _ = f.flush();
    }
    Ok(f)
}

/// An output file this process holds until dropped; [`OutFile::write`] replaces its content.
/// Made by [`claim_file`]; a file it created and never wrote is removed when it is dropped.
pub struct OutFile {
    path: PathBuf,
    file: std::fs::File,
    created: bool,
    written: bool,
}

/// Opens and locks the output file `path` (its content stays until [`OutFile::write`]); a
/// second command writing the same file is refused while this one holds it (exit 2).
pub fn claim_file(path: &Path) -> Result<OutFile, CliError> {
    let created = !path.exists();
    let file = lock(path, path, "output file")?;
    Ok(OutFile {
        path: path.to_path_buf(),
        file,
        created,
        written: false,
    })
}

impl OutFile {
    /// Replaces the file's content with `bytes`, flushed to disk.
    pub fn write(&mut self, bytes: &[u8]) -> Result<(), CliError> {
        let io = |e: std::io::Error| CliError::io(&self.path, e);
        self.file.set_len(0).map_err(io)?;
        self.file.rewind().map_err(io)?;
        self.file.write_all(bytes).map_err(io)?;
        self.file.sync_all().map_err(io)?;
        self.written = true;
        Ok(())
    }
}

impl Drop for OutFile {
    fn drop(&mut self) {
        if self.created && !self.written {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

fn now_s() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// A fresh output folder under `reports/runs/`, `<scenario>-<UTC timestamp>[-n]`, created here
/// (so two commands started in the same second get two folders).
pub fn fresh_dir(root: &Path, scenario: &str) -> Result<PathBuf, CliError> {
    let stamp = utc_stamp(now_s());
    let base = root.join("reports").join("runs");
    std::fs::create_dir_all(&base).map_err(|e| CliError::io(&base, e))?;
    let slug = bench_rig::run::slug(scenario);
    let mut dir = base.join(format!("{slug}-{stamp}"));
    let mut n = 1;
    loop {
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                n += 1;
                dir = base.join(format!("{slug}-{stamp}-{n}"));
            }
            Err(e) => return Err(CliError::io(&dir, e)),
        }
    }
}

/// `YYYYmmddTHHMMSSZ` from seconds since the Unix epoch, UTC (`jiff`'s calendar arithmetic).
pub fn utc_stamp(secs: u64) -> String {
    let t = i64::try_from(secs)
        .ok()
        .and_then(|s| jiff::Timestamp::from_second(s).ok())
        .unwrap_or(jiff::Timestamp::MAX);
    t.strftime("%Y%m%dT%H%M%SZ").to_string()
}

/// A line on stderr for a long read (`intake` calls it every `PROGRESS_EVERY_BYTES`).
pub fn reading(path: &Path, p: intake::Progress) {
    const MIB: f64 = (1u64 << 20) as f64;
    let done = p.done_bytes as f64 / MIB;
    match p.total_bytes {
        Some(t) if p.done_bytes >= t => {
            eprintln!("reading {}: {done:.0} MiB, done", path.display())
        }
        Some(t) => eprintln!(
            "reading {}: {done:.0} of {:.0} MiB",
            path.display(),
            t as f64 / MIB
        ),
        None => eprintln!("reading {}: {done:.0} MiB", path.display()),
    }
}

/// Whether the command was given `--json` (its human lines go to stderr, `say!`).
static JSON: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Sets `--json` for this process's command.
pub fn set_json(on: bool) {
    JSON.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether the command was given `--json`.
pub fn json() -> bool {
    JSON.load(std::sync::atomic::Ordering::Relaxed)
}

/// Under `--json`, `value` pretty-printed as the one thing on stdout; nothing otherwise.
pub fn emit_json(value: &impl serde::Serialize) -> Result<(), crate::error::CliError> {
    if json() {
        let text = serde_json::to_string_pretty(value).map_err(crate::error::CliError::run)?;
        println!("{text}");
    }
    Ok(())
}

/// Seconds between two progress lines when stderr is not a terminal (a CI log), unless
/// `TIDEBENCH_PROGRESS_EVERY_S` sets another (a positive number of seconds).
pub const PROGRESS_LINE_EVERY_S: f64 = 10.0;

/// The interval of progress lines: `TIDEBENCH_PROGRESS_EVERY_S`, or [`PROGRESS_LINE_EVERY_S`].
fn progress_every_s() -> f64 {
    std::env::var("TIDEBENCH_PROGRESS_EVERY_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v > 0.0)
        .unwrap_or(PROGRESS_LINE_EVERY_S)
}

/// When the current job's progress started and when its last line was written.
static PROGRESS: std::sync::Mutex<Option<(std::time::Instant, std::time::Instant)>> =
    std::sync::Mutex::new(None);

/// The terminal's progress bar of the current job, while it runs.
static BAR: std::sync::Mutex<Option<indicatif::ProgressBar>> = std::sync::Mutex::new(None);

/// Progress of a job of `total` steps on stderr: on a terminal an `indicatif` bar (steps, rate,
/// elapsed and time left, redrawn at its own pace however often this is called); in a log (not
/// a terminal) a line `progress: 40 of 200 (20 %), 12 s` at most every
/// [`PROGRESS_LINE_EVERY_S`] and at the end, so a long sweep or run is never silent there.
/// The library reports through a plain `Fn(usize, usize)`: it knows no terminal.
pub fn progress(done: usize, total: usize) {
    use std::io::IsTerminal;
    if total == 0 {
        return;
    }
    if !std::io::stderr().is_terminal() {
        return progress_line(done, total);
    }
    let mut bar = BAR.lock().unwrap_or_else(|p| p.into_inner());
    let b = bar.get_or_insert_with(|| {
        indicatif::ProgressBar::new(total as u64).with_style(
            indicatif::ProgressStyle::with_template(
                "[{bar:40}] {pos}/{len} ({per_sec}, {elapsed} elapsed, {eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("#>-"),
        )
    });
    b.set_length(total as u64);
    b.set_position(done.min(total) as u64);
    if done >= total {
        b.finish();
        // indicatif leaves the cursor after the finished bar: what is said next starts a line
        eprintln!();
        *bar = None;
    }
}

/// [`progress`] in a log: a line when [`PROGRESS_LINE_EVERY_S`] have passed, and at the end.
fn progress_line(done: usize, total: usize) {
    let now = std::time::Instant::now();
    let mut state = PROGRESS.lock().unwrap_or_else(|p| p.into_inner());
    let (start, last) = *state.get_or_insert((now, now));
    let end = done >= total;
    if end || now.duration_since(last).as_secs_f64() >= progress_every_s() {
        eprintln!(
            "progress: {done} of {total} ({:.0} %), {:.0} s",
            100.0 * done as f64 / total as f64,
            now.duration_since(start).as_secs_f64()
        );
        *state = if end { None } else { Some((start, now)) };
    }
}

/// Runs `job`, and while it runs writes `<what>: working, N s` to stderr every
/// [`PROGRESS_LINE_EVERY_S`] when stderr is not a terminal (a CI log), so a diagnosis of
/// minutes is not silent there (`RUST_LOG=info` adds its stages).
pub fn with_heartbeat<T>(what: &str, job: impl FnOnce() -> T) -> T {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        return job();
    }
    let (stop, stopped) = std::sync::mpsc::channel::<()>();
    std::thread::scope(|s| {
        s.spawn(move || {
            let start = std::time::Instant::now();
            let every = std::time::Duration::from_secs_f64(progress_every_s());
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(every)
            {
                eprintln!("{what}: working, {:.0} s", start.elapsed().as_secs_f64());
            }
        });
        let out = job();
        let _ = stop.send(());
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamp_of_known_instants() {
        assert_eq!(utc_stamp(0), "19700101T000000Z");
        assert_eq!(utc_stamp(951_782_400), "20000229T000000Z");
        assert_eq!(utc_stamp(1_797_271_510), "20261214T180510Z");
    }
}
