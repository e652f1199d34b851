//! The MCAP recordings of a scenario run, beside its CSV recordings (Foxglove and the mcap CLI
//! read them; `tidebench replay` rebuilds a run from their attachments).

use crate::scenario::Scenario;
use crate::summary::Summary;
use reports::columns::Columns;
use reports::mcap_file::{McapStats, OpenMcap};
use std::borrow::Borrow;
use std::path::Path;
use std::sync::Arc;

/// The topic of each controller's MCAP in a run, in summary order.
pub fn topics(summary: &Summary) -> Vec<String> {
    summary
        .controllers
        .iter()
        .map(|c| reports::mcap_file::period_topic(&topic_prefix(&c.run.name)))
        .collect()
}

/// The prefix of a controller's topics: `/tidebench/<slug>`.
fn topic_prefix(controller: &str) -> String {
    format!("/tidebench/{}", crate::run::slug(controller))
}

/// Each controller's CSV recording read back on a thread of its own as soon as its run has
/// written it, while the next controller runs, and (made [`Readahead::with_mcaps`]) its MCAP's
/// messages written there too: the loops keep one core and the identification the other only
/// for part of the run, so the reads and the MCAPs' compression (their costs) overlap the loops
/// instead of following them. The MCAPs' attachments and metadata, which need the verdicts,
/// are [`write_open`]'s.
#[derive(Default)]
pub struct Readahead {
    mcaps: bool,
    reads: Vec<(String, std::thread::JoinHandle<Result<Read, String>>)>,
}

/// A recording read back: its columns, and the MCAP of its messages when one was begun (on a
/// thread of its own, so the columns are there for the figures before it ends).
pub type Read = (Arc<Columns>, Option<PendingMcap>);

/// The MCAP messages of a recording being written on a thread of their own.
pub struct PendingMcap(std::thread::JoinHandle<Result<OpenMcap, String>>);

impl PendingMcap {
    /// Begins the MCAP of `cols` (recorded at `csv`, on `prefix`'s topic) on a new thread.
    fn begin(cols: Arc<Columns>, csv: &Path, prefix: String) -> PendingMcap {
        let path = csv.with_extension("mcap");
        PendingMcap(std::thread::spawn(move || {
            OpenMcap::begin(&path, &cols, TIME_COLUMN, &prefix).map_err(|e| e.to_string())
        }))
    }

    /// The MCAP, its messages written (waiting for its thread).
    pub fn wait(self) -> Result<OpenMcap, String> {
        self.0
            .join()
            .unwrap_or_else(|_| Err("an MCAP writer panicked".into()))
    }
}

impl Readahead {
    /// A readahead that also writes each recording's MCAP messages.
    pub fn with_mcaps() -> Readahead {
        Readahead {
            mcaps: true,
            reads: Vec::new(),
        }
    }

    /// Starts reading `recording` (the file name in the summary), `controller`'s, from
    /// `out_dir`.
    pub fn start(&mut self, out_dir: &Path, recording: &str, controller: &str) {
        let path = out_dir.join(recording);
        let prefix = self.mcaps.then(|| topic_prefix(controller));
        let read = std::thread::spawn(move || {
            let cols = Arc::new(Columns::read_keeping_cells(&path).map_err(|e| e.to_string())?);
            let mcap = prefix.map(|p| PendingMcap::begin(Arc::clone(&cols), &path, p));
            Ok((cols, mcap))
        });
        self.reads.push((recording.to_string(), read));
    }

    /// Every controller's recording of `summary`, in its order: those started, joined; any
    /// other (a run that was not started here), read now.
    pub fn finish(self, summary: &Summary, out_dir: &Path) -> Result<Vec<Read>, String> {
        let mut started: std::collections::HashMap<String, _> = self.reads.into_iter().collect();
        let mut missing = Readahead {
            mcaps: self.mcaps,
            reads: Vec::new(),
        };
        for c in &summary.controllers {
            if !started.contains_key(&c.run.recording) {
                missing.start(out_dir, &c.run.recording, &c.run.name);
            }
        }
        started.extend(missing.reads);
        summary
            .controllers
            .iter()
            .map(|c| match started.remove(&c.run.recording) {
                Some(read) => read
                    .join()
                    .unwrap_or_else(|_| Err("a recording's reader panicked".into())),
                None => Err(format!("{}: read twice", c.run.recording)),
            })
            .collect()
    }
}

/// The recordings' time column, the MCAP messages' log time.
const TIME_COLUMN: &str = "t_s";

/// Reads every controller's CSV recording once, in the summary's order (for the MCAPs and the
/// figures both), each on its own thread (the parse is the cost; a run has a few recordings).
pub fn read_recordings(summary: &Summary, out_dir: &Path) -> Result<Vec<Columns>, String> {
    let reads = Readahead::default().finish(summary, out_dir)?;
    Ok(reads
        .into_iter()
        .map(|(cols, _)| Arc::try_unwrap(cols).unwrap_or_else(|shared| (*shared).clone()))
        .collect())
}

