//! `foxglove-layout.json` beside a run's MCAP recordings: a Foxglove layout (File > Import
//! layout) that plots what a control engineer looks at first, every controller of the run in
//! each panel: the level against the reference, the error, the command u(t), the i-PI's
//! estimate F-hat, and the plant's health as state transitions.
//!
//! The layout names message paths `<topic>.<column>` of the one channel each MCAP has
//! (`reports::mcap_file::period_topic`), so it fits the run it was written for.

use serde_json::{json, Value};
use std::path::Path;

/// The file name of the layout in a run's folder.
pub const LAYOUT_FILE: &str = "foxglove-layout.json";

/// One panel: its id (`Kind!suffix`), title, and the columns it plots per controller.
struct Panel {
    id: &'static str,
    title: &'static str,
    columns: &'static [&'static str],
    /// Plot the column for the first controller only (the reference is the same for all).
    first_only: &'static [&'static str],
}

const PANELS: [Panel; 5] = [
    Panel {
        id: "Plot!level",
        title: "level y and reference yr [cm]",
        columns: &["yr_cm", "y_cm"],
        first_only: &["yr_cm"],
    },
    Panel {
        id: "Plot!error",
        title: "error e = yr - y [cm]",
        columns: &["e_cm"],
        first_only: &[],
    },
    Panel {
        id: "Plot!command",
        title: "command u [steps]",
        columns: &["u_steps"],
        first_only: &[],
    },
    Panel {
        id: "Plot!fhat",
        title: "i-PI estimate F-hat [cm/s]",
        columns: &["f_hat_cm_per_s"],
        first_only: &[],
    },
    Panel {
        id: "StateTransitions!health",
        title: "plant health",
        columns: &["health"],
        first_only: &[],
    },
];

/// The message paths of `column` for each controller's topic (`topics` in summary order).
fn paths(topics: &[String], p: &Panel) -> Vec<Value> {
    let mut out = Vec::new();
    for col in p.columns {
        let n = if p.first_only.contains(col) {
            1
        } else {
            topics.len()
        };
        for t in topics.iter().take(n) {
            out.push(json!({ "value": format!("{t}.{col}"), "enabled": true, "timestampMethod": "receiveTime" }));
        }
    }
    out
}

/// The layout for a run whose MCAP channels are `topics` (one per controller, summary order).
pub fn layout(topics: &[String]) -> Value {
    let mut config = serde_json::Map::new();
    for p in &PANELS {
        let c = if p.id.starts_with("Plot!") {
            json!({ "title": p.title, "paths": paths(topics, p), "showXAxisLabels": true,
                    "showYAxisLabels": true, "showLegend": true, "legendDisplay": "floating",
                    "isSynced": true, "xAxisVal": "timestamp" })
        } else {
            json!({ "title": p.title, "paths": paths(topics, p), "isSynced": true })
        };
        config.insert(p.id.to_string(), c);
    }
    // a column of panels, each split off the rest: level, error, command, F-hat, health
    let mut tree = json!(PANELS[PANELS.len() - 1].id);
    for (i, p) in PANELS.iter().enumerate().rev().skip(1) {
        let share = 100.0 / (PANELS.len() - i) as f64;
        tree = json!({ "first": p.id, "second": tree, "direction": "column", "splitPercentage": share });
    }
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1 },
        "layout": tree
    })
}

/// Writes [`LAYOUT_FILE`] into `out_dir` for a run whose MCAP channels are `topics`.
///
/// Architecture invariant: a leaf of bench-rig (it knows topics, not summaries), so the
/// recording's folder rules (`recording::partial`) can name its file.
pub fn write(topics: &[String], out_dir: &Path) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(&layout(topics)).map_err(std::io::Error::other)?;
    std::fs::write(out_dir.join(LAYOUT_FILE), text + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_panel_is_in_the_layout_tree_once_and_plots_each_controller() {
        let topics = vec![
            "/tidebench/a/period".to_string(),
            "/tidebench/b/period".to_string(),
        ];
        let l = layout(&topics);
        let tree = l["layout"].to_string();
        for p in &PANELS {
            assert_eq!(tree.matches(p.id).count(), 1, "{} in {tree}", p.id);
            assert!(l["configById"][p.id].is_object());
        }
        let level: Vec<&str> = l["configById"]["Plot!level"]["paths"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["value"].as_str().unwrap())
            .collect();
        assert_eq!(
            level,
            vec![
                "/tidebench/a/period.yr_cm",
                "/tidebench/a/period.y_cm",
                "/tidebench/b/period.y_cm"
            ]
        );
    }
}
