//! Where a command writes when it is not told: a fresh folder under `reports/runs/` named for
//! the scenario and the UTC time (the CLI, not the library, reads the wall clock); and the
//! progress bar.

use std::path::{Path, PathBuf};

/// `out`, or a fresh `reports/runs/<name>-<UTC time>` under the current folder.
pub fn dir_or_default(out: Option<PathBuf>, name: &str) -> PathBuf {
    out.unwrap_or_else(|| default_out_dir(Path::new("."), name))
}

/// A fresh output folder under `reports/runs/`: `<scenario>-<UTC timestamp>[-n]`.
pub fn default_out_dir(root: &Path, scenario: &str) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let stamp = utc_stamp(secs);
    let base = root.join("reports").join("runs");
    let mut dir = base.join(format!("{}-{stamp}", bench_rig::run::slug(scenario)));
    let mut n = 1;
    while dir.exists() {
        n += 1;
        dir = base.join(format!("{}-{stamp}-{n}", bench_rig::run::slug(scenario)));
    }
    dir
}

/// `YYYYmmddTHHMMSSZ` from seconds since the Unix epoch (proleptic Gregorian calendar).
pub fn utc_stamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil date from a day count: shift the era to start on 0000-03-01 so leap days fall last.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// A progress bar on stderr when it is a terminal; nothing otherwise.
pub fn progress(done: usize, total: usize) {
    use std::io::{IsTerminal, Write};
    let mut e = std::io::stderr();
    if !e.is_terminal() || total == 0 {
        return;
    }
    let width = 40;
    let filled = done * width / total;
    let _ = write!(
        e,
        "\r[{}{}] {done}/{total}",
        "#".repeat(filled),
        " ".repeat(width - filled)
    );
    if done == total {
        let _ = writeln!(e);
    }
    let _ = e.flush();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamp_of_known_instants() {
        assert_eq!(utc_stamp(0), "19700101T000000Z");
        assert_eq!(utc_stamp(951_782_400), "20000229T000000Z");
        assert_eq!(utc_stamp(1_797_271_510), "20261214T180510Z");
    }
}
