//! Hostile input for every parser the bench reads: scenario files, model files, the emulator's
//! record frames, recording CSVs (the report/replay reader and the diagnosis reader) and the wire
//! decoder. Each target gets arbitrary bytes and structure-aware mutations of the shipped valid
//! files (byte flips, truncation, duplicated and removed lines, numbers at the tiny and huge ends
//! of every range, NaN and infinities, zero and negatives, very long strings, deep nesting).
//! Every case must return `Ok` or a typed error (a panic fails the case), finish (the suite
//! ends), and stay within an allocation budget measured by a thread-local counting allocator (a
//! case that allocates more than [`ALLOC_BUDGET`] bytes above what it started with fails). A
//! scenario or model that is accepted must also run bounded (`bounded.rs`).
//!
//! Cases per target: `PROPTEST_CASES` (default [`DEFAULT_CASES`]). Each target prints how many
//! executions it ran and the largest allocation peak it saw; docs/hostile-input.md lists them.
//! Reproduce: `PROPTEST_CASES=20000 cargo test --release -p tidebench --test it hostile_input:: -- --nocapture`.

use crate::bounded::{model_refused_or_bounded, scenario_refused_or_bounded};
use bench_rig::scenario;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
use std::cell::Cell;
use std::path::PathBuf;
use testkit::repo;

/// Cases per target when `PROPTEST_CASES` is not set: enough to cover every mutation kind on
/// every seed file many times, small enough for CI on two cores.
const DEFAULT_CASES: u32 = 5000;

/// The most any one case may allocate above its starting point (live bytes, peak): 64 MiB. The
/// biggest legitimate input here (the 1440 s Mayport gauge reference with its model) needs a
/// few MiB.
const ALLOC_BUDGET: usize = 64 << 20;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

/// One edit of a valid file.
#[derive(Clone, Debug)]
enum Mutation {
    /// XOR the byte at (index mod len) with a non-zero mask.
    Flip(usize, u8),
    /// Cut the text at (index mod len).
    Truncate(usize),
    /// Repeat line (index mod lines).
    DupLine(usize),
    /// Remove line (index mod lines).
    DropLine(usize),
    /// Replace numeric token (index mod tokens) by a hostile number.
    Number(usize, &'static str),
    /// Insert a `key = "xxx..."` line of this many bytes before line (index mod lines).
    LongString(usize, usize),
    /// Insert an array nested this deep before line (index mod lines).
    NestArrays(usize, usize),
    /// Insert an inline table nested this deep before line (index mod lines).
    NestTables(usize, usize),
    /// Insert raw bytes at (index mod len).
    Insert(usize, Vec<u8>),
}

const HOSTILE_NUMBERS: &[&str] = &[
    "1e300",
    "-1e300",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-300",
    "-1e-300",
    "5e-324",
    "-5e-324",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "0",
    "-0.0",
    "-1",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "1000000000000",
    "0x7fffffffffffffff",
    "1_000_000_000_000",
    "99999999999999999999999999999999999999",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1u8..).prop_map(|(i, m)| Mutation::Flip(i, m)),
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::DupLine),
        any::<usize>().prop_map(Mutation::DropLine),
        (any::<usize>(), prop::sample::select(HOSTILE_NUMBERS))
            .prop_map(|(i, n)| Mutation::Number(i, n)),
        (any::<usize>(), 1usize..200_000).prop_map(|(i, n)| Mutation::LongString(i, n)),
        (any::<usize>(), 1usize..5_000).prop_map(|(i, n)| Mutation::NestArrays(i, n)),
        (any::<usize>(), 1usize..5_000).prop_map(|(i, n)| Mutation::NestTables(i, n)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..64))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
    ]
}

fn line_starts(b: &[u8]) -> Vec<usize> {
    let mut v = vec![0];
    v.extend(
        b.iter()
            .enumerate()
            .filter(|(_, &c)| c == b'\n')
            .map(|(i, _)| i + 1),
    );
    v
}

