//! The improved model file: the input file with every recalibrated `[uncertain]` field set to
//! its fitted value in place (comments and layout kept, each changed line annotated with the
//! file's old value and the 95 % interval), so it loads in `tidebench run` as it is; the named
//! effects that are emulator components written in as those (a component model's,
//! [`Rig::write_effects`]), and the others as a commented block.

use std::fmt::Write as _;

use crate::engine::FittedModel;
use crate::model::Rig;

/// Set `value` at `path` (`kind.name.field` or `table.sub.field`) in `doc`; false if absent.
fn set(doc: &mut toml_edit::DocumentMut, path: &str, value: f64, note: &str) -> bool {
    let seg: Vec<&str> = path.split('.').collect();
    let Some((field, parents)) = seg.split_last() else {
        return false;
    };
    let Some(first) = parents.first() else {
        return false;
    };
    let mut table: &mut toml_edit::Table = match doc.get_mut(first) {
        Some(toml_edit::Item::ArrayOfTables(a)) => {
            let Some(name) = parents.get(1) else {
                return false;
            };
            let found = a
                .iter_mut()
                .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name));
            match found {
                Some(t) => t,
                None => return false,
            }
        }
        Some(toml_edit::Item::Table(t)) => t,
        _ => return false,
    };
    let skip = if matches!(doc_kind(first), Kind::Array) {
        2
    } else {
        1
    };
    for s in &parents[skip..] {
        table = match table.get_mut(s).and_then(|i| i.as_table_mut()) {
            Some(t) => t,
            None => return false,
        };
    }
    let Some(item) = table.get_mut(field) else {
        return false;
    };
    let mut v = toml_edit::Value::from(value);
    v.decor_mut().set_suffix(format!("  # {note}"));
    *item = toml_edit::Item::Value(v);
    true
}

enum Kind {
    Array,
    Table,
}

fn doc_kind(first: &str) -> Kind {
    match first {
        "volume" | "orifice" | "weir" | "gate" | "pump" | "leak" | "inflow" | "probe"
        | "level_sensor" | "potentiometer" | "reservoir" | "drain" => Kind::Array,
        _ => Kind::Table,
    }
}

/// The improved model file's text.
pub fn improved_model(
    rig: &dyn Rig,
    model_text: &str,
    recording: &str,
    last: &FittedModel,
) -> String {
    let fields = rig.file_fields(&last.theta);
    let mut text = model_text.to_string();
    let mut written = vec![false; last.effects.len()];
    if let Ok(mut doc) = model_text.parse::<toml_edit::DocumentMut>() {
        let base = rig.base_params();
        for (i, (path, v)) in fields.iter().enumerate() {
            let f = &last.params[i];
            let note = if f.on_bound {
                format!(
                    "recalibrated by tidebench diagnose (was {}; on its bound)",
                    base[i].value
                )
            } else {
                format!(
                    "recalibrated by tidebench diagnose (was {}; {} 95 % [{:.4e}, {:.4e}])",
                    base[i].value, f.name, f.ci95[0], f.ci95[1]
                )
            };
            set(&mut doc, path, *v, &note);
        }
        written = rig.write_effects(&mut doc, &last.effects, &last.theta);
        text = doc.to_string();
    }
    let _ = writeln!(
        text,
        "\n# ---- improved by `tidebench diagnose` on {recording} ----"
    );
    for q in last
        .params
        .iter()
        .skip(fields.len())
        .take(rig.base_params().len() - fields.len())
    {
        let _ = writeln!(
            text,
            "# {} = {:e} {} [{:e}, {:e}] (95 %)",
            q.name, q.value, q.unit, q.ci95[0], q.ci95[1]
        );
    }
    let n_base = rig.base_params().len();
    let mut o = n_base;
    for (e, in_file) in last.effects.iter().zip(written) {
        if in_file {
            let _ = writeln!(
                text,
                "# named effect, written above as the component it is: {} at {}",
                e.name(),
                e.place
            );
            o += e.params.len();
            continue;
        }
        let kind = serde_json::to_value(e.kind)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let _ = writeln!(text, "# named effect (not yet an emulator component):\n# [[effect]]\n# kind = \"{kind}\"\n# place = \"{}\"", e.place);
        for (q, f) in e.params.iter().zip(&last.params[o..]) {
            let _ = writeln!(
                text,
                "# {} = {:e}  # {} [{:e}, {:e}] (95 %)",
                q.name, f.value, q.unit, f.ci95[0], f.ci95[1]
            );
        }
        o += e.params.len();
    }
    text
}
