//! The detectability table of docs/diagnosis.md ("Detectability"): for each main effect of the
//! independent concealed suite, the smallest size the diagnosis names right in 9 of 10 noise
//! seeds under that case's conditions (`bench_rig::conceal::detect`), as a markdown table.
//!
//! `cargo run --release -p bench-rig --example detectability [-- --effects backlash,dead-band
//!  --threads 2 --duration-s 1440]` (every main effect by default; progress on stderr, each
//!  row on stdout as soon as its effect is done, then the whole table with its cost)

use bench_rig::conceal::cases::Role;
use bench_rig::conceal::{detect, suite, Bench};

fn value<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    let i = args.iter().position(|a| a == name)?;
    args.get(i + 1).map(String::as_str)
}

fn positive(args: &[String], name: &str, default: f64) -> Result<f64, String> {
    match value(args, name) {
        None => Ok(default),
        Some(v) => v
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| format!("{name}: expected a positive number, got `{v}`")),
    }
}

fn run(args: &[String]) -> Result<String, String> {
    let duration_s = positive(args, "--duration-s", 1440.0)?;
    let threads = positive(args, "--threads", 2.0)? as usize;
    let all = suite::suite(duration_s);
    let cases: Vec<_> = match value(args, "--effects") {
        None => all.into_iter().filter(|c| c.role == Role::Effect).collect(),
        Some(list) => list
            .split(',')
            .map(|n| suite::case_named(n, duration_s))
            .collect::<Result<_, _>>()?,
    };
    let bench = Bench::embedded().map_err(|e| e.to_string())?;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let model = root.join("models/padova-flume.toml");
    let dir = std::env::temp_dir().join(format!("detectability-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let t0 = std::time::Instant::now();
    let say = |line: &str| eprintln!("[{:>6.0} s] {line}", t0.elapsed().as_secs_f64());
    let mut rows = Vec::new();
    print!("{}", detect::markdown_header());
    for c in &cases {
        let d = detect::detectability(&bench, c, &model, &dir, threads, &say)?;
        print!("{}", detect::markdown_row(&d));
        let _ = std::io::Write::flush(&mut std::io::stdout());
        rows.push(d);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let diagnoses: usize = rows.iter().flat_map(|r| &r.sizes).map(|s| s.tried).sum();
    Ok(format!(
        "\nDetectability over {duration_s} s recordings against models/padova-flume.toml ({diagnoses} diagnoses, {:.0} s wall on {threads} threads):\n\n{}",
        t0.elapsed().as_secs_f64(),
        detect::markdown(&rows)
    ))
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    match run(&args) {
        Ok(t) => {
            print!("{t}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("detectability: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
