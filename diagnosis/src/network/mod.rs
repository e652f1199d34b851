//! The component-model family (issue 15): any rig a plant-emulator model file describes without
//! a stepper drive (the Cascaded Tanks, a draining tank, a canal pool with a gate) is diagnosed
//! by simulating plant-emulator's own model, not a copy of its equations. The fit moves the
//! fields the file marks `[uncertain]` ([`Plant::with_parameter`]) and each volume's initial
//! level; the effect library ([`library`]) is built from the rig's topology: components the
//! diagnosis inserts into the model (a leak, a rim, an orifice's laminar part or head-dependent
//! coefficient) and transforms at its ports (the input, each sensor), so an effect is defined
//! once and offered wherever its port exists.
//!
//! Simulation: each experiment's segments start from their own state (the first segment of the
//! first experiment at the fitted initial levels; every later one with each measured volume at
//! the level its first reading says, the unmeasured ones at the fitted levels: the Cascaded
//! Tanks benchmark's convention that its records start from the same unknown state). At each
//! sample the noise-free reading is taken, then the plant steps the sample's interval with the
//! input held (zero-order hold), `Plant::step_input`.

mod improve;
pub mod library;

use plant_emulator::topology::VolumeInfo;
use plant_emulator::{Health, InputSpec, Plant, Seconds};

use crate::effects::{self, Effect, EffectKind};
use crate::error::{DiagnoseError, SimError};
use crate::localise;
use crate::model::{ChannelSpec, Experiment, Horizon, Rig};
use crate::param::Param;

/// One `[uncertain]` field the fit moves: the component and field [`Plant::with_parameter`]
/// takes, and its path in the model file.
#[derive(Clone, Debug)]
struct Mark {
    component: String,
    field: String,
    path: String,
}

/// The family on its experiments.
pub struct Network {
    plant: Plant,
    exps: Vec<Experiment>,
    marks: Vec<Mark>,
    base: Vec<Param>,
    /// Sensor index (in `plant.sensors()` order) of each measured channel.
    sensor_of: Vec<usize>,
    channels: Vec<ChannelSpec>,
    /// The channel that reads each volume's level, if one does.
    reads: Vec<Option<usize>>,
    volumes: Vec<VolumeInfo>,
    input: Option<InputSpec>,
    library: Vec<Effect>,
    unmapped: Vec<String>,
    /// Every orifice's reference head for a head-dependent coefficient, m (mid level).
    reference_head_m: Option<f64>,
    /// The plant's outputs before the sensor-side effects, for the last few parameter vectors
    /// ([`Network::plant_key`]): a fit that moves only a sensor effect's parameters (the
    /// ladder's screen, a sensor effect's Jacobian columns) simulates the plant once.
    cache: std::sync::Mutex<Vec<Cached>>,
}

/// One cached plant simulation: its key, its horizon, its outputs `[e][c][k]`.
type Cached = (Vec<u64>, Horizon, Vec<Vec<Vec<f64>>>);

/// How many plant simulations the cache keeps.
const CACHE: usize = 16;

/// Whether an effect acts at a sensor only (the plant's simulation does not depend on it).
fn sensor_only(e: &Effect) -> bool {
    matches!(
        e.kind,
        EffectKind::SensorSaturation
            | EffectKind::SensorOffset
            | EffectKind::SensorLag
            | EffectKind::SampleTiming
            | EffectKind::SensorHysteresis
    )
}

