//! Command-line overrides: `--set key.path=value`.

use crate::error::ScenarioError;
use toml::{Table, Value};

/// One `--set` override: a dotted key path and a TOML value.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The argument as given (for messages).
    pub arg: String,
    /// Which run it applies to: `None` for every run, else a run's name or index.
    pub run: Option<String>,
    /// The key path inside the run's document.
    pub path: Vec<String>,
    /// The value.
    pub value: Value,
}

impl Override {
    /// Parses `KEY=VALUE`. `VALUE` is read as a TOML value (`0.6`, `true`, `[0, 1]`,
    /// `{ kind = "ramp", … }`), or as a string if it is not one (`hybrid`). A key
    /// `runs.<name or index>.rest` applies to one run only.
    pub fn parse(arg: &str) -> Result<Self, ScenarioError> {
        let err = |m: &str| ScenarioError::Override {
            arg: arg.to_string(),
            message: m.to_string(),
        };
        let (key, raw) = arg
            .split_once('=')
            .ok_or_else(|| err("expected KEY=VALUE"))?;
        let key = key.trim();
        let mut path: Vec<String> = key.split('.').map(|s| s.trim().to_string()).collect();
        if path.iter().any(String::is_empty) {
            return Err(err("the key has an empty component"));
        }
        let mut run = None;
        if path[0] == "runs" {
            if path.len() < 3 {
                return Err(err("expected runs.<name or index>.<key>"));
            }
            run = Some(path[1].clone());
            path.drain(..2);
        }
        if raw.contains(['\n', '\r']) {
            return Err(err(&format!(
                "the value {raw:?} holds a line break; give one value on one line"
            )));
        }
        let value = parse_value(raw.trim()).map_err(|m| err(&m))?;
        Ok(Self {
            arg: arg.to_string(),
            run,
            path,
            value,
        })
    }

    /// Whether the override applies to run number `index` named `name`.
    pub(crate) fn applies_to(&self, index: usize, name: Option<&str>) -> bool {
        match &self.run {
            None => true,
            Some(sel) => sel == &index.to_string() || Some(sel.as_str()) == name,
        }
    }

    /// Sets the value in `doc`, creating tables along the path.
    pub(crate) fn apply(&self, doc: &mut Table) -> Result<(), ScenarioError> {
        let (last, parents) = self.path.split_last().expect("path is never empty");
        let mut t = doc;
        for (i, p) in parents.iter().enumerate() {
            let entry = t
                .entry(p.clone())
                .or_insert_with(|| Value::Table(Table::new()));
            t = match entry {
                Value::Table(inner) => inner,
                _ => {
                    return Err(ScenarioError::Override {
                        arg: self.arg.clone(),
                        message: format!("`{}` is not a table", self.path[..=i].join(".")),
                    });
                }
            };
        }
        t.insert(last.clone(), self.value.clone());
        Ok(())
    }
}

/// `raw` as one TOML value, or as a string if it is not one; a whole number TOML cannot hold
/// is refused (it is not a string the user meant). [`Override::parse`] refuses line breaks
/// first (`v = 1\nw = 2` is two keys, and all but the first were dropped).
fn parse_value(raw: &str) -> Result<Value, String> {
    match format!("v = {raw}").parse::<Table>() {
        Ok(mut t) if t.len() == 1 => Ok(t
            .remove("v")
            .unwrap_or_else(|| Value::String(raw.to_string()))),
        Ok(_) => Err(format!("`{raw}` is more than one value")),
        Err(_) if looks_integral(raw) => Err(format!(
            "`{raw}` is a whole number outside the range of a TOML integer ({} to {})",
            i64::MIN,
            i64::MAX
        )),
        Err(_) => Ok(Value::String(raw.to_string())),
    }
}

/// An optional sign, then digits (and `_` between them).
fn looks_integral(raw: &str) -> bool {
    let d = raw.strip_prefix(['+', '-']).unwrap_or(raw);
    d.starts_with(|c: char| c.is_ascii_digit()) && d.chars().all(|c| c.is_ascii_digit() || c == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_toml_or_strings() {
        assert_eq!(
            Override::parse("controller.duty=0.6").unwrap().value,
            Value::Float(0.6)
        );
        assert_eq!(Override::parse("seed=3").unwrap().value, Value::Integer(3));
        assert_eq!(
            Override::parse("controller.kind=hybrid").unwrap().value,
            Value::String("hybrid".into())
        );
        let o = Override::parse("runs.admittance.sensor.delay=0.003").unwrap();
        assert_eq!(o.run.as_deref(), Some("admittance"));
        assert_eq!(o.path, vec!["sensor", "delay"]);
        assert!(Override::parse("controller.duty").is_err());
        assert!(Override::parse("controller..duty=1").is_err());
    }
}
