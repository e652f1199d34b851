//! No import circle inside any crate of the workspace (ARCHITECTURE.md, "Architecture
//! invariant"), checked by [`testkit::modgraph`] after it proves it finds a planted one.

use testkit::modgraph::{circles, read_crate};

fn write(dir: &std::path::Path, file: &str, text: &str) {
    let p = dir.join(file);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(p, text).unwrap();
}

#[test]
fn the_circle_check_finds_a_planted_circle_and_passes_a_layered_crate() {
    let d = testkit::tmp("modgraph");
    write(&d, "src/lib.rs", "pub mod a;\npub mod b;\npub mod c;\n");
    write(
        &d,
        "src/a.rs",
        "use crate::b::Thing;\n// crate::c in a comment is not a reference\n",
    );
    write(&d, "src/b.rs", "use crate::{c::{X, Y}, self_free};\n");
    write(&d, "src/c/mod.rs", "pub mod inner;\n");
    write(&d, "src/c/inner.rs", "pub fn f() -> super::super::a::T { todo!() }\n#[cfg(test)]\nmod tests { use crate::b::Q; }\n");
    let g = read_crate(&d.join("src")).unwrap();
    let found = circles(&g);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].0, "");
    let mut members = found[0].1.clone();
    members.pop();
    members.sort();
    assert_eq!(members, ["a", "b", "c"], "{found:?}");
    // a circle through a re-export at the root is still a circle
    write(
        &d,
        "src/lib.rs",
        "pub mod a;\npub mod b;\npub mod c;\npub use a::T;\n",
    );
    write(&d, "src/c/inner.rs", "pub fn f() -> crate::T { todo!() }\n");
    let g = read_crate(&d.join("src")).unwrap();
    assert_eq!(circles(&g).len(), 1, "{:?}", circles(&g));
    // break it: c no longer names a
    write(
        &d,
        "src/c/inner.rs",
        "pub fn f() -> super::Local { todo!() }\n",
    );
    let g = read_crate(&d.join("src")).unwrap();
    assert!(circles(&g).is_empty(), "{:?}", circles(&g));
}

#[test]
fn no_crate_of_the_workspace_has_an_import_circle() {
    let repo = testkit::repo();
    let mut checked = 0;
    let mut all = Vec::new();
    for e in std::fs::read_dir(&repo).unwrap() {
        let dir = e.unwrap().path();
        let src = dir.join("src");
        if !dir.join("Cargo.toml").is_file() || !src.is_dir() {
            continue;
        }
        let g = read_crate(&src).unwrap();
        checked += 1;
        for (parent, cycle) in circles(&g) {
            let crate_name = dir.file_name().unwrap().to_string_lossy().to_string();
            all.push(format!(
                "{crate_name}: in `{parent}`: {}",
                cycle.join(" -> ")
            ));
        }
    }
    assert!(
        checked >= 8,
        "found only {checked} crates under {}",
        repo.display()
    );
    assert!(all.is_empty(), "import circles:\n{}", all.join("\n"));
}
