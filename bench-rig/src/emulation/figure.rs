//! The emulation's figure, `emulation.svg` and `.png`: one panel per sensor in its own unit,
//! one of the true levels of every volume (cm), one of the input when the rig has one. The run
//! keeps every `stride`-th sample for it ([`Kept`]), at most [`MAX_KEPT`], so a long run's
//! figure costs what a short one's does.

use plant_emulator::Plant;
use reports::chart::{self, Chart, Series};
use std::path::{Path, PathBuf};

/// The most samples the figure keeps per series.
pub const MAX_KEPT: u64 = 20_000;

/// The samples kept for the figure.
pub struct Kept {
    stride: u64,
    /// Time of each kept sample \[s\].
    pub t_s: Vec<f64>,
    /// Input at each kept sample (empty without an input).
    pub u: Vec<f64>,
    /// `[sensor][sample]`.
    pub sensors: Vec<Vec<f64>>,
    /// `[volume][sample]`, cm.
    pub levels_cm: Vec<Vec<f64>>,
}

impl Kept {
    /// Room for a run of `n` samples of a plant with `sensors` sensors and `volumes` volumes.
    pub fn new(n: u64, sensors: usize, volumes: usize) -> Kept {
        let stride = n.div_ceil(MAX_KEPT).max(1);
        let cap = n.div_ceil(stride) as usize;
        Kept {
            stride,
            t_s: Vec::with_capacity(cap),
            u: Vec::new(),
            sensors: vec![Vec::with_capacity(cap); sensors],
            levels_cm: vec![Vec::with_capacity(cap); volumes],
        }
    }

    /// Sample `k`: kept when it falls on the stride. `truth` starts with the volumes' levels
    /// (cm, `Plant::truth_channels` order).
    pub fn push(&mut self, k: u64, t_s: f64, u: Option<f64>, y: &[f64], truth: &[f64]) {
        if !k.is_multiple_of(self.stride) {
            return;
        }
        self.t_s.push(t_s);
        if let Some(u) = u {
            self.u.push(u);
        }
        for (s, v) in self.sensors.iter_mut().zip(y) {
            s.push(*v);
        }
        for (l, v) in self.levels_cm.iter_mut().zip(truth) {
            l.push(*v);
        }
    }
}

/// Draws the figure into `dir`; returns the SVG's path.
pub fn draw(p: &Plant, kept: &Kept, dir: &Path) -> Result<PathBuf, chart::ChartError> {
    let titles: Vec<(String, String)> = p
        .sensors()
        .iter()
        .map(|s| {
            (
                format!("sensor {}", s.name),
                format!("{} [{}]", s.name, s.unit),
            )
        })
        .collect();
    let mut panels: Vec<Chart<'_>> = titles
        .iter()
        .zip(&kept.sensors)
        .map(|((title, label), y)| {
            Chart::new(
                title,
                "t [s]",
                label,
                vec![Series::line("reading", &kept.t_s, y)],
            )
        })
        .collect();
    let names: Vec<String> = p.volumes().into_iter().map(|v| v.name).collect();
    let levels = names
        .iter()
        .zip(&kept.levels_cm)
        .map(|(n, l)| Series::line(n, &kept.t_s, l))
        .collect();
    panels.push(Chart::new(
        "true levels (noise-free)",
        "t [s]",
        "level [cm]",
        levels,
    ));
    let input_label = p
        .input()
        .map(|i| format!("{} [{}]", i.name, i.unit.symbol()))
        .unwrap_or_default();
    if !kept.u.is_empty() {
        let s = vec![Series::line("input", &kept.t_s, &kept.u)];
        panels.push(Chart::new(
            "input (held over each sample)",
            "t [s]",
            &input_label,
            s,
        ));
    }
    chart::render_text(&panels, &dir.join("emulation")).map(|r| r.svg)
}
