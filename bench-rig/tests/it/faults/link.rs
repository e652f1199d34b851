//! The link layer against a recording controller.

#[allow(unused_imports)]
use super::*;

/// Answers every sample with `u = seq`, and remembers what it was given.
#[derive(Default)]
struct Recorder {
    seqs: Vec<u64>,
    ys: Vec<f64>,
}

impl ControllerLink for Recorder {
    fn exchange(&mut self, f: &SensorFrame<'_>, _dt: Seconds) -> Result<CommandFrame, LinkError> {
        self.seqs.push(f.seq);
        self.ys.push(f.y_cm);
        Ok(CommandFrame {
            seq_echo: f.seq,
            output: ControlOutput {
                u: Steps(f.seq as i64),
                u_unlimited: f.seq as f64,
                saturated: false,
                sample_valid: f.y_cm.is_finite(),
                f_hat_cm_per_s: 0.0,
                dy_hat_cm_per_s: 0.0,
            },
        })
    }
}

const N: u64 = 20_000;

fn fault(kind: FaultKind, dir: Direction, start_k: u64, end_k: u64) -> Fault {
    Fault {
        index: 0,
        kind,
        target: Target::Link(dir),
        start_k,
        end_k,
        start_s: start_k as f64 * 0.1,
        end_s: end_k as f64 * 0.1,
    }
}

/// Runs `N` periods through the layer; y = 30 + k / 1000 cm. Returns the layer and the command
/// the plant applied each period.
fn drive(faults: &[Fault], range: (f64, f64)) -> (FaultyController<Recorder>, Vec<CommandFrame>) {
    let mut l = FaultyController::new(Recorder::default(), faults, 7, 1, range);
    let mut applied = Vec::new();
    for k in 0..N {
        let y = 30.0 + k as f64 / 1000.0;
        let sensors = [y];
        let frame = SensorFrame {
            seq: k,
            t: Seconds(k as f64 * 0.1),
            y_cm: y,
            reference: RefSample {
                y_cm: 30.0,
                dy_cm_per_s: 0.0,
            },
            sensors: &sensors,
            reset: (k == 0).then_some(Steps(0)),
            final_sample: k + 1 == N,
        };
        applied.push(l.exchange(&frame, Seconds(0.1)).unwrap());
    }
    (l, applied)
}

fn strictly_increasing(v: &[u64]) -> bool {
    v.windows(2).all(|w| w[0] < w[1])
}

/// |x - p n| within 5 binomial standard deviations.

#[test]
fn drop_rate_p_drops_about_p_of_the_samples() {
    let p = 0.3;
    let f = fault(
        FaultKind::Drop { probability: p },
        Direction::PlantToController,
        1,
        N - 1,
    );
    let (l, _) = drive(&[f], (f64::NEG_INFINITY, f64::INFINITY));
    let lost = l.counters.samples_lost;
    assert!(near_binomial(lost, N - 2, p), "lost {lost} of {}", N - 2);
    assert_eq!(l.inner().seqs.len() as u64, N - lost);
    assert_eq!(l.counters.held_periods, lost);
}

#[test]
fn command_drop_holds_the_last_applied_command() {
    let p = 0.5;
    let f = fault(
        FaultKind::Drop { probability: p },
        Direction::ControllerToPlant,
        1,
        N - 1,
    );
    let (l, applied) = drive(&[f], (f64::NEG_INFINITY, f64::INFINITY));
    assert!(near_binomial(l.counters.commands_lost, N - 2, p));
    // The controller saw every sample; the plant held where a command was lost.
    assert_eq!(l.inner().seqs.len() as u64, N);
    for (k, c) in applied.iter().enumerate() {
        assert!(c.seq_echo <= k as u64);
        if k > 0 && c.seq_echo != k as u64 {
            assert_eq!(c.seq_echo, applied[k - 1].seq_echo, "period {k}");
        }
    }
}

