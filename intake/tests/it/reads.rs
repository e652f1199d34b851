//! The caps hold on real files and on a device without a size; progress comes at its interval.

use intake::{Cap, Progress, MODEL, PROGRESS_EVERY_BYTES, RECORDING};
use std::io::ErrorKind;

const SMALL: Cap = Cap {
    what: "test file",
    name: "SMALL",
    max_bytes: 1000,
};

#[test]
fn a_file_beyond_its_cap_is_refused_naming_its_size_and_the_cap_and_one_at_the_cap_is_read() {
    let d = testkit::tmp("intake-cap");
    let at = d.join("at.txt");
    let over = d.join("over.txt");
    std::fs::write(&at, vec![b'a'; 1000]).unwrap();
    std::fs::write(&over, vec![b'a'; 1001]).unwrap();
    assert_eq!(intake::read_to_string(&at, SMALL).unwrap().len(), 1000);
    let e = intake::read_to_string(&over, SMALL).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::FileTooLarge);
    let msg = e.to_string();
    assert!(
        msg.contains("1001 bytes, more than the 1000 bytes a test file may have (SMALL)"),
        "{msg}"
    );
}

#[test]
fn dev_zero_is_refused_at_the_model_cap_with_memory_bounded_by_it() {
    let zero = std::path::Path::new("/dev/zero");
    if !zero.exists() {
        return testkit::require("/dev/zero", "this system has none");
    }
    // the instrument: a read of a file of the cap's size shows at least that much at its peak
    let d = testkit::tmp("intake-zero");
    let f = d.join("model.toml");
    std::fs::write(&f, vec![b'#'; MODEL.max_bytes as usize]).unwrap();
    let peak_ok = testkit::alloc::peak_bytes_during(|| {
        intake::read(&f, MODEL).unwrap();
    });
    assert!(peak_ok as u64 >= MODEL.max_bytes, "peak {peak_ok}");
    let mut result = None;
    let peak = testkit::alloc::peak_bytes_during(|| result = Some(intake::read(zero, MODEL)));
    let e = result.unwrap().unwrap_err();
    assert_eq!(e.kind(), ErrorKind::FileTooLarge);
    assert!(
        e.to_string()
            .contains("more than the 1048576 bytes a model file may have (intake::MODEL"),
        "{e}"
    );
    assert!(
        (peak as u64) < 3 * MODEL.max_bytes,
        "reading /dev/zero held {peak} bytes at its peak"
    );
}

#[test]
fn a_long_read_reports_its_progress_every_interval_and_at_its_end() {
    let d = testkit::tmp("intake-progress");
    let f = d.join("recording.csv");
    let n = 2 * PROGRESS_EVERY_BYTES + 12_345;
    std::fs::write(&f, vec![b'1'; n as usize]).unwrap();
    let mut seen: Vec<Progress> = Vec::new();
    let text = intake::read_to_string_with(&f, RECORDING, &mut |p| seen.push(p)).unwrap();
    assert_eq!(text.len() as u64, n);
    let done: Vec<u64> = seen.iter().map(|p| p.done_bytes).collect();
    assert_eq!(done, [PROGRESS_EVERY_BYTES, 2 * PROGRESS_EVERY_BYTES, n]);
    assert!(seen.iter().all(|p| p.total_bytes == Some(n)));
    // a short read says nothing
    let small = d.join("small.csv");
    std::fs::write(&small, "t_s\n0\n").unwrap();
    let mut calls = 0;
    intake::read_with(&small, RECORDING, &mut |_| calls += 1).unwrap();
    assert_eq!(calls, 0);
}

#[test]
fn text_that_is_not_utf8_is_invalid_data_and_a_missing_file_is_not_found() {
    let d = testkit::tmp("intake-utf8");
    let f = d.join("bad.toml");
    std::fs::write(&f, [b'a', 0xff, b'b']).unwrap();
    let e = intake::read_to_string(&f, MODEL).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::InvalidData);
    assert!(e.to_string().contains("not UTF-8"), "{e}");
    let e = intake::read(&d.join("none.toml"), MODEL).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::NotFound);
}
