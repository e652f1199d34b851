//! The one-page HTML report of a run and its figures: reference and level, tracking error,
//! command and weir position, and the velocity-stage plot at the inlet with the flood/ebb peak
//! ratio ps. The page inlines its SVG figures (it opens with nothing else beside it) and links the
//! PNG copies, the recordings and summary.json.

use crate::chart::{self, Chart, ChartError, Series};
use crate::columns::{Columns, ColumnsError};
use crate::TrackingMetrics;
use std::fmt::Write;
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
    /// The run's tracking metrics, shown in its row of the table.
    pub metrics: &'a TrackingMetrics,
    /// Outcome of the threshold checks: `pass`, `FAIL` (also the cell's CSS class) or `-`.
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

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes the figures and `report.html` into `out_dir`.
pub fn write_run_report(out_dir: &Path, view: &RunView<'_>) -> Result<RunReport, ReportError> {
    let cols = &view.columns;
    let mut recs = Vec::new();
    for c in &view.controllers {
        let r = Columns::read(&out_dir.join(c.recording))?;
        for needed in [
            &cols.t,
            &cols.reference,
            &cols.measured,
            &cols.error,
            &cols.command,
        ] {
            if r.get(needed).is_none() {
                return Err(ReportError::MissingColumn(
                    c.recording.to_string(),
                    needed.clone(),
                ));
            }
        }
        recs.push(r);
    }
    let minutes: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| {
            r.get(&cols.t)
                .unwrap_or(&[])
                .iter()
                .map(|t| t / 60.0)
                .collect()
        })
        .collect();
    let get = |r: &Columns, name: &Option<String>| {
        name.as_ref().and_then(|n| r.get(n)).map(|v| v.to_vec())
    };
    let mut figures = Vec::new();
    let mut inline = Vec::new();
    let mut add = |chart: Chart<'_>, stem: &str| -> Result<(), ReportError> {
        let (svg, png) = chart::render(&chart, &out_dir.join(stem))?;
        let text = std::fs::read_to_string(&svg).map_err(|source| ReportError::Io {
            path: svg.display().to_string(),
            source,
        })?;
        inline.push((stem.to_string(), text));
        figures.push(svg);
        figures.push(png);
        Ok(())
    };

    // Reference and level.
    let names: Vec<String> = view
        .controllers
        .iter()
        .map(|c| format!("y, {}", c.name))
        .collect();
    let levels: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| {
            get(r, &cols.true_level)
                .unwrap_or_else(|| r.get(&cols.measured).unwrap_or(&[]).to_vec())
        })
        .collect();
    let mut series = vec![Series {
        name: "reference yr",
        x: &minutes[0],
        y: recs[0].get(&cols.reference).unwrap_or(&[]),
        points: false,
    }];
    for (i, n) in names.iter().enumerate() {
        series.push(Series {
            name: n,
            x: &minutes[i],
            y: &levels[i],
            points: false,
        });
    }
    let level_label = if cols.true_level.is_some() {
        "level at the inlet, noise-free [cm]"
    } else {
        "measured level [cm]"
    };
    add(
        Chart {
            title: "Reference and level",
            x_label: "t [min]",
            y_label: level_label,
            series,
        },
        "level",
    )?;

    // Tracking error.
    let series = recs
        .iter()
        .enumerate()
        .map(|(i, r)| Series {
            name: view.controllers[i].name,
            x: &minutes[i],
            y: r.get(&cols.error).unwrap_or(&[]),
            points: false,
        })
        .collect();
    add(
        Chart {
            title: "Tracking error e = yr - y (measured)",
            x_label: "t [min]",
            y_label: "e [cm]",
            series,
        },
        "error",
    )?;

    // Command and weir position.
    let crest: Vec<Option<Vec<f64>>> = recs.iter().map(|r| get(r, &cols.crest)).collect();
    let steps: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| r.get(&cols.command).unwrap_or(&[]).to_vec())
        .collect();
    let series = recs
        .iter()
        .enumerate()
        .map(|(i, _)| Series {
            name: view.controllers[i].name,
            x: &minutes[i],
            y: crest[i].as_deref().unwrap_or(&steps[i]),
            points: false,
        })
        .collect();
    let y_label = if cols.crest.is_some() {
        "weir crest travel [mm]"
    } else {
        "command u [steps]"
    };
    add(
        Chart {
            title: "Weir position",
            x_label: "t [min]",
            y_label,
            series,
        },
        "weir",
    )?;

    // Velocity-stage at the inlet.
    let mut ps = Vec::new();
    if let Some(flow_col) = &cols.inlet_flow {
        let area = view.inlet_area_m2.unwrap_or(f64::NAN);
        let scale = if area.is_finite() && area > 0.0 {
            1e-3 / area * 100.0
        } else {
            1.0
        };
        let unit = if scale != 1.0 {
            "inlet velocity [cm/s]"
        } else {
            "inlet flow [L/s]"
        };
        let mut xs = Vec::new();
        let mut vs = Vec::new();
        for (i, r) in recs.iter().enumerate() {
            let t = r.get(&cols.t).unwrap_or(&[]);
            let Some(q) = r.get(flow_col) else { continue };
            let keep: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= view.transient_s).collect();
            xs.push(keep.iter().map(|&k| levels[i][k]).collect::<Vec<f64>>());
            vs.push(keep.iter().map(|&k| q[k] * scale).collect::<Vec<f64>>());
            ps.push((
                view.controllers[i].name.to_string(),
                peak_ratio(t, q, view.transient_s),
            ));
        }
        let labels: Vec<String> = ps
            .iter()
            .map(|(n, p)| format!("{n} (ps = {p:.3})"))
            .collect();
        let series = (0..xs.len())
            .map(|i| Series {
                name: &labels[i],
                x: &xs[i],
                y: &vs[i],
                points: true,
            })
            .collect();
        add(
            Chart {
                title: "Velocity-stage at the inlet (after the transient)",
                x_label: level_label,
                y_label: unit,
                series,
            },
            "velocity-stage",
        )?;
    }

    // Round-trip percentiles of HIL runs.
    if !view.latency.is_empty() {
        let xs: Vec<Vec<f64>> = view
            .latency
            .iter()
            .map(|(_, p)| p.iter().map(|q| q.0).collect())
            .collect();
        let ys: Vec<Vec<f64>> = view
            .latency
            .iter()
            .map(|(_, p)| p.iter().map(|q| q.1).collect())
            .collect();
        let series = view
            .latency
            .iter()
            .enumerate()
            .map(|(i, (n, _))| Series {
                name: n,
                x: &xs[i],
                y: &ys[i],
                points: false,
            })
            .collect();
        add(
            Chart {
                title: "Sensor-to-command round trip (percentile distribution)",
                x_label: "percentile in nines: 0.3 = p50, 1 = p90, 2 = p99, 3 = p99.9, 4 = max",
                y_label: "round trip [us]",
                series,
            },
            "latency",
        )?;
    }

    // The page.
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
         body{{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}}\
         table{{border-collapse:collapse;font-size:0.9em}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}\
         th:first-child,td:first-child{{text-align:left}}.pass{{color:#1a7f37;font-weight:bold}}.FAIL{{color:#c00;font-weight:bold}}\
         figure{{margin:1.5em 0}}figcaption{{font-size:0.85em;color:#555}}svg{{max-width:100%;height:auto}}</style></head><body>\n\
         <h1>{}</h1>\n<p>{}</p>\n",
        esc(view.title),
        esc(view.title),
        esc(&view.subtitle)
    );
    h.push_str("<table><tr><th>controller</th><th>ITSE [cm² s²]</th><th>ISE [cm² s]</th><th>IAE [cm s]</th><th>ITAE [cm s²]</th><th>RMS e [cm]</th><th>max |e| [cm]</th><th>max |e| after transient [cm]</th><th>TV(u) [steps]</th><th>reversals</th><th>ps</th><th>verdict</th></tr>\n");
    for c in &view.controllers {
        let m = c.metrics;
        let p = ps
            .iter()
            .find(|(n, _)| n == c.name)
            .map(|(_, p)| format!("{p:.3}"))
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{:.1}</td><td>{:.4}</td><td>{:.3}</td><td>{:.1}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.0}</td><td>{}</td><td>{p}</td><td class=\"{}\">{}</td></tr>",
            esc(c.name), m.itse_cm2_s2, m.ise_cm2_s, m.iae_cm_s, m.itae_cm_s2, m.rms_error_cm, m.max_abs_error_cm,
            m.max_abs_error_after_transient_cm, m.tv_u_steps, m.reversals, esc(c.verdict), esc(c.verdict)
        );
    }
    h.push_str("</table>\n<ul>\n");
    for c in &view.controllers {
        for n in &c.notes {
            let _ = writeln!(h, "<li><b>{}</b>: {}</li>", esc(c.name), esc(n));
        }
    }
    h.push_str("</ul>\n");
    for (stem, svg) in &inline {
        let body = svg.find("<svg").map(|i| &svg[i..]).unwrap_or(svg);
        let _ = writeln!(h, "<figure>{body}<figcaption><a href=\"{stem}.png\">{stem}.png</a> · <a href=\"{stem}.svg\">{stem}.svg</a></figcaption></figure>");
    }
    h.push_str("<p>");
    for c in &view.controllers {
        let _ = write!(
            h,
            "<a href=\"{}\">{}</a> · ",
            esc(c.recording),
            esc(c.recording)
        );
    }
    h.push_str("<a href=\"summary.json\">summary.json</a></p>\n");
    for l in &view.footer_lines {
        let _ = writeln!(h, "<p>{}</p>", esc(l));
    }
    h.push_str("</body></html>\n");
    let html = out_dir.join("report.html");
    std::fs::write(&html, h).map_err(|source| ReportError::Io {
        path: html.display().to_string(),
        source,
    })?;
    Ok(RunReport { html, figures, ps })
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
