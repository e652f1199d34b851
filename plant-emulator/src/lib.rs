//! Emulator of the Padova laboratory tide generator (Rampazzo, Tognin, Pagan, Carniello, Beghi,
//! "Modelling, simulation and real-time control of a laboratory tide generation system",
//! Control Engineering Practice 83 (2019) 165-175): a component library (control volumes,
//! reservoirs, orifice, sharp-crested weir with a moving crest, pump, stepper drive chain,
//! sensors) assembled by name from a TOML model file.
//!
//! The caller owns the state: a [`Plant`] is the immutable assembled model, a [`PlantState`] the
//! evolving state, and [`Plant::step`] takes the time step explicitly. Nothing allocates in
//! `step`, `sense` or `truth`; numerical trouble is reported as [`Health`], never a panic.
//! Architecture invariant: the plant knows nothing of controllers, transports or wall clocks.
//!
//! Code map:
//! - [`hydraulics`]: eqs (2)-(5): orifice and weir laws, the network and its RK4 step.
//! - [`stepper`]: eq (1): hybrid stepper + averaged microstepping driver (full fidelity).
//! - `drive`: pulse generator (trapezoidal profile), worm gear, lead screw, end stops.
//! - `sensors`: ultrasonic probe and potentiometer measurement models.
//! - `model`: the TOML schema and the mapping of parse errors to [`ModelError`].
//! - `build`: validation and assembly of a [`Plant`] from the schema.
//! - [`bounds`]: the sub-step counts and the sensor delay a model may ask for (work and memory
//!   of a step bounded whatever the file says).
//! - `scale`: [`Plant::with_scaled_parameter`] for plant variations.
//! - `plant`: [`Plant`], [`PlantState`], stepping, equilibrium, sensing, truth.
//! - `error`: [`ModelError`], [`PlantError`].
//! - `uncertain`: the `[uncertain]` table (fields a recalibration may move, with bounds).
//! - [`saint_venant`]: optional 1-D shallow-water channel of the sea basin and lagoon, a
//!   higher-fidelity second opinion on the two volumes, offline (crest-forced) or in the loop.
//! - [`sea_response`]: offline crest-forced runs of either sea model and their harmonic fit
//!   (the cross-check of docs/physics-cross-check.md).
//! - `sea`: the model file's `[sea]` choice; couples the channel into [`Plant::step`] in place
//!   of the two volumes (the default, unchanged, when there is no `[sea]`).
//! - `rapier_drive` (feature `rapier`): the weir drive as rigid multibody in rapier3d-f64, an
//!   offline cross-check of the lumped drive (backlash, friction, end stops).
//!
//! ```no_run
//! use plant_emulator::{load_model, Seconds};
//! let plant = load_model(std::path::Path::new("models/padova-flume.toml")).unwrap();
//! let (mut state, hold) = plant.equilibrium(33.5, 7).unwrap();
//! let mut y = vec![0.0; plant.sensors().len()];
//! for _ in 0..10 {
//!     plant.step(&mut state, hold, Seconds(0.1));
//!     plant.sense(&mut state, &mut y);
//! }
//! ```

pub mod bounds;
mod build;
mod build_drive;
mod build_rig;
mod check;
pub(crate) mod components;
mod drive;
mod error;
pub mod hydraulics;
mod model;
mod plant;
#[cfg(feature = "rapier")]
pub mod rapier_drive;
pub mod saint_venant;
mod scale;
mod sea;
pub mod sea_response;
mod sensors;
pub mod stepper;
pub mod topology;
mod uncertain;

pub use build_drive::MAX_MICROSTEPS_PER_STEP;
pub use drive::{replay_reduced, PulseProfile};
pub use error::{ModelError, ModelErrorKind, PlantError};
pub use plant::{
    ChannelInfo, Fidelity, Health, InputSpec, InputUnit, Plant, PlantState, StepReport,
};
pub use uncertain::UncertainField;
pub use wire::{Seconds, Steps};

/// Read a model file and build the plant. Errors name the path.
pub fn load_model(path: &std::path::Path) -> Result<Plant, ModelError> {
    let origin = path.display().to_string();
    let text = intake::read_to_string(path, intake::MODEL).map_err(|e| {
        ModelError::new(
            ModelErrorKind::Io,
            &origin,
            None,
            "(file)",
            "a readable model file",
            e.to_string(),
        )
    })?;
    parse_model(&text, &origin)
}

/// Build the plant from model text; `origin` names it in error messages.
pub fn parse_model(text: &str, origin: &str) -> Result<Plant, ModelError> {
    let raw = model::parse_raw(text, origin)?;
    build::build(&raw, text, origin)
}
