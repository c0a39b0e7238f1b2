//! The simulator's error type.

use std::fmt;

/// Everything that can go wrong while setting up or running a simulation.
#[derive(Debug)]
pub enum SimError {
    /// A scenario file does not parse: TOML syntax, an unknown or missing field, a wrong type.
    Parse {
        /// The file, or the built-in scenario's name.
        origin: String,
        /// One line: the field and the parser's message with its line and column
        /// (`controller.sigma: invalid type: ... (line 5, column 9)`), or, for text that is not
        /// TOML, the line, its text and the column.
        problem: String,
    },
    /// A scenario value is out of range or inconsistent with another.
    Field {
        /// The file, or the built-in scenario's name.
        origin: String,
        /// The field, with its section: `keys.min_spacing_m`.
        field: String,
        /// What is wrong, worded to follow the field name: `= -1 must be > 0`.
        problem: String,
    },
    /// A name is neither a built-in scenario nor an existing file.
    UnknownScenario {
        /// The name given.
        name: String,
        /// The built-in scenarios.
        builtins: Vec<String>,
    },
    /// Reading or writing a file failed.
    Io {
        /// The file concerned.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A line of a CSV file is unusable.
    Csv {
        /// The file.
        path: String,
        /// Line number, from 1.
        line: usize,
        /// What is wrong with it.
        problem: String,
    },
    /// A path cannot be built from its definition (primitives, points, sample step).
    Path {
        /// What is wrong.
        problem: String,
    },
    /// A scene cannot be built from its points.
    Scene {
        /// What is wrong.
        problem: String,
    },
    /// The key images cannot be placed on the path.
    Keys {
        /// What is wrong.
        problem: String,
    },
    /// The teach phase could not build the plan of a segment (m_ki, key rotation).
    Plan {
        /// The segment (it ends at this key image); 0 for the memory as a whole.
        segment: usize,
        /// What failed.
        problem: String,
    },
    /// The simulated link cannot be built from its configuration.
    Link(crate::link::SimLinkConfigError),
    /// The host session could not write to the link.
    Session(std::io::Error),
    /// Metrics or a summary could not be turned into JSON.
    Json(serde_json::Error),
    /// A plot could not be drawn (the plotting library's error, kept as its text: its type is
    /// generic over the drawing backend).
    Plot {
        /// The plotting library's message.
        problem: String,
    },
}

impl SimError {
    /// A [`SimError::Field`] error.
    pub fn field(origin: &str, field: &str, problem: impl Into<String>) -> Self {
        SimError::Field {
            origin: origin.to_string(),
            field: field.to_string(),
            problem: problem.into(),
        }
    }