#[test]
fn delay_of_d_periods_applies_the_answer_to_sample_k_minus_d() {
    let d = 5;
    let f = fault(
        FaultKind::Delay { periods: d },
        Direction::PlantToController,
        1000,
        2000,
    );
    let (l, applied) = drive(&[f], (f64::NEG_INFINITY, f64::INFINITY));
    for k in 1000 + d..2000 {
        assert_eq!(applied[k as usize].seq_echo, k - d, "period {k}");
    }
    for k in 0..1000 {
        assert_eq!(applied[k as usize].seq_echo, k);
    }
    // The onset leaves d periods without a sample (held); at the end the oldest frame still in
    // flight arrives with the first on-time one (both taken, in order), the other d - 1 arrive
    // after newer ones and are rejected.
    assert!(strictly_increasing(&l.inner().seqs));
    assert_eq!(l.counters.held_periods, d);
    assert_eq!(l.counters.samples_rejected, d - 1);
}

#[test]
fn jitter_and_reordering_never_hand_the_controller_an_older_sample() {
    for kind in [
        FaultKind::Jitter { max_periods: 4 },
        FaultKind::Reorder { probability: 0.2 },
    ] {
        for dir in [Direction::PlantToController, Direction::ControllerToPlant] {
            let (l, applied) = drive(
                &[fault(kind, dir, 1, N - 1)],
                (f64::NEG_INFINITY, f64::INFINITY),
            );
            assert!(strictly_increasing(&l.inner().seqs), "{kind:?} {dir:?}");
            let echoes: Vec<u64> = applied.iter().map(|c| c.seq_echo).collect();
            assert!(echoes.windows(2).all(|w| w[0] <= w[1]), "{kind:?} {dir:?}");
            let rejected = l.counters.samples_rejected + l.counters.commands_rejected;
            assert!(rejected > 100, "{kind:?} {dir:?}: {rejected} rejected");
        }
    }
}

#[test]
fn duplicates_and_stale_frames_are_rejected_by_sequence_number() {
    let p = 0.25;
    for kind in [
        FaultKind::Duplicate { probability: p },
        FaultKind::Stale {
            probability: p,
            age_periods: 10,
        },
    ] {
        for dir in [Direction::PlantToController, Direction::ControllerToPlant] {
            let (l, _) = drive(
                &[fault(kind, dir, 100, N - 1)],
                (f64::NEG_INFINITY, f64::INFINITY),
            );
            let rejected = l.counters.samples_rejected + l.counters.commands_rejected;
            assert!(
                near_binomial(rejected, N - 101, p),
                "{kind:?} {dir:?}: {rejected}"
            );
            assert!(strictly_increasing(&l.inner().seqs), "{kind:?} {dir:?}");
        }
    }
}

#[test]
fn frozen_samples_keep_their_payload_while_the_sequence_counts_up() {
    let f = fault(FaultKind::Frozen, Direction::PlantToController, 500, 800);
    let (l, _) = drive(&[f], (f64::NEG_INFINITY, f64::INFINITY));
    let r = l.inner();
    assert!(strictly_increasing(&r.seqs));
    let frozen = &r.ys[500..800];
    assert!(frozen.iter().all(|y| *y == frozen[0]), "{:?}", &frozen[..3]);
    assert_eq!(frozen[0], 30.5);
    assert_ne!(r.ys[800], frozen[0]);
    // The command direction: the applied command stays what it was when the fault began.
    let f = fault(FaultKind::Frozen, Direction::ControllerToPlant, 500, 800);
    let (_, applied) = drive(&[f], (f64::NEG_INFINITY, f64::INFINITY));
    assert!(applied[500..800].iter().all(|c| c.output.u == Steps(500)));
    assert_eq!(applied[800].output.u, Steps(800));
}

#[test]
fn an_implausible_reading_reaches_the_controller_as_nan() {
    // y runs from 30 to 50 cm; everything above 40 cm is implausible here.
    let (l, _) = drive(&[], (0.0, 40.0));
    let r = l.inner();
    let bad = r.ys.iter().filter(|y| y.is_nan()).count() as u64;
    assert_eq!(bad, N - 10_001);
    assert_eq!(l.counters.samples_implausible, bad);
}

#[test]
fn the_link_layer_is_reproducible_and_seeded() {
    let f = fault(
        FaultKind::Drop { probability: 0.3 },
        Direction::PlantToController,
        1,
        N - 1,
    );
    let (a, _) = drive(std::slice::from_ref(&f), (f64::NEG_INFINITY, f64::INFINITY));
    let (b, _) = drive(&[f], (f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!(a.inner().seqs, b.inner().seqs);
}