/// Byte ranges of numeric tokens (a digit not preceded by a letter, digit, `_` or `.`).
pub fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut e = i;
            while e < b.len()
                && (b[e].is_ascii_digit() || matches!(b[e], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                e += 1;
            }
            out.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &[u8], m: &Mutation) -> Vec<u8> {
    let mut b = text.to_vec();
    if b.is_empty() {
        return b;
    }
    let lines = line_starts(&b);
    let line_range = |i: usize| {
        let s = lines[i % lines.len()];
        let e = lines.get(i % lines.len() + 1).copied().unwrap_or(b.len());
        (s, e)
    };
    match m {
        Mutation::Flip(i, x) => {
            let n = b.len();
            b[i % n] ^= x;
        }
        Mutation::Truncate(i) => b.truncate(i % b.len()),
        Mutation::DupLine(i) => {
            let (s, e) = line_range(*i);
            let line = b[s..e].to_vec();
            b.splice(s..s, line);
        }
        Mutation::DropLine(i) => {
            let (s, e) = line_range(*i);
            b.drain(s..e);
        }
        Mutation::Number(i, n) => {
            let toks = numbers(&b);
            if !toks.is_empty() {
                let (s, e) = toks[i % toks.len()];
                b.splice(s..e, n.bytes());
            }
        }
        Mutation::LongString(i, n) => {
            let (s, _) = line_range(*i);
            let mut ins = b"name = \"".to_vec();
            ins.resize(ins.len() + *n, b'x');
            ins.extend(b"\"\n");
            b.splice(s..s, ins);
        }
        Mutation::NestArrays(i, n) => {
            let (s, _) = line_range(*i);
            let mut ins = b"nest = ".to_vec();
            ins.resize(ins.len() + *n, b'[');
            ins.resize(ins.len() + *n, b']');
            ins.push(b'\n');
            b.splice(s..s, ins);
        }
        Mutation::NestTables(i, n) => {
            let (s, _) = line_range(*i);
            let mut ins = b"nest = ".to_vec();
            for _ in 0..*n {
                ins.extend(b"{a=");
            }
            ins.push(b'1');
            ins.resize(ins.len() + *n, b'}');
            ins.push(b'\n');
            b.splice(s..s, ins);
        }
        Mutation::Insert(i, bytes) => {
            let at = i % (b.len() + 1);
            b.splice(at..at, bytes.iter().copied());
        }
    }
    b
}

/// Input for one case: a seed file with 1 to 4 mutations, or arbitrary bytes.
fn hostile(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    let n = seeds.len();
    prop_oneof![
        4 => (0..n, prop::collection::vec(mutation(), 1..5)).prop_map(move |(i, ms)| {
            ms.iter().fold(seeds[i].clone(), |t, m| apply(&t, m))
        }),
        1 => prop::collection::vec(any::<u8>(), 0..4096),
    ]
}

/// Runs `body` on `cases()` hostile inputs built from `seeds`; asserts the allocation budget,
/// prints executions, how many inputs the parser accepted (`body` returns true) and the largest
/// allocation peak.
fn hammer(target: &str, seeds: Vec<Vec<u8>>, body: impl Fn(&[u8]) -> bool) {
    // A failing case is kept in hostile_input.proptest-regressions beside this file (committed)
    // and tried first on every later run.
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        source_file: Some(file!()),
        ..Config::default()
    });
    let executed = Cell::new(0u64);
    let accepted = Cell::new(0u64);
    let worst = Cell::new(0usize);
    let result = runner.run(&hostile(seeds), |input| {
        let mut ok = false;
        let peak = testkit::alloc::peak_bytes_during(|| ok = body(&input));
        executed.set(executed.get() + 1);
        accepted.set(accepted.get() + u64::from(ok));
        worst.set(worst.get().max(peak));
        prop_assert!(
            peak <= ALLOC_BUDGET,
            "{target}: one input of {} bytes allocated {peak} bytes at its peak",
            input.len()
        );
        Ok(())
    });
    eprintln!(
        "hostile-input: {target}: {} executions, {} accepted as valid, largest allocation peak {:.1} MiB",
        executed.get(),
        accepted.get(),
        worst.get() as f64 / (1 << 20) as f64
    );
    if let Err(e) = result {
        panic!("{target}: {e}");
    }
}

