//! The one-page HTML report of a run and its figures: reference and level, tracking error (the
//! whole run and zoomed after the transient), per controller its command with the periods it was
//! limited shaded (and F-hat for the model-free ones), weir position, and the velocity-stage plot
//! at the inlet with the flood/ebb peak ratio ps. Every controller has one colour in every
//! figure (its position in the run); the reference is black, dashed, drawn on top. The page
//! inlines its SVG figures (it opens with nothing else beside it) and links the PNG copies, the
//! recordings and summary.json. The recordings come read (`ControllerView::data`): the report
//! reads no CSV.

mod figures;
mod html;
mod latency;
#[cfg(test)]
mod tests_figures;
mod velocity;

use crate::chart::{self, ChartError};
use crate::columns::{Columns, ColumnsError};
use crate::TrackingMetrics;
use std::path::{Path, PathBuf};

/// Names of the recording columns the figures use (the bench knows them; this crate does not).
#[derive(Clone, Debug)]
pub struct ColumnNames {
    /// Time since the start of the run, s.
    pub t: String,
    /// Reference level yr, cm.
    pub reference: String,
    /// Measured controlled level y (the sensor reading the controller saw), cm.
    pub measured: String,
    /// Tracking error e = yr - y, cm.
    pub error: String,
    /// Command sent to the weir drive, steps.
    pub command: String,
    /// 1 where the command was limited (rate or range), else 0.
    pub saturated: Option<String>,
    /// The model-free controllers' estimate F-hat of the ultra-local model's F, cm/s.
    pub f_hat: Option<String>,
    /// Noise-free controlled level, if the recording has one.
    pub true_level: Option<String>,
    /// Weir crest travel, mm.
    pub crest: Option<String>,
    /// Signed inlet flow, positive into the lagoon (flood), L/s.
    pub inlet_flow: Option<String>,
}

/// One controller's part of the page.
pub struct ControllerView<'a> {
    /// Controller name: its legend entry and its row of the metrics table.
    pub name: &'a str,
    /// Recording file name, relative to the output folder.
    pub recording: &'a str,
    /// The recording, already read (the caller reads each recording once).
    pub data: &'a Columns,
    /// The controller estimates the ultra-local model's F (the i-PI family): its F-hat is drawn.
    pub estimates_f: bool,
    /// The run's tracking metrics, shown in its row of the table.
    pub metrics: &'a TrackingMetrics,
    /// The controller's verdict, a word of [`crate::verdict::Word`] (also the cell's CSS class).
    pub verdict: &'a str,
    /// Remarks listed under the table, one bullet each (e.g. the paper's figure, an early stop).
    pub notes: Vec<String>,
}

/// The page.
pub struct RunView<'a> {
    /// Page title and heading (the scenario's name).
    pub title: &'a str,
    /// Line under the heading (model, control period, run length, seed, ...).
    pub subtitle: String,
    /// Which recording columns the figures read.
    pub columns: ColumnNames,
    /// Effective inlet area Af, m^2, to turn the inlet flow into a velocity.
    pub inlet_area_m2: Option<f64>,
    /// Start of the after-transient window, s: the velocity-stage plot and ps use only the
    /// samples from then on.
    pub transient_s: f64,
    /// One entry per controller run, in table and legend order.
    pub controllers: Vec<ControllerView<'a>>,
    /// Paragraphs at the end of the page (e.g. the comparisons between controllers).
    pub footer_lines: Vec<String>,
    /// HIL runs: per controller, round-trip percentiles as (nines, us) points, where nines =
    /// -log10(1 - q) (1 = p90, 2 = p99, 3 = p99.9) and the maximum is drawn at 4.
    pub latency: Vec<(String, Vec<(f64, f64)>)>,
}

/// What was written.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunReport {
    /// The page, `<out_dir>/report.html`.
    pub html: PathBuf,
    /// Every figure file written, the SVG and the PNG of each.
    pub figures: Vec<PathBuf>,
    /// Per controller: ps = peak flood velocity / peak ebb velocity at the inlet, after the
    /// transient (> 1 flood dominated).
    pub ps: Vec<(String, f64)>,
}

/// Failure to write the report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A recording could not be read back.
    #[error(transparent)]
    Columns(#[from] ColumnsError),
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Chart(#[from] ChartError),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The caller passed no recording for a controller: (controller, recording file name).
    #[error("controller {0}: its recording {1} was not passed to the report")]
    MissingRecording(String, String),
    /// A recording lacks a column the figures need: (recording, column).
    #[error("recording {0}: no column `{1}`")]
    MissingColumn(String, String),
}

/// ps = max(q) / max(-q) over samples at t >= transient (NaN when there is no ebb flow).
pub fn peak_ratio(t: &[f64], q: &[f64], transient_s: f64) -> f64 {
    let (mut flood, mut ebb) = (0.0f64, 0.0f64);
    for (ti, qi) in t.iter().zip(q) {
        if *ti >= transient_s && qi.is_finite() {
            flood = flood.max(*qi);
            ebb = ebb.max(-*qi);
        }
    }
    if ebb > 0.0 {
        flood / ebb
    } else {
        f64::NAN
    }
}

/// Writes the figures and `report.html` into `out_dir`.
pub fn write_run_report(out_dir: &Path, view: &RunView<'_>) -> Result<RunReport, ReportError> {
    let cols = &view.columns;
    for c in &view.controllers {
        for needed in [
            &cols.t,
            &cols.reference,
            &cols.measured,
            &cols.error,
            &cols.command,
        ] {
            if c.data.get(needed).is_none() {
                return Err(ReportError::MissingColumn(
                    c.recording.to_string(),
                    needed.clone(),
                ));
            }
        }
    }
    let traces = figures::Traces::of(view);
    let (figs, ps) = figures::all(view, &traces, out_dir);
    let mut written = Vec::new();
    let mut inline = Vec::new();
    for ((_, stem), r) in figs.iter().zip(chart::render_all(&figs)) {
        let r = r?;
        let name = stem
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        inline.push((name, r.svg_text));
        written.push(r.svg);
        written.push(r.png);
    }
    let html = out_dir.join("report.html");
    std::fs::write(&html, html::page(view, &ps, &inline)).map_err(|source| ReportError::Io {
        path: html.display().to_string(),
        source,
    })?;
    Ok(RunReport {
        html,
        figures: written,
        ps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_ratio_of_a_symmetric_and_an_asymmetric_flow() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        let sym: Vec<f64> = t.iter().map(|x| (x * 0.05).sin()).collect();
        assert!((peak_ratio(&t, &sym, 0.0) - 1.0).abs() < 1e-3);
        let asym: Vec<f64> = sym
            .iter()
            .map(|q| if *q > 0.0 { 1.5 * q } else { *q })
            .collect();
        assert!((peak_ratio(&t, &asym, 0.0) - 1.5).abs() < 1e-3);
        assert!(peak_ratio(&t, &vec![1.0; 1000], 0.0).is_nan());
    }
}
