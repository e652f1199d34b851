//! The wire frames' contract: round trips, robustness against arbitrary bytes, the exact errors,
//! golden byte vectors, and agreement between docs/wire-format.md and the layout consts.

use crate::common::proptest_config;
use proptest::prelude::*;
use wire::frame::layout::{self, FieldSpec};
use wire::frame::{HEADER_LEN, MAX_LEN, STEPS_LIMIT};
use wire::{
    peek_kind, Command, DecodeError, Frame, Kind, SensorSample, Source, Status, WIRE_VERSION,
};

const FUZZ_CASES: u32 = 10_000;

// ---------------------------------------------------------------- strategies

fn finite() -> impl Strategy<Value = f64> {
    use proptest::num::f64::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO
}

fn bounded(limit: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -limit..=limit,
        1 => Just(limit),
        1 => Just(-limit),
        1 => Just(-0.0),
    ]
}

fn dt() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => 1e-9f64..=60.0,
        1 => Just(60.0),
        1 => Just(f64::from_bits(1)),
    ]
}

fn steps() -> impl Strategy<Value = i64> {
    prop_oneof![
        8 => -STEPS_LIMIT..=STEPS_LIMIT,
        1 => Just(STEPS_LIMIT),
        1 => Just(-STEPS_LIMIT),
    ]
}

fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        // NaN with any payload and sign: exponent all ones, mantissa non-zero.
        (any::<bool>(), 1u64..(1 << 52))
            .prop_map(|(neg, m)| f64::from_bits(((neg as u64) << 63) | (0x7ff << 52) | m)),
    ]
}

fn sample() -> impl Strategy<Value = SensorSample> {
    (
        (any::<[bool; 3]>(), any::<u64>(), finite(), any::<u64>()),
        (bounded(1000.0), bounded(1000.0), bounded(1000.0)),
        (bounded(1000.0), finite(), dt(), steps()),
    )
        .prop_map(
            |(([f, r, inv], seq, t_s, sent_ns), (y, sea, weir), (yr, dyr, dt_s, applied))| {
                SensorSample {
                    final_sample: f,
                    reset: r,
                    sample_invalid: inv,
                    seq,
                    t_s,
                    sent_ns,
                    y_cm: y,
                    sea_cm: sea,
                    weir_mm: weir,
                    yr_cm: yr,
                    dyr_cm_per_s: dyr,
                    dt_s,
                    applied_steps: applied,
                }
            },
        )
}

fn command() -> impl Strategy<Value = Command> {
    (
        any::<[bool; 3]>(),
        any::<[u64; 4]>(),
        steps(),
        (finite(), finite(), finite()),
    )
        .prop_map(
            |([s, v, h], [seq, ans, sent, echo], target, (u, f, dy))| Command {
                saturated: s,
                sample_valid: v,
                holding: h,
                seq,
                answers_seq: ans,
                sent_ns: sent,
                echo_sent_ns: echo,
                target_steps: target,
                u_unlimited_steps: u,
                f_hat_cm_per_s: f,
                dy_hat_cm_per_s: dy,
            },
        )
}

fn source() -> impl Strategy<Value = Source> {
    prop_oneof![
        Just(Source::Plant),
        Just(Source::Controller),
        Just(Source::Bench)
    ]
}

fn status() -> impl Strategy<Value = Status> {
    (
        any::<[bool; 4]>(),
        source(),
        any::<[u64; 3]>(),
        any::<[u32; 4]>(),
    )
        .prop_map(
            |([w, s, p, f], source, [seq, sent, last], [mal, stale, late, gaps])| Status {
                watchdog_tripped: w,
                safe_state: s,
                peer_missing: p,
                fault_injected: f,
                source,
                seq,
                sent_ns: sent,
                last_seq_seen: last,
                malformed: mal,
                stale,
                late,
                gaps,
            },
        )
}

fn frame() -> impl Strategy<Value = Frame> {
    prop_oneof![
        sample().prop_map(Frame::Sample),
        command().prop_map(Frame::Command),
        status().prop_map(Frame::Status),
    ]
}

fn bytes_of(f: &Frame) -> Vec<u8> {
    let mut buf = [0u8; MAX_LEN];
    let n = f.encode(&mut buf);
    buf[..n].to_vec()
}

