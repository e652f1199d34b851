//! Validation and assembly: turns the raw schema into a [`Plant`], resolving names to indices
//! once (so stepping never looks anything up), and scales parameters for plant variations.

use std::collections::HashMap;

use crate::check::{Ctx, Rule};
use crate::error::{ModelError, ModelErrorKind as K};
use crate::hydraulics::{Element, ElementKind, Network, ReservoirP, VolumeP};
use crate::model::{Name, Num, RawModel, RawSea};
use crate::plant::{ChannelInfo, Fidelity, Plant, Solver};
use crate::saint_venant::{SaintVenantConfig, MAX_CELLS};
use crate::sea::{SeaSpec, DEFAULT_CELLS};
use crate::sensors::{Sensor, SensorKind};

/// Default laminar/turbulent transition head of an orifice, m.
pub(crate) const DEFAULT_LAMINAR_HEAD_M: f64 = 1e-5;

/// What a name refers to.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Ref {
    Volume(usize),
    Reservoir(usize),
    Drain(usize),
    Other,
    Weir,
}

pub(crate) fn build(raw: &RawModel, text: &str, origin: &str) -> Result<Plant, ModelError> {
    let cx = Ctx { text, origin };
    let nv = raw.volume.len();
    // Names: unique across all components.
    let mut names: HashMap<String, Ref> = HashMap::new();
    let mut add = |n: &Name, r: Ref| -> Result<(), ModelError> {
        if names.insert(n.get_ref().clone(), r).is_some() {
            return Err(ModelError::new(
                K::DuplicateName,
                origin,
                cx.at(n),
                "name",
                "a name no other component uses",
                format!("`{}` again", n.get_ref()),
            ));
        }
        Ok(())
    };
    for (i, v) in raw.volume.iter().enumerate() {
        add(&v.name, Ref::Volume(i))?;
    }
    for (i, r) in raw.reservoir.iter().enumerate() {
        add(&r.name, Ref::Reservoir(i))?;
    }
    for (i, d) in raw.drain.iter().enumerate() {
        add(&d.name, Ref::Drain(i))?;
    }
    for n in raw
        .gate
        .iter()
        .map(|g| &g.name)
        .chain(raw.inflow.iter().map(|f| &f.name))
        .chain(raw.leak.iter().map(|l| &l.name))
        .chain(raw.level_sensor.iter().map(|l| &l.name))
    {
        add(n, Ref::Other)?;
    }
    for o in &raw.orifice {
        add(&o.name, Ref::Other)?;
    }
    for w in &raw.weir {
        add(&w.name, Ref::Weir)?;
    }
    for p in &raw.pump {
        add(&p.name, Ref::Other)?;
    }
    for p in &raw.probe {
        add(&p.name, Ref::Other)?;
    }
    for p in &raw.potentiometer {
        add(&p.name, Ref::Other)?;
    }
    if let Some(d) = &raw.drive {
        add(&d.get_ref().name, Ref::Other)?;
    }
    if raw.volume.is_empty() {
        return Err(ModelError::new(
            K::MissingComponent,
            origin,
            None,
            "volume",
            "at least one [[volume]]",
            "none",
        ));
    }
    let volume_ix = |field: &str, n: &Name| match names.get(n.get_ref()) {
        Some(Ref::Volume(i)) => Ok(*i),
        _ => Err(cx.undefined(field, n, "the name of a [[volume]]")),
    };
    let nr = raw.reservoir.len();
    let node_ix = |field: &str, n: &Name| match names.get(n.get_ref()) {
        Some(Ref::Volume(i)) => Ok(*i),
        Some(Ref::Reservoir(i)) => Ok(nv + i),
        Some(Ref::Drain(i)) => Ok(nv + nr + i),
        _ => Err(cx.undefined(
            field,
            n,
            "the name of a [[volume]], [[reservoir]] or [[drain]]",
        )),
    };

    let solver = match &raw.solver {
        Some(s) => Solver {
            max_substep_s: cx.opt(
                "max_substep_s",
                &s.max_substep_s,
                0.01,
                Rule::Positive,
                "a positive time in s",
            )?,
            motor_substep_s: cx.opt(
                "motor_substep_s",
                &s.motor_substep_s,
                5e-5,
                Rule::Positive,
                "a positive time in s",
            )?,
            max_dt_s: cx.opt(
                "max_dt_s",
                &s.max_dt_s,
                60.0,
                Rule::Positive,
                "a positive time in s",
            )?,
        },
        None => Solver {
            max_substep_s: 0.01,
            motor_substep_s: 5e-5,
            max_dt_s: 60.0,
        },
    };
    let mut volumes = Vec::with_capacity(nv);
    for v in &raw.volume {
        let max_level_m = cx.num(
            "max_level_m",
            &v.max_level_m,
            Rule::Positive,
            "a positive level in m",
        )?;
        let (area_m2, table) = crate::build_rig::plan_area(&cx, v)?;
        volumes.push(VolumeP {
            name: v.name.get_ref().clone(),
            floor_m: cx.opt(
                "floor_m",
                &v.floor_m,
                0.0,
                Rule::NonNegative,
                "a floor elevation >= 0 in m above the datum",
            )?,
            area_m2,
            table,
            overflow: crate::build_rig::rim(&cx, v, max_level_m, &node_ix)?,
            max_level_m,
            initial_level_m: cx.opt(
                "initial_level_m",
                &v.initial_level_m,
                0.0,
                Rule::NonNegative,
                "a level >= 0 in m",
            )?,
        });
        if let Some(l) = &v.initial_level_m {
            if *l.get_ref() > max_level_m {
                return Err(ModelError::new(
                    K::InvalidValue,
                    origin,
                    cx.at(l),
                    "initial_level_m",
                    format!("a level no higher than max_level_m = {max_level_m:?} m"),
                    format!("{:?}", l.get_ref()),
                ));
            }
        }
    }
    let mut reservoirs = Vec::new();
    for r in &raw.reservoir {
        reservoirs.push(ReservoirP {
            name: r.name.get_ref().clone(),
            volume_m3: cx.num(
                "volume_m3",
                &r.volume_m3,
                Rule::NonNegative,
                "a volume >= 0 in m^3",
            )?,
        });
    }

    // The drive must exist before weirs refer to it.
    let drive = crate::build_rig::drive(&cx, raw)?;
    let input = crate::build_rig::input(&cx, raw, drive.as_ref())?;

    let mut elements = Vec::new();
    for o in &raw.orifice {
        let src = volume_ix("from", &o.from)?;
        let dst = node_ix("to", &o.to)?;
        if src == dst {
            return Err(ModelError::new(
                K::InvalidValue,
                origin,
                cx.at(&o.to),
                "to",
                "a volume other than `from`",
                o.to.get_ref().clone(),
            ));
        }
        elements.push(Element {
            name: o.name.get_ref().clone(),
            src,
            dst,
            kind: ElementKind::Orifice {
                area_m2: cx.num(
                    "area_m2",
                    &o.area_m2,
                    Rule::Positive,
                    "a positive area in m^2",
                )?,
                laminar_head_m: cx.opt(
                    "laminar_head_m",
                    &o.laminar_head_m,
                    DEFAULT_LAMINAR_HEAD_M,
                    Rule::Positive,
                    "a positive head in m",
                )?,
                terms: crate::build_rig::orifice_terms(&cx, o)?,
            },
        });
    }
    for w in &raw.weir {
        let src = volume_ix("volume", &w.volume)?;
        let dst = node_ix("to", &w.to)?;
        if drive.as_ref().map(|d| &d.spec.name) != Some(w.drive.get_ref()) {
            return Err(cx.undefined("drive", &w.drive, "the name of the [drive]"));
        }
        elements.push(Element {
            name: w.name.get_ref().clone(),
            src,
            dst,
            kind: ElementKind::Weir {
                width_m: cx.num(
                    "width_m",
                    &w.width_m,
                    Rule::Positive,
                    "a positive width in m",
                )?,
                discharge_coefficient: cx.num(
                    "discharge_coefficient",
                    &w.discharge_coefficient,
                    Rule::Fraction,
                    "a discharge coefficient in (0, 1]",
                )?,
                crest_at_zero_m: cx.num(
                    "crest_at_zero_m",
                    &w.crest_at_zero_m,
                    Rule::NonNegative,
                    "a height >= 0 in m",
                )?,
            },
        });
    }
    crate::build_rig::rig_elements(
        &cx,
        raw,
        input.as_ref(),
        &volume_ix,
        &node_ix,
        &mut elements,
    )?;

    let max_delay_s = crate::bounds::max_delay_s(solver.max_substep_s);
    let delay = |v: &Option<Num>| -> Result<f64, ModelError> {
        let d = cx.opt(
            "delay_s",
            v,
            0.0,
            Rule::NonNegative,
            "a transport delay >= 0 in s",
        )?;
        match v {
            Some(v) if d > max_delay_s => Err(ModelError::new(
                K::InvalidValue,
                origin,
                cx.at(v),
                "delay_s",
                format!("a transport delay of at most {max_delay_s} s (what the delay line holds at max_substep_s = {} s)", solver.max_substep_s),
                format!("{d:?}"),
            )),
            _ => Ok(d),
        }
    };
    let mut sensors = Vec::new();
    for p in &raw.probe {
        sensors.push(Sensor {
            name: p.name.get_ref().clone(),
            kind: SensorKind::Probe {
                volume: volume_ix("volume", &p.volume)?,
                noise_sigma_cm: cx.num(
                    "noise_sigma_cm",
                    &p.noise_sigma_cm,
                    Rule::NonNegative,
                    "a standard deviation >= 0 in cm",
                )?,
                resolution_cm: 0.1
                    * cx.num(
                        "resolution_mm",
                        &p.resolution_mm,
                        Rule::NonNegative,
                        "a resolution >= 0 in mm",
                    )?,
                offset_cm: cx.opt(
                    "offset_cm",
                    &p.offset_cm,
                    0.0,
                    Rule::Finite,
                    "a finite offset in cm",
                )?,
            },
            delay_s: delay(&p.delay_s)?,
        });
    }
    for p in &raw.potentiometer {
        if names.get(p.crest.get_ref()) != Some(&Ref::Weir) {
            return Err(cx.undefined("crest", &p.crest, "the name of a [[weir]]"));
        }
        sensors.push(Sensor {
            name: p.name.get_ref().clone(),
            kind: SensorKind::Potentiometer {
                noise_sigma_mm: cx.num(
                    "noise_sigma_mm",
                    &p.noise_sigma_mm,
                    Rule::NonNegative,
                    "a standard deviation >= 0 in mm",
                )?,
                resolution_mm: cx.num(
                    "resolution_mm",
                    &p.resolution_mm,
                    Rule::NonNegative,
                    "a resolution >= 0 in mm",
                )?,
                offset_mm: cx.opt(
                    "offset_mm",
                    &p.offset_mm,
                    0.0,
                    Rule::Finite,
                    "a finite offset in mm",
                )?,
            },
            delay_s: delay(&p.delay_s)?,
        });
    }

    for l in &raw.level_sensor {
        sensors.push(crate::build_rig::level_sensor(
            &cx,
            l,
            volume_ix("volume", &l.volume)?,
            delay(&l.delay_s)?,
        )?);
    }
    if sensors.is_empty() {
        return Err(ModelError::new(
            K::MissingComponent,
            origin,
            None,
            "level_sensor",
            "at least one sensor ([[probe]], [[level_sensor]] or [[potentiometer]]): a rig with no measured output cannot be run or diagnosed",
            "none",
        ));
    }

    let fidelity = match raw
        .model
        .fidelity
        .as_ref()
        .map(|f| (f, f.get_ref().as_str()))
    {
        None | Some((_, "reduced")) => Fidelity::Reduced,
        Some((_, "full")) => Fidelity::Full,
        Some((f, other)) => {
            return Err(ModelError::new(
                K::InvalidValue,
                origin,
                cx.at(f),
                "fidelity",
                "\"reduced\" or \"full\"",
                format!("{other:?}"),
            ))
        }
    };

    let sea = match &raw.sea {
        None => None,
        Some(sea) => sea_spec(&cx, sea)?.map(|spec| (spec, cx.at(&sea.model))),
    };

    let tick_s = drive.as_ref().map_or(solver.max_dt_s, |d| d.spec.tick_s);
    check_substeps(&cx, raw, &solver, tick_s)?;
    let net = Network {
        volumes,
        reservoirs,
        elements,
    };
    let sensor_info = sensors
        .iter()
        .map(|s| ChannelInfo {
            name: s.name.clone(),
            unit: match s.kind {
                SensorKind::Probe { .. } => "cm",
                SensorKind::Potentiometer { .. } => "mm",
                SensorKind::Level { unit, .. } => unit,
            },
        })
        .collect();
    let mut truth_reduced: Vec<ChannelInfo> = net
        .volumes
        .iter()
        .map(|v| ChannelInfo {
            name: format!("{}.level", v.name),
            unit: "cm",
        })
        .collect();
    if drive.is_some() {
        truth_reduced.push(ChannelInfo {
            name: "crest.travel".into(),
            unit: "mm",
        });
        truth_reduced.push(ChannelInfo {
            name: "rotor.position".into(),
            unit: "steps",
        });
    }
    truth_reduced.extend(net.elements.iter().map(|e| ChannelInfo {
        name: format!("{}.flow", e.name),
        unit: "L/s",
    }));
    let mut truth_full = truth_reduced.clone();
    truth_full.push(ChannelInfo {
        name: "motor.current_a".into(),
        unit: "A",
    });
    truth_full.push(ChannelInfo {
        name: "motor.current_b".into(),
        unit: "A",
    });

    let mut plant = Plant {
        name: raw.model.name.clone(),
        fidelity,
        net,
        drive,
        input,
        sensors,
        sensor_info,
        truth_reduced,
        truth_full,
        solver,
        finite: true,
        sea: None,
        uncertain: crate::uncertain::resolve(raw.uncertain.as_ref(), text, origin)?,
    };
    if let Some((spec, at)) = sea {
        plant.sea = Some(
            plant
                .sea_channel(spec)
                .map_err(|e| crate::sea::not_buildable(origin, at, &e))?,
        );
    }
    Ok(plant)
}

