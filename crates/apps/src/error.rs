//! The apps' error type: every variant prints as one line naming the file.

use std::path::PathBuf;

/// An error of a `sinew` command.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// Bad command-line usage.
    #[error("{0}")]
    Usage(String),
    /// A file or directory operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A model, motion or setup problem.
    #[error(transparent)]
    Model(#[from] musculoskeletal::MusculoskeletalError),
    /// A study failed.
    #[error(transparent)]
    Eye(#[from] crate::eye::EyeError),
    /// A report could not be written.
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
    /// A flexible-multibody problem (study C).
    #[error(transparent)]
    Flex(#[from] flexbody::FlexError),
    /// An optimisation failed.
    #[error(transparent)]
    Optim(#[from] optim::OptimError),
    /// An innervation table problem (study B).
    #[error(transparent)]
    Innervation(#[from] crate::neuromuscular::innervation::InnervationError),
    /// A motion-file problem.
    #[error(transparent)]
    Motion(#[from] musculoskeletal::motion::MotionError),
    /// A study-B analysis failed.
    #[error(transparent)]
    Study(#[from] crate::neuromuscular::ica::StudyError),
    /// The patellar-reflex simulation failed.
    #[error(transparent)]
    Reflex(#[from] crate::neuromuscular::reflex::ReflexError),
}

/// Result alias.
pub type Result<T, E = AppError> = std::result::Result<T, E>;