/// Arbitrary bytes, half of them with a valid version and kind so that the length and field
/// checks are reached too.
fn junk() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..200),
        (
            proptest::collection::vec(any::<u8>(), 2..200),
            1u8..=3,
            any::<bool>()
        )
            .prop_map(|(mut v, kind, exact)| {
                let kind_ = Kind::from_u8(kind).unwrap();
                if exact {
                    v.resize(kind_.frame_len(), 0);
                }
                v[0] = WIRE_VERSION;
                v[1] = kind;
                v
            }),
    ]
}

// ---------------------------------------------------------------- round trips

proptest! {
    #![proptest_config(proptest_config(FUZZ_CASES))]

    #[test]
    fn sample_round_trips(s in sample()) {
        prop_assert_eq!(s.validate(), Ok(()));
        let mut b = [0u8; SensorSample::LEN];
        s.encode(&mut b);
        prop_assert_eq!(peek_kind(&b), Ok(Kind::SensorSample));
        let d = SensorSample::decode(&b).unwrap();
        prop_assert_eq!(d, s);
        // Bit-exact, including -0.0 and subnormals.
        prop_assert_eq!(d.t_s.to_bits(), s.t_s.to_bits());
        prop_assert_eq!(d.dyr_cm_per_s.to_bits(), s.dyr_cm_per_s.to_bits());
        prop_assert_eq!(d.dt_s.to_bits(), s.dt_s.to_bits());
    }

    #[test]
    fn command_round_trips(c in command()) {
        prop_assert_eq!(c.validate(), Ok(()));
        let mut b = [0u8; Command::LEN];
        c.encode(&mut b);
        prop_assert_eq!(peek_kind(&b), Ok(Kind::Command));
        let d = Command::decode(&b).unwrap();
        prop_assert_eq!(d, c);
        prop_assert_eq!(d.u_unlimited_steps.to_bits(), c.u_unlimited_steps.to_bits());
    }

    #[test]
    fn status_round_trips(s in status()) {
        let mut b = [0u8; Status::LEN];
        s.encode(&mut b);
        prop_assert_eq!(&b[layout::status::RESERVED..layout::status::SEQ], &[0u8, 0, 0][..]);
        prop_assert_eq!(Status::decode(&b), Ok(s));
    }

    #[test]
    fn frame_enum_round_trips(f in frame()) {
        let b = bytes_of(&f);
        prop_assert_eq!(b.len(), f.kind().frame_len());
        prop_assert_eq!(Frame::decode(&b), Ok(f));
    }

    /// The encoding equals the fields' little-endian bytes concatenated in declaration order:
    /// computed here without the layout consts.
    #[test]
    fn encoding_is_the_concatenation_of_le_fields(s in sample(), c in command(), st in status()) {
        let fl = |bits: &[bool]| -> u16 {
            bits.iter().enumerate().map(|(i, &b)| (b as u16) << i).sum()
        };
        let cat = |parts: &[&[u8]]| -> Vec<u8> { parts.concat() };

        let mut b = [0u8; SensorSample::LEN];
        s.encode(&mut b);
        let expected = cat(&[
            &[1, 1],
            &fl(&[s.final_sample, s.reset, s.sample_invalid]).to_le_bytes(),
            &s.seq.to_le_bytes(),
            &s.t_s.to_le_bytes(),
            &s.sent_ns.to_le_bytes(),
            &s.y_cm.to_le_bytes(),
            &s.sea_cm.to_le_bytes(),
            &s.weir_mm.to_le_bytes(),
            &s.yr_cm.to_le_bytes(),
            &s.dyr_cm_per_s.to_le_bytes(),
            &s.dt_s.to_le_bytes(),
            &s.applied_steps.to_le_bytes(),
        ]);
        prop_assert_eq!(&b[..], &expected[..]);

        let mut b = [0u8; Command::LEN];
        c.encode(&mut b);
        let expected = cat(&[
            &[1, 2],
            &fl(&[c.saturated, c.sample_valid, c.holding]).to_le_bytes(),
            &c.seq.to_le_bytes(),
            &c.answers_seq.to_le_bytes(),
            &c.sent_ns.to_le_bytes(),
            &c.echo_sent_ns.to_le_bytes(),
            &c.target_steps.to_le_bytes(),
            &c.u_unlimited_steps.to_le_bytes(),
            &c.f_hat_cm_per_s.to_le_bytes(),
            &c.dy_hat_cm_per_s.to_le_bytes(),
        ]);
        prop_assert_eq!(&b[..], &expected[..]);

        let mut b = [0u8; Status::LEN];
        st.encode(&mut b);
        let src = match st.source { Source::Plant => 1u8, Source::Controller => 2, Source::Bench => 3 };
        let expected = cat(&[
            &[1, 3],
            &fl(&[st.watchdog_tripped, st.safe_state, st.peer_missing, st.fault_injected])
                .to_le_bytes(),
            &[src, 0, 0, 0],
            &st.seq.to_le_bytes(),
            &st.sent_ns.to_le_bytes(),
            &st.last_seq_seen.to_le_bytes(),
            &st.malformed.to_le_bytes(),
            &st.stale.to_le_bytes(),
            &st.late.to_le_bytes(),
            &st.gaps.to_le_bytes(),
        ]);
        prop_assert_eq!(&b[..], &expected[..]);
    }
}

