//! The bounds that keep one [`crate::Plant::step`] finite in work and one state finite in
//! memory, whatever the model file says: the number of sub-steps a step of the longest `dt`
//! (`[solver] max_dt_s`) may take, and the delay a sensor's preallocated history can hold.
//! The model is refused at load (file:line:field) when it would need more; a scaled or
//! delayed plant is checked again ([`crate::Plant::with_scaled_parameter`],
//! [`crate::Plant::with_sensor_delay`]).

/// The most sub-steps of one kind one step of `max_dt_s` may take: hydraulic RK4 sub-steps
/// (`max_dt_s / max_substep_s`), motor RK4 sub-steps at full fidelity
/// (`max_dt_s / motor_substep_s`) and pulse-generator ticks (`max_dt_s / tick_s`). The nominal
/// model needs 6 000, 1 200 000 and 60 000 (60 s at 0.01 s, 5e-5 s and 1 ms); 10^7 leaves a
/// factor of 8 on the finest, and bounds a step's work where `max_substep_s = 1e-300` asked
/// for 10^302 sub-steps (a run that never ended, with no output).
/// The period count of a run is capped the same way (`bench_rig::scenario::MAX_PERIODS`).
pub const MAX_SUBSTEPS_PER_STEP: f64 = 1e7;

/// Entries of a sensor's delay line (src/sensors.rs), preallocated with the state.
pub(crate) const MAX_DELAY_ENTRIES: usize = 1 << 20;

/// The longest transport delay a sensor may have \[s\]: its history holds one reading per
/// hydraulic sub-step (the finest the plant can be read at) for `MAX_DELAY_ENTRIES - 2`
/// sub-steps, 10 485.74 s at the nominal 0.01 s; a longer delay would be silently shortened
/// (the oldest entry dropped), so it is refused.
pub fn max_delay_s(max_substep_s: f64) -> f64 {
    (MAX_DELAY_ENTRIES - 2) as f64 * max_substep_s
}

/// One sub-step count of a step of `max_dt_s`, for the error that names it.
pub(crate) struct Count {
    /// The field whose value sets the count (`max_substep_s`, `motor_substep_s`, `tick_s`).
    pub field: &'static str,
    /// Its value \[s\].
    pub step_s: f64,
    /// `max_dt_s / step_s`.
    pub count: f64,
}

/// The solver's steps the counts are taken of \[s\] (the `[solver]` fields and the drive's
/// tick; plain numbers, so that this module knows no plant type).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Steps {
    /// `[solver] max_dt_s`.
    pub max_dt_s: f64,
    /// `[solver] max_substep_s`.
    pub max_substep_s: f64,
    /// `[solver] motor_substep_s`.
    pub motor_substep_s: f64,
    /// The pulse generator's `tick_s`.
    pub tick_s: f64,
}

/// The three sub-step counts of a step of `max_dt_s`.
pub(crate) fn counts(s: Steps) -> [Count; 3] {
    let c = |field, step_s: f64| Count {
        field,
        step_s,
        count: s.max_dt_s / step_s,
    };
    [
        c("max_substep_s", s.max_substep_s),
        c("motor_substep_s", s.motor_substep_s),
        c("tick_s", s.tick_s),
    ]
}

impl Count {
    /// At least one and at most [`MAX_SUBSTEPS_PER_STEP`] (false for NaN): a sub-step no
    /// longer than `max_dt_s` (a longer one is `max_dt_s` in all but name, and a 1e308 s tick
    /// never lets the drive plan again).
    pub fn ok(&self) -> bool {
        (1.0..=MAX_SUBSTEPS_PER_STEP).contains(&self.count)
    }
    /// What the field should hold, for a step of `max_dt_s`.
    pub fn expected(&self, max_dt_s: f64) -> String {
        format!(
            "a step of at least {:e} s and at most max_dt_s = {max_dt_s} s: 1 to {MAX_SUBSTEPS_PER_STEP:e} sub-steps in a step of max_dt_s (bounds::MAX_SUBSTEPS_PER_STEP)",
            max_dt_s / MAX_SUBSTEPS_PER_STEP
        )
    }
    /// What `max_dt_s` should hold, for this (default) sub-step.
    pub fn expected_max_dt(&self) -> String {
        format!(
            "a longest step of {} s to {:?} s: 1 to {MAX_SUBSTEPS_PER_STEP:e} sub-steps of {} = {} s (bounds::MAX_SUBSTEPS_PER_STEP)",
            self.step_s,
            self.step_s * MAX_SUBSTEPS_PER_STEP,
            self.field,
            self.step_s
        )
    }
    /// What it holds.
    pub fn found(&self) -> String {
        format!("{:?} ({:e} sub-steps)", self.step_s, self.count)
    }
}
