//! Detectability (issue 11, item 6): for one main effect of the independent suite, the
//! smallest size of its ladder ([`super::sizes::ladder`]) that the diagnosis names right
//! ([`super::score::is_right`]) in at least [`NEEDED`] of [`SEEDS`] noise seeds, under that
//! case's own conditions (its drift, drive, noise colour and jitter; only the seed changes).
//!
//! The sizes are tried from small to large. At each size the seeds run in waves of `threads`,
//! and a size stops as soon as more than `SEEDS - NEEDED` seeds have missed (it can no longer
//! reach `NEEDED`), so a size far below the threshold costs two or three diagnoses. The first
//! size that reaches `NEEDED` ends the ladder: sizes above it are not tried (the table says
//! "not tried"), which assumes that a larger effect is not harder to name.
//!
//! The seeds ([`seeds`]) are disjoint from the suite's (1101..=1125), so the suite's own
//! recordings are never among them.

use std::path::Path;

use super::cases::{Case, Hidden};
use super::recording::COLUMNS;
use super::score::{is_right, outcome, right_as_ambiguity};
use super::sizes::ladder;
use super::{generate, Bench};
use diagnosis::{diagnose, Request};

/// Noise seeds per size.
pub const SEEDS: usize = 10;
/// Seeds that must be named right for a size to count as detected.
pub const NEEDED: usize = 9;

/// What one size gave.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeResult {
    /// The hidden entry at this size.
    pub hidden: Hidden,
    /// Seeds diagnosed (fewer than [`SEEDS`] when the size stopped early).
    pub tried: usize,
    /// Of those, named right.
    pub right: usize,
    /// Each seed's outcome, in seed order.
    pub outcomes: Vec<String>,
}

impl SizeResult {
    /// Whether this size was named right in at least [`NEEDED`] of [`SEEDS`].
    pub fn detected(&self) -> bool {
        self.right >= NEEDED
    }
}

/// The detectability of one case: every size tried, small to large.
#[derive(Clone, Debug, PartialEq)]
pub struct Detectability {
    /// The case (its suite size; the ladder replaces it).
    pub case: Case,
    /// The sizes tried.
    pub sizes: Vec<SizeResult>,
    /// Sum of the diagnoses' wall times \[s\] (from each report).
    pub diagnosis_wall_s: f64,
}

impl Detectability {
    /// The smallest size detected, if any.
    pub fn smallest(&self) -> Option<&SizeResult> {
        self.sizes.iter().find(|s| s.detected())
    }
}

/// The noise seeds of case `c`: [`SEEDS`] of them, disjoint from every suite seed.
pub fn seeds(c: &Case) -> Vec<u64> {
    (0..SEEDS as u64)
        .map(|j| 900_000 + 100 * c.seed + j)
        .collect()
}

/// Runs the ladder of `c` (see the module docs); recordings are written to `dir` and removed.
/// `model` is the model file the diagnosis is given; `progress` hears one line per diagnosis.
pub fn detectability(
    b: &Bench,
    c: &Case,
    model: &Path,
    dir: &Path,
    threads: usize,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Detectability, String> {
    let sizes = ladder(&c.hidden).ok_or_else(|| format!("{}: has no ladder of sizes", c.name))?;
    let mut out = Detectability {
        case: c.clone(),
        sizes: Vec::new(),
        diagnosis_wall_s: 0.0,
    };
    for hidden in sizes {
        let r = one_size(
            b,
            c,
            hidden,
            model,
            dir,
            threads.max(1),
            progress,
            &mut out.diagnosis_wall_s,
        )?;
        let done = r.detected();
        out.sizes.push(r);
        if done {
            break;
        }
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn one_size(
    b: &Bench,
    c: &Case,
    hidden: Hidden,
    model: &Path,
    dir: &Path,
    threads: usize,
    progress: &(dyn Fn(&str) + Sync),
    wall_s: &mut f64,
) -> Result<SizeResult, String> {
    let mut r = SizeResult {
        hidden,
        tried: 0,
        right: 0,
        outcomes: Vec::new(),
    };
    for wave in seeds(c).chunks(threads) {
        let got: Vec<Result<(String, f64), String>> = std::thread::scope(|s| {
            let hs: Vec<_> = wave
                .iter()
                .map(|&seed| {
                    let case = Case {
                        hidden,
                        seed,
                        ..c.clone()
                    };
                    s.spawn(move || diagnose_one(b, &case, model, dir))
                })
                .collect();
            hs.into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err("a diagnosis thread panicked".into()))
                })
                .collect()
        });
        for (seed, g) in wave.iter().zip(got) {
            let (o, w) = g?;
            *wall_s += w;
            r.tried += 1;
            let ok = is_right(c, &o);
            r.right += ok as usize;
            progress(&format!(
                "{} {} seed {seed}: {o} ({}) {}/{}",
                c.name,
                super::sizes::size(&hidden),
                if ok { "right" } else { "miss" },
                r.right,
                r.tried
            ));
            r.outcomes.push(o);
        }
        if r.tried - r.right > SEEDS - NEEDED || r.right >= NEEDED {
            break;
        }
    }
    Ok(r)
}

