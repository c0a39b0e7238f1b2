//! YAML reading for the calibration formats: OpenCV's FileStorage pre-pass and deserialization
//! with the field's path in errors.

use super::CalibError;
use serde::de::DeserializeOwned;

/// OpenCV FileStorage text as plain YAML: its `%YAML:1.0` directive (not valid YAML 1.1 syntax,
/// which wants `%YAML 1.1`) becomes an empty line and its `!!opencv-matrix` tags are removed, so
/// a matrix reads as the plain mapping `{rows, cols, dt, data}`. Line numbers are kept.
pub(super) fn strip_opencv(text: &str) -> String {
    text.lines()
        .map(|line| {
            if line.trim_start().starts_with("%YAML:") {
                String::new()
            } else {
                line.replace("!!opencv-matrix", "")
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Deserializes YAML `text` into `T`; an error names `origin` and the field's path.
pub(super) fn parse<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, CalibError> {
    let deserializer = serde_yaml_ng::Deserializer::from_str(text);
    serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let field = e.path().to_string();
        let message = e.inner().to_string();
        let message = message.lines().map(str::trim).collect::<Vec<_>>().join(" ");
        // The YAML error already starts with the path: keep it once.
        let message = message
            .strip_prefix(&format!("{field}: "))
            .map_or(message.clone(), str::to_string);
        let top = field == "." || field.is_empty();
        // A missing field: name it, under the path of the mapping that lacks it.
        if let Some(name) = message
            .split_once("missing field `")
            .and_then(|(_, rest)| rest.split('`').next())
        {
            let full = if top {
                name.to_string()
            } else {
                format!("{field}.{name}")
            };
            return CalibError::field(origin, &full, "is missing");
        }
        if top {
            CalibError::Syntax {
                file: origin.into(),
                problem: message,
            }
        } else {
            CalibError::field(origin, &field, message)
        }
    })
}
