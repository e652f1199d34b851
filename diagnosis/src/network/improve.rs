//! The component model's named effects written into the improved model file as what they are
//! in the emulator: a rim (`overflow_level_m`, and the share caught below), a `[[leak]]` to a
//! drain, an orifice's `laminar_m2_s` or `head_exponent`, a sensor's offset. The improved file
//! then loads in plant-emulator with the effect in it (`tidebench run`, a second diagnosis);
//! the port transforms that are no component (lag, saturation, hysteresis, reading instant,
//! the input's delay and dead band) stay in the file's commented block.

use toml_edit::{value, ArrayOfTables, DocumentMut, Item, Table, Value};

use super::{library, Network};
use crate::effects::{self, Effect, EffectKind};

/// The `[[kind]]` table named `name` in `doc`.
fn named<'d>(doc: &'d mut DocumentMut, kind: &str, name: &str) -> Option<&'d mut Table> {
    doc.get_mut(kind)?
        .as_array_of_tables_mut()?
        .iter_mut()
        .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name))
}

/// `field = v` in `t`, annotated with what set it.
fn put(t: &mut Table, field: &str, v: Value, why: &str) {
    let mut v = v;
    v.decor_mut()
        .set_suffix(format!("  # named by tidebench diagnose: {why}"));
    t.insert(field, Item::Value(v));
}

/// The first drain's name, adding a `[[drain]] name = "floor"` when the file has none.
fn drain(doc: &mut DocumentMut) -> String {
    let first = doc
        .get("drain")
        .and_then(|d| d.as_array_of_tables())
        .and_then(|a| a.iter().next())
        .and_then(|t| t.get("name").and_then(|n| n.as_str()).map(String::from));
    if let Some(n) = first {
        return n;
    }
    let mut t = Table::new();
    t.insert("name", value("floor"));
    let mut a = ArrayOfTables::new();
    a.push(t);
    doc.insert("drain", Item::ArrayOfTables(a));
    "floor".into()
}

/// Writes each effect that is a component (see the module doc); per effect, whether it was.
pub(super) fn write_effects(
    rig: &Network,
    doc: &mut DocumentMut,
    effects: &[Effect],
    theta: &[f64],
) -> Vec<bool> {
    let (p, volumes, _, _) = rig.parts();
    let elements = p.elements();
    let n_base = rig.n_base();
    effects
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let o = effects::effect_offset(n_base, effects, i);
            let th = &theta[o..o + e.params.len()];
            let why = format!("{} at {}", e.name(), e.place);
            let orifice = elements
                .get(e.at)
                .map(|x| x.name.clone())
                .unwrap_or_default();
            match (e.kind, e.site) {
                (EffectKind::Overflow, _) => {
                    let Some(t) = named(doc, "volume", &volumes[e.at].name) else {
                        return false;
                    };
                    put(t, "overflow_level_m", th[0].into(), &why);
                    if let (Some(f), Some(to)) = (th.get(1), library::downstream(p, e.at)) {
                        put(t, "overflow_to", volumes[to].name.as_str().into(), &why);
                        put(t, "overflow_fraction", (*f).into(), &why);
                    }
                    true
                }
                (EffectKind::Leakage, "volume") => {
                    let to = drain(doc);
                    let Some(leaks) = doc
                        .entry("leak")
                        .or_insert(Item::ArrayOfTables(ArrayOfTables::new()))
                        .as_array_of_tables_mut()
                    else {
                        return false;
                    };
                    let mut t = Table::new();
                    let vol = &volumes[e.at].name;
                    t.insert("name", value(format!("{vol}_leak")));
                    t.insert("from", value(vol.as_str()));
                    t.insert("to", value(to));
                    put(&mut t, "conductance_m2_s", th[0].into(), &why);
                    leaks.push(t);
                    true
                }
                (EffectKind::Leakage, "orifice") => {
                    named(doc, "orifice", &orifice).is_some_and(|t| {
                        put(t, "laminar_m2_s", th[0].into(), &why);
                        true
                    })
                }
                (EffectKind::HeadDependentCd, _) => {
                    let href = rig.reference_head_m;
                    named(doc, "orifice", &orifice).is_some_and(|t| {
                        put(t, "head_exponent", th[0].into(), &why);
                        if let Some(h) = href {
                            put(t, "reference_head_m", h.into(), &why);
                        }
                        true
                    })
                }
                (EffectKind::SensorOffset, _) => offset(rig, doc, e.at, th[0], &why),
                _ => false,
            }
        })
        .collect()
}

/// Adds `delta` to channel `c`'s sensor offset, widening its `[uncertain]` bounds to hold the
/// new value (an offset beyond the file's bound is what the effect says).
fn offset(rig: &Network, doc: &mut DocumentMut, c: usize, delta: f64, why: &str) -> bool {
    let Some(name) = rig.channels.get(c).map(|ch| ch.name.clone()) else {
        return false;
    };
    let kinds = [
        ("level_sensor", "offset"),
        ("probe", "offset_cm"),
        ("potentiometer", "offset_mm"),
    ];
    for (kind, field) in kinds {
        let Some(t) = named(doc, kind, &name) else {
            continue;
        };
        let old = t
            .get(field)
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            .unwrap_or(0.0);
        let new = old + delta;
        put(t, field, new.into(), why);
        widen(doc, &format!("{kind}.{name}.{field}"), new);
        return true;
    }
    false
}

/// The `[uncertain]` bounds at `path` widened to hold `v`.
fn widen(doc: &mut DocumentMut, path: &str, v: f64) {
    let Some(b) = doc
        .get_mut("uncertain")
        .and_then(|u| u.as_table_like_mut())
        .and_then(|u| u.get_mut(path))
        .and_then(|b| b.as_array_mut())
    else {
        return;
    };
    let num = |x: Option<&Value>| x.and_then(|x| x.as_float().or(x.as_integer().map(|i| i as f64)));
    let (Some(lo), Some(hi)) = (num(b.get(0)), num(b.get(1))) else {
        return;
    };
    if v < lo {
        b.replace(0, v);
    }
    if v > hi {
        b.replace(1, v);
    }
}