/// The `.toml` files of `dir` (sorted), with their bytes.
pub fn seed_files(dir: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(repo().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no seed files in {dir}");
    v
}

#[test]
fn hostile_scenario_files_are_refused_or_run_bounded_never_a_panic_or_a_huge_allocation() {
    let seeds = seed_files("scenarios");
    // Parse relative to the scenarios directory, so a valid mutant finds its model and gauge.
    let path = repo().join("scenarios/fuzzed.toml");
    hammer(
        "scenario",
        seeds.into_iter().map(|s| s.1).collect(),
        |input| scenario_refused_or_bounded(&String::from_utf8_lossy(input), &path),
    );
}

#[test]
fn hostile_model_files_are_refused_or_run_bounded_never_a_panic_or_a_huge_allocation() {
    let seeds = seed_files("models");
    hammer("model", seeds.into_iter().map(|s| s.1).collect(), |input| {
        model_refused_or_bounded(&String::from_utf8_lossy(input))
    });
}

/// A recording CSV as `tidebench run` writes it (its header, numbers in its format).
fn recording_csv() -> Vec<u8> {
    let mut s = String::from(
        "t_s,seq,yr_cm,dyr_cm_per_s,y_cm,e_cm,u_steps,u_unlimited_steps,saturated,sample_valid,f_hat_cm_per_s,dy_hat_cm_per_s,probe_inlet_cm,weir_pot_mm,true_level_cm,health\n",
    );
    for k in 0..120 {
        let t = k as f64 * 0.1;
        let y = 33.5 + (t / 10.0).sin();
        s.push_str(&format!(
            "{t},{k},{y},0.1,{y},0.0,{},{}.5,0,1,0.01,0.02,{y},12.5,{y},ok\n",
            1000 + k,
            1000 + k
        ));
    }
    s.into_bytes()
}

#[test]
fn hostile_recording_csvs_get_an_error_never_a_panic_or_a_huge_allocation() {
    let tanks = std::fs::read(repo().join("data/cascaded-tanks/dataBenchmark.csv")).unwrap();
    let seeds = vec![recording_csv(), tanks];
    let units: &[(&str, f64)] = &[("V", 1.0), ("cm", 1.0), ("steps", 1.0)];
    hammer("recording-csv", seeds, |input| {
        let text = String::from_utf8_lossy(input);
        // The report reader, and the replay's strict reader (with the end-marker check).
        let ok = reports::columns::Columns::parse(&text, "fuzzed.csv").is_ok();
        let _ = bench_rig::replay::rows::read(input, "fuzzed.csv", None);
        // The diagnosis reader, with a time column and without.
        for spec in [
            "t=t_s[s],u=u_steps[steps],y=y_cm[cm]",
            "u=uEst[V],y=yEst[V]",
        ] {
            let map = diagnosis::recording::parse_mapping(spec).unwrap();
            let tables: Vec<&[(&str, f64)]> = map
                .iter()
                .map(|m| {
                    if m.port == "t" {
                        diagnosis::recording::TIME_UNITS
                    } else {
                        units
                    }
                })
                .collect();
            for gaps_allowed in [false, true] {
                let opts = diagnosis::recording::ReadOptions { gaps_allowed };
                let _ = diagnosis::recording::read_csv(&text, "fuzzed.csv", &map, &tables, opts);
            }
        }
        // The mapping itself is user text too.
        let _ = diagnosis::recording::parse_mapping(&text);
        ok
    });
}

#[test]
fn hostile_record_frames_get_an_error_never_a_panic() {
    use bench_rig::transport::record;
    // A well-formed row record for 3 sensors and 2 truth channels, then mutated.
    let (ns, nt) = (3, 2);
    let mut valid = vec![0u8; record::len(ns, nt)];
    valid[0] = record::ROW;
    valid[1] = record::VERSION;
    valid[2] = ns as u8;
    valid[3] = nt as u8;
    valid[86..92].copy_from_slice(b"volume");
    let end = record::encode_end("{\"outcome\":\"Completed\"}");
    hammer("record-frame", vec![valid, end], |input| {
        let mut sensors = vec![0.0; ns];
        let mut truth = vec![0.0; nt];
        let ok = record::decode_row(input, &mut sensors, &mut truth, |_| "q").is_ok();
        let _ = record::decode_row(input, &mut [], &mut [], |_| "q");
        if input.first() == Some(&record::END) && input.len() >= 2 {
            let _ = serde_json::from_slice::<serde_json::Value>(&input[2..]);
        }
        ok
    });
}

#[test]
fn hostile_wire_frames_get_an_error_never_a_panic() {
    let mut seeds = Vec::new();
    let s = wire::SensorSample {
        final_sample: false,
        reset: true,
        sample_invalid: false,
        seq: 7,
        t_s: 0.7,
        sent_ns: 123,
        y_cm: 33.5,
        sea_cm: 33.4,
        weir_mm: 12.0,
        yr_cm: 33.6,
        dyr_cm_per_s: 0.01,
        dt_s: 0.1,
        applied_steps: 4000,
    };
    let mut b = [0u8; wire::SensorSample::LEN];
    s.encode(&mut b);
    seeds.push(b.to_vec());
    let f = wire::Frame::decode(&b).unwrap();
    assert_eq!(f.kind(), wire::Kind::SensorSample);
    hammer("wire-frame", seeds, |input| {
        let decoded = wire::Frame::decode(input);
        let ok = decoded.is_ok();
        if let Ok(frame) = decoded {
            // Whatever decodes must re-encode to a frame that decodes and re-encodes to the
            // same bytes (compared as bytes: a NaN field is not equal to itself).
            let mut out = [0u8; wire::frame::MAX_LEN];
            let n = frame.encode(&mut out);
            let again = wire::Frame::decode(&out[..n]).unwrap();
            let mut out2 = [0u8; wire::frame::MAX_LEN];
            let n2 = again.encode(&mut out2);
            assert_eq!(&out[..n], &out2[..n2]);
        }
        let _ = wire::SensorSample::decode(input);
        let _ = wire::Command::decode(input);
        let _ = wire::Status::decode(input);
        ok
    });
}

fn paper_sinusoid() -> String {
    std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml")).unwrap()
}

fn parse_text(text: &str) -> Result<scenario::Scenario, scenario::ScenarioError> {
    scenario::parse(text, &repo().join("scenarios/regression.toml"))
}

/// Bug: `duration_s = 1e300` validated, and a run of 10^301 periods never ended (and its
/// recording would have filled the disk). Now refused, naming the field and the limit.
#[test]
fn a_duration_of_1e300_s_is_refused_not_run_forever() {
    let t = paper_sinusoid().replacen("duration_s = 1440.0", "duration_s = 1e300", 1);
    let e = parse_text(&t).unwrap_err().to_string();
    assert!(e.contains("duration_s") && e.contains("100000000"), "{e}");
    // The same hole through a tiny period.
    let t = paper_sinusoid().replacen("control_period_s = 0.1", "control_period_s = 1e-300", 1);
    assert!(parse_text(&t).is_err());
    // The limit itself still runs.
    let ok = paper_sinusoid().replacen("duration_s = 1440.0", "duration_s = 1e7", 1);
    assert!(parse_text(&ok).is_ok());
}

/// Bug: `--duration-s` on `tidebench run --transport zenoh` and on `plant-emulator` bypassed the
/// scenario file's cap, so `--duration-s 1e300` started a run that never ended. Both binaries
/// now refuse it before anything starts, naming the flag and the limit.
#[test]
fn a_duration_flag_of_1e300_s_is_refused_by_both_binaries() {
    let sc = repo().join("scenarios/paper-sinusoid.toml");
    for bad in ["1e300", "-5", "NaN", "1e-9"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_tidebench"))
            .args([
                "run",
                "--transport",
                "zenoh",
                &format!("--duration-s={bad}"),
            ])
            .arg(&sc)
            .args([
                "--out",
                std::env::temp_dir().join("tb-dur").to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--duration-s"), "{bad}: {err}");
        let out = std::process::Command::new(testkit::bin("tidebench-plant"))
            .arg(&sc)
            .arg(format!("--duration-s={bad}"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{bad}: {err}");
        assert!(err.contains("--duration-s"), "{bad}: {err}");
    }
    assert_eq!(scenario::periods_of_duration(1e7, 0.1), Ok(100_000_000));
    assert!(scenario::periods_of_duration(1.0000001e7, 0.1).is_err());
}

/// Bug: a `[sweep]` of `runs = 1000000000000` validated, and the sweep collected every run index
/// and reserved a result slot per run up front (8 TB for the indices alone). Now refused.
#[test]
fn a_sweep_of_1e12_runs_is_refused_not_allocated() {
    let t = std::fs::read_to_string(repo().join("scenarios/robustness.toml"))
        .unwrap()
        .replacen("runs = 200", "runs = 1000000000000", 1);
    let e = parse_text(&t).unwrap_err().to_string();
    assert!(e.contains("runs") && e.contains("100000"), "{e}");
}

#[test]
fn hostile_open_loop_scenario_files_are_refused_or_checked_never_a_panic_or_a_huge_allocation() {
    // Parsed and checked against their model (the plant built, the schedule against the input's
    // range); an accepted one is not run: its length is capped at MAX_PERIODS samples as a
    // closed-loop scenario's is, and each sample's work by the plant's own sub-step bound.
    let seeds = seed_files("scenarios/open-loop");
    let path = repo().join("scenarios/open-loop/fuzzed.toml");
    hammer(
        "open-loop scenario",
        seeds.into_iter().map(|s| s.1).collect(),
        |input| {
            let text = String::from_utf8_lossy(input);
            bench_rig::emulation::parse(&text, &path)
                .ok()
                .is_some_and(|em| em.plant().is_ok())
        },
    );
}