// ---------------------------------------------------------------- arbitrary bytes

proptest! {
    #![proptest_config(proptest_config(FUZZ_CASES))]

    /// No decoder panics, and none accepts a slice of the wrong length or header.
    #[test]
    fn arbitrary_bytes_never_panic_nor_pass_with_a_wrong_length(b in junk()) {
        let header_ok = b.len() >= HEADER_LEN && b[0] == WIRE_VERSION;
        if let Ok(k) = peek_kind(&b) {
            prop_assert!(header_ok);
            prop_assert_eq!(k.code(), b[1]);
        }
        if SensorSample::decode(&b).is_ok() {
            prop_assert!(header_ok && b[1] == 1 && b.len() == SensorSample::LEN);
        }
        if Command::decode(&b).is_ok() {
            prop_assert!(header_ok && b[1] == 2 && b.len() == Command::LEN);
        }
        if Status::decode(&b).is_ok() {
            prop_assert!(header_ok && b[1] == 3 && b.len() == Status::LEN);
        }
        match Frame::decode(&b) {
            Ok(f) => {
                prop_assert_eq!(b.len(), f.kind().frame_len());
                // Whatever is accepted re-encodes to the same bytes up to unknown flag bits
                // and reserved bytes.
                let again = bytes_of(&f);
                let mut orig = b.clone();
                let known = match f {
                    Frame::Sample(_) => SensorSample::FLAGS_KNOWN,
                    Frame::Command(_) => Command::FLAGS_KNOWN,
                    Frame::Status(_) => Status::FLAGS_KNOWN,
                };
                let flags = u16::from_le_bytes([orig[2], orig[3]]) & known;
                orig[2..4].copy_from_slice(&flags.to_le_bytes());
                if let Frame::Status(_) = f {
                    orig[5..8].fill(0);
                }
                prop_assert_eq!(&again[..], &orig[..]);
            }
            Err(e) => {
                // Display never panics and says something.
                prop_assert!(!e.to_string().is_empty());
            }
        }
    }

    /// Any other version byte is reported as such, before anything else.
    #[test]
    fn wrong_version_is_reported(f in frame(), v in any::<u8>().prop_filter("not 1", |v| *v != 1)) {
        let mut b = bytes_of(&f);
        b[0] = v;
        let e = DecodeError::WrongVersion { got: v, expected: WIRE_VERSION };
        prop_assert_eq!(peek_kind(&b), Err(e));
        prop_assert_eq!(Frame::decode(&b), Err(e));
        prop_assert_eq!(SensorSample::decode(&b), Err(e));
        prop_assert_eq!(Command::decode(&b), Err(e));
        prop_assert_eq!(Status::decode(&b), Err(e));
    }

    /// Truncated or extended frames: TooShort below the header, WrongLength above it.
    #[test]
    fn truncation_and_extension_are_reported(f in frame(), cut in 0usize..MAX_LEN, extra in 1usize..32) {
        let b = bytes_of(&f);
        let kind = f.kind();
        let n = cut % b.len();
        let expected = if n < HEADER_LEN {
            DecodeError::TooShort { len: n, need: HEADER_LEN }
        } else {
            DecodeError::WrongLength { kind, len: n, expected: kind.frame_len() }
        };
        prop_assert_eq!(Frame::decode(&b[..n]), Err(expected));
        let mut long = b.clone();
        long.resize(b.len() + extra, 0);
        prop_assert_eq!(
            Frame::decode(&long),
            Err(DecodeError::WrongLength { kind, len: long.len(), expected: kind.frame_len() })
        );
    }

    /// A non-finite value in any f64 field is rejected and the error names that field.
    #[test]
    fn non_finite_floats_are_rejected_by_name(
        s in sample(), c in command(), bad in non_finite(), which in any::<prop::sample::Index>()
    ) {
        let mut b = [0u8; SensorSample::LEN];
        s.encode(&mut b);
        check_non_finite(&mut b, layout::sample::FIELDS, bad, which, |b| SensorSample::decode(b).map(drop))?;
        let mut b = [0u8; Command::LEN];
        c.encode(&mut b);
        check_non_finite(&mut b, layout::command::FIELDS, bad, which, |b| Command::decode(b).map(drop))?;
    }

    /// Unknown flag bits are ignored on decode and never written by encode.
    #[test]
    fn unknown_flag_bits_are_ignored(f in frame(), junk_bits in any::<u16>()) {
        let mut b = bytes_of(&f);
        let known = match f {
            Frame::Sample(_) => SensorSample::FLAGS_KNOWN,
            Frame::Command(_) => Command::FLAGS_KNOWN,
            Frame::Status(_) => Status::FLAGS_KNOWN,
        };
        let flags = u16::from_le_bytes([b[2], b[3]]);
        prop_assert_eq!(flags & !known, 0);
        b[2..4].copy_from_slice(&(flags | (junk_bits & !known)).to_le_bytes());
        prop_assert_eq!(Frame::decode(&b), Ok(f));
    }

    /// A measured value that is not finite goes out as 0.0 with `sample_invalid` set.
    #[test]
    fn non_finite_measurements_are_sent_as_invalid(s in sample(), bad in non_finite(), which in 0usize..3) {
        let mut s2 = s;
        match which {
            0 => s2.y_cm = bad,
            1 => s2.sea_cm = bad,
            _ => s2.weir_mm = bad,
        }
        prop_assert_eq!(s2.validate(), Ok(()));
        let mut b = [0u8; SensorSample::LEN];
        s2.encode(&mut b);
        let d = SensorSample::decode(&b).unwrap();
        prop_assert!(d.sample_invalid);
        let (sent, others) = match which {
            0 => (d.y_cm, [(d.sea_cm, s.sea_cm), (d.weir_mm, s.weir_mm)]),
            1 => (d.sea_cm, [(d.y_cm, s.y_cm), (d.weir_mm, s.weir_mm)]),
            _ => (d.weir_mm, [(d.y_cm, s.y_cm), (d.sea_cm, s.sea_cm)]),
        };
        prop_assert_eq!(sent.to_bits(), 0.0f64.to_bits());
        for (got, was) in others {
            prop_assert_eq!(got.to_bits(), was.to_bits());
        }
    }
}

