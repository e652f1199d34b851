//! The run recording: one CSV row per control period, units in every column name.
//!
//! Columns (documented in the README): `t_s, seq, yr_cm, dyr_cm_per_s, y_cm, e_cm, u_steps,
//! u_unlimited_steps, saturated, sample_valid, f_hat_cm_per_s, dy_hat_cm_per_s`, then one column
//! per sensor (`<sensor>_<unit>`), one per noise-free truth channel (`true_<name>_<unit>`, see
//! [`column_name`]), `health`; a scenario with `[[fault]]` tables adds `fault_active` and
//! `fault_effect` (bit i: fault i's window is on / fault i acted this period; see
//! `crate::faults`), a fault-free one does not; and optionally one text column of flags
//! ([`FlagColumn`], e.g. the plant emulator's `watchdog`). Floats are written in the shortest
//! form that round-trips (ryu; `NaN`, `inf`), so a recording read back gives the same bits and
//! two runs can be compared byte for byte. The digest is FNV-1a over the bytes of every data
//! row (not the end marker).
//!
//! Formatting and I/O are off the control loop: the loop copies each row's numbers into a
//! preallocated block; full blocks go to a writer thread and come back empty, so the loop neither
//! allocates nor formats (copper-rs style: logging never blocks the real-time path beyond a copy).
//!
//! No data lost: a block is handed over at least every [`RecorderOptions::flush_every_rows`]
//! rows (default: one second of run time, [`RecorderOptions::for_period`]) and the writer flushes
//! the file after every block, so a process killed at any moment leaves every row up to the last
//! flush on disk. A run that finishes ([`Recorder::finish`]) writes its end record (rows, last
//! `t_s`, digest) into a sidecar, `recording-X.end.json` ([`end`]), so the CSV holds nothing but
//! its header and rows and pandas, polars or a spreadsheet read it with default options; a
//! recording without its sidecar was cut short, and [`readback::check`] says where ("truncated
//! after row N at t=... s"). Recordings from before the sidecar ended with a marker line
//! ([`END_MARKER`]); they still read back as complete. A write error (disk full,
//! a vanished disk) stops the run cleanly: [`Recorder::row`] returns the writer's own error, and
//! what was written before stays in the file. A folder reused after a killed run keeps that
//! run's files: [`partial::keep_aside`] moves them into `partial-<stamp>/` first.

pub mod end;
pub mod partial;
pub mod readback;

use crate::row::Row;
use controller::{ControlOutput, RefSample};
use plant_emulator::{Health, Plant};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;
use wire::Seconds;

/// Rows per block handed to the writer thread (and the largest flush interval).
pub const BLOCK_ROWS: usize = 512;
/// Blocks in circulation (the loop waits only if the writer is this many blocks behind).
const BLOCKS: usize = 4;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// The first characters of the end-of-run marker line that recordings made before the
/// sidecar ([`end`]) carry as their last line; read back, never written.
pub const END_MARKER: &str = "# end ";

/// A CSV-friendly column name: `<prefix><name>_<unit>` with `.` as `_` and `/` as `_per_`,
/// lower case (`lagoon.level`, `L/s` -> `lagoon_level_l_per_s`).
pub fn column_name(prefix: &str, name: &str, unit: &str) -> String {
    let clean = |s: &str| {
        s.replace('.', "_")
            .replace('/', "_per_")
            .replace(' ', "_")
            .to_lowercase()
    };
    format!("{prefix}{}_{}", clean(name), clean(unit))
}

/// Creates `dir` if needed and proves a file can be written there (a probe file, written,
/// flushed to disk and removed), so an unwritable output folder is an error before the run
/// starts, not after it. The error says which step failed and why (the caller names `dir`).
pub fn check_writable(dir: &Path) -> std::io::Result<()> {
    let named =
        |e: std::io::Error, what: &str| std::io::Error::new(e.kind(), format!("{what}: {e}"));
    std::fs::create_dir_all(dir).map_err(|e| named(e, "cannot create the output folder"))?;
    let probe = dir.join(format!(".tidebench-write-probe-{}", std::process::id()));
    let result = File::create(&probe)
        .and_then(|mut f| {
            f.write_all(b"probe\n")?;
            f.sync_all()
        })
        .map_err(|e| named(e, "cannot write a file in the output folder"));
    let _ = std::fs::remove_file(&probe);
    result
}

