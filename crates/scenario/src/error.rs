//! Scenario errors: each names the run, the key and the value at fault.

use impadm::ParamError;
use std::fmt;

/// Why a scenario could not be loaded.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioError {
    /// The text is not valid TOML (the message carries line and column).
    Syntax(String),
    /// A key is unknown, has the wrong type or is missing.
    Schema {
        /// The run it applies to (empty for the base document).
        run: String,
        /// The key's dotted path, e.g. `environment.stiffness`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A value fails its requirement.
    Invalid {
        /// The run it applies to.
        run: String,
        /// The failed check.
        error: ParamError,
    },
    /// A file could not be read.
    File {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// A `--set` argument is malformed.
    Override {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

impl ScenarioError {
    pub(crate) fn schema(run: &str, key: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError::Schema {
            run: run.to_string(),
            key: key.into(),
            message: message.into(),
        }
    }
}

fn run_prefix(run: &str) -> String {
    if run.is_empty() {
        String::new()
    } else {
        format!("run \"{run}\": ")
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Syntax(m) => write!(f, "invalid TOML: {m}"),
            ScenarioError::Schema { run, key, message } => {
                if key.is_empty() {
                    write!(f, "{}{message}", run_prefix(run))
                } else {
                    write!(f, "{}{key}: {message}", run_prefix(run))
                }
            }
            ScenarioError::Invalid { run, error } => write!(f, "{}{error}", run_prefix(run)),
            ScenarioError::Override { arg, message } => write!(f, "--set {arg}: {message}"),
            ScenarioError::File { path, message } => write!(f, "cannot read {path}: {message}"),
        }
    }
}

impl std::error::Error for ScenarioError {}

/// Deserialises `value` into `T`; on failure, the dotted key and a message that names the
/// value as written (issue 11 item 8: `plant = 1` said only "invalid type: unit variant,
/// expected string only"). For a key that takes one of several names, the message lists them.
pub(crate) fn deserialize_named<T: serde::de::DeserializeOwned>(
    value: toml::Value,
) -> Result<T, (String, String)> {
    let probe = value.clone();
    let e = match serde_path_to_error::deserialize::<_, T>(value) {
        Ok(t) => return Ok(t),
        Err(e) => e,
    };
    let key = e.path().to_string();
    let key = if key == "." { String::new() } else { key };
    let message = e.into_inner().message().to_string();
    let Some(written) = lookup(&probe, &key).cloned() else {
        return Err((key, message));
    };
    if !message.starts_with("invalid type") {
        return Err((key, message));
    }
    let shown = written.to_string();
    // A name this key does not take makes the deserialiser list the ones it does.
    let mut named = probe;
    if let Some(slot) = lookup_mut(&mut named, &key) {
        *slot = toml::Value::String("\u{1}".into());
        if let Err(e2) = serde_path_to_error::deserialize::<_, T>(named)
            && e2.path().to_string() == key
        {
            let m = e2.into_inner().message().to_string();
            if m.starts_with("unknown variant")
                && let Some(i) = m.find("expected ")
            {
                return Err((
                    key,
                    format!(
                        "{shown} is not a name this key takes: expected {} (a quoted string)",
                        &m[i + "expected ".len()..]
                    ),
                ));
            }
        }
    }
    let message = message
        .replace("unit variant", &format!("{} {shown}", kind(&written)))
        .replace("invalid type: ", "");
    Err((key, format!("{shown} is of the wrong type: {message}")))
}

/// What a TOML value is, in words.
fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "the string",
        toml::Value::Integer(_) => "the integer",
        toml::Value::Float(_) => "the number",
        toml::Value::Boolean(_) => "the boolean",
        toml::Value::Datetime(_) => "the date",
        toml::Value::Array(_) => "the array",
        toml::Value::Table(_) => "the table",
    }
}

/// The segments of a serde_path_to_error path: `a.b[2].c` is `a`, `b`, `2`, `c`.
fn segments(key: &str) -> Vec<String> {
    key.replace('[', ".")
        .replace(']', "")
        .split('.')
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect()
}

fn lookup<'a>(v: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    segments(key).iter().try_fold(v, |v, s| match v {
        toml::Value::Table(t) => t.get(s),
        toml::Value::Array(a) => a.get(s.parse::<usize>().ok()?),
        _ => None,
    })
}

fn lookup_mut<'a>(v: &'a mut toml::Value, key: &str) -> Option<&'a mut toml::Value> {
    segments(key).iter().try_fold(v, |v, s| match v {
        toml::Value::Table(t) => t.get_mut(s),
        toml::Value::Array(a) => a.get_mut(s.parse::<usize>().ok()?),
        _ => None,
    })
}
