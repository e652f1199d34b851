//! The actuator layer against an ideal drive (the rotor is wherever it was last sent).

#[allow(unused_imports)]
use super::*;

#[derive(Default)]
struct IdealDrive {
    rotor: i64,
    sent: Vec<i64>,
}

impl bench_rig::transport::PlantLink for IdealDrive {
    fn sense(&mut self, out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 33.0);
    }
    fn truth(&mut self, out: &mut [f64]) {
        out[0] = self.rotor as f64;
    }
    fn apply(&mut self, target: Steps, _dt: Seconds) -> plant_emulator::StepReport {
        self.rotor = target.0;
        self.sent.push(target.0);
        plant_emulator::StepReport {
            health: plant_emulator::Health::Ok,
            at_end_stop: false,
        }
    }
}

/// Commands 1000 + 7 k steps for 400 periods through the layer; returns what the drive got.
fn actuate(kind: FaultKind, start_k: u64, end_k: u64) -> (Vec<i64>, i64) {
    use bench_rig::transport::PlantLink;
    let f = Fault {
        index: 0,
        kind,
        target: Target::Drive,
        start_k,
        end_k,
        start_s: 0.0,
        end_s: 0.0,
    };
    let mut p = bench_rig::faults::FaultyPlant::new(IdealDrive::default(), &[f], 1, 1, Some(0));
    for k in 0..400u64 {
        p.begin_period(k);
        let mut s = [0.0];
        p.sense(&mut s);
        p.apply(Steps(1000 + 7 * k as i64), Seconds(0.1));
    }
    let lost = p.counters.lost_steps;
    (p.inner().sent.clone(), lost)
}

#[test]
fn stall_and_missed_steps_lose_steps_for_good_on_an_ideal_drive() {
    let cmd = |k: usize| 1000 + 7 * k as i64;
    let (sent, lost) = actuate(FaultKind::Stall, 100, 200);
    assert!(sent[..100].iter().enumerate().all(|(k, s)| *s == cmd(k)));
    assert!(
        sent[100..200].iter().all(|s| *s == cmd(99)),
        "the rotor stops where it was"
    );
    assert_eq!(lost, cmd(199) - cmd(99));
    assert!(sent[200..]
        .iter()
        .enumerate()
        .all(|(i, s)| *s == cmd(200 + i) - lost));
    let (sent, lost) = actuate(
        FaultKind::MissedSteps {
            steps_per_period: 3,
        },
        100,
        200,
    );
    assert_eq!(lost, 3 * 100);
    assert_eq!(sent[150], cmd(150) - 3 * 51);
    assert!(sent[200..]
        .iter()
        .enumerate()
        .all(|(i, s)| *s == cmd(200 + i) - 300));
    let (sent, _) = actuate(FaultKind::EndStop { steps: 2000 }, 50, 300);
    assert!(sent[50..300].iter().all(|s| *s <= 2000));
    assert_eq!(sent[299], 2000);
    assert_eq!(sent[300], cmd(300));
}