fn check_non_finite(
    b: &mut [u8],
    fields: &[FieldSpec],
    bad: f64,
    which: prop::sample::Index,
    decode: impl Fn(&[u8]) -> Result<(), DecodeError>,
) -> Result<(), TestCaseError> {
    let floats: Vec<&FieldSpec> = fields.iter().filter(|f| f.ty == "f64").collect();
    let f = floats[which.index(floats.len())];
    b[f.offset..f.offset + 8].copy_from_slice(&bad.to_le_bytes());
    prop_assert_eq!(decode(b), Err(DecodeError::NonFinite { field: f.name }));
    Ok(())
}

// ---------------------------------------------------------------- fixed cases

fn a_sample() -> SensorSample {
    SensorSample {
        final_sample: false,
        reset: true,
        sample_invalid: false,
        seq: 255,
        t_s: 1.5,
        sent_ns: 0,
        y_cm: 33.5,
        sea_cm: -1.0,
        weir_mm: 2.0,
        yr_cm: 0.0,
        dyr_cm_per_s: -0.0,
        dt_s: 0.1,
        applied_steps: 2_000_000,
    }
}

fn a_command() -> Command {
    Command {
        saturated: true,
        sample_valid: true,
        holding: false,
        seq: 7,
        answers_seq: 6,
        sent_ns: 0x1122_3344_5566_7788,
        echo_sent_ns: 0,
        target_steps: -2,
        u_unlimited_steps: 1.0,
        f_hat_cm_per_s: -2.5,
        dy_hat_cm_per_s: 0.5,
    }
}

fn a_status() -> Status {
    Status {
        watchdog_tripped: true,
        safe_state: false,
        peer_missing: true,
        fault_injected: false,
        source: Source::Controller,
        seq: 0x0102_0304_0506_0708,
        sent_ns: 1_000_000_000,
        last_seq_seen: 41,
        malformed: 1,
        stale: 2,
        late: 0x0100_0000,
        gaps: 0xDEAD_BEEF,
    }
}

