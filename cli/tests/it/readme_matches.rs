//! The README's command table says what `--help` says: every subcommand has a row and every row
//! a subcommand, every option a row names exists, and a row's exit codes are its `--help`'s;
//! and the README's description of a run's outputs names every file a run writes (with
//! `--parquet`, the optional files too) and every field of its summary.json.

use crate::common::{repo, tidebench, tidebench_outside, tmp};
use std::collections::BTreeSet;

/// The rows of the README's `## Commands` table: (first cell, last cell).
fn command_rows() -> Vec<(String, String)> {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let table = readme
        .split("## Commands")
        .nth(1)
        .unwrap()
        .lines()
        .skip(3)
        .take_while(|l| l.starts_with('|'));
    table
        .map(|l| {
            let cells: Vec<&str> = l.split(" | ").collect();
            (cells[0].to_string(), cells[cells.len() - 1].to_string())
        })
        .collect()
}

/// The subcommands a cell names (`tidebench run ...` / `tidebench sweep-merge ...`), each with
/// its part of the cell.
fn subcommands(cell: &str) -> Vec<(String, String)> {
    cell.split("`tidebench ")
        .skip(1)
        .filter_map(|s| Some((s.split([' ', '`']).next()?.to_string(), s.to_string())))
        .collect()
}

/// Every `--option` in `text`.
fn options(text: &str) -> BTreeSet<String> {
    text.split("--")
        .skip(1)
        .filter_map(|s| {
            let name: String = s
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            (name.len() > 1).then(|| format!("--{name}"))
        })
        .collect()
}

/// The exit codes (0 to 4) a text lists: each standalone digit.
fn codes(text: &str) -> BTreeSet<char> {
    let b: Vec<char> = text.chars().collect();
    (0..b.len())
        .filter(|&i| {
            ('0'..='4').contains(&b[i])
                && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != '.')
                && (i + 1 == b.len() || !b[i + 1].is_ascii_alphanumeric() && b[i + 1] != '.')
        })
        .map(|i| b[i])
        .collect()
}

/// The subcommands `tidebench --help` lists.
fn help_subcommands() -> BTreeSet<String> {
    let (_, help, _) = tidebench(&["--help"]);
    help.split("Commands:")
        .nth(1)
        .unwrap()
        .split("Options:")
        .next()
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn the_readme_command_table_matches_every_subcommands_help() {
    let rows = command_rows();
    // the instrument: the table was found, with its rows
    assert!(rows.len() >= 10, "{rows:?}");
    let mut named = BTreeSet::new();
    let mut wrong = Vec::new();
    for (first, last) in &rows {
        for (sub, part) in subcommands(first) {
            named.insert(sub.clone());
            let (code, help, err) = tidebench(&[&sub, "--help"]);
            assert_eq!(code, 0, "{sub}: {err}");
            let known = options(&help);
            for o in options(&part) {
                if !known.contains(&o) {
                    wrong.push(format!(
                        "README names `{o}` for `{sub}`; its --help has {known:?}"
                    ));
                }
            }
            let status = help
                .split("Exit status:")
                .nth(1)
                .unwrap_or_else(|| panic!("`tidebench {sub} --help` lists no exit status: {help}"));
            if last.trim_end_matches(" |").trim() != "same" && codes(last) != codes(status) {
                wrong.push(format!(
                    "`{sub}`: README says `{last}`, --help says `{status}`"
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert_eq!(
        named,
        help_subcommands(),
        "a subcommand without a row, or a row without one"
    );
}

#[test]
fn the_readme_names_every_file_a_run_writes_and_every_field_of_its_summary() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let dir = tmp("readme-outputs");
    let out = dir.join("run");
    let (code, stdout, stderr) = tidebench_outside(&[
        "run",
        "--duration-s",
        "300",
        "--parquet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    // A file's name as the README writes it: controllers' names stand as `<controller>`.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let slugs: Vec<String> = s["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let r = c["recording"].as_str().unwrap();
            r.trim_start_matches("recording-")
                .trim_end_matches(".csv")
                .to_string()
        })
        .collect();
    let mut files = 0;
    let mut unnamed = Vec::new();
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.starts_with('.') {
            continue;
        }
        files += 1;
        let mut generic = name.clone();
        for slug in &slugs {
            generic = generic.replace(slug, "<controller>");
        }
        let stem = generic.split('.').next().unwrap().to_string();
        let ext = generic.rsplit('.').next().unwrap();
        let said = readme.contains(&format!("`{generic}`"))
            || readme.contains(&format!("`{stem}`"))
            || readme.contains("`recording-<controller>.csv`")
                && generic.starts_with("recording-<controller>")
                && readme.contains(&format!(
                    "`.{}`",
                    generic.trim_start_matches("recording-<controller>.")
                ))
            || (ext == "png" || ext == "svg") && readme.contains(&format!("`{stem}`"));
        if !said {
            unnamed.push(format!(
                "the README does not name `{name}` (as `{generic}`)"
            ));
        }
    }
    assert!(files >= 10, "the instrument: the run wrote its files");
    let section = readme.split("## What a run writes").nth(1).unwrap();
    let keys =
        |v: &serde_json::Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    for k in keys(&s).iter().chain(keys(&s["controllers"][0]).iter()) {
        assert!(
            section.contains(&format!("`{k}`")),
            "summary.json's `{k}` is not in the README"
        );
    }
}
