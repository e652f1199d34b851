//! Issue 6, "who may talk to the bench" on a lab network (docs/lab-network.md): Zenoh's TLS
//! transport with mutual authentication and the router's access control from
//! `hil::config::tls_lab`, with certificates this test makes itself (a lab CA; plant,
//! controller, bench and intruder certificates; a rogue CA). Everything on tls/127.0.0.1.
//!
//! Needs the `tls` feature: `cargo test --release -p hil --features tls --test tls_acl --
//! --test-threads=1` (CI runs the labs one at a time, see .ci/run).
#![cfg(feature = "tls")]

use hil::config::{tls_lab, LabSubjects, Role, TlsFiles};
use hil::Keys;
use rcgen::{BasicConstraints, CertificateParams, DnType, IsCa, KeyPair, SanType};
use std::net::{IpAddr, Ipv4Addr};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use zenoh::handlers::FifoChannel;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

struct Ca {
    cert: rcgen::Certificate,
    key: KeyPair,
}

fn ca(name: &str) -> Ca {
    let mut p = CertificateParams::new(Vec::<String>::new()).unwrap();
    p.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    p.distinguished_name.push(DnType::CommonName, name);
    let key = KeyPair::generate().unwrap();
    let cert = p.self_signed(&key).unwrap();
    Ca { cert, key }
}

/// Writes `<dir>/<file>.{crt,key}` for common name `cn`, signed by `by`; returns the files.
fn issue(dir: &Path, file: &str, cn: &str, by: &Ca, lab_ca: &Path) -> TlsFiles {
    let mut p = CertificateParams::new(vec!["localhost".to_string()]).unwrap();
    p.subject_alt_names
        .push(SanType::IpAddress(IpAddr::V4(Ipv4Addr::LOCALHOST)));
    p.distinguished_name.push(DnType::CommonName, cn);
    let key = KeyPair::generate().unwrap();
    let cert = p.signed_by(&key, &by.cert, &by.key).unwrap();
    let (c, k) = (
        dir.join(format!("{file}.crt")),
        dir.join(format!("{file}.key")),
    );
    std::fs::write(&c, cert.pem()).unwrap();
    std::fs::write(&k, key.serialize_pem()).unwrap();
    TlsFiles {
        root_ca: lab_ca.to_path_buf(),
        certificate: c,
        private_key: k,
    }
}

struct Lab {
    dir: PathBuf,
    router: TlsFiles,
    plant: TlsFiles,
    controller: TlsFiles,
    bench: TlsFiles,
    intruder: TlsFiles,
    rogue_controller: TlsFiles,
}

