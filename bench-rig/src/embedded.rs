//! The scenarios, models and data files shipped with tidebench, compiled into the binary, so a
//! `cargo install`ed tool has them with no checkout: `embedded:<path>` names one
//! (`embedded:scenarios/paper-ebb.toml`), and the paths inside an embedded scenario
//! (`model = "../models/padova-flume.toml"`, a gauge's `file`) resolve among the embedded
//! files as they do among the repository's. `tidebench shipped` lists them and writes them out.
//!
//! Architecture invariant: the list is the repository's files, byte for byte; a test compares
//! every entry with its file, and every shipped scenario, model and data file is in it.

use std::path::{Component, Path};

/// The prefix of an embedded file's name.
pub const PREFIX: &str = "embedded:";

/// (path relative to the repository, text) of every shipped scenario, model and data file.
pub const FILES: &[(&str, &str)] = &[
    (
        "scenarios/delay-1s.toml",
        include_str!("../../scenarios/delay-1s.toml"),
    ),
    (
        "scenarios/delay-2s.toml",
        include_str!("../../scenarios/delay-2s.toml"),
    ),
    (
        "scenarios/delay-4s.toml",
        include_str!("../../scenarios/delay-4s.toml"),
    ),
    (
        "scenarios/faults-actuator.toml",
        include_str!("../../scenarios/faults-actuator.toml"),
    ),
    (
        "scenarios/faults-link.toml",
        include_str!("../../scenarios/faults-link.toml"),
    ),
    (
        "scenarios/faults-sensor.toml",
        include_str!("../../scenarios/faults-sensor.toml"),
    ),
    (
        "scenarios/mayport-ebb.toml",
        include_str!("../../scenarios/mayport-ebb.toml"),
    ),
    (
        "scenarios/open-loop/cascaded-tanks-prbs.toml",
        include_str!("../../scenarios/open-loop/cascaded-tanks-prbs.toml"),
    ),
    (
        "scenarios/open-loop/draining-tank.toml",
        include_str!("../../scenarios/open-loop/draining-tank.toml"),
    ),
    (
        "scenarios/paper-ebb.toml",
        include_str!("../../scenarios/paper-ebb.toml"),
    ),
    (
        "scenarios/paper-flood.toml",
        include_str!("../../scenarios/paper-flood.toml"),
    ),
    (
        "scenarios/paper-sinusoid.toml",
        include_str!("../../scenarios/paper-sinusoid.toml"),
    ),
    (
        "scenarios/paper-triangle.toml",
        include_str!("../../scenarios/paper-triangle.toml"),
    ),
    (
        "scenarios/robustness.toml",
        include_str!("../../scenarios/robustness.toml"),
    ),
    (
        "scenarios/saint-venant-sinusoid.toml",
        include_str!("../../scenarios/saint-venant-sinusoid.toml"),
    ),
    (
        "models/cascaded-tanks.toml",
        include_str!("../../models/cascaded-tanks.toml"),
    ),
    (
        "models/draining-tank.toml",
        include_str!("../../models/draining-tank.toml"),
    ),
    (
        "models/emps-force.toml",
        include_str!("../../models/emps-force.toml"),
    ),
    (
        "models/padova-flume-sv.toml",
        include_str!("../../models/padova-flume-sv.toml"),
    ),
    (
        "models/padova-flume.toml",
        include_str!("../../models/padova-flume.toml"),
    ),
    (
        "data/noaa-tide-gauges/8720220_mayport_2000-01.csv",
        include_str!("../../data/noaa-tide-gauges/8720220_mayport_2000-01.csv"),
    ),
];

/// The text of the embedded file `name` (`embedded:` and any `..` resolved), if there is one.
pub fn get(name: &str) -> Option<&'static str> {
    let rel = normalise(name.strip_prefix(PREFIX)?)?;
    FILES.iter().find(|(p, _)| *p == rel).map(|(_, t)| *t)
}

/// `a/b/../c` -> `a/c`; None when `..` climbs above the root.
fn normalise(rel: &str) -> Option<String> {
    let mut parts: Vec<&str> = Vec::new();
    for c in Path::new(rel).components() {
        match c {
            Component::Normal(s) => parts.push(s.to_str()?),
            Component::ParentDir => {
                parts.pop()?;
            }
            Component::CurDir => {}
            _ => return None,
        }
    }
    Some(parts.join("/"))
}

/// `path` as shown: an embedded name with its `..` resolved (`embedded:models/padova-flume.toml`),
/// any other path as it is.
pub fn shown(path: &Path) -> String {
    let s = path.display().to_string();
    match s.strip_prefix(PREFIX).and_then(normalise) {
        Some(rel) => format!("{PREFIX}{rel}"),
        None => s,
    }
}

/// Whether `path` names an embedded file (starts with [`PREFIX`]).
pub fn is_embedded(path: &Path) -> bool {
    path.to_str().is_some_and(|s| s.starts_with(PREFIX))
}

/// The embedded scenario a bare name stands for: `paper-ebb` or `paper-ebb.toml` ->
/// `embedded:scenarios/paper-ebb.toml`, when there is one; an open-loop one from
/// `scenarios/open-loop/` (`draining-tank`).
pub fn scenario_named(name: &str) -> Option<String> {
    let file = if name.ends_with(".toml") {
        name.to_string()
    } else {
        format!("{name}.toml")
    };
    ["scenarios", "scenarios/open-loop"]
        .iter()
        .map(|dir| format!("{PREFIX}{dir}/{file}"))
        .find(|full| get(full).is_some())
}

/// Reads `path`: an embedded file by its name, any other from disk within `cap`.
pub fn read_to_string(path: &Path, cap: intake::Cap) -> std::io::Result<String> {
    if is_embedded(path) {
        let name = path.to_string_lossy();
        return get(&name).map(str::to_string).ok_or_else(|| {
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("no embedded file `{name}` (`tidebench shipped` lists them)"),
            )
        });
    }
    intake::read_to_string(path, cap)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_inside_an_embedded_scenario_resolves_among_the_embedded_files() {
        let model = get("embedded:scenarios/../models/padova-flume.toml").unwrap();
        assert!(model.contains("[[component]]") || model.contains("name"));
        assert!(get("embedded:../etc/passwd").is_none());
        assert!(get("embedded:scenarios/none.toml").is_none());
        assert_eq!(
            scenario_named("paper-ebb").as_deref(),
            Some("embedded:scenarios/paper-ebb.toml")
        );
        assert!(scenario_named("paper").is_none());
    }
}
