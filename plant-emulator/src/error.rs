//! Typed errors: [`ModelError`] for a model file or a parameter change that cannot be built,
//! [`PlantError`] for a request the assembled plant cannot satisfy.

use core::fmt;

/// What class of problem a [`ModelError`] reports. Tests and callers match on this; humans read
/// the `Display` form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelErrorKind {
    /// The file could not be read.
    Io,
    /// Not valid TOML.
    Syntax,
    /// A value of the wrong TOML type (a string where a number belongs, ...).
    WrongType,
    /// A field that no component of this kind has.
    UnknownField,
    /// A numeric field written without its unit suffix (`area` instead of `area_m2`).
    MissingUnit,
    /// A required field is absent.
    MissingField,
    /// A value outside its valid range (negative area, zero flow coefficient, ...).
    InvalidValue,
    /// A top-level table that names no known component kind.
    UnknownKind,
    /// A connection (`from`, `to`, `volume`, `drive`, `crest`) to a name nobody defines.
    UndefinedName,
    /// Two components share a name.
    DuplicateName,
    /// A component another one needs is missing (a weir without a drive, no volume at all, ...).
    MissingComponent,
    /// `with_scaled_parameter` named a component or field that does not exist.
    UnknownParameter,
}

/// A model that cannot be built. `Display` reads
/// `origin:line:column: field `name`: expected ..., found ...` (line and column when known).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError(Box<Inner>);

#[derive(Clone, Debug, PartialEq)]
struct Inner {
    kind: ModelErrorKind,
    origin: String,
    line_col: Option<(usize, usize)>,
    field: String,
    expected: String,
    found: String,
}

impl ModelError {
    pub(crate) fn new(
        kind: ModelErrorKind,
        origin: &str,
        line_col: Option<(usize, usize)>,
        field: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        ModelError(Box::new(Inner {
            kind,
            origin: origin.to_string(),
            line_col,
            field: field.into(),
            expected: expected.into(),
            found: found.into(),
        }))
    }

    /// The class of problem.
    pub fn kind(&self) -> ModelErrorKind {
        self.0.kind
    }
    /// The file path or origin label given to the loader.
    pub fn origin(&self) -> &str {
        &self.0.origin
    }
    /// 1-based line and column of the offending text, when it is in a file.
    pub fn line_col(&self) -> Option<(usize, usize)> {
        self.0.line_col
    }
    /// The field (or component/table name) at fault.
    pub fn field(&self) -> &str {
        &self.0.field
    }
    /// What the field should have held ("a positive area in m^2").
    pub fn expected(&self) -> &str {
        &self.0.expected
    }
    /// What it held.
    pub fn found(&self) -> &str {
        &self.0.found
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0.origin)?;
        if let Some((line, col)) = self.0.line_col {
            write!(f, ":{line}:{col}")?;
        }
        write!(
            f,
            ": field `{}`: expected {}, found {}",
            self.0.field, self.0.expected, self.0.found
        )
    }
}

impl std::error::Error for ModelError {}

/// A request the assembled plant cannot satisfy.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The requested level needs a crest outside the end stops.
    #[error("level {level_cm} cm is not reachable: it needs crest travel {travel_mm} mm, outside {min_mm}..{max_mm} mm")]
    Unreachable {
        /// Requested level.
        level_cm: f64,
        /// Travel the weir would need.
        travel_mm: f64,
        /// Lower end stop.
        min_mm: f64,
        /// Upper end stop.
        max_mm: f64,
    },
    /// The request or a parameter is not a finite number.
    #[error("{quantity} is not finite")]
    NonFinite {
        /// What was not finite.
        quantity: &'static str,
    },
    /// The network has no steady state with all volumes level (e.g. no weir, no pump, a pump into
    /// a volume without a weir).
    #[error("no equilibrium: {reason}")]
    NoEquilibrium {
        /// Why.
        reason: &'static str,
    },
}