/// Golden vectors written out byte by byte (IEEE-754 patterns: 1.5 = 0x3FF8..., 33.5 =
/// 0x4040C0..., -1.0 = 0xBFF0..., 2.0 = 0x4000..., -0.0 = 0x8000..., 0.1 = 0x3FB999999999999A,
/// 1.0 = 0x3FF0..., -2.5 = 0xC004..., 0.5 = 0x3FE0...).
#[rustfmt::skip]
const GOLDEN_SAMPLE: [u8; 84] = [
    0x01, 0x01, 0x02, 0x00,                         // v1, SensorSample, flags = reset
    0xFF, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // seq = 255
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF8, 0x3F, // t_s = 1.5
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // sent_ns = 0
    0x00, 0x00, 0x00, 0x00, 0x00, 0xC0, 0x40, 0x40, // y_cm = 33.5
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0xBF, // sea_cm = -1.0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x40, // weir_mm = 2.0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // yr_cm = 0.0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, // dyr_cm_per_s = -0.0
    0x9A, 0x99, 0x99, 0x99, 0x99, 0x99, 0xB9, 0x3F, // dt_s = 0.1
    0x80, 0x84, 0x1E, 0x00, 0x00, 0x00, 0x00, 0x00, // applied_steps = 2 000 000
];

#[rustfmt::skip]
const GOLDEN_COMMAND: [u8; 68] = [
    0x01, 0x02, 0x03, 0x00,                         // v1, Command, saturated | sample_valid
    0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // seq = 7
    0x06, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // answers_seq = 6
    0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11, // sent_ns
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // echo_sent_ns = 0
    0xFE, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, // target_steps = -2
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0x3F, // u_unlimited_steps = 1.0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0xC0, // f_hat_cm_per_s = -2.5
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xE0, 0x3F, // dy_hat_cm_per_s = 0.5
];

#[rustfmt::skip]
const GOLDEN_STATUS: [u8; 48] = [
    0x01, 0x03, 0x05, 0x00,                         // v1, Status, watchdog | peer_missing
    0x02, 0x00, 0x00, 0x00,                         // source = controller, reserved
    0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01, // seq
    0x00, 0xCA, 0x9A, 0x3B, 0x00, 0x00, 0x00, 0x00, // sent_ns = 1e9
    0x29, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // last_seq_seen = 41
    0x01, 0x00, 0x00, 0x00,                         // malformed = 1
    0x02, 0x00, 0x00, 0x00,                         // stale = 2
    0x00, 0x00, 0x00, 0x01,                         // late = 2^24
    0xEF, 0xBE, 0xAD, 0xDE,                         // gaps = 0xDEADBEEF
];

#[test]
fn golden_vectors() {
    assert_eq!(SensorSample::LEN, 84);
    assert_eq!(Command::LEN, 68);
    assert_eq!(Status::LEN, 48);
    assert_eq!(MAX_LEN, 84);

    let mut b = [0u8; SensorSample::LEN];
    a_sample().encode(&mut b);
    assert_eq!(b, GOLDEN_SAMPLE);
    let d = SensorSample::decode(&GOLDEN_SAMPLE).unwrap();
    assert_eq!(d, a_sample());
    assert!(d.dyr_cm_per_s.is_sign_negative());

    let mut b = [0u8; Command::LEN];
    a_command().encode(&mut b);
    assert_eq!(b, GOLDEN_COMMAND);
    assert_eq!(Command::decode(&GOLDEN_COMMAND), Ok(a_command()));

    let mut b = [0u8; Status::LEN];
    a_status().encode(&mut b);
    assert_eq!(b, GOLDEN_STATUS);
    assert_eq!(Status::decode(&GOLDEN_STATUS), Ok(a_status()));
}

#[test]
fn reserved_status_bytes_are_ignored() {
    let mut b = GOLDEN_STATUS;
    b[5..8].copy_from_slice(&[0xAA, 0xBB, 0xCC]);
    assert_eq!(Status::decode(&b), Ok(a_status()));
}

