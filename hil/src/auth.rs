//! Who may talk to the bench: the sender check on the control path.
//!
//! Every control-path publisher of tidebench attaches its identity to each frame as a Zenoh
//! attachment, the ASCII text `tidebench-id/1 <role> <name>` (role `plant`, `controller` or
//! `bench`; name the configured identity, `controller` by default). The plant emulator admits a
//! command only when the attachment names role `controller` and the configured controller name
//! and the payload is exactly a Command frame (kind, version and length); everything else is
//! counted and dropped, never applied.
//!
//! What this protects against: mistakes and stray publishers on the same key (a second rig's
//! controller with the same prefix, a test tool, a flood of garbage or of replayed frames from
//! an unidentified publisher). What it does not: an attacker who can reach the Zenoh router can
//! write the same attachment. On a network others can reach, use TLS with access control
//! ([`crate::config::tls_lab`], docs/lab-network.md), where the router itself refuses a command
//! put from anyone but the controller's certificate.

use std::sync::atomic::{AtomicU64, Ordering};
use zenoh::sample::Sample;

/// The attachment's leading tag and format version.
pub const TAG: &str = "tidebench-id/1";

/// The longest identity name accepted (bytes).
pub const MAX_NAME_LEN: usize = 64;

/// The default identity name of the controller (and of the other roles).
pub const DEFAULT_NAME: &str = "controller";

/// The identity name of the bare echo of `tidebench latency` (`tidebench-controller --pong`,
/// role controller): the bench admits pongs only from it, and the echo answers only pings from
/// the bench (role bench, [`DEFAULT_NAME`]).
pub const PONG_NAME: &str = "pong";

/// Which side of the loop a publisher is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The plant (the emulator, or a board): it publishes samples.
    Plant,
    /// A controller: the only role whose commands the plant applies.
    Controller,
    /// The bench (the `tidebench` CLI): the pings of `tidebench latency`.
    Bench,
}

impl Role {
    /// Its word in the attachment: `plant`, `controller` or `bench`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
            Role::Bench => "bench",
        }
    }

    fn parse(s: &str) -> Option<Role> {
        match s {
            "plant" => Some(Role::Plant),
            "controller" => Some(Role::Controller),
            "bench" => Some(Role::Bench),
            _ => None,
        }
    }
}

/// Why a sample was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// The sample carries no attachment.
    #[error("no sender identity attached")]
    Unidentified,
    /// The attachment is not `tidebench-id/1 <role> <name>` with a known role and a valid name
    /// (too long, not UTF-8, another tag or version, a missing or extra word).
    #[error("sender identity is not `{TAG} <role> <name>`")]
    BadIdentity,
    /// A well-formed identity of another role (e.g. a plant's frame on the command key).
    #[error("sender is a {got}, expected a {expected}")]
    WrongRole {
        /// The role the attachment names.
        got: &'static str,
        /// The role admitted.
        expected: &'static str,
    },
    /// The right role under another name (e.g. a second rig's controller on the same prefix).
    #[error("sender `{got}` is not the configured `{expected}`")]
    WrongName {
        /// The name the attachment carries.
        got: String,
        /// The configured name.
        expected: String,
    },
}

/// A publisher's identity.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Identity {
    /// Which side of the loop it is.
    pub role: Role,
    /// Its configured name, 1 to [`MAX_NAME_LEN`] bytes of `[A-Za-z0-9._-]`.
    pub name: String,
}

/// Why an identity cannot be configured.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("identity name `{0}`: expected 1 to {MAX_NAME_LEN} characters from [A-Za-z0-9._-]")]
pub struct BadName(pub String);

impl Identity {
    /// An identity; the name must be 1 to [`MAX_NAME_LEN`] bytes of `[A-Za-z0-9._-]`.
    pub fn new(role: Role, name: &str) -> Result<Identity, BadName> {
        let ok = !name.is_empty()
            && name.len() <= MAX_NAME_LEN
            && name
                .bytes()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, b'.' | b'_' | b'-'));
        if ok {
            Ok(Identity {
                role,
                name: name.to_string(),
            })
        } else {
            Err(BadName(name.to_string()))
        }
    }

    /// The attachment bytes a publisher with this identity sends.
    pub fn attachment(&self) -> Vec<u8> {
        format!("{TAG} {} {}", self.role.as_str(), self.name).into_bytes()
    }

    /// Reads an attachment (no allocation unless it is well formed).
    pub fn parse(bytes: &[u8]) -> Result<Identity, Refusal> {
        if bytes.len() > TAG.len() + 12 + MAX_NAME_LEN {
            return Err(Refusal::BadIdentity);
        }
        let text = std::str::from_utf8(bytes).map_err(|_| Refusal::BadIdentity)?;
        let mut parts = text.split(' ');
        let (Some(tag), Some(role), Some(name), None) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            return Err(Refusal::BadIdentity);
        };
        if tag != TAG {
            return Err(Refusal::BadIdentity);
        }
        let role = Role::parse(role).ok_or(Refusal::BadIdentity)?;
        Identity::new(role, name).map_err(|_| Refusal::BadIdentity)
    }
}