/// Generates `case`, diagnoses it against `model`, returns (outcome, diagnosis wall s).
fn diagnose_one(b: &Bench, case: &Case, model: &Path, dir: &Path) -> Result<(String, f64), String> {
    let rec = generate(b, case).map_err(|e| format!("{}: {e}", case.name))?;
    let p = dir.join(format!("{}-{}.csv", case.name, case.seed));
    std::fs::write(&p, rec.to_csv()).map_err(|e| format!("{}: {e}", p.display()))?;
    let report = diagnose(&Request::new(model.to_path_buf(), p.clone(), COLUMNS));
    let _ = std::fs::remove_file(&p);
    let report = report.map_err(|e| format!("{}: {e}", p.display()))?;
    Ok((outcome(&report), report.wall_time_s))
}

/// The table in markdown: effect, the sizes tried with their right counts (and how many of
/// those were right only as a declared ambiguity: the first rung named the alias), the smallest size
/// named in [`NEEDED`] of [`SEEDS`], and what the misses were named at the largest size tried.
pub fn markdown(rows: &[Detectability]) -> String {
    let mut t = markdown_header();
    for d in rows {
        t.push_str(&markdown_row(d));
    }
    t
}

/// The table's header lines (see [`markdown`]).
pub fn markdown_header() -> String {
    format!(
        "| effect | sizes tried (named right / seeds) | smallest named in {NEEDED} of {SEEDS} | misses at the largest size tried |\n|---|---|---|---|\n"
    )
}

/// One row of [`markdown`], with its line end.
pub fn markdown_row(d: &Detectability) -> String {
    let tried: Vec<String> = d
        .sizes
        .iter()
        .map(|s| {
            let amb = s
                .outcomes
                .iter()
                .filter(|o| right_as_ambiguity(&d.case, o))
                .count();
            let note = match amb {
                0 => String::new(),
                n => format!(" ({n} as an ambiguity)"),
            };
            format!(
                "{}: {}/{}{note}",
                super::sizes::size(&s.hidden),
                s.right,
                s.tried
            )
        })
        .collect();
    let first = ladder(&d.case.hidden).and_then(|l| l.first().copied());
    let smallest = match d.smallest() {
        Some(s) if Some(s.hidden) == first => {
            format!("{} (the smallest tried)", super::sizes::size(&s.hidden))
        }
        Some(s) => super::sizes::size(&s.hidden),
        None => "none up to the largest".into(),
    };
    let misses = d.sizes.last().map(|s| misses(d, s)).unwrap_or_default();
    format!(
        "| {} | {} | {smallest} | {misses} |\n",
        d.case.name,
        tried.join("; ")
    )
}

fn misses(d: &Detectability, s: &SizeResult) -> String {
    let mut m: Vec<(String, usize)> = Vec::new();
    for o in s.outcomes.iter().filter(|o| !is_right(&d.case, o)) {
        let f = o.split(" at ").next().unwrap_or(o).to_string();
        match m.iter_mut().find(|(x, _)| *x == f) {
            Some((_, n)) => *n += 1,
            None => m.push((f, 1)),
        }
    }
    m.iter()
        .map(|(f, n)| format!("{f} x{n}"))
        .collect::<Vec<_>>()
        .join(", ")
}