/// Writes `recording-<controller>.mcap` beside each CSV recording (`recordings`: the CSVs as
/// read by [`read_recordings`]): one message per control period with every signal and
/// `health`, the scenario and model files as attachments, the verdicts and outcome as metadata
/// (with the scenario file's path and the model's digest, from which a replay rebuilds the run
/// when its summary.json is gone); and `foxglove-layout.json` ([`crate::foxglove`]) that plots
/// them.
pub fn write(
    sc: &Scenario,
    summary: &Summary,
    out_dir: &Path,
    recordings: &[Columns],
) -> Result<Vec<(String, McapStats)>, String> {
    let open = recordings.iter().map(|_| None).collect();
    write_open(sc, summary, out_dir, recordings, open)
}

/// [`write()`], with the MCAPs whose messages a [`Readahead`] has begun (`open`, one per
/// recording, `None` where it has not) finished instead of written again.
pub fn write_open(
    sc: &Scenario,
    summary: &Summary,
    out_dir: &Path,
    recordings: &[impl Borrow<Columns> + Sync],
    open: Vec<Option<PendingMcap>>,
) -> Result<Vec<(String, McapStats)>, String> {
    // One thread per recording not begun: each MCAP's zstd is the longest job after the runs,
    // and the figures' thread is idle before these end (two cores, the OS shares them).
    let out = std::thread::scope(|scope| {
        let writers: Vec<_> = summary
            .controllers
            .iter()
            .zip(recordings)
            .zip(open)
            .map(|((c, cols), open)| {
                scope.spawn(move || {
                    let path = out_dir.join(&c.run.recording).with_extension("mcap");
                    let open = match open {
                        Some(pending) => pending.wait()?,
                        None => {
                            let prefix = topic_prefix(&c.run.name);
                            OpenMcap::begin(&path, cols.borrow(), TIME_COLUMN, &prefix)
                                .map_err(|e| e.to_string())?
                        }
                    };
                    open.finish(&extras(sc, summary, c))
                        .map(|stats| (c.run.name.clone(), stats))
                        .map_err(|e| e.to_string())
                })
            })
            .collect();
        writers
            .into_iter()
            .map(|w| {
                w.join()
                    .unwrap_or_else(|_| Err("an MCAP writer panicked".into()))
            })
            .collect::<Result<Vec<_>, String>>()
    })?;
    crate::foxglove::write(&topics(summary), out_dir).map_err(|e| {
        format!(
            "{}: {e}",
            out_dir.join(crate::foxglove::LAYOUT_FILE).display()
        )
    })?;
    Ok(out)
}

/// The MCAP's attachments (the scenario and model files) and metadata (verdicts, and the run:
/// what `tidebench replay` needs when summary.json is gone) for controller `c`'s recording.
fn extras(
    sc: &Scenario,
    summary: &Summary,
    c: &crate::summary::ControllerSummary,
) -> reports::mcap_file::McapExtras {
    use reports::mcap_file::McapExtras;
    use std::collections::BTreeMap;
    let mut verdicts = BTreeMap::new();
    for v in &c.verdicts {
        verdicts.insert(
            v.check.clone(),
            format!(
                "{} (value {}, limit {})",
                reports::verdict::Word::held(v.passed),
                v.value,
                v.limit
            ),
        );
    }
    let mut run = BTreeMap::new();
    run.insert("scenario".to_string(), summary.scenario.clone());
    // What `tidebench replay` needs when the summary is gone (crate::replay::source).
    run.insert("scenario_file".to_string(), summary.scenario_file.clone());
    run.insert("model_digest".to_string(), summary.model_digest.clone());
    run.insert("controller".to_string(), c.run.name.clone());
    run.insert("outcome".to_string(), format!("{:?}", c.run.outcome));
    run.insert(
        "control_period_s".to_string(),
        summary.control_period_s.to_string(),
    );
    run.insert("run_length_s".to_string(), summary.run_length_s.to_string());
    run.insert("seed".to_string(), summary.seed.to_string());
    run.insert("digest".to_string(), c.run.digest.clone());
    run.insert("verdict".to_string(), c.verdict.to_string());
    McapExtras {
        time_column: TIME_COLUMN.into(),
        topic_prefix: topic_prefix(&c.run.name),
        attachments: vec![
            (
                "scenario.toml".into(),
                "application/toml".into(),
                sc.text.as_bytes().to_vec(),
            ),
            (
                "model.toml".into(),
                "application/toml".into(),
                sc.model_text.as_bytes().to_vec(),
            ),
        ],
        metadata: vec![("verdicts".into(), verdicts), ("run".into(), run)],
    }
}
