//! The architecture invariants of ARCHITECTURE.md that a machine can check, read from the
//! resolved dependency graph (`cargo metadata`) and from the sources; each check first shows it
//! sees what it must (a dependency that is there, a name in a file that has it).

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The workspace's resolved graph: package name → names of its normal (not dev, not build)
/// dependencies, and the metadata itself.
fn graph() -> (BTreeMap<String, BTreeSet<String>>, Value) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--offline"])
        .current_dir(testkit::repo())
        .output()
        .expect("cargo metadata runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: Value = serde_json::from_slice(&o.stdout).unwrap();
    let name_of: BTreeMap<String, String> = m["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["id"].as_str().unwrap().into(),
                p["name"].as_str().unwrap().into(),
            )
        })
        .collect();
    let mut g = BTreeMap::new();
    for n in m["resolve"]["nodes"].as_array().unwrap() {
        let deps = n["deps"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| {
                d["dep_kinds"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|k| k["kind"].is_null())
            })
            .map(|d| name_of[d["pkg"].as_str().unwrap()].clone())
            .collect();
        g.insert(name_of[n["id"].as_str().unwrap()].clone(), deps);
    }
    (g, m)
}

/// Every package `root` depends on, directly or not (normal dependencies).
fn closure(g: &BTreeMap<String, BTreeSet<String>>, root: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![root.to_string()];
    while let Some(p) = todo.pop() {
        for d in g.get(&p).into_iter().flatten() {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn the_crates_depend_only_downward() {
    let (g, _) = graph();
    // the instrument sees a dependency that is there
    assert!(closure(&g, "tidebench").contains("zenoh"));
    assert!(closure(&g, "bench-rig").contains("controller"));
    let must_not: &[(&str, &[&str])] = &[
        // the bench library: no network, no Zenoh side
        ("bench-rig", &["hil", "zenoh"]),
        // the diagnosis knows no controller and no transport
        ("diagnosis", &["controller", "hil", "zenoh", "bench-rig"]),
        // the control laws are model-free of the plant, and know no network
        ("controller", &["plant-emulator", "hil", "zenoh"]),
        (
            "plant-emulator",
            &["controller", "hil", "zenoh", "bench-rig"],
        ),
        ("wire", &["controller", "plant-emulator", "hil", "zenoh"]),
        (
            "reports",
            &["controller", "plant-emulator", "hil", "zenoh", "bench-rig"],
        ),
    ];
    let mut broken = Vec::new();
    for (krate, banned) in must_not {
        let c = closure(&g, krate);
        assert!(g.contains_key(*krate), "no package {krate}");
        for b in *banned {
            if c.contains(*b) {
                broken.push(format!("{krate} depends on {b}"));
            }
        }
    }
    // the bounded reader sits at the bottom: no dependency at all
    assert!(g.contains_key("intake"), "no package intake");
    for d in closure(&g, "intake") {
        broken.push(format!("intake depends on {d}"));
    }
    assert!(broken.is_empty(), "{broken:#?}");
}

/// The Rust code of every `.rs` file under `dir`, comments removed, with its path.
fn code_under(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    if !dir.is_dir() {
        return out;
    }
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                let code: String = text
                    .lines()
                    .map(|l| l.find("//").map_or(l, |i| &l[..i]))
                    .collect::<Vec<_>>()
                    .join("\n");
                out.push((p.display().to_string(), code));
            }
        }
    }
    out
}

fn files_naming(dir: &Path, names: &[&str]) -> Vec<String> {
    code_under(dir)
        .into_iter()
        .filter_map(|(p, code)| {
            let hit: Vec<&str> = names.iter().copied().filter(|n| code.contains(n)).collect();
            (!hit.is_empty()).then(|| format!("{p}: {}", hit.join(", ")))
        })
        .collect()
}