fn lab(tag: &str) -> Lab {
    let dir = std::env::temp_dir().join(format!("hil-tls-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let lab_ca = ca("tidebench test lab CA");
    let ca_file = dir.join("ca.crt");
    std::fs::write(&ca_file, lab_ca.cert.pem()).unwrap();
    let rogue = ca("rogue CA");
    Lab {
        router: issue(&dir, "router", "router", &lab_ca, &ca_file),
        plant: issue(&dir, "plant", "plant", &lab_ca, &ca_file),
        controller: issue(&dir, "controller", "controller", &lab_ca, &ca_file),
        bench: issue(&dir, "bench", "bench", &lab_ca, &ca_file),
        intruder: issue(&dir, "intruder", "intruder", &lab_ca, &ca_file),
        // The controller's name, but not signed by the lab's CA.
        rogue_controller: issue(&dir, "rogue", "controller", &rogue, &ca_file),
        dir,
    }
}

fn subjects() -> LabSubjects {
    LabSubjects {
        controller: "controller".into(),
        plant: "plant".into(),
        bench: "bench".into(),
    }
}

fn client(port: u16, files: &TlsFiles) -> Result<zenoh::Session, hil::HilError> {
    hil::open(tls_lab(Role::Connect, port, files, None)?)
}

/// Drains `sub` until `until` says stop or `timeout` passes; returns the payloads seen.
fn drain(
    sub: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    timeout: Duration,
    until: impl Fn(&[u8]) -> bool,
) -> Vec<Vec<u8>> {
    let deadline = Instant::now() + timeout;
    let mut seen = Vec::new();
    while let Ok(Some(s)) = sub.recv_deadline(deadline) {
        let b = s.payload().to_bytes().into_owned();
        let stop = until(&b);
        seen.push(b);
        if stop {
            break;
        }
    }
    seen
}

#[test]
fn only_the_controller_may_command_and_only_the_plant_may_send_samples() {
    let lab = lab("acl");
    let keys = Keys::new("lab/rig1");
    let port = hil::free_loopback_port().unwrap();
    let who = subjects();
    let router =
        hil::open(tls_lab(Role::Listen, port, &lab.router, Some((&keys.prefix, &who))).unwrap())
            .expect("router over TLS");
    let plant = client(port, &lab.plant).expect("plant connects");
    let controller = client(port, &lab.controller).expect("controller connects");
    let intruder = client(port, &lab.intruder).expect("a lab-signed intruder still connects");

    let commands_at_plant = plant
        .declare_subscriber(keys.command.clone())
        .with(FifoChannel::new(4096))
        .wait()
        .unwrap();
    let samples_at_controller = controller
        .declare_subscriber(keys.sample.clone())
        .with(FifoChannel::new(4096))
        .wait()
        .unwrap();
    // Blocking congestion control on every publisher: a full queue waits instead of dropping,
    // so a count that comes short is the router's refusal, not a queue's.
    let publisher = |s: &zenoh::Session, k: &str| {
        s.declare_publisher(k.to_string())
            .congestion_control(CongestionControl::Block)
            .wait()
            .unwrap()
    };
    let cmd_ctrl = publisher(&controller, &keys.command);
    let smp_plant = publisher(&plant, &keys.sample);
    let cmd_intruder = publisher(&intruder, &keys.command);
    let smp_intruder = publisher(&intruder, &keys.sample);
    // The plant's certificate is a known subject, but not the controller's: no commands. (A
    // second session: a session's own puts reach its own subscribers without the router.)
    let plant2 = client(port, &lab.plant).expect("a second plant session connects");
    let cmd_plant = publisher(&plant2, &keys.command);

    // Bounded wait until the controller's commands and the plant's samples flow.
    let deadline = Instant::now() + Duration::from_secs(20);
    let (mut cmd_ok, mut smp_ok) = (false, false);
    while !(cmd_ok && smp_ok) {
        assert!(
            Instant::now() < deadline,
            "the allowed paths never opened (commands {cmd_ok}, samples {smp_ok})"
        );
        cmd_ctrl.put(&b"hello"[..]).wait().unwrap();
        smp_plant.put(&b"hello"[..]).wait().unwrap();
        std::thread::sleep(Duration::from_millis(50));
        while let Ok(Some(_)) = commands_at_plant.try_recv() {
            cmd_ok = true;
        }
        while let Ok(Some(_)) = samples_at_controller.try_recv() {
            smp_ok = true;
        }
    }

    let n = 200;
    for i in 0..n {
        cmd_intruder.put(format!("intruder {i}")).wait().unwrap();
        smp_intruder.put(format!("intruder {i}")).wait().unwrap();
        cmd_plant.put(format!("plant {i}")).wait().unwrap();
        if i % 20 == 0 {
            cmd_ctrl.put(format!("controller {i}")).wait().unwrap();
            smp_plant.put(format!("plant {i}")).wait().unwrap();
        }
    }
    // The senders' last words: once these arrive, everything sent before them has too (and
    // a little more time for any other session's stragglers).
    cmd_ctrl.put(&b"end"[..]).wait().unwrap();
    smp_plant.put(&b"end"[..]).wait().unwrap();
    let t = Duration::from_secs(10);
    let mut at_plant = drain(&commands_at_plant, t, |b| b == b"end");
    let mut at_controller = drain(&samples_at_controller, t, |b| b == b"end");
    at_plant.extend(drain(
        &commands_at_plant,
        Duration::from_millis(500),
        |_| false,
    ));
    at_controller.extend(drain(
        &samples_at_controller,
        Duration::from_millis(500),
        |_| false,
    ));
    let text = |v: &[Vec<u8>]| -> Vec<String> {
        v.iter()
            .map(|b| String::from_utf8_lossy(b).into_owned())
            .collect()
    };
    let (at_plant, at_controller) = (text(&at_plant), text(&at_controller));
    eprintln!(
        "commands at the plant: {} (controller's), samples at the controller: {} (plant's); \
         sent by the intruder: {n} commands and {n} samples, by the plant: {n} commands",
        at_plant.len(),
        at_controller.len()
    );
    if !at_plant.iter().any(|s| s == "end") {
        // Say what state the path is in, for the log: is the plant still linked, and do
        // the controller's commands reach it again?
        let routers = plant.info().routers_zid().wait().count();
        let mut reopened = false;
        let until = Instant::now() + Duration::from_secs(5);
        while !reopened && Instant::now() < until {
            cmd_ctrl.put(&b"probe"[..]).wait().unwrap();
            reopened = !drain(&commands_at_plant, Duration::from_millis(100), |_| true).is_empty();
        }
        panic!(
            "the controller's end command never reached the plant (routers linked to the \
             plant's session: {routers}; commands reach it again within 5 s: {reopened}); \
             received: {at_plant:?}"
        );
    }
    assert!(
        at_controller.iter().any(|s| s == "end"),
        "{at_controller:?}"
    );
    assert_eq!(
        at_plant
            .iter()
            .filter(|s| s.starts_with("controller "))
            .count(),
        10,
        "{at_plant:?}"
    );
    assert!(
        at_plant
            .iter()
            .all(|s| s.starts_with("controller ") || s == "end" || s == "hello"),
        "a command from someone other than the controller reached the plant: {at_plant:?}"
    );
    assert!(
        at_controller
            .iter()
            .all(|s| s.starts_with("plant ") || s == "end" || s == "hello"),
        "a sample from someone other than the plant reached the controller: {at_controller:?}"
    );
    drop((intruder, controller, plant2, plant, router));
    let _ = std::fs::remove_dir_all(&lab.dir);
}

/// A frame on the record key as a forger writes it: the run "completed" (an end record) or a
/// row-tagged frame, each naming who sent it and its number.
fn record_frame(end: bool, who: &str, i: u64) -> Vec<u8> {
    use bench_rig::transport::record;
    let json = serde_json::json!({"outcome": {"status": "completed"}, "rows": i, "who": who});
    if end {
        record::encode_end(&json.to_string())
    } else {
        let mut b = vec![record::ROW, record::VERSION];
        b.extend_from_slice(format!("{who} {i}").as_bytes());
        b
    }
}

#[test]
fn only_the_plant_may_write_the_record() {
    use hil::auth::{record_attachment, Identity, Role as IdRole, RunNonce, PLANT_NAME};
    let lab = lab("record");
    let keys = Keys::new("lab/rig3");
    let port = hil::free_loopback_port().unwrap();
    let who = subjects();
    let router =
        hil::open(tls_lab(Role::Listen, port, &lab.router, Some((&keys.prefix, &who))).unwrap())
            .expect("router over TLS");
    let bench = client(port, &lab.bench).expect("bench connects");
    let plant = client(port, &lab.plant).expect("plant connects");
    let forgers = [
        (
            "intruder",
            client(port, &lab.intruder).expect("intruder connects"),
        ),
        (
            "controller",
            client(port, &lab.controller).expect("controller connects"),
        ),
        // A second bench session: a session's own puts reach its own subscribers unrouted.
        (
            "bench",
            client(port, &lab.bench).expect("a second bench session connects"),
        ),
    ];
    let at_bench = bench
        .declare_subscriber(keys.record.clone())
        .with(FifoChannel::new(4096))
        .wait()
        .unwrap();
    // Every forgery carries the run's own attachment, as a loopback listener would copy it:
    // the router refuses them for the certificate, not the attachment.
    let theirs = record_attachment(
        &Identity::new(IdRole::Plant, PLANT_NAME).unwrap(),
        RunNonce(0x0123_4567_89ab_cdef),
    );
    let put = |s: &zenoh::Session, b: Vec<u8>| {
        s.put(keys.record.clone(), b)
            .attachment(&theirs[..])
            .wait()
            .unwrap()
    };
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut open = false;
    while !open {
        assert!(
            Instant::now() < deadline,
            "the plant's records never arrived"
        );
        put(&plant, b"hello".to_vec());
        std::thread::sleep(Duration::from_millis(50));
        while let Ok(Some(_)) = at_bench.try_recv() {
            open = true;
        }
    }
    let n = 100;
    for i in 0..n {
        for (name, s) in &forgers {
            put(s, record_frame(false, name, i));
            put(s, record_frame(true, name, i));
        }
        if i % 10 == 0 {
            put(&plant, record_frame(false, "plant", i));
        }
    }
    put(&plant, record_frame(true, "plant", n));
    let mut seen = drain(&at_bench, Duration::from_secs(10), |b| {
        b.first() == Some(&bench_rig::transport::record::END)
    });
    seen.extend(drain(&at_bench, Duration::from_millis(500), |_| false));
    let text: Vec<String> = seen
        .iter()
        .map(|b| String::from_utf8_lossy(b).into_owned())
        .collect();
    eprintln!(
        "record frames at the bench: {} (the plant's 10 rows and its end); put by the intruder, \
         the controller and a bench session: {} each, rows and end records",
        text.len(),
        2 * n
    );
    assert!(
        text.iter().any(|t| t.contains("\"who\":\"plant\"")),
        "the plant's end record did not arrive: {text:?}"
    );
    assert_eq!(
        text.iter().filter(|t| t.contains("plant ")).count(),
        10,
        "{text:?}"
    );
    for (name, _) in &forgers {
        let through: Vec<&String> = text.iter().filter(|t| t.contains(name)).collect();
        assert!(
            through.is_empty(),
            "{} record frames from the {name}'s certificate reached the bench, the first: {:?}",
            through.len(),
            &through[..through.len().min(3)]
        );
    }
    drop((forgers, plant, bench, router));
    let _ = std::fs::remove_dir_all(&lab.dir);
}

#[test]
fn without_a_certificate_from_the_lab_ca_no_session_connects() {
    let lab = lab("rogue");
    let port = hil::free_loopback_port().unwrap();
    let keys = Keys::new("lab/rig2");
    let who = subjects();
    let _router =
        hil::open(tls_lab(Role::Listen, port, &lab.router, Some((&keys.prefix, &who))).unwrap())
            .expect("router over TLS");
    assert!(hil::wait_for_port(port, Duration::from_secs(10)));
    // The controller's common name under a rogue CA.
    let rogue = client(port, &lab.rogue_controller);
    assert!(rogue.is_err(), "a certificate from a rogue CA connected");
    // Plain TCP to the TLS port.
    let plain = hil::open(hil::config::loopback(Role::Connect, port).unwrap());
    assert!(plain.is_err(), "plain tcp connected to the TLS router");
    // The lab's own controller still connects (the refusals above are about the certificates).
    assert!(client(port, &lab.controller).is_ok());
    let _ = std::fs::remove_dir_all(&lab.dir);
}

#[test]
fn the_lab_configuration_stays_on_loopback_with_scouting_off() {
    let lab = lab("cfg");
    for role in [Role::Listen, Role::Connect] {
        let json = hil::config::tls_lab_json5(role, 7448, &lab.router, Some(("p", &subjects())));
        let c = tls_lab(role, 7448, &lab.router, Some(("p", &subjects()))).unwrap();
        let get = |k: &str| -> serde_json::Value {
            serde_json::from_str(&c.get_json(k).unwrap()).unwrap()
        };
        assert_eq!(get("scouting/multicast/enabled"), serde_json::json!(false));
        assert_eq!(get("scouting/gossip/enabled"), serde_json::json!(false));
        let eps = format!("{}{}", get("listen/endpoints"), get("connect/endpoints"));
        assert!(eps.contains("tls/127.0.0.1:7448"), "{eps}");
        assert!(!eps.contains("tcp/"), "{eps}");
        assert_eq!(
            get("transport/link/tls/enable_mtls"),
            serde_json::json!(true)
        );
        if role == Role::Listen {
            assert_eq!(get("access_control/enabled"), serde_json::json!(true));
            assert_eq!(
                get("access_control/default_permission"),
                serde_json::json!("deny")
            );
        }
        assert!(json.contains("tls/127.0.0.1:7448"));
    }
    let _ = std::fs::remove_dir_all(&lab.dir);
}
