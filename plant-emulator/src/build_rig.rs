//! Validation of the components a rig other than the flume uses (src/components.rs): a
//! volume's plan area and rim, the `[input]`, the optional drive, the orifice's optional terms,
//! pumps, gates, inflows, leaks and level sensors. Each error names the file, the line and the
//! field (the same standard as src/build.rs, whose `Ctx` they use).

use toml::Spanned;

use crate::check::{Ctx, Rule};
use crate::components::{AreaTable, FlowCurve, GateKind, OrificeTerms, RimOverflow};
use crate::drive::Drive;
use crate::error::{ModelError, ModelErrorKind as K};
use crate::hydraulics::{Element, ElementKind};
use crate::model::{Name, RawLevelSensor, RawModel, RawOrifice, RawVolume};
use crate::plant::{InputSpec, InputUnit};
use crate::sensors::{Sensor, SensorKind, LEVEL_SENSOR_UNITS};

type NodeIx<'a> = dyn Fn(&str, &Name) -> Result<usize, ModelError> + 'a;

fn invalid(
    cx: &Ctx<'_>,
    at: Option<(usize, usize)>,
    field: &str,
    want: &str,
    got: String,
) -> ModelError {
    ModelError::new(K::InvalidValue, cx.origin, at, field, want, got)
}

/// A volume's plan area: `area_m2` (prismatic) or `area_by_level_m_m2` (points from level 0
/// up, strictly increasing, positive areas), exactly one. Returns the area at level 0 and the
/// table.
pub(crate) fn plan_area(
    cx: &Ctx<'_>,
    v: &RawVolume,
) -> Result<(f64, Option<AreaTable>), ModelError> {
    match (&v.area_m2, &v.area_by_level_m_m2) {
        (Some(a), None) => Ok((
            cx.num("area_m2", a, Rule::Positive, "a positive area in m^2")?,
            None,
        )),
        (None, Some(t)) => {
            let pts: Vec<[f64; 2]> = t.get_ref().iter().map(|p| *p.get_ref()).collect();
            for (i, p) in t.get_ref().iter().enumerate() {
                let [h, a] = *p.get_ref();
                let first_ok = i > 0 || h == 0.0;
                let rising = i == 0 || h > pts[i - 1][0];
                if !(h.is_finite() && a.is_finite() && a > 0.0 && first_ok && rising) {
                    return Err(invalid(
                        cx,
                        cx.at(p),
                        "area_by_level_m_m2",
                        "points [level_m, area_m2] from level 0 up, levels strictly increasing, areas positive",
                        format!("[{h:?}, {a:?}] as point {}", i + 1),
                    ));
                }
            }
            if pts.is_empty() {
                return Err(invalid(
                    cx,
                    cx.at(t),
                    "area_by_level_m_m2",
                    "at least one point [0.0, area_m2]",
                    "[]".into(),
                ));
            }
            Ok((pts[0][1], Some(AreaTable::new(&pts))))
        }
        (Some(a), Some(_)) => Err(invalid(
            cx,
            cx.at(a),
            "area_m2",
            "either area_m2 or area_by_level_m_m2, not both",
            "both".into(),
        )),
        (None, None) => Err(ModelError::new(
            K::MissingField,
            cx.origin,
            cx.at(&v.name),
            "area_m2",
            "area_m2 (prismatic) or area_by_level_m_m2 (plan area against level)",
            "nothing",
        )),
    }
}

/// A volume's rim: `overflow_level_m` (above the floor, at most `max_level_m`), the node
/// `overflow_to` that catches `overflow_fraction` (default 1 with a node, 0 without).
pub(crate) fn rim(
    cx: &Ctx<'_>,
    v: &RawVolume,
    max_level_m: f64,
    node_ix: &NodeIx<'_>,
) -> Result<Option<RimOverflow>, ModelError> {
    let Some(l) = &v.overflow_level_m else {
        if let Some(n) = &v.overflow_to {
            return Err(invalid(
                cx,
                cx.at(n),
                "overflow_to",
                "an overflow_level_m for the rim",
                "overflow_to alone".into(),
            ));
        }
        return Ok(None);
    };
    let level_m = cx.num(
        "overflow_level_m",
        l,
        Rule::Positive,
        "a positive level in m",
    )?;
    if level_m > max_level_m {
        return Err(invalid(
            cx,
            cx.at(l),
            "overflow_level_m",
            &format!("a rim no higher than max_level_m = {max_level_m:?} m"),
            format!("{level_m:?}"),
        ));
    }
    let to = v
        .overflow_to
        .as_ref()
        .map(|n| node_ix("overflow_to", n))
        .transpose()?;
    if let Some(n) = v
        .overflow_to
        .as_ref()
        .filter(|n| n.get_ref() == v.name.get_ref())
    {
        return Err(invalid(
            cx,
            cx.at(n),
            "overflow_to",
            "another node than the volume itself",
            format!("`{}`", n.get_ref()),
        ));
    }
    let default = if to.is_some() { 1.0 } else { 0.0 };
    let fraction = cx.opt(
        "overflow_fraction",
        &v.overflow_fraction,
        default,
        Rule::NonNegative,
        "a fraction in [0, 1]",
    )?;
    if fraction > 1.0 {
        let at = v.overflow_fraction.as_ref().and_then(|f| cx.at(f));
        return Err(invalid(
            cx,
            at,
            "overflow_fraction",
            "a fraction in [0, 1]",
            format!("{fraction:?}"),
        ));
    }
    Ok(Some(RimOverflow {
        level_m,
        to,
        fraction,
    }))
}

