//! The simulator's error type.

use std::fmt;

/// Everything that can go wrong while setting up or running a simulation.
#[derive(Debug)]
pub enum SimError {
    /// A path definition is unusable (the message says why).
    Path(String),
    /// A scene definition is unusable.
    Scene(String),
    /// A scenario file or value is wrong.
    Scenario(String),
    /// Reading or writing a file failed.
    Io {
        /// The file concerned.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The teach phase could not build the plan (key images, m_ki).
    Plan(String),
    /// The closed loop could not run (link, firmware, protocol).
    Loop(String),
    /// Writing the outputs (JSON, CSV, plots) failed.
    Output(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Path(m) => write!(f, "path: {m}"),
            SimError::Scene(m) => write!(f, "scene: {m}"),
            SimError::Scenario(m) => write!(f, "scenario: {m}"),
            SimError::Io { path, source } => write!(f, "{path}: {source}"),
            SimError::Plan(m) => write!(f, "plan: {m}"),
            SimError::Loop(m) => write!(f, "simulation loop: {m}"),
            SimError::Output(m) => write!(f, "output: {m}"),
        }
    }
}

impl std::error::Error for SimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SimError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Reads a whole text file, naming it in the error.
pub fn read_text(path: &std::path::Path) -> Result<String, SimError> {
    std::fs::read_to_string(path).map_err(|source| SimError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Parses rows of comma-separated numbers (a header line and `#` comments are skipped) with
/// exactly `columns` values each; `what` names the data in errors.
pub fn parse_csv_rows(text: &str, columns: usize, what: &str) -> Result<Vec<Vec<f64>>, SimError> {
    let mut rows = Vec::new();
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
                return Err(SimError::Scenario(format!(
                    "{what}: line {}: expected {columns} finite numbers, found {}",
                    n + 1,
                    values.len()
                )))
            }
            // A first non-numeric line is a header.
            Err(_) if rows.is_empty() && n == 0 => continue,
            Err(e) => {
                return Err(SimError::Scenario(format!(
                    "{what}: line {}: {e}: {line:?}",
                    n + 1
                )))
            }
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_skip_header_and_reject_bad_lines() {
        let rows = parse_csv_rows("x,y\n1,2\n# c\n3.5, -4\n", 2, "t").unwrap();
        assert_eq!(rows, vec![vec![1.0, 2.0], vec![3.5, -4.0]]);
        assert!(parse_csv_rows("1,2\n3\n", 2, "t").is_err());
        assert!(parse_csv_rows("1,2\nx,y\n", 2, "t").is_err());
        assert!(parse_csv_rows("1,nan\n", 2, "t").is_err());
    }
}
