//! The grey-box model interface shared by the three rig families: recorded experiments and the
//! [`Rig`] trait a family implements (its parameters are [`Param`]s).

use serde::Serialize;

use crate::effects::Effect;
use crate::error::SimError;
use crate::param::Param;

/// One recorded experiment: a common time base, the input, the measured channels, and which
/// samples are training data (the rest are held out). `segment_starts` lists the sample indices
/// where the recording resumes after a gap (always starts with 0); each segment is simulated
/// from its own initial state.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Name (e.g. `estimation`).
    pub name: String,
    /// Sample times \[s\].
    pub t_s: Vec<f64>,
    /// Input samples in the model's input unit.
    pub u: Vec<f64>,
    /// Measured channels, each in the model's unit for that channel.
    pub y: Vec<Vec<f64>>,
    /// `true` for training samples.
    pub train: Vec<bool>,
    /// Sample indices where a new segment starts.
    pub segment_starts: Vec<usize>,
}

impl Experiment {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }
    /// Whether the experiment has no samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
    /// Sample time of sample `k` (difference to the next; the last repeats the previous).
    pub fn dt_s(&self, k: usize) -> f64 {
        if k + 1 < self.t_s.len() {
            self.t_s[k + 1] - self.t_s[k]
        } else if k > 0 {
            self.t_s[k] - self.t_s[k - 1]
        } else {
            1.0
        }
    }
    /// One past the last training sample (0 when every sample is held out): how far a fit's
    /// residual reads ([`Horizon::Train`]).
    pub fn train_end(&self) -> usize {
        self.train.iter().rposition(|&t| t).map_or(0, |k| k + 1)
    }
    /// Index range of segment `s`.
    pub fn segment(&self, s: usize) -> std::ops::Range<usize> {
        let a = self.segment_starts[s];
        let b = self
            .segment_starts
            .get(s + 1)
            .copied()
            .unwrap_or(self.len());
        a..b
    }
}

/// How much of each experiment a simulation must cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Horizon {
    /// Every sample.
    All,
    /// Each experiment up to its last training sample ([`Experiment::train_end`]): all that a
    /// fit's residual reads. A causal family may stop there: its outputs may then end at that
    /// point, or hold no meaningful value after it; they are not read there.
    Train,
}

/// An output channel of a family.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelSpec {
    /// Port name used in the column mapping, e.g. `probe_inlet`.
    pub name: String,
    /// Model unit, e.g. `cm`.
    pub unit: &'static str,
}

/// A model family: it simulates its outputs for a structure (nominal + effects) and a parameter
/// vector laid out as `base_params()` followed by each effect's parameters in order.
pub trait Rig: Sync {
    /// Family name as written in model files.
    fn family(&self) -> &'static str;
    /// The nominal free and fixed parameters (including initial states).
    fn base_params(&self) -> Vec<Param>;
    /// The effects this family can insert, each at its port.
    fn library(&self) -> Vec<Effect>;
    /// The library offered after recalibration to the parameters `baseline` (a family may
    /// offer an effect only where a recalibrated field sits on its bound). Default: [`Rig::library`].
    fn library_at(&self, baseline: &[f64]) -> Vec<Effect> {
        let _ = baseline;
        self.library()
    }
    /// Indices of base parameters that are expensive to vary (each change re-runs a costly part
    /// of the simulation, e.g. the drive replay): the ladder screens candidates with them held
    /// at the recalibrated values and refits each rung's winner with them free.
    fn slow_params(&self) -> Vec<usize> {
        Vec::new()
    }
    /// The model file's fields that parameter vector `theta` sets, as `(path, value in the
    /// field's unit)` (the recalibrated `[uncertain]` fields), for the improved model file.
    fn file_fields(&self, theta: &[f64]) -> Vec<(String, f64)> {
        let _ = theta;
        Vec::new()
    }
    /// Writes each of `effects` (with parameters from `theta`, laid out as base ++ effects)
    /// into the model file `doc` as the emulator component or field it is, where it is one;
    /// returns per effect whether it was written (the improved model file comments the rest).
    /// Default: none is a component.
    fn write_effects(
        &self,
        doc: &mut toml_edit::DocumentMut,
        effects: &[Effect],
        theta: &[f64],
    ) -> Vec<bool> {
        let _ = (doc, theta);
        vec![false; effects.len()]
    }
    /// The family's sensors that the recording does not map (not fitted; said in the report).
    fn unmapped(&self) -> Vec<String> {
        Vec::new()
    }
    /// What kind of component a mismatch on `channel` that no effect explains points at, given
    /// every channel that is above its noise (`mismatched`).
    fn component_of(&self, mismatched: &[&str], channel: &str) -> String {
        let _ = (mismatched, channel);
        "the model of the plant or of this sensor".into()
    }
    /// Measured channels.
    fn channels(&self) -> Vec<ChannelSpec>;
    /// The experiments (measured data, already in model units).
    fn experiments(&self) -> &[Experiment];
    /// Simulated (free-run) or predicted outputs of every experiment: `out[e][c][k]`.
    fn simulate(
        &self,
        effects: &[Effect],
        theta: &[f64],
        out: &mut Vec<Vec<Vec<f64>>>,
    ) -> Result<(), SimError>;
    /// [`Rig::simulate`] over `horizon` only. Default: the whole record.
    fn simulate_to(
        &self,
        effects: &[Effect],
        theta: &[f64],
        horizon: Horizon,
        out: &mut Vec<Vec<Vec<f64>>>,
    ) -> Result<(), SimError> {
        let _ = horizon;
        self.simulate(effects, theta, out)
    }
    /// [`Rig::simulate_to`] for several parameter vectors of one structure (a Jacobian's
    /// columns): `outs[i]` for `thetas[i]`, each result as a lone call would give it (a family
    /// may step them together for speed, never for different numbers). Default: one by one.
    fn simulate_many(
        &self,
        effects: &[Effect],
        thetas: &[&[f64]],
        horizon: Horizon,
        outs: &mut [Vec<Vec<Vec<f64>>>],
    ) -> Vec<Result<(), SimError>> {
        thetas
            .iter()
            .zip(outs.iter_mut())
            .map(|(th, out)| self.simulate_to(effects, th, horizon, out))
            .collect()
    }
    /// The measured values the residual compares against: `meas[e][c][k]` (usually the raw
    /// channels; the EMPS force model compares against the drive force). Default: the
    /// experiments' recorded channels.
    fn measured(&self) -> Vec<Vec<Vec<f64>>> {
        self.experiments().iter().map(|e| e.y.clone()).collect()
    }
    /// Named operating regimes as sample masks (level bands, reversals, ...) over all
    /// experiments joined end to end: `y[c]` and `u` are the joined measured channels and input.
    fn regimes(&self, y: &[Vec<f64>], u: &[f64]) -> Vec<(String, Vec<bool>)>;
    /// The experiment that would tell two effects apart.
    fn discriminating_experiment(&self, a: &Effect, b: &Effect) -> String {
        format!(
            "excite the {} port and the {} port separately ({} vs {})",
            a.port(),
            b.port(),
            a.name(),
            b.name()
        )
    }
}