/// The `[drive]`, required when a weir or a potentiometer needs it or `[input] unit = "steps"`.
pub(crate) fn drive(cx: &Ctx<'_>, raw: &RawModel) -> Result<Option<Drive>, ModelError> {
    if let Some(d) = &raw.drive {
        return crate::build_drive::build_drive(cx, d).map(Some);
    }
    let missing = |at, found: String| {
        ModelError::new(
            K::MissingComponent,
            cx.origin,
            at,
            "drive",
            "a [drive] table for the weir's crest",
            found,
        )
    };
    if let Some(w) = raw.weir.first() {
        return Err(missing(
            cx.at(&w.drive),
            format!("weir `{}` with no [drive]", w.name.get_ref()),
        ));
    }
    if let Some(p) = raw.potentiometer.first() {
        return Err(missing(
            cx.at(&p.name),
            format!("potentiometer `{}` with no [drive]", p.name.get_ref()),
        ));
    }
    if let Some(i) = raw.input.as_ref().filter(|i| i.unit.get_ref() == "steps") {
        return Err(missing(
            cx.at(&i.unit),
            "[input] unit = \"steps\" with no [drive]".into(),
        ));
    }
    Ok(None)
}

/// The rig's input: the drive's steps when there is a `[drive]` (port `u`, its end stops as
/// the range, unless `[input]` renames it); otherwise `[input]` (V, m3/s or L/s), or none.
pub(crate) fn input(
    cx: &Ctx<'_>,
    raw: &RawModel,
    drive: Option<&Drive>,
) -> Result<Option<InputSpec>, ModelError> {
    let Some(i) = &raw.input else {
        return Ok(drive.map(|d| InputSpec {
            name: "u".into(),
            unit: InputUnit::Steps,
            min: d.min_steps as f64,
            max: d.max_steps as f64,
        }));
    };
    let unit = match i.unit.get_ref().as_str() {
        "steps" => InputUnit::Steps,
        "V" => InputUnit::Volts,
        "m3/s" => InputUnit::CubicMetresPerSecond,
        "L/s" => InputUnit::LitresPerSecond,
        other => {
            return Err(invalid(
                cx,
                cx.at(&i.unit),
                "unit",
                "\"steps\", \"V\", \"m3/s\" or \"L/s\"",
                format!("{other:?}"),
            ));
        }
    };
    if unit != InputUnit::Steps && drive.is_some() {
        return Err(invalid(
            cx,
            cx.at(&i.unit),
            "unit",
            "\"steps\": a rig with a [drive] is commanded in steps",
            format!("{:?}", i.unit.get_ref()),
        ));
    }
    let (dmin, dmax) = drive.map_or((0.0, f64::MAX), |d| {
        (d.min_steps as f64, d.max_steps as f64)
    });
    let min = cx.opt("min", &i.min, dmin, Rule::Finite, "a finite lowest input")?;
    let max = cx.opt("max", &i.max, dmax, Rule::Finite, "a finite highest input")?;
    if max <= min {
        let at = i.max.as_ref().or(i.min.as_ref()).and_then(|v| cx.at(v));
        return Err(invalid(
            cx,
            at,
            "max",
            &format!("a highest input above min = {min:?}"),
            format!("{max:?}"),
        ));
    }
    Ok(Some(InputSpec {
        name: i.name.get_ref().clone(),
        unit,
        min,
        max,
    }))
}

