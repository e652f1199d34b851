//! A rig's topology as its users see it (the diagnosis builds its effect library from it), and
//! the two components a fit inserts into a loaded model: a leak out of a volume and a rim over
//! which it overflows. Everything else a fit changes is a field ([`Plant::with_parameter`]).

use crate::components::RimOverflow;
use crate::error::{ModelError, ModelErrorKind as K};
use crate::hydraulics::{Element, ElementKind};
use crate::plant::{ChannelInfo, Plant};
use crate::sensors::SensorKind;

/// A control volume.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeInfo {
    /// Name.
    pub name: String,
    /// Plan area at level 0, m^2.
    pub area_m2: f64,
    /// Highest level the model allows (its health bound), m.
    pub max_level_m: f64,
    /// The model file's initial level, m.
    pub initial_level_m: f64,
    /// Its rim, m above its floor, when the model file gives it one.
    pub overflow_level_m: Option<f64>,
}

/// What kind of flow element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementClass {
    /// Torricelli orifice (eq 4 and its optional terms).
    Orifice,
    /// The flume's weir, moved by the drive.
    Weir,
    /// Undershot or overshot gate.
    Gate,
    /// Constant-flow pump.
    Pump,
    /// Pump driven by the input voltage.
    VoltPump,
    /// The input as a flow.
    Inflow,
    /// Linear leak.
    Leak,
}

/// A flow element and the volumes it joins (`None`: a reservoir, a drain or the outside).
#[derive(Clone, Debug, PartialEq)]
pub struct ElementInfo {
    /// Name.
    pub name: String,
    /// Kind.
    pub class: ElementClass,
    /// Upstream volume.
    pub from: Option<usize>,
    /// Downstream volume.
    pub to: Option<usize>,
    /// An orifice's laminar part `laminar_m2_s` and head exponent `head_exponent` as the
    /// model file gives them (0: absent; 0 too for every other element).
    pub laminar_m2_s: f64,
    /// See `laminar_m2_s`.
    pub head_exponent: f64,
}

impl Plant {
    /// The control volumes, in model order.
    pub fn volumes(&self) -> Vec<VolumeInfo> {
        self.net
            .volumes
            .iter()
            .map(|v| VolumeInfo {
                name: v.name.clone(),
                area_m2: v.area_m2,
                max_level_m: v.max_level_m,
                initial_level_m: v.initial_level_m,
                overflow_level_m: v.overflow.map(|o| o.level_m),
            })
            .collect()
    }

    /// The flow elements, in model order.
    pub fn elements(&self) -> Vec<ElementInfo> {
        let nv = self.net.volumes.len();
        let vol = |n: usize| (n < nv).then_some(n);
        self.net
            .elements
            .iter()
            .map(|e| ElementInfo {
                name: e.name.clone(),
                class: match e.kind {
                    ElementKind::Orifice { .. } => ElementClass::Orifice,
                    ElementKind::Weir { .. } => ElementClass::Weir,
                    ElementKind::Gate { .. } => ElementClass::Gate,
                    ElementKind::Pump { .. } => ElementClass::Pump,
                    ElementKind::VoltPump { .. } => ElementClass::VoltPump,
                    ElementKind::Inflow => ElementClass::Inflow,
                    ElementKind::Leak { .. } => ElementClass::Leak,
                },
                from: vol(e.src),
                to: vol(e.dst),
                laminar_m2_s: match &e.kind {
                    ElementKind::Orifice { terms, .. } => terms.laminar_m2_s,
                    _ => 0.0,
                },
                head_exponent: match &e.kind {
                    ElementKind::Orifice { terms, .. } => terms.head_exponent,
                    _ => 0.0,
                },
            })
            .collect()
    }

    /// The volume sensor `i` (in `sensors()` order) reads the level of, if it reads one.
    pub fn sensor_volume(&self, i: usize) -> Option<usize> {
        match self.sensors.get(i)?.kind {
            SensorKind::Probe { volume, .. } | SensorKind::Level { volume, .. } => Some(volume),
            SensorKind::Potentiometer { .. } => None,
        }
    }

