//! Why a pattern, texture or mixture could not be compiled. Each message names the
//! primitive and includes its cause, so the cause is not chained again.

use crate::func::data::DataError;
use crate::func::LoadError;

/// A modifier that cannot be used, named by its primitive (file, line, type and name).
#[derive(Debug, thiserror::Error)]
pub enum ModifierError {
    /// Wrong number or kind of arguments (RADIANCE: "bad # arguments").
    #[error("{at}: {what}: {message}")]
    Arguments {
        at: String,
        what: String,
        message: String,
    },
    /// A function file or an expression argument did not load or compile.
    #[error("{at}: {what}: {cause}")]
    Function {
        at: String,
        what: String,
        cause: Box<LoadError>,
    },
    /// A data file did not load.
    #[error("{at}: {what}: {cause}")]
    Data {
        at: String,
        what: String,
        cause: Box<DataError>,
    },
    /// A picture did not load.
    #[error("{at}: {what}: cannot read picture \"{file}\": {message}")]
    Picture {
        at: String,
        what: String,
        file: String,
        message: String,
    },
    /// A mixture names a modifier that is not defined before it.
    #[error("{at}: {what}: undefined modifier \"{name}\"")]
    UndefinedModifier {
        at: String,
        what: String,
        name: String,
    },
    /// A text pattern's font or text file did not load, or its vectors are degenerate.
    #[error("{at}: {what}: {message}")]
    Text {
        at: String,
        what: String,
        message: String,
    },
    /// A type we do not evaluate yet (text patterns without fonts, spectral patterns).
    #[error("{at}: {what}: {message}")]
    Unsupported {
        at: String,
        what: String,
        message: String,
    },
    /// The whole function program (all files together) failed to build.
    #[error("function files: {0}")]
    Program(Box<LoadError>),
}