/// The orifice's optional terms (src/components.rs), each at its null value when absent.
pub(crate) fn orifice_terms(cx: &Ctx<'_>, o: &RawOrifice) -> Result<OrificeTerms, ModelError> {
    let d = OrificeTerms::default();
    Ok(OrificeTerms {
        discharge_coefficient: cx.opt(
            "discharge_coefficient",
            &o.discharge_coefficient,
            d.discharge_coefficient,
            Rule::Fraction,
            "a discharge coefficient in (0, 1]",
        )?,
        laminar_m2_s: cx.opt(
            "laminar_m2_s",
            &o.laminar_m2_s,
            d.laminar_m2_s,
            Rule::NonNegative,
            "a laminar conductance >= 0 in m^2/s",
        )?,
        head_exponent: cx.opt(
            "head_exponent",
            &o.head_exponent,
            d.head_exponent,
            Rule::Finite,
            "a finite exponent",
        )?,
        reference_head_m: cx.opt(
            "reference_head_m",
            &o.reference_head_m,
            d.reference_head_m,
            Rule::Positive,
            "a positive head in m",
        )?,
    })
}

/// A pump's flow: `flow_m3_s` (constant), `flow_m3_s_per_v` or `flow_curve_v_m3_s` (driven by
/// an `[input]` in V), exactly one.
fn pump_kind(
    cx: &Ctx<'_>,
    p: &crate::model::RawPump,
    input: Option<&InputSpec>,
) -> Result<ElementKind, ModelError> {
    let needs_volts = |at| {
        if input.map(|i| i.unit) == Some(InputUnit::Volts) {
            Ok(())
        } else {
            Err(invalid(
                cx,
                at,
                "flow_m3_s_per_v",
                "an [input] with unit = \"V\" to drive the pump",
                "no voltage input".into(),
            ))
        }
    };
    match (&p.flow_m3_s, &p.flow_m3_s_per_v, &p.flow_curve_v_m3_s) {
        (Some(q), None, None) => Ok(ElementKind::Pump {
            flow_m3_s: cx.num("flow_m3_s", q, Rule::NonNegative, "a flow >= 0 in m^3/s")?,
        }),
        (None, Some(k), None) => {
            needs_volts(cx.at(k))?;
            let m3_s_per_v = cx.num(
                "flow_m3_s_per_v",
                k,
                Rule::NonNegative,
                "a gain >= 0 in m^3/s per V",
            )?;
            Ok(ElementKind::VoltPump {
                curve: FlowCurve::Linear { m3_s_per_v },
            })
        }
        (None, None, Some(c)) => {
            needs_volts(cx.at(c))?;
            curve(cx, c)
        }
        _ => Err(ModelError::new(
            K::MissingField,
            cx.origin,
            cx.at(&p.name),
            "flow_m3_s",
            "exactly one of flow_m3_s, flow_m3_s_per_v, flow_curve_v_m3_s",
            "none or several",
        )),
    }
}

fn curve(cx: &Ctx<'_>, c: &Spanned<Vec<Spanned<[f64; 2]>>>) -> Result<ElementKind, ModelError> {
    let pts: Vec<[f64; 2]> = c.get_ref().iter().map(|p| *p.get_ref()).collect();
    for (i, p) in c.get_ref().iter().enumerate() {
        let [u, q] = *p.get_ref();
        if !(u.is_finite() && q.is_finite() && q >= 0.0 && (i == 0 || u > pts[i - 1][0])) {
            return Err(invalid(
                cx,
                cx.at(p),
                "flow_curve_v_m3_s",
                "points [u_v, q_m3_s], voltages strictly increasing, flows >= 0",
                format!("[{u:?}, {q:?}] as point {}", i + 1),
            ));
        }
    }
    if pts.len() < 2 {
        return Err(invalid(
            cx,
            cx.at(c),
            "flow_curve_v_m3_s",
            "at least two points",
            format!("{} point(s)", pts.len()),
        ));
    }
    Ok(ElementKind::VoltPump {
        curve: FlowCurve::Table {
            u_v: pts.iter().map(|p| p[0]).collect(),
            q_m3_s: pts.iter().map(|p| p[1]).collect(),
        },
    })
}