/// The identity name the plant emulator publishes under (and the controller's default
/// `--plant-id`).
pub const PLANT_NAME: &str = "plant";

/// A run's nonce: 64 random bits the bench makes for each run and hands to the plant it spawns
/// (`tidebench-plant --run-nonce`). The plant carries it in every record frame's attachment
/// ([`record_attachment`]), so the bench can tell its run's records from anyone else's. It is
/// not a secret from a process that can subscribe to the record key (it reads the attachment);
/// it is what a stranger who only writes, or a second rig's plant, does not have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunNonce(pub u64);

/// Why a `--run-nonce` value cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("run nonce `{0}`: expected exactly 16 hexadecimal digits")]
pub struct BadNonce(pub String);

impl RunNonce {
    /// A fresh nonce from the operating system's random source.
    pub fn random() -> RunNonce {
        use rand::RngCore;
        RunNonce(rand::rngs::OsRng.next_u64())
    }

    /// Reads exactly 16 hexadecimal digits (either case).
    pub fn parse(s: &str) -> Result<RunNonce, BadNonce> {
        if s.len() != 16 || !s.bytes().all(|c| c.is_ascii_hexdigit()) {
            return Err(BadNonce(s.chars().take(40).collect()));
        }
        u64::from_str_radix(s, 16)
            .map(RunNonce)
            .map_err(|_| BadNonce(s.to_string()))
    }
}

impl std::fmt::Display for RunNonce {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

/// The attachment of a record frame: the sender's identity and its run's nonce,
/// `tidebench-id/1 plant <name> run=<16 hex digits>`.
pub fn record_attachment(plant: &Identity, run: RunNonce) -> Vec<u8> {
    let mut a = plant.attachment();
    a.extend_from_slice(format!(" run={run}").as_bytes());
    a
}

/// Reads a record frame's attachment: the identity, and the run nonce when it carries one
/// (a well-formed identity without ` run=...` gives `None`).
pub fn parse_record_attachment(bytes: &[u8]) -> Result<(Identity, Option<RunNonce>), Refusal> {
    const RUN: &[u8] = b" run=";
    let split = bytes.windows(RUN.len()).rposition(|w| w == RUN);
    let Some(at) = split else {
        return Identity::parse(bytes).map(|id| (id, None));
    };
    let id = Identity::parse(&bytes[..at])?;
    let hex = std::str::from_utf8(&bytes[at + RUN.len()..]).map_err(|_| Refusal::BadIdentity)?;
    let run = RunNonce::parse(hex).map_err(|_| Refusal::BadIdentity)?;
    Ok((id, Some(run)))
}

/// Admits samples from one configured identity; counts (and logs, rate-limited) the others.
#[derive(Debug)]
pub struct SenderFilter {
    expected: Identity,
    expected_attachment: Vec<u8>,
    refused: AtomicU64,
}

impl SenderFilter {
    /// A filter that admits only `expected`'s exact attachment.
    pub fn new(expected: Identity) -> SenderFilter {
        SenderFilter {
            expected_attachment: expected.attachment(),
            expected,
            refused: AtomicU64::new(0),
        }
    }

    /// The configured identity.
    pub fn expected(&self) -> &Identity {
        &self.expected
    }

    /// Why `attachment` is not the configured sender's, or Ok.
    pub fn check(&self, attachment: Option<&[u8]>) -> Result<(), Refusal> {
        let a = attachment.ok_or(Refusal::Unidentified)?;
        if a == self.expected_attachment.as_slice() {
            return Ok(());
        }
        let id = Identity::parse(a)?;
        if id.role != self.expected.role {
            return Err(Refusal::WrongRole {
                got: id.role.as_str(),
                expected: self.expected.role.as_str(),
            });
        }
        Err(Refusal::WrongName {
            got: id.name,
            expected: self.expected.name.clone(),
        })
    }

