//! The MCAP recordings of a scenario run, beside its CSV recordings (Foxglove and the mcap CLI
//! read them; `tidebench replay` rebuilds a run from their attachments).

use crate::scenario::Scenario;
use crate::summary::Summary;
use reports::columns::Columns;
use std::path::Path;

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
/// written it, while the next controller runs: the loops keep one core and the identification
/// the other only for part of the run, so the reads (the parse is their cost) overlap the loops
/// instead of following them.
#[derive(Default)]
pub struct Readahead {
    reads: Vec<(String, std::thread::JoinHandle<Result<Columns, String>>)>,
}

impl Readahead {
    /// Starts reading `recording` (the file name in the summary) from `out_dir`.
    pub fn start(&mut self, out_dir: &Path, recording: &str) {
        let path = out_dir.join(recording);
        let read = std::thread::spawn(move || {
            Columns::read_keeping_cells(&path).map_err(|e| e.to_string())
        });
        self.reads.push((recording.to_string(), read));
    }

    /// Every controller's recording of `summary`, in its order: those started, joined; any
    /// other (a run that was not started here), read now.
    pub fn finish(self, summary: &Summary, out_dir: &Path) -> Result<Vec<Columns>, String> {
        let mut started: std::collections::HashMap<String, _> = self.reads.into_iter().collect();
        let mut missing = Readahead::default();
        for c in &summary.controllers {
            if !started.contains_key(&c.run.recording) {
                missing.start(out_dir, &c.run.recording);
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

/// Reads every controller's CSV recording once, in the summary's order (for the MCAPs and the
/// figures both), each on its own thread (the parse is the cost; a run has a few recordings).
pub fn read_recordings(summary: &Summary, out_dir: &Path) -> Result<Vec<Columns>, String> {
    Readahead::default().finish(summary, out_dir)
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
) -> Result<Vec<(String, reports::mcap_file::McapStats)>, String> {
    use reports::mcap_file::{write_mcap, McapExtras};
    use std::collections::BTreeMap;
    let mut out = Vec::new();
    for (c, cols) in summary.controllers.iter().zip(recordings) {
        let csv = out_dir.join(&c.run.recording);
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
        let extras = McapExtras {
            time_column: "t_s".into(),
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
        };
        let path = csv.with_extension("mcap");
        let stats = write_mcap(&path, cols, &extras).map_err(|e| e.to_string())?;
        out.push((c.run.name.clone(), stats));
    }
    crate::foxglove::write(&topics(summary), out_dir).map_err(|e| {
        format!(
            "{}: {e}",
            out_dir.join(crate::foxglove::LAYOUT_FILE).display()
        )
    })?;
    Ok(out)
}
