//! A named physical parameter of a grey-box model: its unit, its box, whether the fit may move
//! it, and (for an effect's parameter) its null value, where the effect vanishes. The nominal
//! model's parameters ([`crate::model::Rig::base_params`]) and every effect's
//! ([`crate::effects::Effect::params`]) are of this one kind.

use serde::Serialize;

/// One named physical parameter with its box and, for an effect parameter, its null value
/// (where the effect vanishes).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Param {
    /// Name with unit suffix, e.g. `discharge_coefficient` or `backlash_mm`.
    pub name: String,
    /// Unit, e.g. `mm`, `-`.
    pub unit: &'static str,
    /// Current (or nominal) value.
    pub value: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Whether the fit may move it.
    pub free: bool,
    /// Forward-difference step of its Jacobian column, relative to the box width (1e-6; larger
    /// for a parameter whose effect is quantised, like a pulse generator's integer steps).
    #[serde(skip)]
    pub fd_step: f64,
}

impl Param {
    /// A free parameter.
    pub fn free(name: &str, unit: &'static str, value: f64, lo: f64, hi: f64) -> Self {
        Self {
            name: name.to_string(),
            unit,
            value,
            lo,
            hi,
            free: true,
            fd_step: 1e-6,
        }
    }
    /// The same parameter with a relative finite-difference step `rel` (of its box width).
    pub fn with_fd_step(mut self, rel: f64) -> Self {
        self.fd_step = rel;
        self
    }
    /// A fixed parameter.
    pub fn fixed(name: &str, unit: &'static str, value: f64) -> Self {
        Self {
            name: name.to_string(),
            unit,
            value,
            lo: value,
            hi: value,
            free: false,
            fd_step: 1e-6,
        }
    }
}
