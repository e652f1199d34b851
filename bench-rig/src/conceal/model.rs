//! What the independent suite takes from a plant-emulator model file: the drive (as a
//! `plant_emulator::Plant` at full fidelity with the case's pulse generator and drift), and the
//! constants its own hydraulics and sensors need.
//!
//! `plant_emulator` exposes the drive's kinematics and limits (`steps_per_mm`,
//! `travel_limits`, `max_step_rate_steps_per_s`) but not the hydraulic constants, the sensors'
//! noise or the solver step, so those are read from the model file's TOML here (after
//! `plant_emulator::parse_model` has validated it, so a bad file is reported with its line and
//! field by the emulator first).

use plant_emulator::{Fidelity, Plant};

use super::cases::{Case, Ramp, NO_RAMP_S};
use super::hydraulics::FlumeConstants;
use super::ConcealError;

/// Noise and resolution of one channel (in the channel's unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelNoise {
    /// Standard deviation of the reading's noise.
    pub sigma: f64,
    /// Quantisation step.
    pub resolution: f64,
}

/// The constants read from a model file.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelConstants {
    /// The two volumes' constants (nominal).
    pub flume: FlumeConstants,
    /// Inlet probe noise \[cm\].
    pub probe_inlet: ChannelNoise,
    /// Sea probe noise \[cm\].
    pub probe_sea: ChannelNoise,
    /// Potentiometer noise \[mm\].
    pub weir_pot: ChannelNoise,
    /// The hydraulic sub-step of the emulator \[s\]: the closed loop steps the drive this often.
    pub max_substep_s: f64,
    /// Microsteps per full step (a stepper slips in electrical cycles of 4 full steps).
    pub microsteps_per_step: f64,
    /// Names of the weir, the inlet orifice and the pump (for `with_scaled_parameter`).
    pub names: [String; 3],
    /// Index in `PlantState::level_m()` of the volume the inlet probe and the sea probe read.
    pub probe_volume: [usize; 2],
}

fn bad(origin: &str, field: &str, detail: &str) -> ConcealError {
    ConcealError::Model {
        origin: origin.to_string(),
        detail: format!("{field}: {detail}"),
    }
}

fn table<'a>(
    v: &'a toml::Value,
    kind: &str,
    name: Option<&str>,
    origin: &str,
) -> Result<&'a toml::Value, ConcealError> {
    let all = v.get(kind).and_then(|x| x.as_array());
    let found = all.and_then(|a| match name {
        Some(n) => a
            .iter()
            .find(|t| t.get("name").and_then(|x| x.as_str()) == Some(n)),
        None => a.first(),
    });
    let what = name.map_or(format!("[[{kind}]]"), |n| {
        format!("[[{kind}]] name = \"{n}\"")
    });
    found.ok_or_else(|| bad(origin, &what, "missing (the independent suite needs it)"))
}

fn num(t: &toml::Value, key: &str, what: &str, origin: &str) -> Result<f64, ConcealError> {
    t.get(key)
        .and_then(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
        .filter(|x| x.is_finite())
        .ok_or_else(|| bad(origin, &format!("{what} {key}"), "missing or not a number"))
}

fn text_of<'a>(
    t: &'a toml::Value,
    key: &str,
    what: &str,
    origin: &str,
) -> Result<&'a str, ConcealError> {
    t.get(key)
        .and_then(|x| x.as_str())
        .ok_or_else(|| bad(origin, &format!("{what} {key}"), "missing or not a name"))
}

fn probe_noise(
    v: &toml::Value,
    name: &str,
    origin: &str,
) -> Result<(ChannelNoise, String), ConcealError> {
    let p = table(v, "probe", Some(name), origin)?;
    let w = format!("[[probe]] {name}");
    Ok((
        ChannelNoise {
            sigma: num(p, "noise_sigma_cm", &w, origin)?,
            resolution: 0.1 * num(p, "resolution_mm", &w, origin)?,
        },
        text_of(p, "volume", &w, origin)?.to_string(),
    ))
}