/// Refuses a solver or drive whose step of `max_dt_s` would take more than
/// [`crate::bounds::MAX_SUBSTEPS_PER_STEP`] sub-steps of one kind; the error stands at the
/// sub-step's own value, or at `max_dt_s` when the sub-step is the default.
fn check_substeps(
    cx: &Ctx<'_>,
    raw: &RawModel,
    solver: &Solver,
    tick_s: f64,
) -> Result<(), ModelError> {
    let s = raw.solver.as_ref();
    let tick = raw
        .drive
        .as_ref()
        .map(|d| &d.get_ref().pulse_generator.tick_s);
    for c in crate::bounds::counts(solver.steps(tick_s)) {
        if c.ok() {
            continue;
        }
        let own = match c.field {
            "max_substep_s" => s.and_then(|s| s.max_substep_s.as_ref()),
            "motor_substep_s" => s.and_then(|s| s.motor_substep_s.as_ref()),
            _ => tick,
        };
        let max_dt = s.and_then(|s| s.max_dt_s.as_ref());
        let (field, at, expected, found) = match (own, max_dt) {
            (None, Some(dt)) => (
                "max_dt_s",
                cx.at(dt),
                c.expected_max_dt(),
                format!("{:?}", solver.max_dt_s),
            ),
            (v, _) => (
                c.field,
                v.and_then(|v| cx.at(v)),
                c.expected(solver.max_dt_s),
                c.found(),
            ),
        };
        return Err(ModelError::new(
            K::InvalidValue,
            cx.origin,
            at,
            field,
            expected,
            found,
        ));
    }
    Ok(())
}

