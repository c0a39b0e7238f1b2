//! Why a calibration file is refused: [`CalibError`], naming the file and the field.

/// Why a calibration file is refused.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibError {
    /// The file cannot be read.
    Read {
        /// The file.
        file: String,
        /// What went wrong.
        problem: String,
    },
    /// The text is not YAML or TOML of the expected shape (the parser's message, with the line).
    Syntax {
        /// The file.
        file: String,
        /// The parser's message.
        problem: String,
    },
    /// A field is missing, of the wrong type or out of range.
    Field {
        /// The file.
        file: String,
        /// The field (`cam0.intrinsics`, `mirror_parameters.xi`).
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

impl CalibError {
    /// A refused field.
    pub fn field(file: &str, field: &str, problem: impl Into<String>) -> Self {
        CalibError::Field {
            file: file.into(),
            field: field.into(),
            problem: problem.into(),
        }
    }

    /// The field the error is about, if one is known.
    pub fn field_name(&self) -> Option<&str> {
        match self {
            CalibError::Field { field, .. } => Some(field),
            _ => None,
        }
    }
}

impl std::fmt::Display for CalibError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CalibError::Read { file, problem } => write!(f, "{file}: cannot be read: {problem}"),
            CalibError::Syntax { file, problem } => write!(f, "{file}: {problem}"),
            CalibError::Field {
                file,
                field,
                problem,
            } => {
                let sep = if problem.starts_with([':', '=']) {
                    " "
                } else {
                    ": "
                };
                write!(f, "{file}: {field}{sep}{problem}")
            }
        }
    }
}

impl std::error::Error for CalibError {}
