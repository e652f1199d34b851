//! The human-facing report of a scenario run: figures and report.html next to summary.json,
//! drawn from the recordings the caller has read (each recording is read once per run, for the
//! report and the MCAP alike).

use crate::recording::column_name;
use crate::scenario::Scenario;
use crate::summary::Summary;
use plant_emulator::Plant;
use reports::columns::Columns;
use reports::page::{self, ColumnNames, ControllerView, ReportError, RunReport, RunView};
use std::path::Path;

/// The recordings of a run, read: (recording file name as in the summary, its columns).
pub type Recordings<'a> = [(&'a str, &'a Columns)];

/// Writes the figures and report.html for a finished scenario run into `out_dir`, from
/// `recordings` (one per controller of `summary`, by its recording file name).
pub fn write(
    sc: &Scenario,
    plant: &Plant,
    summary: &Summary,
    recordings: &Recordings<'_>,
    out_dir: &Path,
) -> Result<RunReport, ReportError> {
    let sensor = sc.file.scenario.controlled_sensor.get_ref();
    let truth = plant.truth_channels();
    let truth_col = |i: usize| truth.get(i).map(|c| column_name("true_", &c.name, c.unit));
    let inlet = plant.inlet_orifice_of_sensor(sensor);
    let columns = ColumnNames {
        t: "t_s".into(),
        reference: "yr_cm".into(),
        measured: "y_cm".into(),
        error: "e_cm".into(),
        command: "u_steps".into(),
        saturated: Some("saturated".into()),
        f_hat: Some("f_hat_cm_per_s".into()),
        true_level: plant.truth_index_of_sensor(sensor).and_then(truth_col),
        crest: truth
            .iter()
            .position(|c| c.name == "crest.travel")
            .and_then(truth_col),
        inlet_flow: inlet.and_then(|(i, _)| truth_col(i)),
    };
    let controllers = summary
        .controllers
        .iter()
        .map(|c| {
            let data = recordings
                .iter()
                .find(|(n, _)| *n == c.run.recording)
                .map(|(_, d)| *d)
                .ok_or_else(|| {
                    ReportError::MissingRecording(c.run.name.clone(), c.run.recording.clone())
                })?;
            let estimates_f = sc
                .file
                .controllers
                .iter()
                .find(|s| s.name == c.run.name)
                .is_some_and(|s| s.law_kind().is_model_free());
            let mut notes = Vec::new();
            if let Some(d) = &c.design_check {
                notes.push(format!(
                    "design check: b/alpha = {:.3e} (bound {:.3}), b/(alpha h) = {:.3e} rad/s vs 1/TI = {:.3e} rad/s, noise jitter {:.0} of {:.0} steps/period: {}",
                    d.gain_ratio, d.gain_ratio_bound, d.cancellation_rad_s, d.routh_min_cancellation_rad_s,
                    d.noise_jitter_steps, d.rate_limit_steps_per_period, d.verdict
                ));
            }
            if let Some(p) = c.paper_itse_cm2_s2 {
                notes.push(format!("paper ITSE {p:.0} cm² s² (run length not stated in the paper)"));
            }
            if let Some(n) = foreign_records(c.run.link.as_ref()) {
                notes.push(format!(
                    "refused {n} foreign frame(s) on the record key (not the run's plant, nonce or sequence): none was recorded or scored"
                ));
            }
            if let crate::run::Outcome::PlantUnhealthy { t_s, detail } | crate::run::Outcome::LinkFailed { t_s, detail } = &c.run.outcome {
                notes.push(format!("stopped at t = {t_s} s: {detail}"));
            }
            Ok(ControllerView {
                name: &c.run.name,
                recording: &c.run.recording,
                data,
                estimates_f,
                metrics: &c.run.metrics,
                verdict: c.verdict_word(),
                notes,
            })
        })
        .collect::<Result<Vec<_>, ReportError>>()?;
    let view = RunView {
        title: &summary.scenario,
        subtitle: format!(
            "{} — model {} ({} stepper), h = {} s, run length {} s, transient {} s, seed {}",
            summary.description,
            summary.model,
            summary.fidelity,
            summary.control_period_s,
            summary.run_length_s,
            summary.transient_s,
            summary.seed
        ),
        columns,
        inlet_area_m2: inlet.map(|(_, a)| a),
        transient_s: summary.transient_s,
        latency: summary
            .controllers
            .iter()
            .filter_map(|c| {
                let rt = c.run.link.as_ref()?.get("round_trip")?;
                let pts: Vec<(f64, f64)> = [
                    ("p50_us", 0.5),
                    ("p90_us", 0.9),
                    ("p99_us", 0.99),
                    ("p999_us", 0.999),
                    ("max_us", 0.9999),
                ]
                .iter()
                .filter_map(|(k, q)| rt.get(*k)?.as_f64().map(|v| (-(1.0f64 - q).log10(), v)))
                .collect();
                (rt.get("count")?.as_u64()? > 0 && pts.len() == 5)
                    .then(|| (c.run.name.clone(), pts))
            })
            .collect(),
        controllers,
        footer_lines: summary.comparisons.iter().map(|c| c.line()).collect(),
    };
    page::write_run_report(out_dir, &view)
}

/// A run over a link that refused frames on its record key: how many (`link.foreign_records`).
fn foreign_records(link: Option<&serde_json::Value>) -> Option<u64> {
    link?.get("foreign_records")?.as_u64().filter(|n| *n > 0)
}