    /// A path or scene construction error, told as a problem of `field` of `origin`; other
    /// errors (a file that cannot be read, a bad CSV line) already name their file and stay.
    pub fn in_field(self, origin: &str, field: &str) -> Self {
        match self {
            SimError::Path { problem }
            | SimError::Scene { problem }
            | SimError::Keys { problem } => SimError::field(origin, field, format!(": {problem}")),
            other => other,
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Parse { origin, problem } => write!(f, "{origin}: {problem}"),
            SimError::Field {
                origin,
                field,
                problem,
            } => {
                let sep = if problem.starts_with(':') { "" } else { " " };
                write!(f, "{origin}: {field}{sep}{problem}")
            }
            SimError::UnknownScenario { name, builtins } => write!(
                f,
                "{name:?} is neither a built-in scenario ({}) nor a file",
                builtins.join(", ")
            ),
            SimError::Io { path, source } => write!(f, "{path}: {source}"),
            SimError::Csv {
                path,
                line,
                problem,
            } => write!(f, "{path}: line {line}: {problem}"),
            SimError::Path { problem } => write!(f, "path: {problem}"),
            SimError::Scene { problem } => write!(f, "scene: {problem}"),
            SimError::Keys { problem } => write!(f, "keys: {problem}"),
            SimError::Plan { segment, problem } => {
                write!(f, "plan of segment {segment}: {problem}")
            }
            SimError::Link(e) => write!(f, "simulated link: {e}"),
            SimError::Session(e) => write!(f, "host session: {e}"),
            SimError::Json(e) => write!(f, "JSON: {e}"),
            SimError::Plot { problem } => write!(f, "plot: {problem}"),
        }
    }
}

/// The Display of every variant already tells its cause (an I/O error's text follows the file
/// name), so no source is chained: `{:#}` printers would repeat it.
impl std::error::Error for SimError {}

/// Reads a whole text file, naming it in the error.
pub fn read_text(path: &std::path::Path) -> Result<String, SimError> {
    std::fs::read_to_string(path).map_err(|source| SimError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Parses rows of comma-separated numbers (a header line and `#` comments are skipped) with
/// exactly `columns` values each; `path` names the file in errors.
pub fn parse_csv_rows(text: &str, columns: usize, path: &str) -> Result<Vec<Vec<f64>>, SimError> {
    let mut rows = Vec::new();
    let bad = |n: usize, problem: String| SimError::Csv {
        path: path.to_string(),
        line: n + 1,
        problem,
    };
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
        match parsed {
            Ok(values) if values.len() == columns && values.iter().all(|v| v.is_finite()) => {
                rows.push(values)
            }
            Ok(values) => {
                return Err(bad(
                    n,
                    format!(
                        "expected {columns} finite numbers, found {} values",
                        values.len()
                    ),
                ))
            }
            // A first non-numeric line is a header.
            Err(_) if rows.is_empty() && n == 0 => continue,
            Err(e) => return Err(bad(n, format!("{e}: {line:?}"))),
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_skip_header_and_reject_bad_lines() {
        let rows = parse_csv_rows("x,y\n1,2\n# c\n3.5, -4\n", 2, "t.csv").unwrap();
        assert_eq!(rows, vec![vec![1.0, 2.0], vec![3.5, -4.0]]);
        assert!(parse_csv_rows("1,2\nx,y\n", 2, "t.csv").is_err());
        assert!(parse_csv_rows("1,nan\n", 2, "t.csv").is_err());
        let e = parse_csv_rows("1,2\n3\n", 2, "pts.csv").unwrap_err();
        assert!(
            matches!(&e, SimError::Csv { path, line: 2, .. } if path == "pts.csv"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "pts.csv: line 2: expected 2 finite numbers, found 1 values"
        );
    }

    #[test]
    fn field_errors_name_origin_and_field() {
        let e = SimError::field("x.toml", "keys.min_spacing_m", "= -1 must be > 0");
        assert_eq!(e.to_string(), "x.toml: keys.min_spacing_m = -1 must be > 0");
        let e = SimError::Path {
            problem: "no primitives".into(),
        }
        .in_field("y.toml", "path.primitives");
        assert_eq!(e.to_string(), "y.toml: path.primitives: no primitives");
        let e = SimError::Plan {
            segment: 3,
            problem: "only 5 points".into(),
        };
        assert_eq!(e.to_string(), "plan of segment 3: only 5 points");
        let e = crate::sim::scene::Scene::from_points(Vec::new()).unwrap_err();
        assert_eq!(e.to_string(), "scene: the scene has no points");
        assert_eq!(
            e.in_field("z.toml", "scene.points").to_string(),
            "z.toml: scene.points: the scene has no points"
        );
        let path = crate::sim::path::Path::paper_loop();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
        let e = path.key_positions(&mut rng, 60.0, 61.0, 3).unwrap_err();
        assert!(matches!(e, SimError::Keys { .. }), "{e:?}");
        assert!(e.to_string().starts_with("keys: no key image fits"), "{e}");
        let e = SimError::UnknownScenario {
            name: "nope".into(),
            builtins: vec!["a".into(), "b".into()],
        };
        assert_eq!(
            e.to_string(),
            "\"nope\" is neither a built-in scenario (a, b) nor a file"
        );
    }
}