#[test]
fn peek_kind_and_wrong_kind() {
    assert_eq!(peek_kind(&GOLDEN_SAMPLE), Ok(Kind::SensorSample));
    assert_eq!(peek_kind(&GOLDEN_COMMAND), Ok(Kind::Command));
    assert_eq!(peek_kind(&GOLDEN_STATUS), Ok(Kind::Status));
    // Only the header matters to peek_kind.
    assert_eq!(peek_kind(&GOLDEN_COMMAND[..4]), Ok(Kind::Command));
    assert_eq!(
        peek_kind(&[1, 1, 0]),
        Err(DecodeError::TooShort { len: 3, need: 4 })
    );
    for code in [0u8, 4, 255] {
        assert_eq!(
            peek_kind(&[1, code, 0, 0]),
            Err(DecodeError::UnknownKind(code))
        );
        assert_eq!(
            Frame::decode(&[1, code, 0, 0]),
            Err(DecodeError::UnknownKind(code))
        );
    }
    assert_eq!(
        Command::decode(&GOLDEN_SAMPLE),
        Err(DecodeError::WrongKind {
            got: Kind::SensorSample,
            expected: Kind::Command
        })
    );
    assert_eq!(
        SensorSample::decode(&GOLDEN_STATUS),
        Err(DecodeError::WrongKind {
            got: Kind::Status,
            expected: Kind::SensorSample
        })
    );
    assert_eq!(
        Status::decode(&GOLDEN_COMMAND),
        Err(DecodeError::WrongKind {
            got: Kind::Command,
            expected: Kind::Status
        })
    );
    // A frame of another kind is WrongKind even when its length is not ours.
    assert_eq!(
        Status::decode(&GOLDEN_SAMPLE[..10]),
        Err(DecodeError::WrongKind {
            got: Kind::SensorSample,
            expected: Kind::Status
        })
    );
}

fn sample_err(edit: impl FnOnce(&mut SensorSample)) -> Result<SensorSample, DecodeError> {
    // Bypass encode's NaN rule by writing the struct's raw values.
    let mut s = a_sample();
    edit(&mut s);
    let mut b = GOLDEN_SAMPLE;
    for (off, v) in [
        (layout::sample::T_S, s.t_s),
        (layout::sample::Y_CM, s.y_cm),
        (layout::sample::SEA_CM, s.sea_cm),
        (layout::sample::WEIR_MM, s.weir_mm),
        (layout::sample::YR_CM, s.yr_cm),
        (layout::sample::DYR_CM_PER_S, s.dyr_cm_per_s),
        (layout::sample::DT_S, s.dt_s),
    ] {
        b[off..off + 8].copy_from_slice(&v.to_le_bytes());
    }
    b[layout::sample::APPLIED_STEPS..layout::sample::APPLIED_STEPS + 8]
        .copy_from_slice(&s.applied_steps.to_le_bytes());
    SensorSample::decode(&b)
}

#[test]
fn ranges_are_enforced() {
    fn oor<T>(field: &'static str) -> Result<T, DecodeError> {
        Err(DecodeError::OutOfRange { field })
    }
    assert_eq!(sample_err(|s| s.y_cm = 1000.0 + 1e-9), oor("y_cm"));
    assert_eq!(
        sample_err(|s| s.y_cm = -1000.0).map(|s| s.y_cm),
        Ok(-1000.0)
    );
    assert_eq!(sample_err(|s| s.sea_cm = -1e4), oor("sea_cm"));
    assert_eq!(sample_err(|s| s.weir_mm = 1001.0), oor("weir_mm"));
    assert_eq!(sample_err(|s| s.yr_cm = f64::MAX), oor("yr_cm"));
    assert_eq!(sample_err(|s| s.dt_s = 0.0), oor("dt_s"));
    assert_eq!(sample_err(|s| s.dt_s = -0.0), oor("dt_s"));
    assert_eq!(sample_err(|s| s.dt_s = -0.1), oor("dt_s"));
    assert_eq!(sample_err(|s| s.dt_s = 60.000001), oor("dt_s"));
    assert_eq!(sample_err(|s| s.dt_s = 60.0).map(|s| s.dt_s), Ok(60.0));
    assert_eq!(
        sample_err(|s| s.applied_steps = STEPS_LIMIT + 1),
        oor("applied_steps")
    );
    assert_eq!(
        sample_err(|s| s.applied_steps = i64::MIN),
        oor("applied_steps")
    );
    // Large but finite values where only finiteness is required pass.
    assert!(sample_err(|s| s.t_s = -1e300).is_ok());
    assert!(sample_err(|s| s.dyr_cm_per_s = 1e300).is_ok());
    // Decode does not apply the sender's NaN rule: NaN on the wire is malformed.
    assert_eq!(
        sample_err(|s| s.y_cm = f64::NAN),
        Err(DecodeError::NonFinite { field: "y_cm" })
    );
    // The first failing field in offset order is reported.
    assert_eq!(
        sample_err(|s| {
            s.dt_s = 0.0;
            s.sea_cm = f64::INFINITY;
            s.y_cm = 5000.0
        }),
        oor("y_cm")
    );

    let mut c = a_command();
    c.target_steps = -STEPS_LIMIT - 1;
    assert_eq!(c.validate(), oor("target_steps"));
    let mut b = [0u8; Command::LEN];
    c.encode(&mut b);
    assert_eq!(Command::decode(&b), oor("target_steps"));
    c.target_steps = STEPS_LIMIT;
    c.encode(&mut b);
    assert_eq!(Command::decode(&b), Ok(c));

    let mut s = a_sample();
    s.dt_s = f64::NAN;
    assert_eq!(s.validate(), Err(DecodeError::NonFinite { field: "dt_s" }));
    s.dt_s = 0.1;
    s.y_cm = 2000.0;
    assert_eq!(s.validate(), oor("y_cm"));
}