/// An extra text column after `health`: each row carries a code, written as `labels[code]`
/// (an unknown code as `?`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlagColumn {
    /// The column's header, e.g. `watchdog`.
    pub name: &'static str,
    /// The text of each code, indexed by the code (e.g. `live`, `held`, `tripped`).
    pub labels: &'static [&'static str],
}

/// How a recording is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecorderOptions {
    /// Rows between two flushes to the file, 1 to [`BLOCK_ROWS`] (bigger values are clamped).
    /// This bounds what a killed process can lose.
    pub flush_every_rows: usize,
    /// An extra flags column, or none (the in-process recordings have none).
    pub flag_column: Option<FlagColumn>,
    /// Write the `fault_active` and `fault_effect` columns (a scenario with faults).
    pub fault_columns: bool,
}

impl RecorderOptions {
    /// Flush every [`BLOCK_ROWS`] rows: for lockstep runs, where one second of run time passes
    /// in tens of microseconds and a flush per second of run time would cost a fifth of the
    /// run; a killed lockstep run still keeps all but at most [`BLOCK_ROWS`] rows.
    pub fn for_lockstep() -> RecorderOptions {
        RecorderOptions {
            flush_every_rows: BLOCK_ROWS,
            flag_column: None,
            fault_columns: false,
        }
    }

    /// Flush once per second of run time (control period `h`), at least every row and at most
    /// every [`BLOCK_ROWS`] rows.
    pub fn for_period(h: Seconds) -> RecorderOptions {
        let rows = if h.s() > 0.0 && h.s().is_finite() {
            (1.0 / h.s()).round().clamp(1.0, BLOCK_ROWS as f64) as usize
        } else {
            1
        };
        RecorderOptions {
            flush_every_rows: rows,
            flag_column: None,
            fault_columns: false,
        }
    }
}

/// The columns the recorder writes as whole numbers, each with whether it can be negative
/// (`u_steps`); every other column is a float or, `health` and the flags column, text. A
/// Parquet copy of the recording types its columns by this ([`crate::parquets`]).
pub const INTEGER_COLUMNS: [(&str, bool); 6] = [
    ("seq", false),
    ("u_steps", true),
    ("saturated", false),
    ("sample_valid", false),
    ("fault_active", false),
    ("fault_effect", false),
];

/// Numbers per row besides the integer columns: t, yr, dyr, y, e, u_unlimited, f_hat, dy_hat.
const FIXED_F64: usize = 8;

struct Block {
    f: Vec<f64>,
    ints: Vec<(u64, i64, u8, u8, u8)>,
    health: Vec<Health>,
    faults: Vec<(u32, u32)>,
    rows: usize,
}

impl Block {
    fn new(width: usize) -> Block {
        Block {
            f: vec![0.0; BLOCK_ROWS * width],
            ints: vec![(0, 0, 0, 0, 0); BLOCK_ROWS],
            health: vec![Health::Ok; BLOCK_ROWS],
            faults: vec![(0, 0); BLOCK_ROWS],
            rows: 0,
        }
    }
}

/// What the loop sends the writer: a block of rows, or the end of a finished run.
enum ToWriter {
    Rows(Block),
    End,
}

/// What the writer thread returns: the rows it wrote, or the first write error with the rows
/// written.
type WriterResult = Result<Written, std::io::Error>;

/// The rows a writer thread wrote: their count, the last `t_s` and the digest.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Written {
    rows: u64,
    last_t_s: f64,
    digest: u64,
}

/// Writes a recording row by row; see the module doc.
pub struct Recorder {
    width: usize,
    flush_every: usize,
    current: Option<Block>,
    to_writer: Option<SyncSender<ToWriter>>,
    empties: Receiver<Block>,
    writer: Option<JoinHandle<WriterResult>>,
    /// The CSV's path, for its sidecar ([`end`]); none for an injected writer.
    csv: Option<std::path::PathBuf>,
}

