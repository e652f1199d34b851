//! Typed errors of the diagnosis library.

use thiserror::Error;

/// Why a diagnosis could not be made.
#[derive(Debug, Error)]
pub enum DiagnoseError {
    /// A file could not be read or written.
    #[error("{path}: {detail}")]
    Io {
        /// The file.
        path: String,
        /// What the OS said.
        detail: String,
    },
    /// The model file is malformed or names an unknown family.
    #[error("model {path}: {detail}")]
    Model {
        /// The model file.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// The column mapping is malformed or names a column or unit the recording does not have.
    #[error("column mapping: {0}")]
    Columns(String),
    /// A unit the library does not know, or one that does not fit the port.
    #[error("unknown or unsuitable unit `{unit}` for `{port}` (known: {known})")]
    Unit {
        /// The port, e.g. `u`.
        port: String,
        /// The unit given.
        unit: String,
        /// The units accepted for that port.
        known: String,
    },
    /// A row of the recording is unusable (named by its 1-based line number).
    #[error("recording {path} line {line}: {detail}")]
    Recording {
        /// The recording.
        path: String,
        /// 1-based line number in the file.
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// Too little usable data to fit and hold out.
    #[error("not enough data: {0}")]
    NotEnoughData(String),
    /// The model cannot be simulated on this recording.
    #[error("model cannot be simulated: {0}")]
    Simulation(#[from] SimError),
}

/// A simulation failure: the state left its domain or became non-finite.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A state or output became NaN or infinite.
    #[error("{quantity} became non-finite at sample {sample}")]
    NonFinite {
        /// Which quantity.
        quantity: &'static str,
        /// Sample index.
        sample: usize,
    },
    /// A parameter value the model's component refuses (outside the range its model file
    /// holds it to), or a state the model cannot start from.
    #[error("the model refuses {0}")]
    Refused(String),
    /// The simulated state left its domain (a level above its volume's bound).
    #[error("{quantity} left its range at sample {sample}")]
    OutOfRange {
        /// Which quantity.
        quantity: &'static str,
        /// Sample index.
        sample: usize,
    },
    /// A parameter vector had the wrong length (a bug in the caller).
    #[error("parameter vector has {got} entries, the structure needs {want}")]
    Arity {
        /// Length given.
        got: usize,
        /// Length needed.
        want: usize,
    },
}