/// Pumps, gates, inflows and leaks, appended to `out` in that order.
pub(crate) fn rig_elements(
    cx: &Ctx<'_>,
    raw: &RawModel,
    input: Option<&InputSpec>,
    volume_ix: &NodeIx<'_>,
    node_ix: &NodeIx<'_>,
    out: &mut Vec<Element>,
) -> Result<(), ModelError> {
    let mut push = |name: &Name, src, dst, kind| {
        out.push(Element {
            name: name.get_ref().clone(),
            src,
            dst,
            kind,
        });
    };
    for p in &raw.pump {
        push(
            &p.name,
            node_ix("from", &p.from)?,
            node_ix("to", &p.to)?,
            pump_kind(cx, p, input)?,
        );
    }
    for g in &raw.gate {
        let kind = match g.kind.get_ref().as_str() {
            "undershot" => GateKind::Undershot,
            "overshot" => GateKind::Overshot,
            other => {
                return Err(invalid(
                    cx,
                    cx.at(&g.kind),
                    "kind",
                    "\"undershot\" or \"overshot\"",
                    format!("{other:?}"),
                ))
            }
        };
        let k = ElementKind::Gate {
            kind,
            width_m: cx.num(
                "width_m",
                &g.width_m,
                Rule::Positive,
                "a positive width in m",
            )?,
            discharge_coefficient: cx.num(
                "discharge_coefficient",
                &g.discharge_coefficient,
                Rule::Fraction,
                "a discharge coefficient in (0, 1]",
            )?,
            height_m: cx.num(
                "height_m",
                &g.height_m,
                Rule::NonNegative,
                "a height >= 0 in m",
            )?,
        };
        push(
            &g.name,
            volume_ix("from", &g.from)?,
            node_ix("to", &g.to)?,
            k,
        );
    }
    let flow_input = matches!(
        input.map(|i| i.unit),
        Some(InputUnit::CubicMetresPerSecond | InputUnit::LitresPerSecond)
    );
    for f in &raw.inflow {
        if !flow_input {
            return Err(invalid(
                cx,
                cx.at(&f.name),
                "inflow",
                "an [input] with unit = \"m3/s\" or \"L/s\" (the inflow's flow)",
                "no flow input".into(),
            ));
        }
        let src = f
            .from
            .as_ref()
            .map_or(Ok(usize::MAX), |n| node_ix("from", n))?;
        push(&f.name, src, node_ix("to", &f.to)?, ElementKind::Inflow);
    }
    for l in &raw.leak {
        let k = ElementKind::Leak {
            conductance_m2_s: cx.num(
                "conductance_m2_s",
                &l.conductance_m2_s,
                Rule::NonNegative,
                "a conductance >= 0 in m^2/s",
            )?,
        };
        push(&l.name, node_ix("from", &l.from)?, node_ix("to", &l.to)?, k);
    }
    let drives = |k: &ElementKind| matches!(k, ElementKind::VoltPump { .. } | ElementKind::Inflow);
    if let Some(i) = input.filter(|i| i.unit != InputUnit::Steps) {
        if !out.iter().any(|e| drives(&e.kind)) {
            return Err(ModelError::new(
                K::MissingComponent,
                cx.origin,
                raw.input.as_ref().and_then(|r| cx.at(&r.name)),
                "input",
                "a [[pump]] with flow_m3_s_per_v or flow_curve_v_m3_s (input in V) or an [[inflow]] (input a flow) that the input drives",
                format!("input `{}` drives nothing", i.name),
            ));
        }
    }
    Ok(())
}

/// A `[[level_sensor]]` on volume `volume` (its unit one of [`LEVEL_SENSOR_UNITS`]).
pub(crate) fn level_sensor(
    cx: &Ctx<'_>,
    l: &RawLevelSensor,
    volume: usize,
    delay_s: f64,
) -> Result<Sensor, ModelError> {
    let Some(unit) = LEVEL_SENSOR_UNITS.iter().find(|u| **u == l.unit.get_ref()) else {
        return Err(invalid(
            cx,
            cx.at(&l.unit),
            "unit",
            &format!("one of {}", LEVEL_SENSOR_UNITS.join(", ")),
            format!("{:?}", l.unit.get_ref()),
        ));
    };
    Ok(Sensor {
        name: l.name.get_ref().clone(),
        kind: SensorKind::Level {
            volume,
            gain_per_m: cx
                .num(
                    "gain_per_m",
                    &l.gain_per_m,
                    Rule::Finite,
                    "a finite, non-zero gain in the sensor's unit per m",
                )
                .and_then(|g| {
                    if g != 0.0 {
                        Ok(g)
                    } else {
                        Err(invalid(
                            cx,
                            cx.at(&l.gain_per_m),
                            "gain_per_m",
                            "a non-zero gain",
                            "0.0".into(),
                        ))
                    }
                })?,
            offset: cx.opt(
                "offset",
                &l.offset,
                0.0,
                Rule::Finite,
                "a finite offset in the sensor's unit",
            )?,
            noise_sigma: cx.opt(
                "noise_sigma",
                &l.noise_sigma,
                0.0,
                Rule::NonNegative,
                "a standard deviation >= 0 in the sensor's unit",
            )?,
            resolution: cx.opt(
                "resolution",
                &l.resolution,
                0.0,
                Rule::NonNegative,
                "a resolution >= 0 in the sensor's unit",
            )?,
            unit,
        },
        delay_s,
    })
}
