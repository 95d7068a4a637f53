//! Building a [`Procedural`] from the CLI's `key = value` settings or a TOML
//! table.

use super::Procedural;
use crate::error::{Error, Result};

impl Procedural {
    /// Builds a kind from `key = value` settings, as the CLI's `--set` gives
    /// them: each value is parsed as a TOML value (numbers, booleans, arrays
    /// such as `[1, 0.5, 0]`, inline tables), or taken as a string if it is
    /// not one (so `fractal=ridged` works unquoted); dotted keys nest.
    /// Unknown kinds and unknown keys are errors that name them.
    pub fn from_settings(kind: &str, settings: &[(&str, &str)]) -> Result<Procedural> {
        if !Procedural::KINDS.contains(&kind) {
            return Err(Error::Parameter(format!(
                "unknown procedural kind `{kind}` (expected one of {})",
                Procedural::KINDS.join(", ")
            )));
        }
        let mut table = toml::Table::new();
        table.insert("kind".into(), toml::Value::String(kind.into()));
        for (key, value) in settings {
            let key = key.trim();
            if key.is_empty() || key == "kind" {
                return Err(Error::Parameter(format!(
                    "procedural `{kind}`: cannot set `{key}`"
                )));
            }
            let v = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
                Ok(mut t) => t
                    .remove("v")
                    .unwrap_or(toml::Value::String(value.to_string())),
                Err(_) => toml::Value::String(value.trim().to_string()),
            };
            let mut parts: Vec<&str> = key.split('.').collect();
            let last = parts.pop().unwrap_or(key);
            let mut t = &mut table;
            for part in parts {
                let entry = t
                    .entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                t = match entry {
                    toml::Value::Table(inner) => inner,
                    _ => {
                        return Err(Error::Parameter(format!(
                            "procedural `{kind}`: `{key}`: `{part}` is not a table"
                        )))
                    }
                };
            }
            t.insert(last.to_string(), v);
        }
        Procedural::from_table(table)
    }

    /// Deserialises from a TOML table (`kind = "..."` plus the parameters)
    /// and validates it.
    pub fn from_table(table: toml::Table) -> Result<Procedural> {
        let kind = table
            .get("kind")
            .and_then(|k| k.as_str())
            .unwrap_or("?")
            .to_string();
        let p: Procedural = serde::Deserialize::deserialize(toml::Value::Table(table)).map_err(
            |e: toml::de::Error| {
                Error::Parameter(format!("procedural `{kind}`: {}", e.message().trim()))
            },
        )?;
        p.validate()?;
        Ok(p)
    }
}