#[test]
fn status_source_codes() {
    for (code, src) in [
        (1u8, Source::Plant),
        (2, Source::Controller),
        (3, Source::Bench),
    ] {
        let mut b = GOLDEN_STATUS;
        b[layout::status::SOURCE] = code;
        assert_eq!(Status::decode(&b).map(|s| s.source), Ok(src));
        assert_eq!(src.code(), code);
    }
    for code in [0u8, 4, 255] {
        let mut b = GOLDEN_STATUS;
        b[layout::status::SOURCE] = code;
        assert_eq!(
            Status::decode(&b),
            Err(DecodeError::OutOfRange { field: "source" })
        );
    }
}

#[test]
fn errors_display() {
    let cases = [
        (DecodeError::TooShort { len: 2, need: 4 }, "2"),
        (
            DecodeError::WrongLength {
                kind: Kind::Command,
                len: 70,
                expected: 68,
            },
            "Command",
        ),
        (
            DecodeError::WrongVersion {
                got: 2,
                expected: 1,
            },
            "version 2",
        ),
        (DecodeError::UnknownKind(9), "9"),
        (
            DecodeError::WrongKind {
                got: Kind::Status,
                expected: Kind::SensorSample,
            },
            "SensorSample",
        ),
        (DecodeError::NonFinite { field: "t_s" }, "t_s"),
        (DecodeError::OutOfRange { field: "dt_s" }, "dt_s"),
    ];
    for (e, needle) in cases {
        let s = e.to_string();
        assert!(s.contains(needle), "{s:?} should mention {needle:?}");
    }
}

#[test]
fn channels_and_prefix() {
    assert_eq!(wire::DEFAULT_PREFIX, "tidebench/rig0");
    assert_eq!(wire::CHANNEL_SAMPLE, "sample");
    assert_eq!(wire::CHANNEL_COMMAND, "command");
    assert_eq!(wire::CHANNEL_STATUS, "status");
}

// ---------------------------------------------------------------- docs/wire-format.md

const DOC: &str = include_str!("../../../docs/wire-format.md");

/// The lines of the `## ` section whose heading starts with `title`.
fn section(title: &str) -> Vec<&'static str> {
    let mut lines = DOC
        .lines()
        .skip_while(|l| !l.starts_with(&format!("## {title}")));
    let heading = lines
        .next()
        .unwrap_or_else(|| panic!("no section {title:?}"));
    let mut out = vec![heading];
    out.extend(lines.take_while(|l| !l.starts_with("## ")));
    out
}

/// Rows of the first table in `lines` whose header starts with `| first_col |`.
fn table(lines: &[&'static str], first_col: &str) -> Vec<Vec<String>> {
    let start = lines
        .iter()
        .position(|l| l.starts_with(&format!("| {first_col} |")))
        .unwrap_or_else(|| panic!("no table starting with {first_col:?}"));
    lines[start + 2..]
        .iter()
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().trim_matches('`').to_string())
                .collect()
        })
        .collect()
}

fn doc_fields(title: &str) -> Vec<FieldSpec> {
    table(&section(title), "offset")
        .into_iter()
        .map(|r| FieldSpec {
            name: Box::leak(r[3].clone().into_boxed_str()),
            offset: r[0].parse().unwrap(),
            size: r[1].parse().unwrap(),
            ty: Box::leak(r[2].clone().into_boxed_str()),
        })
        .collect()
}