/// The unit of an `[uncertain]` field, from its name's suffix (or the sensor's unit for a
/// level sensor's offset).
fn unit_of(field: &str, sensor_unit: Option<&'static str>) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_m3_s_per_v", "m^3/s/V"),
        ("_m2_s", "m^2/s"),
        ("_m3_s", "m^3/s"),
        ("_m2", "m^2"),
        ("_m3", "m^3"),
        ("_per_m", "1/m"),
        ("_cm", "cm"),
        ("_mm", "mm"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    if matches!(field, "offset" | "noise_sigma" | "resolution") {
        return sensor_unit.unwrap_or("-");
    }
    SUFFIXES
        .iter()
        .find(|(s, _)| field.ends_with(s))
        .map_or("-", |(_, u)| u)
}

impl Network {
    /// The family of `plant` on `exps`, whose channels are the sensors named `mapped` (in the
    /// experiments' channel order). Errors when the model has a drive (the flume family's),
    /// or marks a field [`Plant::with_parameter`] cannot set.
    pub fn new(
        plant: &Plant,
        exps: Vec<Experiment>,
        mapped: &[String],
        origin: &str,
    ) -> Result<Self, DiagnoseError> {
        let model_err = |detail: String| DiagnoseError::Model {
            path: origin.into(),
            detail,
        };
        if plant.has_drive() {
            return Err(model_err(
                "a rig with a [drive] is diagnosed by the flume family".into(),
            ));
        }
        let sensors = plant.sensors();
        let mut sensor_of = Vec::new();
        let mut channels = Vec::new();
        for name in mapped {
            let i = sensors
                .iter()
                .position(|s| &s.name == name)
                .ok_or_else(|| {
                    model_err(format!(
                        "no sensor named `{name}` (its sensors: {})",
                        sensor_names(plant)
                    ))
                })?;
            sensor_of.push(i);
            channels.push(ChannelSpec {
                name: name.clone(),
                unit: sensors[i].unit,
            });
        }
        let volumes = plant.volumes();
        let reads = (0..volumes.len())
            .map(|v| {
                sensor_of
                    .iter()
                    .position(|&s| plant.sensor_volume(s) == Some(v))
            })
            .collect();
        let mut rig = Self {
            plant: plant.clone(),
            exps,
            marks: Vec::new(),
            base: Vec::new(),
            sensor_of,
            channels,
            reads,
            volumes,
            input: plant.input().cloned(),
            library: Vec::new(),
            reference_head_m: None,
            cache: std::sync::Mutex::new(Vec::with_capacity(CACHE)),
            unmapped: sensors
                .iter()
                .filter(|s| !mapped.contains(&s.name))
                .map(|s| s.name.clone())
                .collect(),
        };
        rig.mark_uncertain(origin)?;
        rig.base.extend(rig.initial_levels());
        (rig.plant, rig.reference_head_m) =
            library::with_reference_heads(&rig.plant, &rig.exps, &rig.sensor_of);
        rig.library = library::effects(&rig);
        Ok(rig)
    }

    /// The `[uncertain]` fields as the first base parameters; each checked settable at once.
    /// A volume's `initial_level_m` is not among them: its mark bounds that volume's fitted
    /// initial level ([`Network::initial_levels`]).
    fn mark_uncertain(&mut self, origin: &str) -> Result<(), DiagnoseError> {
        for f in self
            .plant
            .uncertain()
            .iter()
            .filter(|f| !is_initial_level(&f.path))
        {
            let mut seg = f.path.splitn(3, '.');
            let (Some(_kind), Some(component), Some(field)) = (seg.next(), seg.next(), seg.next())
            else {
                return Err(DiagnoseError::Model {
                    path: origin.into(),
                    detail: format!("line {}: uncertain.\"{}\": a component model recalibrates `kind.name.field` paths", f.line, f.path),
                });
            };
            if let Err(e) = self.plant.with_parameter(component, field, f.value) {
                return Err(DiagnoseError::Model {
                    path: origin.into(),
                    detail: format!("line {}: uncertain.\"{}\": {e}", f.line, f.path),
                });
            }
            let sensor_unit = self
                .plant
                .sensors()
                .iter()
                .find(|s| s.name == component)
                .map(|s| s.unit);
            self.base.push(Param::free(
                &f.path,
                unit_of(field, sensor_unit),
                f.value,
                f.low,
                f.high,
            ));
            self.marks.push(Mark {
                component: component.into(),
                field: field.into(),
                path: f.path.clone(),
            });
        }
        Ok(())
    }

    /// Each volume's initial level (m) in the first experiment: free in the bounds its
    /// `[uncertain]` mark gives `volume.<name>.initial_level_m` (default [0, max_level_m]),
    /// starting at its first reading, or for an unmeasured volume at the mean of those.
    fn initial_levels(&self) -> Vec<Param> {
        let marked = |name: &str| {
            let path = format!("volume.{name}.initial_level_m");
            self.plant
                .uncertain()
                .iter()
                .find(|f| f.path == path)
                .map(|f| (f.low, f.high))
        };
        let first = |v: usize| -> Option<f64> {
            let c = self.reads[v]?;
            let y = self.exps.first()?.y.get(c)?.first()?;
            self.plant.level_of_reading(self.sensor_of[c], *y)
        };
        let known: Vec<f64> = (0..self.volumes.len()).filter_map(first).collect();
        let mean = if known.is_empty() {
            0.0
        } else {
            known.iter().sum::<f64>() / known.len() as f64
        };
        self.volumes
            .iter()
            .enumerate()
            .map(|(v, info)| {
                let (lo, hi) = marked(&info.name).unwrap_or((0.0, info.max_level_m));
                let (lo, hi) = (lo.max(0.0), hi.min(info.max_level_m));
                let start = first(v).unwrap_or(mean).clamp(lo, hi);
                Param::free(
                    &format!("{}.initial_level_m", info.name),
                    "m",
                    start,
                    lo,
                    hi,
                )
            })
            .collect()
    }

    /// The rig's volumes, input and measured channels' sensors (for the library).
    pub(crate) fn parts(&self) -> (&Plant, &[VolumeInfo], Option<&InputSpec>, &[usize]) {
        (
            &self.plant,
            &self.volumes,
            self.input.as_ref(),
            &self.sensor_of,
        )
    }

    fn n_base(&self) -> usize {
        self.base.len()
    }

    /// What the plant's simulation depends on: every base parameter and every effect that is
    /// not at a sensor (its kind, place and parameters), to the bit.
    fn plant_key(&self, effects: &[Effect], th: &[f64]) -> Vec<u64> {
        let nb = self.n_base();
        let mut key: Vec<u64> = th[..nb].iter().map(|v| v.to_bits()).collect();
        for (i, e) in effects.iter().enumerate().filter(|(_, e)| !sensor_only(e)) {
            let o = effects::effect_offset(nb, effects, i);
            key.push(((e.kind as u64) << 48) ^ ((e.at as u64) << 8) ^ e.site.len() as u64);
            key.extend(th[o..o + e.params.len()].iter().map(|v| v.to_bits()));
        }
        key
    }

    /// The plant's outputs for `effects` and `th` over `horizon`, before the sensor-side
    /// effects: from the cache when the same key was simulated over as much, else simulated.
    fn plant_outputs(
        &self,
        effects: &[Effect],
        th: &[f64],
        horizon: Horizon,
    ) -> Result<Vec<Vec<Vec<f64>>>, SimError> {
        let key = self.plant_key(effects, th);
        let covers = |h: Horizon| h == Horizon::All || h == horizon;
        if let Ok(c) = self.cache.lock() {
            if let Some((_, _, raw)) = c.iter().find(|(k, h, _)| *k == key && covers(*h)) {
                return Ok(raw.clone());
            }
        }
        let p = self.configured(effects, th)?;
        let mut out: Vec<Vec<Vec<f64>>> = self
            .exps
            .iter()
            .map(|ex| vec![vec![0.0; ex.len()]; self.channels.len()])
            .collect();
        for (e, y) in out.iter_mut().enumerate() {
            self.run(&p, effects, th, (e, horizon), y)?;
        }
        if let Ok(mut c) = self.cache.lock() {
            if c.len() >= CACHE {
                c.remove(0);
            }
            c.push((key, horizon, out.clone()));
        }
        Ok(out)
    }

    /// The plant with the fitted fields set and the state-side effects inserted.
    fn configured(&self, effects: &[Effect], th: &[f64]) -> Result<Plant, SimError> {
        let refused = |e: plant_emulator::ModelError| SimError::Refused(e.to_string());
        let mut p = self.plant.clone();
        for (m, v) in self.marks.iter().zip(th) {
            p = p
                .with_parameter(&m.component, &m.field, *v)
                .map_err(refused)?;
        }
        for (i, eff) in effects.iter().enumerate() {
            let o = effects::effect_offset(self.n_base(), effects, i);
            p = library::insert(&p, eff, &th[o..o + eff.params.len()]).map_err(refused)?;
        }
        Ok(p)
    }

    /// Experiment `e`'s input after the input-side effects.
    fn input_of(&self, effects: &[Effect], th: &[f64], e: usize) -> Vec<f64> {
        let ex = &self.exps[e];
        let mut u = ex.u.clone();
        for (i, eff) in effects.iter().enumerate() {
            let o = effects::effect_offset(self.n_base(), effects, i);
            match eff.kind {
                EffectKind::TransportDelay => effects::delay(&mut u, th[o], ex.dt_s(0)),
                EffectKind::DeadZone => effects::dead_band(&mut u, th[o]),
                _ => {}
            }
        }
        u
    }

    /// The levels segment `s` of experiment `e` starts from.
    fn start_levels(&self, p: &Plant, th: &[f64], e: usize, s: usize) -> Vec<f64> {
        let fitted = &th[self.marks.len()..self.marks.len() + self.volumes.len()];
        if e == 0 && s == 0 {
            return fitted.to_vec();
        }
        let k = self.exps[e].segment(s).start;
        (0..self.volumes.len())
            .map(|v| {
                let read = self.reads[v]
                    .and_then(|c| p.level_of_reading(self.sensor_of[c], self.exps[e].y[c][k]));
                read.filter(|h| h.is_finite())
                    .unwrap_or(fitted[v])
                    .clamp(0.0, self.volumes[v].max_level_m)
            })
            .collect()
    }

    /// Free run of experiment `e` into `y[c][k]`, over `horizon`: to [`Horizon::Train`] it
    /// stops one sample after the last training sample (the reading instant effect reads the
    /// next sample); the samples after hold no meaningful value.
    fn run(
        &self,
        p: &Plant,
        effects: &[Effect],
        th: &[f64],
        (e, horizon): (usize, Horizon),
        y: &mut [Vec<f64>],
    ) -> Result<(), SimError> {
        let ex = &self.exps[e];
        let end = match horizon {
            Horizon::All => ex.len(),
            Horizon::Train => (ex.train_end() + 1).min(ex.len()),
        };
        let u = self.input_of(effects, th, e);
        let mut reading = vec![0.0; p.sensors().len()];
        for s in 0..ex.segment_starts.len() {
            let r = ex.segment(s);
            let r = r.start..r.end.min(end);
            if r.is_empty() {
                continue;
            }
            let levels = self.start_levels(p, th, e, s);
            let mut st = p
                .state_at_levels(&levels, 0)
                .map_err(|e| SimError::Refused(e.to_string()))?;
            for k in r {
                p.sense_noise_free(&mut st, &mut reading);
                for (c, &i) in self.sensor_of.iter().enumerate() {
                    y[c][k] = reading[i];
                }
                let step = p.step_input(
                    &mut st,
                    u.get(k).copied().unwrap_or(0.0),
                    Seconds(ex.dt_s(k)),
                );
                match step.health {
                    Health::Ok => {}
                    Health::NonFinite { .. } => {
                        return Err(SimError::NonFinite {
                            quantity: "level",
                            sample: k,
                        })
                    }
                    Health::OutOfRange { .. } => {
                        return Err(SimError::OutOfRange {
                            quantity: "level",
                            sample: k,
                        })
                    }
                }
            }
        }
        Ok(())
    }

    /// The sensor-side effects on channel outputs `y` of experiment `e`, in the order the
    /// physics acts: a wetted probe's offset on the true reading, then saturation, offset, lag,
    /// and the reading instant.
    fn sensor_effects(&self, effects: &[Effect], th: &[f64], e: usize, y: &mut [Vec<f64>]) {
        let ex = &self.exps[e];
        let at = |i: usize| effects::effect_offset(self.n_base(), effects, i);
        for (i, eff) in effects.iter().enumerate() {
            let o = at(i);
            if eff.kind == EffectKind::SensorHysteresis {
                let width = library::hysteresis_width(&self.exps, eff.at);
                effects::hysteretic_offset(&mut y[eff.at], th[o], th[o + 1], th[o + 2], width);
            }
        }
        for (i, eff) in effects.iter().enumerate() {
            let (o, yc) = (at(i), &mut y[eff.at.min(self.channels.len() - 1)]);
            match eff.kind {
                EffectKind::SensorSaturation => effects::saturate(yc, th[o]),
                EffectKind::SensorOffset => yc.iter_mut().for_each(|v| *v += th[o]),
                EffectKind::SensorLag => effects::lag(yc, th[o], ex.dt_s(0)),
                EffectKind::SampleTiming => {
                    for s in 0..ex.segment_starts.len() {
                        effects::sample_later(&mut yc[ex.segment(s)], th[o]);
                    }
                }
                _ => {}
            }
        }
    }
}

fn is_initial_level(path: &str) -> bool {
    path.starts_with("volume.") && path.ends_with(".initial_level_m")
}

fn sensor_names(p: &Plant) -> String {
    p.sensors()
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

impl Rig for Network {
    fn family(&self) -> &'static str {
        "component model"
    }
    fn base_params(&self) -> Vec<Param> {
        self.base.clone()
    }
    fn library(&self) -> Vec<Effect> {
        self.library.clone()
    }
    fn library_at(&self, baseline: &[f64]) -> Vec<Effect> {
        library::at_baseline(self, baseline)
    }
    fn write_effects(
        &self,
        doc: &mut toml_edit::DocumentMut,
        effects: &[Effect],
        theta: &[f64],
    ) -> Vec<bool> {
        improve::write_effects(self, doc, effects, theta)
    }
    fn file_fields(&self, theta: &[f64]) -> Vec<(String, f64)> {
        self.marks
            .iter()
            .zip(theta)
            .map(|(m, v)| (m.path.clone(), *v))
            .collect()
    }
    fn unmapped(&self) -> Vec<String> {
        self.unmapped.clone()
    }
    fn channels(&self) -> Vec<ChannelSpec> {
        self.channels.clone()
    }
    fn experiments(&self) -> &[Experiment] {
        &self.exps
    }
    fn simulate(
        &self,
        effects: &[Effect],
        th: &[f64],
        out: &mut Vec<Vec<Vec<f64>>>,
    ) -> Result<(), SimError> {
        self.simulate_to(effects, th, Horizon::All, out)
    }
    fn simulate_to(
        &self,
        effects: &[Effect],
        th: &[f64],
        horizon: Horizon,
        out: &mut Vec<Vec<Vec<f64>>>,
    ) -> Result<(), SimError> {
        let want = self.n_base() + effects.iter().map(|e| e.params.len()).sum::<usize>();
        if th.len() != want {
            return Err(SimError::Arity {
                got: th.len(),
                want,
            });
        }
        *out = self.plant_outputs(effects, th, horizon)?;
        for (e, y) in out.iter_mut().enumerate() {
            self.sensor_effects(effects, th, e, y);
        }
        Ok(())
    }
    fn regimes(&self, y: &[Vec<f64>], u: &[f64]) -> Vec<(String, Vec<bool>)> {
        let mut r = Vec::new();
        for (c, ch) in self.channels.iter().enumerate() {
            let volume = self
                .plant
                .sensor_volume(self.sensor_of[c])
                .map_or("", |v| self.volumes[v].name.as_str());
            r.extend(localise::level_bands(
                &y[c],
                &format!("{volume} level {}", ch.name),
                ch.unit,
            ));
        }
        if let Some(i) = &self.input {
            r.extend(localise::input_regimes(u, &format!("input {}", i.name), 3));
        }
        r
    }
    fn discriminating_experiment(&self, a: &Effect, b: &Effect) -> String {
        match &self.input {
            Some(i) => format!(
                "hold the input {} at a high constant value until the levels settle, then step it to its lowest: {} ({}) and {} ({}) then predict different steady levels and decays",
                i.name,
                a.name(),
                a.place,
                b.name(),
                b.place
            ),
            None => format!(
                "record a draining from a higher and from a lower start: {} ({}) and {} ({}) then predict different decays",
                a.name(),
                a.place,
                b.name(),
                b.place
            ),
        }
    }
}

/// The family name `diagnose` dispatches on: a model file with no `[model] family`.
pub const FAMILY: &str = "component model";

/// The plant a component model file describes (plant-emulator's loader and its errors).
pub fn load(text: &str, origin: &str) -> Result<Plant, DiagnoseError> {
    plant_emulator::parse_model(text, origin).map_err(|e| DiagnoseError::Model {
        path: origin.into(),
        detail: e.to_string(),
    })
}

/// The units a recording's column may be in for a port of unit `unit`, with their factors to it.
fn units_for(unit: &str) -> &'static [(&'static str, f64)] {
    match unit {
        "V" => &[("V", 1.0), ("mV", 1e-3)],
        "mV" => &[("mV", 1.0), ("V", 1e3)],
        "mA" => &[("mA", 1.0), ("A", 1e3)],
        "cm" => &[("cm", 1.0), ("mm", 0.1), ("m", 100.0)],
        "mm" => &[("mm", 1.0), ("cm", 10.0), ("m", 1000.0)],
        "m" => &[("m", 1.0), ("cm", 0.01), ("mm", 1e-3)],
        "m3/s" => &[("m3/s", 1.0), ("L/s", 1e-3)],
        "L/s" => &[("L/s", 1.0), ("m3/s", 1e3)],
        "steps" => &[("steps", 1.0)],
        _ => &[],
    }
}

