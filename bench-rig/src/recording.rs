//! The run recording: one CSV row per control period, units in every column name.
//!
//! Columns (documented in the README): `t_s, seq, yr_cm, dyr_cm_per_s, y_cm, e_cm, u_steps,
//! u_unlimited_steps, saturated, sample_valid, f_hat_cm_per_s, dy_hat_cm_per_s`, then one column
//! per sensor (`<sensor>_<unit>`), one per noise-free truth channel (`true_<name>_<unit>`, see
//! [`column_name`]), and `health`; a scenario with `[[fault]]` tables adds `fault_active` and
//! `fault_effect` last (bit i: fault i's window is on / fault i acted this period; see
//! `crate::faults`), a fault-free one writes exactly the columns above. Floats are written in the shortest form that round-trips
//! (ryu; `NaN`, `inf`), so a recording read back gives the same bits and two runs can be compared
//! byte for byte. The digest is FNV-1a over the bytes of every data row.
//!
//! Formatting and I/O are off the control loop: the loop copies each row's numbers into a
//! preallocated block; full blocks go to a writer thread and come back empty, so the loop neither
//! allocates nor formats (copper-rs style: logging never blocks the real-time path beyond a copy).

use controller::{ControlOutput, RefSample};
use plant_emulator::{Health, Plant};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;
use wire::Seconds;

/// Rows per block handed to the writer thread.
const BLOCK_ROWS: usize = 512;
/// Blocks in circulation (the loop waits only if the writer is this many blocks behind).
const BLOCKS: usize = 4;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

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

/// Numbers per row besides the integer columns: t, yr, dyr, y, e, u_unlimited, f_hat, dy_hat.
const FIXED_F64: usize = 8;

struct Block {
    f: Vec<f64>,
    ints: Vec<(u64, i64, u8, u8)>,
    health: Vec<Health>,
    faults: Vec<(u32, u32)>,
    rows: usize,
}

impl Block {
    fn new(width: usize) -> Block {
        Block {
            f: vec![0.0; BLOCK_ROWS * width],
            ints: vec![(0, 0, 0, 0); BLOCK_ROWS],
            health: vec![Health::Ok; BLOCK_ROWS],
            faults: vec![(0, 0); BLOCK_ROWS],
            rows: 0,
        }
    }
}

/// Writes a recording row by row; see the module doc.
pub struct Recorder {
    width: usize,
    current: Option<Block>,
    to_writer: Option<SyncSender<Block>>,
    empties: Receiver<Block>,
    writer: Option<JoinHandle<std::io::Result<u64>>>,
}

impl Recorder {
    /// Creates the file, writes the header and starts the writer thread.
    pub fn create(path: &Path, plant: &Plant) -> std::io::Result<Recorder> {
        Recorder::create_with(path, plant, false)
    }

    /// [`Recorder::create`], with the `fault_active` and `fault_effect` columns when
    /// `fault_columns` (a scenario with faults).
    pub fn create_with(
        path: &Path,
        plant: &Plant,
        fault_columns: bool,
    ) -> std::io::Result<Recorder> {
        let mut out = BufWriter::with_capacity(1 << 16, File::create(path)?);
        let mut header = String::from(
            "t_s,seq,yr_cm,dyr_cm_per_s,y_cm,e_cm,u_steps,u_unlimited_steps,saturated,sample_valid,f_hat_cm_per_s,dy_hat_cm_per_s",
        );
        for c in plant.sensors() {
            header.push_str(&format!(",{}", column_name("", &c.name, c.unit)));
        }
        for c in plant.truth_channels() {
            header.push_str(&format!(",{}", column_name("true_", &c.name, c.unit)));
        }
        header.push_str(if fault_columns {
            ",health,fault_active,fault_effect\n"
        } else {
            ",health\n"
        });
        out.write_all(header.as_bytes())?;
        let n_sensors = plant.sensors().len();
        let width = FIXED_F64 + n_sensors + plant.truth_channels().len();
        let (to_writer, full) = sync_channel::<Block>(BLOCKS);
        let (to_loop, empties) = sync_channel::<Block>(BLOCKS);
        for _ in 1..BLOCKS {
            let _ = to_loop.send(Block::new(width));
        }
        let writer = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || write_blocks(out, full, to_loop, width, n_sensors, fault_columns))?;
        Ok(Recorder {
            width,
            current: Some(Block::new(width)),
            to_writer: Some(to_writer),
            empties,
            writer: Some(writer),
        })
    }

    /// Appends one period. Fails only when the writer thread has stopped (an I/O error, which
    /// [`Recorder::finish`] then reports).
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
        faults: (u32, u32),
    ) -> std::io::Result<()> {
        let w = self.width;
        let Some(b) = self.current.as_mut() else {
            return Err(writer_gone());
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
        b.ints[i] = (seq, out.u.0, out.saturated as u8, out.sample_valid as u8);
        b.health[i] = *health;
        b.faults[i] = faults;
        b.rows += 1;
        if b.rows == BLOCK_ROWS {
            self.ship()?;
        }
        Ok(())
    }

    fn ship(&mut self) -> std::io::Result<()> {
        let (Some(b), Some(tx)) = (self.current.take(), self.to_writer.as_ref()) else {
            return Err(writer_gone());
        };
        tx.send(b).map_err(|_| writer_gone())?;
        self.current = self.empties.recv().ok();
        if self.current.is_none() {
            return Err(writer_gone());
        }
        Ok(())
    }

    /// Writes what is left, flushes, syncs and closes; returns the digest.
    pub fn finish(mut self) -> std::io::Result<u64> {
        if let (Some(b), Some(tx)) = (self.current.take(), self.to_writer.as_ref()) {
            if b.rows > 0 {
                let _ = tx.send(b);
            }
        }
        self.to_writer = None;
        match self.writer.take().map(|h| h.join()) {
            Some(Ok(r)) => r,
            _ => Err(std::io::Error::other("the recorder thread panicked")),
        }
    }
}

fn writer_gone() -> std::io::Error {
    std::io::Error::other("the recorder thread stopped (see the error at finish)")
}

fn write_blocks(
    mut out: BufWriter<File>,
    full: Receiver<Block>,
    back: SyncSender<Block>,
    width: usize,
    n_sensors: usize,
    fault_columns: bool,
) -> std::io::Result<u64> {
    use std::fmt::Write as _;
    let mut digest = FNV_OFFSET;
    let mut fmt = ryu::Buffer::new();
    let mut l = String::with_capacity(1024);
    while let Ok(mut b) = full.recv() {
        for i in 0..b.rows {
            let row = &b.f[i * width..(i + 1) * width];
            let (seq, u, sat, valid) = b.ints[i];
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
            l.push('\n');
            for byte in l.as_bytes() {
                digest ^= *byte as u64;
                digest = digest.wrapping_mul(FNV_PRIME);
            }
            out.write_all(l.as_bytes())?;
        }
        b.rows = 0;
        // The loop may already be finishing; then the block is simply dropped.
        let _ = back.try_send(b);
    }
    out.flush()?;
    out.get_ref().sync_all()?;
    Ok(digest)
}
