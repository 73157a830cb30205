//! The error type of [`crate::motion`].

use std::path::PathBuf;

/// Everything that can go wrong reading, processing or writing motion, marker, external-load
/// and tool-setup files. File errors name the file and the 1-based line (and column or element
/// path where there is one); processing errors name the column and the value.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A text file (`.sto`, `.mot`, `.trc`) is malformed at a given line.
    #[error("{}:{line}: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A data row has a different number of fields than the column labels.
    #[error("{}:{line}: {found} values in the row, but {expected} columns", path.display())]
    ColumnCount {
        /// The file.
        path: PathBuf,
        /// 1-based line of the row.
        line: usize,
        /// Number of columns (time included).
        expected: usize,
        /// Number of values found.
        found: usize,
    },
    /// A field is not a number, or is NaN or infinite.
    #[error("{}:{line}: column `{column}`: {message} `{text}`", path.display())]
    BadValue {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The column label.
        column: String,
        /// The offending text.
        text: String,
        /// "not a number", "not finite" …
        message: &'static str,
    },
    /// A header value contradicts the data (`nRows`, `nColumns`, `NumMarkers`) or is invalid.
    #[error("{}:{line}: header `{key}`: {message}", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// 1-based line of the header entry.
        line: usize,
        /// The header key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A column label (or an ExternalForce identifier) names no column.
    #[error("{}: no column `{label}`", source_name(path))]
    UnknownLabel {
        /// The file the table came from, if any.
        path: Option<PathBuf>,
        /// The label asked for.
        label: String,
    },
    /// The file is not well-formed XML (this includes OpenSim's invalid tag names such as
    /// `HuntCrossleyForce::ContactParametersSet`).
    #[error("{}:{line}:{column}: malformed XML: {message}", path.display())]
    Xml {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
        /// The parser's message.
        message: String,
    },
    /// An XML element is missing, malformed or inconsistent.
    #[error("{}:{line}: {element}: {message}", path.display())]
    Element {
        /// The file.
        path: PathBuf,
        /// 1-based line of the element.
        line: u32,
        /// Element path from the document root (`ExternalLoads/objects/ExternalForce[right]`).
        element: String,
        /// What is wrong.
        message: String,
    },
    /// An `ExternalForce` identifier matches a number of columns other than three.
    #[error(
        "external force `{force}`: {kind} identifier `{identifier}` matches {found} columns of {}, expected 3",
        source_name(path)
    )]
    Identifier {
        /// The data file.
        path: Option<PathBuf>,
        /// The ExternalForce name.
        force: String,
        /// force, point or torque.
        kind: &'static str,
        /// The identifier (column prefix).
        identifier: String,
        /// How many columns start with it.
        found: usize,
    },
    /// The time column is not increasing where it has to be.
    #[error(
        "{}: time {time} at row {row} is not after the previous time {previous}",
        source_name(path)
    )]
    Time {
        /// The file the table came from, if any.
        path: Option<PathBuf>,
        /// 0-based data row.
        row: usize,
        /// The time at that row.
        time: f64,
        /// The time at the row before.
        previous: f64,
    },
    /// Too few samples for the requested operation.
    #[error("{what}: {found} samples, at least {needed} needed")]
    TooFewSamples {
        /// The operation and column.
        what: String,
        /// Samples available.
        found: usize,
        /// Samples required.
        needed: usize,
    },
    /// An argument is out of its domain (spline degree, cutoff frequency, time range…).
    #[error("{what}: {message}")]
    InvalidArgument {
        /// The argument.
        what: String,
        /// What is wrong with it.
        message: String,
    },
    /// A write would replace one of the files the data was read from.
    #[error("{}: refusing to overwrite an input file", path.display())]
    OverwriteInput {
        /// The file.
        path: PathBuf,
    },
}

fn source_name(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "<table>".to_string(),
    }
}

/// Result alias of [`crate::motion`].
pub type Result<T, E = MotionError> = std::result::Result<T, E>;
