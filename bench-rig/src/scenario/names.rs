//! Controller names: each names its recording file (`recording-<slug>.csv`), so two names must
//! not give the same file, and no name may give a file name the file system refuses.

use super::locate::{self, Seg};
use super::{ControllerSpec, ScenarioError};

/// The longest controller name, in bytes. Its recording is `recording-<slug>.csv`, and a file
/// name has at most 255 bytes on the file systems the bench runs on; 128 leaves room for the
/// prefix and suffix with a wide margin, and is longer than any name a table or a report can
/// show (a 300-byte name failed with "File name too long" after two controllers had run).
pub const MAX_NAME_BYTES: usize = 128;

/// A file-name-safe form of a name: ASCII letters and digits lowercased, every other run of
/// characters one `-`, none at either end (`"i-PI (rule, Levant)"` → `i-pi-rule-levant`).
pub fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    let mut out = String::new();
    for part in s.split('-').filter(|p| !p.is_empty()) {
        if !out.is_empty() {
            out.push('-');
        }
        out.push_str(part);
    }
    out
}

/// `recording-<slug>.csv`: the file a controller's run is recorded in.
pub fn recording_file_name(controller_name: &str) -> String {
    format!("recording-{}.csv", slug(controller_name))
}

/// Refuses a controller name that is too long ([`MAX_NAME_BYTES`]), has no letter or digit (an
/// empty slug), or gives the same recording file as an earlier controller's (the same name, or
/// one that differs only in case or punctuation: `PI (Table 3)` and `PI table 3`). The error
/// stands at the later name and names both.
pub fn check(cs: &[ControllerSpec], text: &str, shown: &str) -> Result<(), ScenarioError> {
    let at = |i: usize| [Seg::Key("controller"), Seg::Ix(i), Seg::Key("name")];
    for (i, c) in cs.iter().enumerate() {
        let refuse = |expected: &str, found: String| {
            Err(locate::invalid(
                shown,
                text,
                &at(i),
                "name",
                expected,
                found,
            ))
        };
        if c.name.len() > MAX_NAME_BYTES {
            return refuse(
                &format!("a controller name of at most {MAX_NAME_BYTES} bytes (it names the recording file)"),
                format!("a name of {} bytes", c.name.len()),
            );
        }
        if slug(&c.name).is_empty() {
            return refuse(
                "a controller name with at least one ASCII letter or digit (it names the recording file)",
                format!("`{}`", c.name),
            );
        }
        let file = recording_file_name(&c.name);
        if let Some(j) = cs[..i]
            .iter()
            .position(|o| recording_file_name(&o.name) == file)
        {
            let (line, _) = super::line_col(text, locate::offset(text, &at(j)));
            return refuse(
                &format!(
                    "a name unique in the scenario once made a file name; controller `{}` (line {line}) already writes `{file}`",
                    cs[j].name
                ),
                format!("`{}`, which would write it too", c.name),
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slug_keeps_alphanumerics() {
        assert_eq!(slug("i-PI (rule, Levant)"), "i-pi-rule-levant");
        assert_eq!(slug("PI Table 3"), "pi-table-3");
        assert_eq!(slug("PI (Table 3)"), slug("PI table 3"));
        assert_eq!(slug("(!)"), "");
    }
}