impl Recorder {
    /// Creates the file, writes the header and starts the writer thread.
    /// A sidecar left from an earlier recording at `path` is removed first.
    pub fn create(path: &Path, plant: &Plant, opts: RecorderOptions) -> std::io::Result<Recorder> {
        end::remove_stale(path)?;
        let file = File::create(path)?;
        let sync = file.try_clone().ok();
        let mut r = Recorder::start(Box::new(file), sync, plant, opts)?;
        r.csv = Some(path.to_path_buf());
        Ok(r)
    }

    /// Writes the recording to any writer (tests inject failing ones); no fsync at the end, and
    /// no sidecar: [`Recorder::finish`] returns the end record instead.
    pub fn with_writer(
        out: Box<dyn Write + Send>,
        plant: &Plant,
        opts: RecorderOptions,
    ) -> std::io::Result<Recorder> {
        Recorder::start(out, None, plant, opts)
    }

    fn start(
        out: Box<dyn Write + Send>,
        sync: Option<File>,
        plant: &Plant,
        opts: RecorderOptions,
    ) -> std::io::Result<Recorder> {
        let mut out = BufWriter::with_capacity(1 << 16, out);
        let mut header = String::from(
            "t_s,seq,yr_cm,dyr_cm_per_s,y_cm,e_cm,u_steps,u_unlimited_steps,saturated,sample_valid,f_hat_cm_per_s,dy_hat_cm_per_s",
        );
        for c in plant.sensors() {
            header.push_str(&format!(",{}", column_name("", &c.name, c.unit)));
        }
        for c in plant.truth_channels() {
            header.push_str(&format!(",{}", column_name("true_", &c.name, c.unit)));
        }
        header.push_str(",health");
        if opts.fault_columns {
            header.push_str(",fault_active,fault_effect");
        }
        if let Some(f) = opts.flag_column {
            header.push(',');
            header.push_str(f.name);
        }
        header.push('\n');
        out.write_all(header.as_bytes())?;
        out.flush()?;
        let n_sensors = plant.sensors().len();
        let width = FIXED_F64 + n_sensors + plant.truth_channels().len();
        let (to_writer, full) = sync_channel::<ToWriter>(BLOCKS);
        let (to_loop, empties) = sync_channel::<Block>(BLOCKS);
        for _ in 1..BLOCKS {
            let _ = to_loop.send(Block::new(width));
        }
        let layout = Layout {
            width,
            n_sensors,
            flags: opts.flag_column,
            fault_columns: opts.fault_columns,
        };
        let writer = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || write_blocks(out, sync, full, to_loop, layout))?;
        Ok(Recorder {
            width,
            flush_every: opts.flush_every_rows.clamp(1, BLOCK_ROWS),
            current: Some(Block::new(width)),
            to_writer: Some(to_writer),
            empties,
            writer: Some(writer),
            csv: None,
        })
    }

    /// Appends one period. Fails only when the writer thread has stopped: the error is the
    /// writer's own (e.g. "No space left on device"), and the rows before it stay in the file.
    #[allow(clippy::too_many_arguments)]
    pub fn row(
        &mut self,
        t: Seconds,
        seq: u64,
        r: &RefSample,
        y_cm: f64,
        out: &ControlOutput,
        sensors: &[f64],
        truth: &[f64],
        health: &Health,
    ) -> std::io::Result<()> {
        self.push(t, seq, r, y_cm, out, sensors, truth, health, 0, (0, 0))
    }

    /// Appends one period of the loop with the code of the flags column (ignored without one).
    pub fn record(&mut self, row: &Row<'_>, flag: u8) -> std::io::Result<()> {
        self.push(
            row.t,
            row.k,
            &row.reference,
            row.y_cm,
            &row.out,
            row.sensors,
            row.truth,
            &row.health,
            flag,
            (row.fault_active, row.fault_effect),
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        t: Seconds,
        seq: u64,
        r: &RefSample,
        y_cm: f64,
        out: &ControlOutput,
        sensors: &[f64],
        truth: &[f64],
        health: &Health,
        flag: u8,
        faults: (u32, u32),
    ) -> std::io::Result<()> {
        let w = self.width;
        let Some(b) = self.current.as_mut() else {
            return Err(self.writer_error());
        };
        let i = b.rows;
        let row = &mut b.f[i * w..(i + 1) * w];
        row[..FIXED_F64].copy_from_slice(&[
            t.s(),
            r.y_cm,
            r.dy_cm_per_s,
            y_cm,
            r.y_cm - y_cm,
            out.u_unlimited,
            out.f_hat_cm_per_s,
            out.dy_hat_cm_per_s,
        ]);
        let ns = sensors.len().min(w - FIXED_F64);
        row[FIXED_F64..FIXED_F64 + ns].copy_from_slice(&sensors[..ns]);
        let nt = truth.len().min(w - FIXED_F64 - ns);
        row[FIXED_F64 + ns..FIXED_F64 + ns + nt].copy_from_slice(&truth[..nt]);
        b.ints[i] = (
            seq,
            out.u.0,
            out.saturated as u8,
            out.sample_valid as u8,
            flag,
        );
        b.health[i] = *health;
        b.faults[i] = faults;
        b.rows += 1;
        if b.rows >= self.flush_every {
            self.ship()?;
        }
        Ok(())
    }

    fn ship(&mut self) -> std::io::Result<()> {
        let (Some(b), Some(tx)) = (self.current.take(), self.to_writer.as_ref()) else {
            return Err(self.writer_error());
        };
        if tx.send(ToWriter::Rows(b)).is_err() {
            return Err(self.writer_error());
        }
        self.current = self.empties.recv().ok();
        if self.current.is_none() {
            return Err(self.writer_error());
        }
        Ok(())
    }

    /// The writer thread has stopped: its own error (joined once), or a generic one after that.
    fn writer_error(&mut self) -> std::io::Error {
        self.to_writer = None;
        match self.writer.take().map(|h| h.join()) {
            Some(Ok(Err(e))) => e,
            Some(Ok(Ok(_))) => std::io::Error::other("the recorder thread stopped early"),
            Some(Err(_)) => std::io::Error::other("the recorder thread panicked"),
            None => std::io::Error::other("the recording stopped after a write error (above)"),
        }
    }

    /// Writes what is left, flushes, syncs and closes, then writes the sidecar (a recording made
    /// by [`Recorder::create`]); returns the end record.
    pub fn finish(mut self) -> std::io::Result<end::End> {
        if let (Some(b), Some(tx)) = (self.current.take(), self.to_writer.as_ref()) {
            if b.rows > 0 && tx.send(ToWriter::Rows(b)).is_err() {
                return Err(self.writer_error());
            }
            if tx.send(ToWriter::End).is_err() {
                return Err(self.writer_error());
            }
        }
        self.to_writer = None;
        let w = match self.writer.take().map(|h| h.join()) {
            Some(Ok(r)) => r?,
            Some(Err(_)) => return Err(std::io::Error::other("the recorder thread panicked")),
            None => {
                return Err(std::io::Error::other(
                    "the recording stopped after a write error",
                ))
            }
        };
        let file_name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
        let e = end::End {
            recording: self.csv.as_deref().and_then(file_name).unwrap_or_default(),
            rows: w.rows,
            last_t_s: w.last_t_s.is_finite().then_some(w.last_t_s),
            digest: format!("{:016x}", w.digest),
        };
        if let Some(csv) = &self.csv {
            end::write(csv, &e)?;
        }
        Ok(e)
    }
}

