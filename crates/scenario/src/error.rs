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
