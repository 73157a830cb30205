//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong importing a model or computing with it. File errors name the
/// file and the line and element path (`Model/ForceSet/objects/Thelen2003Muscle[soleus_r]/…`);
/// computation errors name the muscle, coordinate or frame and the offending value.
#[derive(Debug, thiserror::Error)]
pub enum MusculoskeletalError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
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
    /// An element is missing, malformed or inconsistent.
    #[error("{}:{line}: {element}: {message}", path.display())]
    Element {
        /// The file.
        path: PathBuf,
        /// 1-based line of the element.
        line: u32,
        /// Element path from the document root, with component names in brackets.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A component the importer cannot represent and the model cannot do without (a joint
    /// type, a path point type, a function type).
    #[error("{}:{line}: {element}: unsupported {what} `{class}`", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u32,
        /// Element path.
        element: String,
        /// What kind of thing (joint, function, path point …).
        what: &'static str,
        /// The OpenSim class name.
        class: String,
    },
    /// A name refers to nothing in the model (body, frame, coordinate, wrap object, muscle).
    #[error("{context}: unknown {kind} `{name}`")]
    UnknownReference {
        /// Where the reference appears.
        context: String,
        /// body, coordinate, wrap object …
        kind: &'static str,
        /// The name referred to.
        name: String,
    },
    /// An optimisation problem failed (infeasible, not converged, bad data).
    #[error(transparent)]
    Optim(#[from] optim::OptimError),
    /// An input vector has the wrong size or a non-finite entry.
    #[error("{what}: {message}")]
    InvalidInput {
        /// The argument.
        what: String,
        /// What is wrong with it.
        message: String,
    },
    /// An expression of an `ExpressionBasedCoordinateForce` does not parse.
    #[error("expression `{expression}`: {message} at character {position}")]
    Expression {
        /// The expression text.
        expression: String,
        /// 0-based character position.
        position: usize,
        /// What is wrong.
        message: String,
    },
    /// The rigid-body model rejected the skeleton.
    #[error(transparent)]
    Skeleton(#[from] skeleton::SkeletonError),
    /// A muscle path could not be solved or built.
    #[error("muscle `{muscle}`: {source}")]
    Wrap {
        /// The muscle.
        muscle: String,
        /// The wrapping error.
        #[source]
        source: wrapping::WrapError,
    },
    /// A model file parsed, but building the model from it failed (the file, then the cause).
    #[error("{}: {source}", path.display())]
    InFile {
        /// The model file.
        path: PathBuf,
        /// What is wrong with its content.
        #[source]
        source: Box<MusculoskeletalError>,
    },
    /// A path point lies inside one of its path's wrap obstacles in every pose (only from
    /// [`crate::Model::refuse_points_inside_wraps`]: such models load, as in OpenSim).
    #[error(
        "muscle `{muscle}`: path point `{point}` lies {:.2} mm inside wrap object `{wrap}` \
         (it moves with the obstacle, so that wrap never engages)", depth * 1e3
    )]
    PointInsideWrapObstacle {
        /// The muscle.
        muscle: String,
        /// The path point.
        point: String,
        /// The wrap object.
        wrap: String,
        /// How deep inside (m, > 0).
        depth: f64,
    },
    /// A motion, loads or setup file is invalid.
    #[error(transparent)]
    Motion(#[from] crate::motion::MotionError),
    /// A musculotendon parameter set is invalid.
    #[error(transparent)]
    Muscle(#[from] muscle::MuscleError),
}

/// Result alias.
pub type Result<T, E = MusculoskeletalError> = std::result::Result<T, E>;
