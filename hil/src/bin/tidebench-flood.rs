//! `tidebench-flood`: a hostile local publisher for load tests (docs/hostile-input.md).
//!
//! It joins a rig's Zenoh router as a client (loopback only by default, like every tidebench
//! process) and floods the rig's command and sample keys with a seeded mix of:
//! garbage bytes, frames with a wrong version or kind, truncated copies of real frames,
//! well-formed frames from an unidentified sender or a wrong identity (a command for the sample
//! the plant is waiting on, a sample from the future: each would change the run if applied),
//! verbatim duplicates of the newest real frames and replays of older ones (out of order, stale).
//! Real frames are captured by subscribing to the same keys.
//!
//! It stops after `--duration-s`, or when the plant's liveliness token goes, and prints what it
//! sent as one JSON line on stdout.

use anyhow::Result;
use clap::Parser;
use hil::Keys;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use wire::{Command, SensorSample};
use zenoh::handlers::FifoChannel;
use zenoh::sample::SampleKind;
use zenoh::Wait;

#[derive(Parser)]
#[command(
    name = "tidebench-flood",
    about = "Flood a rig's command and sample keys with hostile frames (and its status key with forged controller Status)"
)]
struct Args {
    #[arg(long, default_value = wire::DEFAULT_PREFIX)]
    prefix: String,
    /// Connect to tcp/127.0.0.1:PORT (ignored with --zenoh-config).
    #[arg(long, default_value_t = 7447)]
    port: u16,
    #[arg(long)]
    zenoh_config: Option<PathBuf>,
    /// Puts per second over both keys; 0 = as fast as the link takes them.
    #[arg(long, default_value_t = 20_000.0)]
    rate_hz: f64,
    /// Stop after this long at most.
    #[arg(long, default_value_t = 120.0)]
    duration_s: f64,
    /// Give up when no router accepts the connection within this long.
    #[arg(long, default_value_t = 30.0)]
    connect_timeout_s: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// A captured real frame: its payload and attachment.
#[derive(Clone)]
struct Captured {
    payload: Vec<u8>,
    attachment: Option<Vec<u8>>,
}

#[derive(Default)]
struct Seen {
    samples: VecDeque<Captured>,
    commands: VecDeque<Captured>,
    newest_sample_seq: u64,
}

const KEEP: usize = 64;

/// What was sent, by class.
#[derive(Default, serde::Serialize)]
struct Sent {
    garbage: u64,
    wrong_version_or_kind: u64,
    truncated: u64,
    unidentified: u64,
    wrong_identity: u64,
    duplicate: u64,
    replayed_old: u64,
    /// Status frames claiming to be the controller's ([`FORGED_STATUS_GAPS`]), every 16th put,
    /// half without an identity and half with the intruder's.
    forged_status: u64,
}

/// The `gaps` counter of the flood's forged Status frames: a value no real node reaches, so a
/// plant that believed one shows it in its `controller_status`.
const FORGED_STATUS_GAPS: u32 = 0xF10D_F10D;

fn main() -> std::process::ExitCode {
    hil::logging::init();
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tidebench-flood: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<()> {
    let a = Args::parse();
    anyhow::ensure!(
        a.rate_hz >= 0.0 && a.rate_hz.is_finite(),
        "--rate-hz must be >= 0"
    );
    anyhow::ensure!(
        a.duration_s > 0.0 && a.duration_s.is_finite(),
        "--duration-s must be positive"
    );
    let keys = Keys::new(&a.prefix);
    let deadline = Instant::now() + Duration::from_secs_f64(a.connect_timeout_s);
    let session = loop {
        let cfg = hil::config::choose(
            a.zenoh_config.as_deref(),
            hil::config::Role::Connect,
            a.port,
        )?;
        match hil::open(cfg) {
            Ok(s) => break s,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(50)),
            Err(e) => return Err(e.into()),
        }
    };
    let seen = Arc::new(Mutex::new(Seen::default()));
    let capture = |key: &str, is_sample: bool| {
        let seen = seen.clone();
        session
            .declare_subscriber(key.to_string())
            .callback(move |s| {
                let c = Captured {
                    payload: s.payload().to_bytes().into_owned(),
                    attachment: s.attachment().map(|a| a.to_bytes().into_owned()),
                };
                let Ok(mut st) = seen.lock() else { return };
                // Only frames from the real sides (they carry an identity) are replayed.
                if c.attachment.is_none() {
                    return;
                }
                let q = if is_sample {
                    if let Ok(f) = SensorSample::decode(&c.payload) {
                        st.newest_sample_seq = st.newest_sample_seq.max(f.seq);
                    }
                    &mut st.samples
                } else {
                    &mut st.commands
                };
                if q.len() == KEEP {
                    q.pop_front();
                }
                q.push_back(c);
            })
            .wait()
            .map_err(hil::HilError::zenoh)
    };
    let _s1 = capture(&keys.sample, true)?;
    let _s2 = capture(&keys.command, false)?;
    let plant = session
        .liveliness()
        .declare_subscriber(keys.alive_plant.clone())
        .history(true)
        .with(FifoChannel::new(16))
        .wait()
        .map_err(hil::HilError::zenoh)?;
    // Ordinary publishers (drop under congestion): a flood must not be able to block itself.
    let pubs = [
        session
            .declare_publisher(keys.command.clone())
            .wait()
            .map_err(hil::HilError::zenoh)?,
        session
            .declare_publisher(keys.sample.clone())
            .wait()
            .map_err(hil::HilError::zenoh)?,
    ];
    let status_pub = session
        .declare_publisher(keys.status.clone())
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let wrong_ids = [
        hil::auth::Identity::new(hil::auth::Role::Controller, "intruder")?.attachment(),
        hil::auth::Identity::new(hil::auth::Role::Plant, "intruder")?.attachment(),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let mut sent = Sent::default();
    let started = Instant::now();
    let end = started + Duration::from_secs_f64(a.duration_s);
    let period = (a.rate_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / a.rate_hz));
    let mut next = Instant::now();
    let mut plant_seen = false;
    let mut total = 0u64;
    'flood: while Instant::now() < end {
        if total & 255 == 0 {
            while let Ok(Some(s)) = plant.try_recv() {
                match s.kind() {
                    SampleKind::Put => plant_seen = true,
                    SampleKind::Delete if plant_seen => break 'flood,
                    SampleKind::Delete => {}
                }
            }
        }
        let on_command = rng.gen_bool(0.5);
        let (captured, newest) = {
            let Ok(st) = seen.lock() else { break };
            let q = if on_command {
                &st.commands
            } else {
                &st.samples
            };
            let pick = |back: usize| q.len().checked_sub(1 + back).map(|i| q[i].clone());
            let back = rng.gen_range(1..KEEP);
            (
                [pick(0), pick(back.min(q.len().saturating_sub(1)))],
                st.newest_sample_seq,
            )
        };
        let mut attachment: Option<Vec<u8>> = None;
        let payload: Vec<u8> = match rng.gen_range(0..7u8) {
            0 => {
                sent.garbage += 1;
                let n = rng.gen_range(0..160);
                (0..n).map(|_| rng.gen()).collect()
            }
            1 => {
                sent.wrong_version_or_kind += 1;
                let mut b = forged(on_command, newest, &mut rng);
                let i = rng.gen_range(0..2);
                b[i] = b[i].wrapping_add(rng.gen_range(1..=255));
                attachment = captured[0].as_ref().and_then(|c| c.attachment.clone());
                b
            }
            2 => {
                sent.truncated += 1;
                let mut b = forged(on_command, newest, &mut rng);
                b.truncate(rng.gen_range(0..b.len()));
                attachment = captured[0].as_ref().and_then(|c| c.attachment.clone());
                b
            }
            3 => {
                sent.unidentified += 1;
                forged(on_command, newest, &mut rng)
            }
            4 => {
                sent.wrong_identity += 1;
                attachment = Some(wrong_ids[usize::from(!on_command)].clone());
                forged(on_command, newest, &mut rng)
            }
            k => {
                let Some(c) = captured[usize::from(k == 6)].clone() else {
                    continue;
                };
                if k == 5 {
                    sent.duplicate += 1;
                } else {
                    sent.replayed_old += 1;
                }
                attachment = c.attachment;
                c.payload
            }
        };
        let p = &pubs[usize::from(!on_command)];
        let put = p.put(payload);
        let r = match attachment {
            Some(at) => put.attachment(at).wait(),
            None => put.wait(),
        };
        if let Err(e) = r {
            eprintln!("tidebench-flood: put failed: {e}");
            break;
        }
        total += 1;
        if total.is_multiple_of(16) {
            // outside the random stream: the command and sample floods stay what they were
            let b = forged_status(total);
            let put = status_pub.put(&b[..]);
            let r = if total.is_multiple_of(32) {
                put.attachment(&wrong_ids[0][..]).wait()
            } else {
                put.wait()
            };
            if let Err(e) = r {
                eprintln!("tidebench-flood: status put failed: {e}");
                break;
            }
            sent.forged_status += 1;
        }
        if let Some(p) = period {
            next += p;
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            } else if now - next > Duration::from_millis(100) {
                next = now;
            }
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let report = serde_json::json!({
        "sent": sent,
        "total": total,
        "wall_s": wall,
        "achieved_rate_hz": total as f64 / wall.max(1e-9),
    });
    println!("{report}");
    let _ = session.close().wait();
    Ok(())
}

/// A well-formed Status frame claiming the controller's watchdog tripped, marked by
/// [`FORGED_STATUS_GAPS`].
fn forged_status(seq: u64) -> [u8; wire::Status::LEN] {
    let st = wire::Status {
        watchdog_tripped: true,
        safe_state: true,
        peer_missing: true,
        fault_injected: false,
        source: wire::Source::Controller,
        seq,
        sent_ns: 0,
        last_seq_seen: u64::MAX,
        malformed: 0,
        stale: 0,
        late: 0,
        gaps: FORGED_STATUS_GAPS,
    };
    let mut b = [0u8; wire::Status::LEN];
    st.encode(&mut b);
    b
}

/// A well-formed frame that would change the run if it were applied: a command answering the
/// newest sample with a wild target, or a sample from the future with a wild level.
fn forged(command: bool, newest: u64, rng: &mut ChaCha8Rng) -> Vec<u8> {
    if command {
        let c = Command {
            saturated: false,
            sample_valid: true,
            holding: false,
            seq: rng.gen_range(0..1_000_000),
            answers_seq: newest + rng.gen_range(0..2),
            sent_ns: 1,
            echo_sent_ns: 1,
            target_steps: rng.gen_range(-1_000_000..1_000_000),
            u_unlimited_steps: 0.0,
            f_hat_cm_per_s: 0.0,
            dy_hat_cm_per_s: 0.0,
        };
        let mut b = [0u8; Command::LEN];
        c.encode(&mut b);
        b.to_vec()
    } else {
        let s = SensorSample {
            final_sample: rng.gen_bool(0.1),
            reset: rng.gen_bool(0.1),
            sample_invalid: false,
            seq: newest + rng.gen_range(1..4),
            t_s: 0.0,
            sent_ns: 1,
            y_cm: rng.gen_range(0.0..100.0),
            sea_cm: 0.0,
            weir_mm: 0.0,
            yr_cm: rng.gen_range(0.0..100.0),
            dyr_cm_per_s: 0.0,
            dt_s: 0.1,
            applied_steps: rng.gen_range(-1_000_000..1_000_000),
        };
        let mut b = [0u8; SensorSample::LEN];
        s.encode(&mut b);
        b.to_vec()
    }
}
