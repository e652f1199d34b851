//! What a scenario asks of its model, checked when the plant is built (`summary::plant_for`,
//! before any run): the `[plant]` changes the model accepts, a controlled sensor that reads a
//! level in cm, `[limits]` inside the drive's own, a control period one plant step takes, an
//! initial level the plant can rest at inside the limits, `[sweep]` parameters the model has,
//! and a `[faults.must_hold]` travel that is a range. Every error is a [`ScenarioError`] at the
//! offending value (file:line:col, field), so the CLI refuses the file with exit 2 instead of a
//! run failing (exit 3) after others ran.

use super::locate::{Cx, Seg};
use super::{Scenario, ScenarioError};
use plant_emulator::{ModelError, ModelErrorKind, Plant};

fn cx(sc: &Scenario) -> (String, &str) {
    (sc.path.display().to_string(), sc.text.as_str())
}

/// The model error `e` as a scenario error at `doc`, named `field`.
fn model(cx: &Cx<'_>, doc: &[Seg<'_>], field: &str, e: &ModelError) -> ScenarioError {
    cx.invalid(doc, field, e.expected(), e.found())
}

/// The plant with the scenario's `[plant]` changes: sensor delays, then scale factors in file
/// order; a change the model refuses is an error at its entry.
pub fn apply_plant(sc: &Scenario, mut plant: Plant) -> Result<Plant, ScenarioError> {
    let Some(pl) = &sc.file.plant else {
        return Ok(plant);
    };
    let (shown, text) = cx(sc);
    let cx = Cx {
        text,
        shown: &shown,
    };
    for (name, d) in &pl.sensor_delay_s {
        let doc = [
            Seg::Key("plant"),
            Seg::Key("sensor_delay_s"),
            Seg::Key(name),
        ];
        let field = format!("sensor_delay_s.{name}");
        plant = plant
            .with_sensor_delay(name, *d)
            .map_err(|e| model(&cx, &doc, &field, &e))?;
    }
    for (i, s) in pl.scale.iter().enumerate() {
        let key = |k| {
            [
                Seg::Key("plant"),
                Seg::Key("scale"),
                Seg::Ix(i),
                Seg::Key(k),
            ]
        };
        plant = plant
            .with_scaled_parameter(&s.component, &s.field, s.factor)
            .map_err(|e| scale_error(&cx, &key("field"), &key("factor"), &e))?;
    }
    Ok(plant)
}

