//! The scenario loader on any text: it never panics, and every refusal is one line that names
//! the file and a field (or, for a file that is not TOML, the line and column).
//!
//! [`check_scenario`] loads the text as `vpf sim --scenario` does (parse, section checks,
//! then the world's construction: path, scene, start, camera, link, plant, controller), with
//! files resolved against a directory that does not exist. Scenarios that name a CSV file are
//! only parsed and checked, not built, so that the check never reads a file of the machine.

use vpf_host::sim::error::SimError;
use vpf_host::sim::run::World;
use vpf_host::sim::scenario::Scenario;

use super::Violation;

/// The name the checked text is loaded under (every error must start with it).
pub const ORIGIN: &str = "checked.toml";

/// How far a text got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioOutcome {
    /// Refused with a good error.
    Refused,
    /// Parsed and checked; its world was not built (it names a CSV file).
    Checked,
    /// Parsed, checked and its world built.
    Built,
}

/// Loads `text` and checks the refusal, if any (see the module doc).
pub fn check_scenario(text: &str) -> Result<ScenarioOutcome, Violation> {
    let scenario = match Scenario::from_toml(text, ORIGIN) {
        Ok(s) => s,
        Err(e) => return refusal(&e, ORIGIN).map(|()| ScenarioOutcome::Refused),
    };
    if scenario.scene.csv.is_some() || scenario.path.csv.is_some() {
        return Ok(ScenarioOutcome::Checked);
    }
    let base = std::path::Path::new("/nonexistent-vpf-checked-dir");
    match World::build(&scenario, base) {
        Ok(_) => Ok(ScenarioOutcome::Built),
        Err(e) => refusal(&e, ORIGIN).map(|()| ScenarioOutcome::Refused),
    }
}

/// A refusal is good when it is one line starting with the file (`origin`) and names a field
/// (or the place in the file where TOML could not be read).
pub fn refusal(e: &SimError, origin: &str) -> Result<(), Violation> {
    let text = e.to_string();
    let bad = |why: &str| Err(Violation::new(format!("{why}: {e:?} shown as {text:?}")));
    if text.contains('\n') {
        return bad("the error is not one line");
    }
    if !text.starts_with(&format!("{origin}: ")) {
        return bad("the error does not start with the file");
    }
    match e {
        SimError::Field { field, .. } if !field.is_empty() => Ok(()),
        SimError::Parse { problem, .. } if names_a_place(problem) => Ok(()),
        _ => bad("the error names no field"),
    }
}

/// A parse problem names a field (`section.key: ...`) or a place (`line N, column M`).
fn names_a_place(problem: &str) -> bool {
    let field = problem
        .split_once(": ")
        .is_some_and(|(path, _)| !path.is_empty() && !path.contains(' '));
    field || problem.contains("line ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_build_and_garbage_is_refused_well() {
        for (name, text) in vpf_host::sim::scenario::BUILTINS {
            assert_eq!(
                check_scenario(text).unwrap(),
                ScenarioOutcome::Built,
                "{name}"
            );
        }
        assert_eq!(check_scenario("[[[").unwrap(), ScenarioOutcome::Refused);
    }
}
