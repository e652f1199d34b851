//! The residual figures of a diagnosis, `residual-<channel>.svg` and `.png`: the held-out
//! free-run residual of each channel against time, before (the recalibrated nominal model, grey)
//! and after (with the named effects, blue), on axes with units, and the windows the
//! localisation flagged on the baseline residual shaded; and the rows that place those windows
//! on the held-out part's time.

use crate::localise::ChannelLocalisation;
use crate::model::Rig;
use reports::chart::{self, Chart, ChartError, Rendered, Series, Shading, Style};
use std::path::Path;

/// Before the ladder: grey.
const BEFORE: Style = Style {
    rgb: (150, 150, 150),
    width_px: 1,
    dashed: false,
};
/// After the ladder: blue, drawn on top.
const AFTER: Style = Style {
    rgb: (31, 95, 191),
    width_px: 1,
    dashed: false,
};

/// The flagged windows of `loc` as spans of held-out time \[s\]: for each window (samples of the
/// joined record) and each experiment it reaches, from its first to its last held-out sample.
pub fn flagged_windows_s(rig: &dyn Rig, loc: &ChannelLocalisation) -> Vec<(f64, f64)> {
    let experiments: Vec<(&[f64], &[bool])> = rig
        .experiments()
        .iter()
        .map(|ex| (ex.t_s.as_slice(), ex.train.as_slice()))
        .collect();
    loc.findings
        .iter()
        .filter(|f| f.flagged)
        .filter_map(|f| f.samples)
        .flat_map(|w| held_out_spans_s(w, &experiments))
        .collect()
}

/// The held-out part of the joined samples `[a, b)` in each experiment `(t_s, train)` it
/// reaches, as (first, last) held-out time \[s\].
fn held_out_spans_s((a, b): (usize, usize), experiments: &[(&[f64], &[bool])]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (t_s, train) in experiments {
        let n = t_s.len().min(train.len());
        let (lo, hi) = (a.max(start), b.min(start + n));
        let mut held = (lo..hi)
            .map(|j| j - start)
            .filter(|&k| !train[k])
            .map(|k| t_s[k]);
        if let Some(first) = held.next() {
            out.push((first, held.next_back().unwrap_or(first)));
        }
        start += n;
    }
    out
}

/// One channel's residual figure.
pub struct ResidualFigure<'a> {
    /// Channel name.
    pub channel: &'a str,
    /// Channel unit.
    pub unit: &'a str,
    /// Held-out sample times \[s\].
    pub t_s: &'a [f64],
    /// Residual before the ladder, in `unit`.
    pub before: &'a [f64],
    /// Residual after the ladder, in `unit`.
    pub after: &'a [f64],
    /// Flagged windows \[s\].
    pub flagged_s: Vec<(f64, f64)>,
}

/// Writes `<dir>/residual-<channel>.svg` and `.png`.
pub fn write(dir: &Path, f: &ResidualFigure<'_>) -> Result<Rendered, ChartError> {
    let title = format!("Held-out free-run residual on {}", f.channel);
    let y_label = format!("residual, simulated - measured [{}]", f.unit);
    let c = Chart {
        shaded: Some(Shading {
            label: if f.flagged_s.is_empty() {
                "no window flagged by the localisation"
            } else {
                "window flagged by the localisation"
            },
            spans: f.flagged_s.clone(),
        }),
        ..Chart::new(
            &title,
            "t [s]",
            &y_label,
            vec![
                Series::line("before (recalibrated nominal)", f.t_s, f.before).styled(BEFORE),
                Series::line("after (with the named effects)", f.t_s, f.after).styled(AFTER),
            ],
        )
    };
    chart::render_text(&[c], &dir.join(format!("residual-{}", f.channel)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flagged_window_is_shaded_over_its_held_out_samples_only() {
        // two experiments of 10 samples at 1 s, the last 3 of each held out
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let train: Vec<bool> = (0..10).map(|k| k < 7).collect();
        let ex = [(t.as_slice(), train.as_slice()); 2];
        // samples 5..15 of the joined record: 7..9 of the first, 0..4 (all training) of the second
        assert_eq!(held_out_spans_s((5, 15), &ex), vec![(7.0, 9.0)]);
        assert_eq!(held_out_spans_s((0, 5), &ex), vec![]);
        assert_eq!(held_out_spans_s((18, 20), &ex), vec![(8.0, 9.0)]);
    }

    #[test]
    fn the_residual_figure_has_axes_with_units_and_its_flagged_window_shaded() {
        let dir = std::env::temp_dir().join(format!("diag-residual-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..500).map(f64::from).collect();
        let before: Vec<f64> = t.iter().map(|x| 0.3 * (x / 20.0).sin()).collect();
        let after: Vec<f64> = before.iter().map(|b| 0.1 * b).collect();
        let mut fig = ResidualFigure {
            channel: "level",
            unit: "cm",
            t_s: &t,
            before: &before,
            after: &after,
            flagged_s: vec![(100.0, 200.0)],
        };
        let (r, g, b) = reports::chart::style::SHADE_RGB;
        let shade = format!("fill=\"#{r:02X}{g:02X}{b:02X}\"");
        let shaded = write(&dir, &fig).unwrap();
        assert!(shaded.png.is_file());
        let svg = &shaded.svg_text;
        assert!(svg.contains("t [s]") && svg.contains("residual, simulated - measured [cm]"));
        // the instrument: without a flagged window only the legend's sample has the colour
        fig.flagged_s.clear();
        let plain = write(&dir, &fig).unwrap().svg_text;
        assert!(svg.matches(&shade).count() > plain.matches(&shade).count());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
