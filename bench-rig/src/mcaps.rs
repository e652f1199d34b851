//! The MCAP recordings of a scenario run, beside its CSV recordings (Foxglove and the mcap CLI
//! read them; `tidebench replay` rebuilds a run from their attachments).

use crate::scenario::Scenario;
use crate::summary::Summary;
use std::path::Path;

/// Writes `recording-<controller>.mcap` beside each CSV recording: one channel per signal with
/// its unit, the scenario and model files as attachments, the verdicts and outcome as metadata
/// (with the scenario file's path and the model's digest, from which a replay rebuilds the run
/// when its summary.json is gone).
pub fn write(
    sc: &Scenario,
    summary: &Summary,
    out_dir: &Path,
) -> Result<Vec<(String, reports::mcap_file::McapStats)>, String> {
    use reports::mcap_file::{write_mcap, McapExtras};
    use std::collections::BTreeMap;
    let mut out = Vec::new();
    for c in &summary.controllers {
        let csv = out_dir.join(&c.run.recording);
        let cols = reports::columns::Columns::read(&csv).map_err(|e| e.to_string())?;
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
            topic_prefix: format!("/tidebench/{}", crate::run::slug(&c.run.name)),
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
        let stats = write_mcap(&path, &cols, &extras).map_err(|e| e.to_string())?;
        out.push((c.run.name.clone(), stats));
    }
    Ok(out)
}