/// Read the constants of a flume model file (validated first by `plant_emulator`).
pub fn constants(text: &str, origin: &str) -> Result<ModelConstants, ConcealError> {
    plant_emulator::parse_model(text, origin).map_err(|e| ConcealError::Model {
        origin: origin.to_string(),
        detail: e.to_string(),
    })?;
    let v: toml::Value = toml::from_str(text).map_err(|e| bad(origin, "(file)", &e.to_string()))?;
    let (ori, weir, pump) = (
        table(&v, "orifice", None, origin)?,
        table(&v, "weir", None, origin)?,
        table(&v, "pump", None, origin)?,
    );
    let sea_name = text_of(weir, "volume", "[[weir]]", origin)?;
    let lagoon_name = text_of(ori, "to", "[[orifice]]", origin)?;
    let sea = table(&v, "volume", Some(sea_name), origin)?;
    let lagoon = table(&v, "volume", Some(lagoon_name), origin)?;
    let (probe_inlet, inlet_vol) = probe_noise(&v, "probe_inlet", origin)?;
    let (probe_sea, sea_vol) = probe_noise(&v, "probe_sea", origin)?;
    let pot = table(&v, "potentiometer", Some("weir_pot"), origin)?;
    let volumes = v
        .get("volume")
        .and_then(|x| x.as_array())
        .cloned()
        .unwrap_or_default();
    let index = |n: &str| {
        volumes
            .iter()
            .position(|t| t.get("name").and_then(|x| x.as_str()) == Some(n))
            .ok_or_else(|| bad(origin, "[[probe]] volume", &format!("no volume `{n}`")))
    };
    let stepper = v
        .get("drive")
        .and_then(|d| d.get("stepper"))
        .ok_or_else(|| bad(origin, "[drive.stepper]", "missing"))?;
    let max_substep_s = v
        .get("solver")
        .and_then(|s| s.get("max_substep_s"))
        .and_then(|x| x.as_float())
        .unwrap_or(0.01);
    Ok(ModelConstants {
        flume: FlumeConstants {
            sea_area_m2: num(sea, "area_m2", "[[volume]] sea", origin)?,
            lagoon_area_m2: num(lagoon, "area_m2", "[[volume]] lagoon", origin)?,
            inlet_area_m2: num(ori, "area_m2", "[[orifice]]", origin)?,
            laminar_head_m: num(ori, "laminar_head_m", "[[orifice]]", origin)?,
            weir_width_m: num(weir, "width_m", "[[weir]]", origin)?,
            discharge_coefficient: num(weir, "discharge_coefficient", "[[weir]]", origin)?,
            crest_at_zero_m: num(weir, "crest_at_zero_m", "[[weir]]", origin)?,
            pump_flow_m3_s: num(pump, "flow_m3_s", "[[pump]]", origin)?,
        },
        probe_inlet,
        probe_sea,
        weir_pot: ChannelNoise {
            sigma: num(pot, "noise_sigma_mm", "[[potentiometer]] weir_pot", origin)?,
            resolution: num(pot, "resolution_mm", "[[potentiometer]] weir_pot", origin)?,
        },
        max_substep_s,
        microsteps_per_step: num(stepper, "microsteps_per_step", "[drive.stepper]", origin)?,
        names: [
            text_of(weir, "name", "[[weir]]", origin)?.to_string(),
            text_of(ori, "name", "[[orifice]]", origin)?.to_string(),
            text_of(pump, "name", "[[pump]]", origin)?.to_string(),
        ],
        probe_volume: [index(&inlet_vol)?, index(&sea_vol)?],
    })
}

/// Check that a model file's sea basin is the Saint-Venant channel (`saint_venant`) or the two
/// volumes (not `saint_venant`): the suite's two-volume cases are checked against the Plant's
/// own two volumes, its nuisance case runs on the channel.
pub fn require_sea_model(text: &str, origin: &str, saint_venant: bool) -> Result<(), ConcealError> {
    let p = plant_emulator::parse_model(text, origin).map_err(|e| ConcealError::Model {
        origin: origin.to_string(),
        detail: e.to_string(),
    })?;
    if p.saint_venant().is_some() == saint_venant {
        return Ok(());
    }
    let want = if saint_venant {
        "[sea] model = \"saint-venant\" (the Saint-Venant nuisance case's plant)"
    } else {
        "the two-volume sea basin (no [sea] table, or [sea] model = \"two-volume\")"
    };
    Err(bad(origin, "[sea] model", &format!("expected {want}")))
}

/// The model text with the case's pulse generator: max rate times `1 + rate`, the acceleration
/// scaled (or "no ramp", [`NO_RAMP_S`]), the case's tick.
pub fn with_pulse_generator(text: &str, origin: &str, case: &Case) -> Result<String, ConcealError> {
    let mut v: toml::Table =
        toml::from_str(text).map_err(|e| bad(origin, "(file)", &e.to_string()))?;
    let pg = v
        .get_mut("drive")
        .and_then(|d| d.get_mut("pulse_generator"))
        .and_then(|p| p.as_table_mut())
        .ok_or_else(|| bad(origin, "[drive.pulse_generator]", "missing"))?;
    let get = |pg: &toml::Table, k: &str| {
        pg.get(k).and_then(|x| x.as_float()).ok_or_else(|| {
            bad(
                origin,
                &format!("[drive.pulse_generator] {k}"),
                "missing or not a number",
            )
        })
    };
    let rate = get(pg, "max_rate_steps_per_s")? * (1.0 + case.drive.rate);
    let acc = match case.drive.ramp {
        Ramp::Times(f) => get(pg, "acceleration_steps_per_s2")? * f,
        Ramp::None => rate / NO_RAMP_S,
    };
    pg.insert("max_rate_steps_per_s".into(), rate.into());
    pg.insert("acceleration_steps_per_s2".into(), acc.into());
    pg.insert("tick_s".into(), case.drive.tick_s.into());
    // this flume's drive is not the model file's: the file's `[uncertain]` bounds say what the
    // diagnosis may recalibrate, not what a flume may be (a case may lie outside them)
    v.remove("uncertain");
    toml::to_string(&v).map_err(|e| bad(origin, "(rewritten file)", &e.to_string()))
}

/// The drive of a case: `plant_emulator::Plant` on the model text with the case's pulse
/// generator, at `Fidelity::Full`, its Cq, Af and pump flow scaled by the case's drift (so its
/// own two volumes are the plain model of the same flume: the reference the null cases are
/// checked against, and the hydraulics of the Saint-Venant case).
pub fn drive_plant(
    text: &str,
    origin: &str,
    k: &ModelConstants,
    case: &Case,
) -> Result<Plant, ConcealError> {
    let changed = with_pulse_generator(text, origin, case)?;
    let err = |e: plant_emulator::ModelError| ConcealError::Model {
        origin: format!("{origin} (pulse generator of case `{}`)", case.name),
        detail: e.to_string(),
    };
    let mut p = plant_emulator::parse_model(&changed, origin)
        .map_err(err)?
        .with_fidelity(Fidelity::Full);
    let fields = ["discharge_coefficient", "area_m2", "flow_m3_s"];
    for ((name, field), d) in k.names.iter().zip(fields).zip(case.drift) {
        p = p.with_scaled_parameter(name, field, 1.0 + d).map_err(err)?;
    }
    Ok(p)
}