#[test]
fn doc_offset_tables_match_the_layout() {
    assert_eq!(doc_fields("Header"), layout::header::FIELDS);
    for (title, kind, fields) in [
        ("SensorSample", Kind::SensorSample, layout::sample::FIELDS),
        ("Command", Kind::Command, layout::command::FIELDS),
        ("Status", Kind::Status, layout::status::FIELDS),
    ] {
        assert_eq!(doc_fields(title), fields, "{title} table");
        let heading = section(title)[0];
        let expected = format!(
            "## {title} (kind {}, {} bytes)",
            kind.code(),
            kind.frame_len()
        );
        assert_eq!(heading, expected);
    }
}

#[test]
fn doc_flag_tables_match_the_consts() {
    for (title, flags, known) in [
        (
            "SensorSample",
            &[
                ("final", SensorSample::FLAG_FINAL),
                ("reset", SensorSample::FLAG_RESET),
                ("sample_invalid", SensorSample::FLAG_SAMPLE_INVALID),
            ][..],
            SensorSample::FLAGS_KNOWN,
        ),
        (
            "Command",
            &[
                ("saturated", Command::FLAG_SATURATED),
                ("sample_valid", Command::FLAG_SAMPLE_VALID),
                ("holding", Command::FLAG_HOLDING),
            ][..],
            Command::FLAGS_KNOWN,
        ),
        (
            "Status",
            &[
                ("watchdog_tripped", Status::FLAG_WATCHDOG_TRIPPED),
                ("safe_state", Status::FLAG_SAFE_STATE),
                ("peer_missing", Status::FLAG_PEER_MISSING),
                ("fault_injected", Status::FLAG_FAULT_INJECTED),
            ][..],
            Status::FLAGS_KNOWN,
        ),
    ] {
        let rows = table(&section(title), "bit");
        assert_eq!(rows.len(), flags.len(), "{title} flag count");
        let mut all = 0;
        for (row, (name, mask)) in rows.iter().zip(flags) {
            let bit: u32 = row[0].parse().unwrap();
            let doc_mask = u16::from_str_radix(row[1].trim_start_matches("0x"), 16).unwrap();
            assert_eq!(row[2], *name, "{title} flag name");
            assert_eq!(1u16 << bit, *mask, "{title} {name} bit");
            assert_eq!(doc_mask, *mask, "{title} {name} mask");
            all |= mask;
        }
        assert_eq!(all, known);
    }
}

#[test]
fn doc_c_declarations_match_the_layout() {
    let c = DOC
        .split("```c")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("a C block");
    for (tag, len, fields) in [
        ("tb_header", HEADER_LEN, layout::header::FIELDS),
        ("tb_sample", SensorSample::LEN, layout::sample::FIELDS),
        ("tb_command", Command::LEN, layout::command::FIELDS),
        ("tb_status", Status::LEN, layout::status::FIELDS),
    ] {
        assert!(
            c.contains(&format!("_Static_assert(sizeof(struct {tag}) == {len},")),
            "{tag} size assert"
        );
        let body = c
            .split(&format!("struct __attribute__((packed)) {tag} {{"))
            .nth(1)
            .and_then(|s| s.split("};").next())
            .unwrap_or_else(|| panic!("struct {tag}"));
        let decls: Vec<(String, String)> = body
            .lines()
            .filter_map(|l| l.split(';').next())
            .filter(|d| !d.trim().is_empty())
            .map(|d| {
                let mut w = d.split_whitespace();
                (w.next().unwrap().to_string(), w.next().unwrap().to_string())
            })
            .collect();
        assert_eq!(decls.len(), fields.len(), "{tag} member count");
        for ((cty, name), f) in decls.iter().zip(fields) {
            let (name, array) = match name.split_once('[') {
                Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().unwrap()),
                None => (name.as_str(), 1),
            };
            assert_eq!(name, f.name, "{tag} member order");
            let size = match cty.as_str() {
                "uint8_t" => 1,
                "uint16_t" => 2,
                "uint32_t" => 4,
                "uint64_t" | "int64_t" | "double" => 8,
                other => panic!("unexpected C type {other}"),
            } * array;
            assert_eq!(size, f.size, "{tag}.{name} size");
            let rust_ty = match (cty.as_str(), array) {
                ("uint8_t", 1) => "u8".to_string(),
                ("uint8_t", n) => format!("u8[{n}]"),
                ("uint16_t", _) => "u16".into(),
                ("uint32_t", _) => "u32".into(),
                ("uint64_t", _) => "u64".into(),
                ("int64_t", _) => "i64".into(),
                ("double", _) => "f64".into(),
                _ => unreachable!(),
            };
            assert_eq!(rust_ty, f.ty, "{tag}.{name} type");
        }
    }
}