impl Drop for Recorder {
    /// A recorder dropped without [`Recorder::finish`] (a run that failed) still writes and
    /// flushes every row it was given, but no sidecar: the file reads back as truncated.
    fn drop(&mut self) {
        if let (Some(b), Some(tx)) = (self.current.take(), self.to_writer.as_ref()) {
            if b.rows > 0 {
                let _ = tx.send(ToWriter::Rows(b));
            }
        }
        self.to_writer = None;
        if let Some(h) = self.writer.take() {
            let _ = h.join();
        }
    }
}

/// What the writer thread needs to format a row.
struct Layout {
    width: usize,
    n_sensors: usize,
    flags: Option<FlagColumn>,
    fault_columns: bool,
}

fn write_blocks(
    mut out: BufWriter<Box<dyn Write + Send>>,
    sync: Option<File>,
    full: Receiver<ToWriter>,
    back: SyncSender<Block>,
    layout: Layout,
) -> WriterResult {
    use std::fmt::Write as _;
    let Layout {
        width,
        n_sensors,
        flags,
        fault_columns,
    } = layout;
    let mut digest = FNV_OFFSET;
    let mut rows_written = 0u64;
    let mut last_t_s = f64::NAN;
    let mut fmt = ryu::Buffer::new();
    let mut l = String::with_capacity(1024);
    // Rows known to be in the file: all of them up to the last successful flush.
    let mut rows_flushed = 0u64;
    let at_row = |e: std::io::Error, rows: u64| {
        std::io::Error::new(
            e.kind(),
            format!("{e} (the first {rows} rows are in the file)"),
        )
    };
    while let Ok(msg) = full.recv() {
        let mut b = match msg {
            ToWriter::Rows(b) => b,
            ToWriter::End => break,
        };
        for i in 0..b.rows {
            let row = &b.f[i * width..(i + 1) * width];
            let (seq, u, sat, valid, flag) = b.ints[i];
            l.clear();
            let mut num = |l: &mut String, v: f64| {
                if v.is_finite() {
                    l.push_str(fmt.format_finite(v));
                } else if v.is_nan() {
                    l.push_str("NaN");
                } else if v > 0.0 {
                    l.push_str("inf");
                } else {
                    l.push_str("-inf");
                }
            };
            // t_s, seq, yr, dyr, y, e, u, u_unlimited, saturated, sample_valid, f_hat, dy_hat
            num(&mut l, row[0]);
            let _ = write!(l, ",{seq}");
            for v in &row[1..5] {
                l.push(',');
                num(&mut l, *v);
            }
            let _ = write!(l, ",{u}");
            l.push(',');
            num(&mut l, row[5]);
            let _ = write!(l, ",{sat},{valid}");
            for v in &row[6..FIXED_F64 + n_sensors] {
                l.push(',');
                num(&mut l, *v);
            }
            for v in &row[FIXED_F64 + n_sensors..] {
                l.push(',');
                num(&mut l, *v);
            }
            let _ = match b.health[i] {
                Health::Ok => write!(l, ",ok"),
                Health::NonFinite { quantity } => write!(l, ",non_finite:{quantity}"),
                Health::OutOfRange { quantity, value } => {
                    write!(l, ",out_of_range:{quantity}={value}")
                }
            };
            if fault_columns {
                let (a, e) = b.faults[i];
                let _ = write!(l, ",{a},{e}");
            }
            if let Some(f) = flags {
                l.push(',');
                l.push_str(f.labels.get(flag as usize).copied().unwrap_or("?"));
            }
            l.push('\n');
            for byte in l.as_bytes() {
                digest ^= *byte as u64;
                digest = digest.wrapping_mul(FNV_PRIME);
            }
            out.write_all(l.as_bytes())
                .map_err(|e| at_row(e, rows_flushed))?;
            rows_written += 1;
            last_t_s = row[0];
        }
        out.flush().map_err(|e| at_row(e, rows_flushed))?;
        rows_flushed = rows_written;
        b.rows = 0;
        // The loop may already be finishing; then the block is simply dropped.
        let _ = back.try_send(b);
    }
    out.flush().map_err(|e| at_row(e, rows_flushed))?;
    if let Some(f) = sync {
        f.sync_all().map_err(|e| at_row(e, rows_written))?;
    }
    Ok(Written {
        rows: rows_written,
        last_t_s,
        digest,
    })
}
