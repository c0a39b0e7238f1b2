//! Errors of the visual memory: every one names the file and, where there is one, the field.

use std::fmt;
use std::path::PathBuf;

/// What is wrong with a visual memory on disk (or with writing one).
#[derive(Debug, Clone, PartialEq)]
pub enum MemoryError {
    /// A file could not be read or written.
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// memory.json is not valid JSON or does not have the documented shape.
    Parse {
        /// The file.
        file: PathBuf,
        /// Path of the field (e.g. `keys[2].features[4]`).
        field: String,
        /// The parser's message.
        message: String,
    },
    /// A field has a value the memory cannot have.
    Invalid {
        /// The file.
        file: PathBuf,
        /// Path of the field.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// A key image could not be decoded, or its size is not the camera's.
    Image {
        /// The image file.
        file: PathBuf,
        /// What is wrong.
        problem: String,
    },
}

impl fmt::Display for MemoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MemoryError::Io { file, message } => write!(f, "{}: {message}", file.display()),
            MemoryError::Parse {
                file,
                field,
                message,
            } => write!(f, "{}: field `{field}`: {message}", file.display()),
            MemoryError::Invalid {
                file,
                field,
                problem,
            } => write!(f, "{}: field `{field}`: {problem}", file.display()),
            MemoryError::Image { file, problem } => write!(f, "{}: {problem}", file.display()),
        }
    }
}

impl std::error::Error for MemoryError {}