    /// The level (m) that sensor `i` reads as `reading` (its unit), noise aside: the inverse of
    /// its gain and offset. `None` for a sensor that reads no level.
    pub fn level_of_reading(&self, i: usize, reading: f64) -> Option<f64> {
        match self.sensors.get(i)?.kind {
            SensorKind::Probe { offset_cm, .. } => Some((reading - offset_cm) / 100.0),
            SensorKind::Level {
                gain_per_m, offset, ..
            } => Some((reading - offset) / gain_per_m),
            SensorKind::Potentiometer { .. } => None,
        }
    }

    /// The plant with a linear leak `Q = k h` (k = `conductance_m2_s`, m^2/s) from volume
    /// `volume` to the outside (src/components.rs, `leak_flow_m3_s`): a seep the model file
    /// does not have. Its flow is a truth channel `<volume>.leak.flow`.
    pub fn with_leak(&self, volume: usize, conductance_m2_s: f64) -> Result<Plant, ModelError> {
        let name = self.volume_name(volume, "leak")?;
        if !(conductance_m2_s.is_finite() && conductance_m2_s >= 0.0) {
            return Err(bad(
                "leak",
                &name,
                "a conductance >= 0 in m^2/s",
                conductance_m2_s,
            ));
        }
        let mut p = self.clone();
        let leak = format!("{name}.leak");
        for t in [&mut p.truth_reduced, &mut p.truth_full] {
            t.push(ChannelInfo {
                name: format!("{leak}.flow"),
                unit: "L/s",
            });
        }
        p.net.elements.push(Element {
            name: leak,
            src: volume,
            dst: usize::MAX,
            kind: ElementKind::Leak { conductance_m2_s },
        });
        Ok(p)
    }

    /// The plant with a rim on volume `volume` at `level_m` (m above its floor, at most its
    /// `max_level_m`): above it the excess spills at once, `fraction` of it into volume `to`
    /// (src/components.rs, `RimOverflow`), the rest to the floor.
    pub fn with_rim(
        &self,
        volume: usize,
        level_m: f64,
        to: Option<usize>,
        fraction: f64,
    ) -> Result<Plant, ModelError> {
        let name = self.volume_name(volume, "overflow_level_m")?;
        let max = self.net.volumes[volume].max_level_m;
        if !(level_m.is_finite() && level_m > 0.0 && level_m <= max) {
            return Err(bad(
                "overflow_level_m",
                &name,
                "a rim in (0, max_level_m] m",
                level_m,
            ));
        }
        if !(0.0..=1.0).contains(&fraction) {
            return Err(bad(
                "overflow_fraction",
                &name,
                "a fraction in [0, 1]",
                fraction,
            ));
        }
        if to.is_some_and(|j| j >= self.net.volumes.len() || j == volume) {
            return Err(bad(
                "overflow_to",
                &name,
                "another volume of the model",
                f64::NAN,
            ));
        }
        let mut p = self.clone();
        p.net.volumes[volume].overflow = Some(RimOverflow {
            level_m,
            to,
            fraction,
        });
        Ok(p)
    }

    fn volume_name(&self, volume: usize, field: &str) -> Result<String, ModelError> {
        self.net
            .volumes
            .get(volume)
            .map(|v| v.name.clone())
            .ok_or_else(|| {
                ModelError::new(
                    K::UnknownParameter,
                    "topology",
                    None,
                    field,
                    "the index of a volume of the model",
                    format!("{volume}"),
                )
            })
    }
}

fn bad(field: &str, volume: &str, what: &str, v: f64) -> ModelError {
    ModelError::new(
        K::InvalidValue,
        "topology",
        None,
        format!("{volume}.{field}"),
        what,
        format!("{v:?}"),
    )
}
