//! `base = "NAME"`: a scenario file written as the changes to a built-in scenario. The
//! built-in's tables are merged key by key under the file's (a table merges into a table, any
//! other value replaces), so a fault scenario names only its faults.

use super::BUILTINS;
use crate::sim::error::SimError;
use toml::{Table, Value};

/// How many `base` links a scenario may follow (a built-in may itself have a base).
const MAX_DEPTH: usize = 4;

/// The scenario text `text` as one table, with its `base` (if any) merged underneath.
pub fn resolve(text: &str, origin: &str) -> Result<Table, SimError> {
    resolve_at(text, origin, 0)
}

fn resolve_at(text: &str, origin: &str, depth: usize) -> Result<Table, SimError> {
    let mut table: Table =
        toml::from_str(text).map_err(|e| super::parse::parse_error(origin, text, None, &e))?;
    let Some(base) = table.remove("base") else {
        return Ok(table);
    };
    let Value::String(name) = base else {
        return Err(SimError::field(
            origin,
            "base",
            "must be the name of a built-in scenario",
        ));
    };
    let Some((_, base_text)) = BUILTINS.iter().find(|(n, _)| *n == name) else {
        let names: Vec<&str> = BUILTINS.iter().map(|(n, _)| *n).collect();
        return Err(SimError::field(
            origin,
            "base",
            format!(
                "= {name:?} is not a built-in scenario (one of: {})",
                names.join(", ")
            ),
        ));
    };
    if depth >= MAX_DEPTH {
        return Err(SimError::field(
            origin,
            "base",
            "links more than 4 scenarios",
        ));
    }
    let mut merged = resolve_at(base_text, &name, depth + 1)?;
    merge(&mut merged, table);
    Ok(merged)
}

/// Merges `over` into `under`: tables key by key, any other value replaces.
fn merge(under: &mut Table, over: Table) {
    for (key, value) in over {
        match (under.get_mut(&key), value) {
            (Some(Value::Table(u)), Value::Table(o)) => merge(u, o),
            (_, value) => {
                under.insert(key, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_overrides_its_base_key_by_key() {
        let t = resolve(
            "base = \"vpf-6.2-rt\"\nname = \"x\"\n[restarts]\nhost_restart_at_s = [5.0]\n[keys]\ncount = 10\n",
            "x.toml",
        )
        .unwrap();
        assert_eq!(t["name"].as_str(), Some("x"));
        assert_eq!(t["keys"]["count"].as_integer(), Some(10));
        // Kept from the base.
        assert_eq!(t["keys"]["min_spacing_m"].as_float(), Some(1.42));
        assert_eq!(t["controller"]["mode"].as_str(), Some("rt"));
        assert!(t.get("base").is_none());
        let e = resolve("base = \"nope\"", "y.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("y.toml") && e.contains("base") && e.contains("nope"),
            "{e}"
        );
        let e = resolve("base = 3", "y.toml").unwrap_err().to_string();
        assert!(e.contains("y.toml") && e.contains("base"), "{e}");
    }
}
