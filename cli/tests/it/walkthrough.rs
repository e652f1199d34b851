//! docs/new-rig.md is true: its files written, its commands run with `sh` in a fresh folder
//! (the `tidebench` on the PATH is this build's), each exits as its `# exits N` comment says
//! (0 without one), and every line of the `text` block after a command is in what it printed.

use crate::common::{repo, tmp};

/// One fenced block: its info string and its lines.
struct Block {
    info: String,
    body: String,
}

fn blocks(doc: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for line in doc.lines() {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(info)) => {
                open = Some(Block {
                    info: info.trim().to_string(),
                    body: String::new(),
                })
            }
            (Some(_), Some(_)) => out.extend(open.take()),
            (Some(b), None) => {
                b.body.push_str(line);
                b.body.push('\n');
            }
            (None, None) => {}
        }
    }
    out
}

/// The status a command line's `# exits N` comment expects (0 without one).
fn expected_status(line: &str) -> i32 {
    line.split("# exits ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

#[test]
fn the_new_rig_walkthrough_runs_as_written_and_prints_what_it_says() {
    let doc = std::fs::read_to_string(repo().join("docs/new-rig.md")).unwrap();
    let dir = tmp("walkthrough");
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_tidebench"));
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let (mut files, mut commands, mut checked) = (0, 0, 0);
    let mut printed = String::new();
    for b in blocks(&doc) {
        if let Some(name) = b.info.strip_prefix("toml file=") {
            std::fs::write(dir.join(name), &b.body).unwrap();
            files += 1;
        } else if b.info == "sh" {
            printed.clear();
            for line in b.body.lines().filter(|l| !l.trim().is_empty()) {
                let o = std::process::Command::new("sh")
                    .arg("-c")
                    .arg(line)
                    .current_dir(&dir)
                    .env("PATH", &path)
                    .output()
                    .unwrap();
                let shown = format!(
                    "{}{}",
                    String::from_utf8_lossy(&o.stdout),
                    String::from_utf8_lossy(&o.stderr)
                );
                assert_eq!(
                    o.status.code(),
                    Some(expected_status(line)),
                    "{line}\n{shown}"
                );
                printed.push_str(&shown);
                commands += 1;
            }
        } else if b.info == "text" {
            for want in b.body.lines().filter(|l| !l.trim().is_empty()) {
                assert!(
                    printed.contains(want),
                    "docs/new-rig.md says\n{want}\nbut it printed\n{printed}"
                );
                checked += 1;
            }
        }
    }
    // the instrument: the page has its two files, its two commands and their printed lines
    assert!(
        files >= 2 && commands >= 2 && checked >= 4,
        "{files} files, {commands} commands, {checked} lines"
    );
    assert!(dir.join("diagnosis/improved-model.toml").is_file());
}

#[test]
fn the_walkthrough_check_fails_on_a_line_the_commands_did_not_print() {
    // the instrument of the test above: a status comment is read, and `contains` is strict
    assert_eq!(expected_status("tidebench x   # exits 1: named"), 1);
    assert_eq!(expected_status("tidebench run a.toml"), 0);
    let b = blocks("```sh\na\n```\n```text\n  verdict: named\n```\n");
    assert_eq!(b.len(), 2);
    assert!(!"  verdict: consistent".contains(b[1].body.trim_end()));
}
