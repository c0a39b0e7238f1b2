//! Reading a scenario's TOML into its sections, with one-line errors that name the field.
//!
//! The TOML parser's own message spans several lines (a snippet of the file with a caret) and,
//! for a value of the wrong type, names no key. Here the value is deserialized through a path
//! tracker, so the error reads `FILE: section.key: what is wrong (line L, column C)`.

use super::Scenario;
use crate::sim::error::SimError;

/// Parses `text` into a [`Scenario`] (no value checks); `origin` names it in errors.
pub(super) fn parse(text: &str, origin: &str) -> Result<Scenario, SimError> {
    let deserializer =
        toml::Deserializer::parse(text).map_err(|e| parse_error(origin, text, None, &e))?;
    serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let field = e.path().to_string();
        parse_error(origin, text, Some(field), e.inner())
    })
}

/// [`parse`] for a scenario already merged into one table (a file with a `base`): errors name
/// the field, not the line.
pub(super) fn parse_table(table: toml::Table, origin: &str) -> Result<Scenario, SimError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let field = e.path().to_string();
        parse_error(origin, "", Some(field), e.inner())
    })
}

/// One line: the field (when known), the parser's message, and where in the file.
pub(super) fn parse_error(
    origin: &str,
    text: &str,
    field: Option<String>,
    e: &toml::de::Error,
) -> SimError {
    let message = one_line(e.message());
    let at = e.span().map(|span| line_column(text, span.start));
    let place = at
        .map(|(line, column)| format!(" (line {line}, column {column})"))
        .unwrap_or_default();
    let problem = match (field.filter(|f| f != "."), at) {
        (Some(field), _) => format!("{field}: {message}{place}"),
        (None, None) => message,
        // Not TOML (or a key given twice): no field is known, the line itself shows it.
        (None, Some((line, column))) => {
            let shown = text
                .lines()
                .nth(line - 1)
                .map(|l| l.trim().chars().take(60).collect::<String>())
                .filter(|l| !l.is_empty())
                .map(|l| format!(" `{l}`"))
                .unwrap_or_default();
            format!("line {line}, column {column}{shown}: {message}")
        }
    };
    SimError::Parse {
        origin: origin.to_string(),
        problem,
    }
}

/// The message with its lines joined by "; ".
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Line and column (both from 1, the column in characters) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut before = text.get(..offset.min(text.len())).unwrap_or(text);
    // A span inside a multi-byte character: back to its start.
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
        before = text.get(..end).unwrap_or("");
    }
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_from_one_in_characters() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("é\nx", 1), (1, 1));
        assert_eq!(line_column("x", 99), (1, 2));
    }

    #[test]
    fn errors_are_one_line_and_name_the_field() {
        let e = parse("name = 3\n", "f.toml").unwrap_err().to_string();
        assert_eq!(
            e,
            "f.toml: name: invalid type: integer `3`, expected a string (line 1, column 8)"
        );
        let e = parse("name = \n", "f.toml").unwrap_err().to_string();
        assert!(e.starts_with("f.toml: line 1, column 8 `name =`: "), "{e}");
        assert!(!e.contains('\n'), "{e}");
        let e = parse("[keys]\ncount = 2\ncount = 3\n", "f.toml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.toml: line 3, column 1 `count = 3`: duplicate key"
        );
    }
}