/// An unknown parameter stands at `field`, a factor that leaves its range at `factor`.
fn scale_error(
    cx: &Cx<'_>,
    field: &[Seg<'_>],
    factor: &[Seg<'_>],
    e: &ModelError,
) -> ScenarioError {
    if e.kind() == ModelErrorKind::UnknownParameter {
        cx.invalid(field, "field", e.expected(), format!("`{}`", e.field()))
    } else {
        model(cx, factor, "factor", e)
    }
}

/// Checks the scenario against its (changed) plant; `initial_level_cm` is where the run starts
/// (`laws::initial_level_cm`).
pub fn check(sc: &Scenario, plant: &Plant, initial_level_cm: f64) -> Result<(), ScenarioError> {
    let (shown, text) = cx(sc);
    let cx = Cx {
        text,
        shown: &shown,
    };
    controlled_sensor(sc, plant, &cx)?;
    let h = *sc.file.scenario.control_period_s.get_ref();
    if h > plant.max_dt_s() {
        return Err(cx.at(
            sc.file.scenario.control_period_s.span(),
            "control_period_s",
            &format!(
                "a period no longer than model `{}`'s [solver] max_dt_s = {} s (one plant step per period)",
                plant.name(),
                plant.max_dt_s()
            ),
            format!("{h}"),
        ));
    }
    let (lo, hi) = limits(sc, plant, &cx)?;
    start(sc, plant, initial_level_cm, (lo, hi), &cx)?;
    sweep_parameters(sc, plant, &cx)?;
    must_hold_travel(sc, plant, &cx)
}

fn controlled_sensor(sc: &Scenario, plant: &Plant, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let sensor = &sc.file.scenario.controlled_sensor;
    let found = plant.sensors().iter().find(|c| &c.name == sensor.get_ref());
    match found {
        Some(c) if c.unit == "cm" => Ok(()),
        Some(c) => Err(cx.at(
            sensor.span(),
            "controlled_sensor",
            "a level probe of the model (a sensor in cm: the controlled quantity is a level)",
            format!("`{}`, which reads {}", c.name, c.unit),
        )),
        None => {
            let names: Vec<&str> = plant.sensors().iter().map(|c| c.name.as_str()).collect();
            Err(cx.at(
                sensor.span(),
                "controlled_sensor",
                &format!(
                    "a sensor of model `{}` (one of: {})",
                    plant.name(),
                    names.join(", ")
                ),
                format!("`{}`", sensor.get_ref()),
            ))
        }
    }
}

/// `[limits]` inside the drive's travel and rate; the command range the run will have.
fn limits(sc: &Scenario, plant: &Plant, cx: &Cx<'_>) -> Result<(i64, i64), ScenarioError> {
    let (dmin, dmax) = plant.travel_limits();
    let (dmin, dmax) = (dmin.0, dmax.0);
    let Some(l) = &sc.file.limits else {
        return Ok((dmin, dmax));
    };
    let at = |k| [Seg::Key("limits"), Seg::Key(k)];
    let travel = format!("the drive's travel [{dmin}, {dmax}] steps");
    if let Some(v) = l.min_steps.filter(|v| !(dmin..dmax).contains(v)) {
        let what = format!("a command inside {travel}, below its upper end");
        return Err(cx.invalid(&at("min_steps"), "min_steps", &what, v));
    }
    if let Some(v) = l.max_steps.filter(|v| !(dmin + 1..=dmax).contains(v)) {
        let what = format!("a command inside {travel}, above its lower end");
        return Err(cx.invalid(&at("max_steps"), "max_steps", &what, v));
    }
    let rate = plant.max_step_rate_steps_per_s();
    if let Some(v) = l.max_rate_steps_per_s.filter(|v| *v > rate) {
        let what = format!("a rate no higher than the drive's own {rate} steps/s");
        return Err(cx.invalid(
            &at("max_rate_steps_per_s"),
            "max_rate_steps_per_s",
            &what,
            format!("{v:?}"),
        ));
    }
    let (lo, hi) = (l.min_steps.unwrap_or(dmin), l.max_steps.unwrap_or(dmax));
    if lo >= hi {
        let what = format!("a command above the lower end {lo} steps");
        return Err(cx.invalid(&at("max_steps"), "max_steps", &what, hi));
    }
    Ok((lo, hi))
}

/// The run starts at rest: the plant must have an equilibrium at the initial level, and the
/// command that holds it must lie inside the command range (else the first period jumps).
fn start(
    sc: &Scenario,
    plant: &Plant,
    level_cm: f64,
    (lo, hi): (i64, i64),
    cx: &Cx<'_>,
) -> Result<(), ScenarioError> {
    let given = sc.file.scenario.initial_level_cm.as_ref();
    let (doc, field) = match given {
        Some(_) => (
            vec![Seg::Key("scenario"), Seg::Key("initial_level_cm")],
            "initial_level_cm",
        ),
        None => (vec![Seg::Key("reference")], "reference"),
    };
    let what = if given.is_some() {
        "an initial level"
    } else {
        "a reference whose value at t = 0 (the initial level when initial_level_cm is not given) is a level"
    };
    let u0 = match plant.equilibrium(level_cm, sc.file.scenario.seed) {
        Ok((_, u0)) => u0.0,
        Err(e) => {
            let expected = format!("{what} the plant can rest at ({e})");
            return Err(cx.invalid(&doc, field, &expected, format!("{level_cm} cm")));
        }
    };
    if !(lo..=hi).contains(&u0) {
        let expected = format!(
            "{what} held by a command inside the command range [{lo}, {hi}] steps ([limits])"
        );
        let found = format!("{level_cm} cm, held at {u0} steps");
        return Err(cx.invalid(&doc, field, &expected, found));
    }
    Ok(())
}

/// Each `[[sweep.parameter]]` names a parameter of the model that both ends of its factor range
/// keep in its valid range (checked here, not after the first runs of a sweep).
fn sweep_parameters(sc: &Scenario, plant: &Plant, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let Some(sw) = &sc.file.sweep else {
        return Ok(());
    };
    for (i, p) in sw.parameters.iter().enumerate() {
        let key = |k| {
            [
                Seg::Key("sweep"),
                Seg::Key("parameter"),
                Seg::Ix(i),
                Seg::Key(k),
            ]
        };
        for (end, f) in [("min_factor", p.min_factor), ("max_factor", p.max_factor)] {
            plant
                .with_scaled_parameter(&p.component, &p.field, f)
                .map_err(|e| scale_error(cx, &key("field"), &key(end), &e))?;
        }
    }
    Ok(())
}

/// `weir_within_travel`'s range, with the drive's ends for the ends not given, is a range.
fn must_hold_travel(sc: &Scenario, plant: &Plant, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let Some(m) = sc.file.fault_settings.as_ref().map(|s| &s.must_hold) else {
        return Ok(());
    };
    let (dmin, dmax) = plant.travel_limits();
    let per_mm = plant.steps_per_mm();
    let lo = m.weir_travel_min_mm.unwrap_or(dmin.0 as f64 / per_mm);
    let hi = m.weir_travel_max_mm.unwrap_or(dmax.0 as f64 / per_mm);
    if lo < hi {
        return Ok(());
    }
    let field = if m.weir_travel_max_mm.is_some() {
        "weir_travel_max_mm"
    } else {
        "weir_travel_min_mm"
    };
    Err(cx.invalid(
        &[Seg::Key("faults"), Seg::Key("must_hold"), Seg::Key(field)],
        field,
        &format!("an allowed crest travel [{lo}, {hi}] mm with its lower end below its upper (the drive's own ends where not given)"),
        format!("{:?}", if field == "weir_travel_max_mm" { hi } else { lo }),
    ))
}
