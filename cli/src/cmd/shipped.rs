//! `tidebench shipped`: the scenarios, models and data files compiled into the binary
//! (`bench_rig::embedded`), listed, or written out into a folder to edit.

use crate::error::{CliError, Status};
use bench_rig::embedded::{FILES, PREFIX};
use std::path::PathBuf;

/// `tidebench shipped`.
#[derive(clap::Args)]
pub struct ShippedArgs {
    /// Write every shipped file into this folder (as `scenarios/`, `models/`, `data/`, so the
    /// scenarios' relative paths hold); an existing file there is not replaced.
    #[arg(long)]
    write: Option<PathBuf>,
}

/// The first comment or `description` of a file, for the list.
fn what(text: &str) -> &str {
    text.lines()
        .find_map(|l| {
            let l = l.trim();
            l.strip_prefix("description = \"")
                .and_then(|d| d.strip_suffix('"'))
                .or_else(|| l.strip_prefix("# ").filter(|c| !c.is_empty()))
        })
        .unwrap_or("")
}

/// Lists the shipped files (their embedded names), or writes them out.
pub fn run(a: &ShippedArgs) -> Result<Status, CliError> {
    let Some(dir) = &a.write else {
        for (path, text) in FILES {
            println!("{PREFIX}{path:<44} {}", what(text));
        }
        println!(
            "(a shipped scenario runs by its name: `tidebench run paper-ebb`; `--write DIR` writes them all out)"
        );
        return Ok(Status::Done);
    };
    let mut kept = 0;
    for (path, text) in FILES {
        let to = dir.join(path);
        if to.exists() {
            kept += 1;
            continue;
        }
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent).map_err(|e| CliError::io(parent, e))?;
        }
        std::fs::write(&to, text).map_err(|e| CliError::io(&to, e))?;
    }
    println!(
        "shipped: wrote {} files into {}{}",
        FILES.len() - kept,
        dir.display(),
        if kept > 0 {
            format!(" ({kept} already there, left as they were)")
        } else {
            String::new()
        }
    );
    Ok(Status::Done)
}