/// The ports of `plant` with their units: the input first (`u` with no units when the rig has
/// none), then every sensor.
fn ports(plant: &Plant) -> Vec<(String, &'static [(&'static str, f64)])> {
    let input = plant.input().map_or(("u".to_string(), &[][..]), |i| {
        (i.name.clone(), units_for(i.unit.symbol()))
    });
    std::iter::once(input)
        .chain(
            plant
                .sensors()
                .iter()
                .map(|s| (s.name.clone(), units_for(s.unit))),
        )
        .collect()
}

/// A recording read onto a rig's ports: the experiments, the sensors the estimation mapping
/// maps (in port order), and what the rows were.
pub type Mapped = (
    Vec<Experiment>,
    Vec<String>,
    Vec<crate::recording::RowCounts>,
);

/// The experiments of `request` on `plant`'s ports, the sensors the estimation mapping maps (in
/// port order), and what the rows were. The input must be mapped when the rig has one, and at
/// least one sensor.
pub fn experiments(request: &crate::Request, plant: &Plant) -> Result<Mapped, DiagnoseError> {
    let owned = ports(plant);
    let table: Vec<(&str, &[(&str, f64)])> = owned.iter().map(|(n, u)| (n.as_str(), *u)).collect();
    let mapped = mapped_sensors(&request.columns, &table)?;
    let required = usize::from(plant.input().is_some());
    let (exps, rows) = crate::experiments_counted(request, &table, required)?;
    Ok((exps, mapped, rows))
}

