//! Logs on stderr through `tracing`, filtered by `RUST_LOG` (Zenoh's own logs included, since
//! Zenoh logs through `tracing` too): `RUST_LOG=info tidebench run ... --transport zenoh` shows
//! the nodes started and the link's events, `RUST_LOG=zenoh=debug` Zenoh's sessions. Without
//! `RUST_LOG`, warnings and errors only. stdout stays the command's result.

/// The filter when `RUST_LOG` is not set.
pub const DEFAULT_FILTER: &str = "warn";

/// Installs the stderr subscriber once per process (a second call does nothing).
pub fn init() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(DEFAULT_FILTER));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_target(true)
        .try_init();
}