#[test]
fn only_hil_names_zenoh_and_the_libraries_read_no_wall_clock() {
    let repo = testkit::repo();
    // the instrument finds the names where they are
    assert!(!files_naming(&repo.join("hil/src"), &["zenoh::"]).is_empty());
    assert!(!files_naming(&repo.join("cli/src"), &["Instant::now"]).is_empty());
    let mut broken = Vec::new();
    // Zenoh's API (a `zenoh::` path, `use zenoh`) appears in hil only; the CLI reaches it
    // through hil's runner (the word "zenoh" in a flag's value is not its API)
    let api = ["zenoh::", "use zenoh"];
    for krate in [
        "intake",
        "wire",
        "controller",
        "plant-emulator",
        "bench-rig",
        "reports",
        "diagnosis",
        "cli",
    ] {
        for sub in ["src", "tests", "benches", "examples"] {
            broken.extend(files_naming(&repo.join(krate).join(sub), &api));
        }
    }
    // the libraries under hil do not name hil at all
    for krate in [
        "intake",
        "wire",
        "controller",
        "plant-emulator",
        "bench-rig",
        "reports",
        "diagnosis",
    ] {
        for sub in ["src", "tests", "benches", "examples"] {
            broken.extend(files_naming(&repo.join(krate).join(sub), &["hil::"]));
        }
    }
    for krate in [
        "intake",
        "wire",
        "controller",
        "plant-emulator",
        "bench-rig",
        "reports",
    ] {
        broken.extend(files_naming(
            &repo.join(krate).join("src"),
            &["Instant::now", "SystemTime::now"],
        ));
    }
    // hil does not hand Zenoh on: no re-export
    broken.extend(files_naming(&repo.join("hil/src"), &["pub use zenoh"]));
    // only hil's manifest names the zenoh crate
    for e in std::fs::read_dir(&repo).unwrap() {
        let m = e.unwrap().path().join("Cargo.toml");
        let name = m
            .parent()
            .unwrap()
            .file_name()
            .unwrap()
            .to_string_lossy()
            .to_string();
        if m.is_file() && name != "hil" {
            let t = std::fs::read_to_string(&m).unwrap();
            if t.lines().any(|l| l.trim_start().starts_with("zenoh")) {
                broken.push(format!("{}: depends on zenoh", m.display()));
            }
        }
    }
    assert!(broken.is_empty(), "{broken:#?}");
}

fn version(v: &str) -> (u64, u64, u64) {
    let mut it = v.split('.').map(|x| x.parse::<u64>().unwrap_or(0));
    (
        it.next().unwrap_or(0),
        it.next().unwrap_or(0),
        it.next().unwrap_or(0),
    )
}

#[test]
fn the_declared_minimum_rust_covers_every_dependency_and_every_crate_declares_it() {
    let (_, m) = graph();
    let members: BTreeSet<&str> = m["workspace_members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    let packages = m["packages"].as_array().unwrap();
    let ours: Vec<&Value> = packages
        .iter()
        .filter(|p| members.contains(p["id"].as_str().unwrap()))
        .collect();
    assert!(ours.len() >= 8);
    let declared: BTreeSet<&str> = ours
        .iter()
        .map(|p| p["rust_version"].as_str().unwrap_or("none"))
        .collect();
    assert_eq!(
        declared.len(),
        1,
        "one rust-version for every crate: {declared:?}"
    );
    let msrv = *declared.iter().next().unwrap();
    assert_ne!(msrv, "none", "every crate declares rust-version");
    let needs: Vec<String> = packages
        .iter()
        .filter(|p| !members.contains(p["id"].as_str().unwrap()))
        .filter_map(|p| {
            let v = p["rust_version"].as_str()?;
            (version(v) > version(msrv))
                .then(|| format!("{} {} needs {v}", p["name"], p["version"]))
        })
        .collect();
    // the instrument: some dependency states a version at all
    assert!(packages.iter().any(|p| p["rust_version"].is_string()));
    assert!(
        needs.is_empty(),
        "rust-version {msrv} is below what dependencies need: {needs:#?}"
    );
}

/// The names of a flow law: a square root of a head, gravity, the weir's 3/2 power.
const FLOW_LAW: &[&str] = &[".sqrt()", "9.80665", "G_M_S2", "powf(1.5)", "* 1.5"];

#[test]
fn the_component_model_family_has_no_flow_law_of_its_own() {
    let repo = testkit::repo();
    // the instrument finds a flow law where there is one: the emulator's and the flume copy's
    assert!(!files_naming(&repo.join("plant-emulator/src"), FLOW_LAW).is_empty());
    assert!(!files_naming(&repo.join("diagnosis/src/flume"), FLOW_LAW).is_empty());
    // issue 15: a rig described by a model file is simulated by plant-emulator's model
    let own = files_naming(&repo.join("diagnosis/src/network"), FLOW_LAW);
    assert!(own.is_empty(), "{own:#?}");
}