/// The sensors `columns` maps, in port order; an error when it maps none.
pub(crate) fn mapped_sensors(
    columns: &str,
    table: &[(&str, &[(&str, f64)])],
) -> Result<Vec<String>, DiagnoseError> {
    let map = crate::recording::parse_mapping(columns)?;
    let mapped: Vec<String> = table[1..]
        .iter()
        .filter(|(p, _)| map.iter().any(|m| m.port == *p))
        .map(|(p, _)| p.to_string())
        .collect();
    if mapped.is_empty() {
        return Err(DiagnoseError::Columns(format!(
            "the mapping `{columns}` maps none of the model's sensors ({}): a diagnosis needs a measured output",
            table[1..].iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(mapped)
}

/// The family on the estimation experiment of `request` and a test experiment read with
/// `test` (it must map the same sensors); the test experiment's index is 1.
pub fn with_test(
    request: &crate::Request,
    test: &crate::Request,
    plant: &Plant,
    origin: &str,
) -> Result<Network, DiagnoseError> {
    let (mut est, mapped, _) = experiments(request, plant)?;
    let (mut t, test_mapped, _) = experiments(test, plant)?;
    if mapped != test_mapped {
        return Err(DiagnoseError::Columns(format!(
            "the test mapping `{}` maps the sensors {}, the estimation mapping {}: they must be the same",
            test.columns,
            test_mapped.join(", "),
            mapped.join(", ")
        )));
    }
    let mut t = t.remove(0);
    t.name = "test".into();
    t.train.iter_mut().for_each(|x| *x = false);
    Network::new(plant, vec![est.remove(0), t], &mapped, origin)
}