    /// True when `sample` carries the configured identity; otherwise counts and logs it.
    pub fn admit(&self, sample: &Sample) -> bool {
        let bytes = sample.attachment().map(|a| a.to_bytes());
        match self.check(bytes.as_deref()) {
            Ok(()) => true,
            Err(why) => {
                let n = self.refused.fetch_add(1, Ordering::Relaxed) + 1;
                if n <= 20 || n.is_multiple_of(1000) {
                    eprintln!(
                        "drop: sample #{n} on {} refused: {why} (counted as refused)",
                        sample.key_expr()
                    );
                }
                false
            }
        }
    }

    /// Samples refused so far.
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller() -> SenderFilter {
        SenderFilter::new(Identity::new(Role::Controller, "pi-lab2").unwrap())
    }

    #[test]
    fn the_configured_controller_is_admitted() {
        let f = controller();
        let a = Identity::new(Role::Controller, "pi-lab2")
            .unwrap()
            .attachment();
        assert_eq!(f.check(Some(&a)), Ok(()));
    }

    #[test]
    fn an_unidentified_sender_is_refused() {
        assert_eq!(controller().check(None), Err(Refusal::Unidentified));
    }

    #[test]
    fn another_controller_name_is_refused() {
        let a = Identity::new(Role::Controller, "pi-lab3")
            .unwrap()
            .attachment();
        assert!(matches!(
            controller().check(Some(&a)),
            Err(Refusal::WrongName { .. })
        ));
    }

    #[test]
    fn the_plant_cannot_send_commands() {
        let a = Identity::new(Role::Plant, "pi-lab2").unwrap().attachment();
        assert!(matches!(
            controller().check(Some(&a)),
            Err(Refusal::WrongRole { .. })
        ));
    }

    #[test]
    fn malformed_identities_are_refused() {
        let long = format!("{TAG} controller {}", "x".repeat(10_000));
        for a in [
            &b""[..],
            b"tidebench-id/1",
            b"tidebench-id/1 controller",
            b"tidebench-id/2 controller pi-lab2",
            b"tidebench-id/1 controller pi-lab2 extra",
            b"tidebench-id/1 robot pi-lab2",
            b"tidebench-id/1 controller pi lab2",
            b"tidebench-id/1 controller \xff\xfe",
            long.as_bytes(),
        ] {
            assert_eq!(
                controller().check(Some(a)),
                Err(Refusal::BadIdentity),
                "{a:?}"
            );
        }
    }

    #[test]
    fn identity_names_are_validated() {
        assert!(Identity::new(Role::Controller, "").is_err());
        assert!(Identity::new(Role::Controller, "a b").is_err());
        assert!(Identity::new(Role::Controller, &"a".repeat(65)).is_err());
        assert!(Identity::new(Role::Controller, "ipi_1.2-x").is_ok());
    }

    #[test]
    fn a_record_attachment_reads_back_with_its_run_nonce() {
        let plant = Identity::new(Role::Plant, PLANT_NAME).unwrap();
        let run = RunNonce(0x0123_4567_89ab_cdef);
        let a = record_attachment(&plant, run);
        assert_eq!(a, b"tidebench-id/1 plant plant run=0123456789abcdef");
        assert_eq!(parse_record_attachment(&a), Ok((plant.clone(), Some(run))));
        assert_eq!(
            parse_record_attachment(&plant.attachment()),
            Ok((plant, None))
        );
        for bad in [
            &b"tidebench-id/1 plant plant run="[..],
            b"tidebench-id/1 plant plant run=0123",
            b"tidebench-id/1 plant plant run=0123456789abcdeg",
            b"tidebench-id/1 plant run=0123456789abcdef",
            b"run=0123456789abcdef",
        ] {
            assert_eq!(
                parse_record_attachment(bad),
                Err(Refusal::BadIdentity),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn run_nonces_are_16_hex_digits_and_random() {
        assert_eq!(RunNonce::parse("00000000000000ff"), Ok(RunNonce(255)));
        assert_eq!(RunNonce::parse("FFFFFFFFFFFFFFFF"), Ok(RunNonce(u64::MAX)));
        for bad in [
            "",
            "ff",
            "+00000000000000f",
            "0x000000000000ff",
            "00000000000000ffa",
        ] {
            assert!(RunNonce::parse(bad).is_err(), "{bad}");
        }
        assert_ne!(RunNonce::random(), RunNonce::random());
    }

    proptest::proptest! {
        #[test]
        fn no_attachment_bytes_panic_and_only_the_exact_one_is_admitted(
            a in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..200)
        ) {
            let f = controller();
            let ok = f.check(Some(&a)).is_ok();
            proptest::prop_assert_eq!(ok, a == b"tidebench-id/1 controller pi-lab2");
        }
    }
}
