//! The bench: scenario files, the lockstep loop behind the transport seam, recordings, the
//! identification and design rule for the model-free controllers, and summaries.
//!
//! Code map:
//! - [`scenario`]: the scenario file format and its validation (errors with file:line:col).
//! - [`emulation`]: open-loop runs of any rig a model file describes (no drive needed): an
//!   input schedule, the recording `tidebench diagnose` reads.
//! - [`laws`]: controllers and references built from a scenario (enums, static dispatch).
//! - [`transport`]: the seam between the loop and the two sides (in-process implementations).
//! - [`run`]: the lockstep loop of one controller.
//! - [`recording`]: the CSV recording and its digest.
//! - [`identify`]: the open-loop step test and FOPDT fit.
//! - [`design`]: the i-PI tuning rule and the design check.
//! - [`summary`]: a whole scenario, its verdicts and summary.json.
//! - [`sweep`]: plant variations and seeds in parallel, partitions and their merge, quantile gates.
//! - [`sweep_figure`]: the sweep's ITSE figure on a log axis, with its gates.
//! - [`replay`]: re-run a controller on a recorded sensor stream, report the first divergence
//!   (a damaged recording refused, a cut one "truncated"; a killed run's from `--scenario`).
//! - [`report`]: report.html, its figures and the MCAP recordings.
//! - [`parquets`]: the Parquet copies of a run's recordings (`--parquet`), typed, with units and
//!   end record.
//! - [`alpha_bound`]: the alpha stability bound against the plain i-PI on the flume (issue 7).
//! - [`conceal`]: the independent concealed-effect suite for the flume diagnosis (own
//!   hydraulics and hidden effects around the full-fidelity drive, closed loop with the PI).
//! - [`faults`]: fault injection (link, sensor, actuator) as decorators of the transport seam,
//!   the `[[fault]]` scenario tables, the invariants `check` gates and docs/faults.md's table.
//!
//! Architecture invariant: the library knows no wall clock except to report the real-time factor,
//! and no network; those belong to the binaries.

pub mod alpha_bound;
pub mod conceal;
pub mod design;
pub mod embedded;
pub mod emulation;
pub mod faults;
pub mod faults_table;
pub mod foxglove;
pub mod identify;
pub mod laws;
pub mod mcaps;
pub mod parquets;
pub mod recording;
pub mod replay;
pub mod report;
pub mod row;
pub mod run;
pub mod scenario;
pub mod summary;
pub mod sweep;
pub mod sweep_figure;
pub mod transport;
pub mod tune;
pub mod verdict;