/// The `[sea]` table: `None` for the two volumes, the channel's spec for `"saint-venant"`.
fn sea_spec(cx: &Ctx<'_>, sea: &RawSea) -> Result<Option<SeaSpec>, ModelError> {
    let model = sea.model.get_ref().as_str();
    let two_volume = match model {
        "two-volume" => true,
        "saint-venant" => false,
        other => {
            return Err(ModelError::new(
                K::InvalidValue,
                cx.origin,
                cx.at(&sea.model),
                "sea.model",
                "\"two-volume\" or \"saint-venant\"",
                format!("{other:?}"),
            ))
        }
    };
    if two_volume {
        let extra = [
            sea.cells.as_ref().map(|c| ("sea.cells", cx.at(c))),
            sea.manning_n_s_m13
                .as_ref()
                .map(|c| ("sea.manning_n_s_m13", cx.at(c))),
            sea.cfl.as_ref().map(|c| ("sea.cfl", cx.at(c))),
        ];
        if let Some((field, at)) = extra.into_iter().flatten().next() {
            return Err(ModelError::new(
                K::InvalidValue,
                cx.origin,
                at,
                field,
                "no channel parameter with model = \"two-volume\"",
                "a channel parameter",
            ));
        }
        return Ok(None);
    }
    let cells = match &sea.cells {
        None => DEFAULT_CELLS,
        Some(c) => {
            let n = *c.get_ref();
            let ok = usize::try_from(n)
                .ok()
                .filter(|n| (3..=MAX_CELLS).contains(n));
            ok.ok_or_else(|| {
                ModelError::new(
                    K::InvalidValue,
                    cx.origin,
                    cx.at(c),
                    "sea.cells",
                    format!(
                        "a whole number of cells in 3..={MAX_CELLS} (at least one per section)"
                    ),
                    n.to_string(),
                )
            })?
        }
    };
    let manning_n_s_m13 = cx.opt(
        "sea.manning_n_s_m13",
        &sea.manning_n_s_m13,
        SaintVenantConfig::default().manning_n_s_m13,
        Rule::NonNegative,
        "a Manning coefficient >= 0 in s m^-1/3",
    )?;
    let cfl = cx.opt(
        "sea.cfl",
        &sea.cfl,
        SaintVenantConfig::default().cfl,
        Rule::Positive,
        "a Courant number in (0, 0.7]",
    )?;
    if cfl > 0.7 {
        return Err(ModelError::new(
            K::InvalidValue,
            cx.origin,
            sea.cfl.as_ref().and_then(|c| cx.at(c)),
            "sea.cfl",
            "a Courant number in (0, 0.7]",
            format!("{cfl:?}"),
        ));
    }
    Ok(Some(SeaSpec {
        cells,
        manning_n_s_m13,
        cfl,
    }))
}
