//! The weights file of a neural duty policy: versioned JSON holding the network's structure, its
//! parameters, the bounds it was trained within, and how it was obtained.
//!
//! ```json
//! { "format": "impadm-weights", "version": 1, "plant": "mass",
//!   "structure": { "inputs": 3, "hidden": 4, "activation": "sigmoid", "hidden_bias": "shared",
//!                  "output": "sin2", "input_names": ["x", "v", "force"] },
//!   "parameters": [ …19 numbers… ],
//!   "bounds": { "lower": [ …or null… ], "upper": [ … ] },
//!   "provenance": { "source": "…", "optimizer": "…", "seed": 1, "fitness": 1.2e-5, … } }
//! ```

use crate::doc::PlantKind;
use impadm::policy::{HIDDEN, NeuralPolicy};
use serde::{Deserialize, Serialize};

/// The value of `format`.
pub const FORMAT: &str = "impadm-weights";
/// The current `version`.
pub const VERSION: u32 = 1;

/// A weights file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsFile {
    /// Always `"impadm-weights"`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The plant the network was trained for.
    pub plant: PlantKind,
    /// The network's structure.
    pub structure: Structure,
    /// Parameters in the order of `impadm::policy::NeuralPolicy` (neuron by neuron).
    pub parameters: Vec<f64>,
    /// Training bounds per parameter (`null`: unbounded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Bounds>,
    /// How the parameters were obtained.
    pub provenance: Provenance,
}

/// The network's structure, checked against the plant on loading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Structure {
    /// Input count: 3 for the mass, 6 for the arm.
    pub inputs: usize,
    /// Hidden units (4).
    pub hidden: usize,
    /// `"sigmoid"`.
    pub activation: String,
    /// `"shared"`: one bias for the hidden layer.
    pub hidden_bias: String,
    /// `"sin2"`: `n = sin²(w_f y)`.
    pub output: String,
    /// The inputs' names, in order.
    pub input_names: Vec<String>,
}

/// Lower and upper bounds per parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower bounds (`null`: none).
    pub lower: Vec<Option<f64>>,
    /// Upper bounds (`null`: none).
    pub upper: Vec<Option<f64>>,
}

/// Provenance: where the parameters come from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// A sentence: e.g. "thesis table 5.2" or "impadm train configs/mass.toml".
    pub source: String,
    /// The optimiser and its settings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimizer: Option<serde_json::Value>,
    /// The optimiser's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The training set (stiffnesses, steps, duration, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub training_set: Option<serde_json::Value>,
    /// The fitness `F` reached.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fitness: Option<f64>,
    /// Fitness evaluations spent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluations: Option<u64>,
    /// Wall time of the training (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_time_s: Option<f64>,
    /// Date (ISO 8601).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub date: Option<String>,
    /// impadm version that wrote the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impadm_version: Option<String>,
    /// The selection on a validation set, if the training made one (its set, the candidates
    /// scored, the rank of the chosen one, its validation `F`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<serde_json::Value>,
    /// Anything else worth knowing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notes: Option<String>,
}

/// The input names of each plant's network.
pub fn input_names(plant: PlantKind) -> &'static [&'static str] {
    match plant {
        PlantKind::Mass => &["x", "v", "force"],
        PlantKind::Arm => &["x", "vx", "force_x", "y", "vy", "force_y"],
    }
}

impl WeightsFile {
    /// A file for `plant` holding `parameters`.
    pub fn new(plant: PlantKind, parameters: Vec<f64>, provenance: Provenance) -> Self {
        let names = input_names(plant);
        Self {
            format: FORMAT.into(),
            version: VERSION,
            plant,
            structure: Structure {
                inputs: names.len(),
                hidden: HIDDEN,
                activation: "sigmoid".into(),
                hidden_bias: "shared".into(),
                output: "sin2".into(),
                input_names: names.iter().map(|s| s.to_string()).collect(),
            },
            parameters,
            bounds: None,
            provenance,
        }
    }

    /// Parses and checks a weights file for `plant`. Errors say precisely what does not match.
    pub fn parse(text: &str, plant: PlantKind) -> Result<(Self, NeuralPolicy), String> {
        let file: WeightsFile =
            serde_json::from_str(text).map_err(|e| format!("not a weights file: {e}"))?;
        let net = file.check(plant)?;
        Ok((file, net))
    }

    /// Checks the file against `plant` and builds the network.
    pub fn check(&self, plant: PlantKind) -> Result<NeuralPolicy, String> {
        if self.format != FORMAT {
            return Err(format!(
                "format = \"{}\", expected \"{FORMAT}\"",
                self.format
            ));
        }
        if self.version != VERSION {
            return Err(format!(
                "version = {}, this impadm reads version {VERSION}",
                self.version
            ));
        }
        let names = input_names(plant);
        let plant_name = |p: PlantKind| if p == PlantKind::Mass { "mass" } else { "arm" };
        if self.plant != plant {
            return Err(format!(
                "plant = \"{}\", but the scenario's plant is \"{}\"",
                plant_name(self.plant),
                plant_name(plant)
            ));
        }
        let s = &self.structure;
        if s.inputs != names.len() {
            return Err(format!(
                "structure.inputs = {}, but the {} network has {} inputs ({})",
                s.inputs,
                plant_name(plant),
                names.len(),
                names.join(", ")
            ));
        }
        if s.hidden != HIDDEN {
            return Err(format!(
                "structure.hidden = {}, impadm's network has {HIDDEN} hidden units",
                s.hidden
            ));
        }
        for (key, got, want) in [
            ("activation", &s.activation, "sigmoid"),
            ("hidden_bias", &s.hidden_bias, "shared"),
            ("output", &s.output, "sin2"),
        ] {
            if got != want {
                return Err(format!("structure.{key} = \"{got}\", expected \"{want}\""));
            }
        }
        if s.input_names
            .iter()
            .map(String::as_str)
            .ne(names.iter().copied())
        {
            return Err(format!(
                "structure.input_names = {:?}, expected {names:?}",
                s.input_names
            ));
        }
        let want = NeuralPolicy::parameter_count(names.len());
        if self.parameters.len() != want {
            return Err(format!(
                "parameters has {} values, the network needs {want}",
                self.parameters.len()
            ));
        }
        if let Some(b) = &self.bounds
            && (b.lower.len() != want || b.upper.len() != want)
        {
            return Err(format!(
                "bounds.lower/upper have {}/{} values, expected {want}",
                b.lower.len(),
                b.upper.len()
            ));
        }
        NeuralPolicy::from_params(names.len(), &self.parameters).map_err(|e| e.to_string())
    }

    /// The file as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a weights file always serialises") + "\n"
    }
}

/// Parses a duty map file: CSV with a header holding `stiffness` and `duty` columns (the
/// `optimal.csv` that `impadm sweep` writes; other columns are ignored).
pub fn parse_map_csv(text: &str) -> Result<impadm::policy::DutyMap, String> {
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = r.headers().map_err(|e| e.to_string())?.clone();
    // A repeated column name would make which column is read a matter of position.
    for (i, h) in header.iter().enumerate() {
        if header.iter().take(i).any(|g| g == h) {
            return Err(format!(
                "the header names the column `{h}` twice (header: {}); keep one",
                header.iter().collect::<Vec<_>>().join(",")
            ));
        }
    }
    let col = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            format!(
                "no `{name}` column (header: {})",
                header.iter().collect::<Vec<_>>().join(",")
            )
        })
    };
    let (ks, ns) = (col("stiffness")?, col("duty")?);
    let (mut stiffness, mut duty) = (Vec::new(), Vec::new());
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| e.to_string())?;
        let num = |i: usize, name: &str| -> Result<f64, String> {
            let raw = rec.get(i).unwrap_or("");
            raw.parse::<f64>()
                .map_err(|_| format!("row {}: {name} = \"{raw}\" is not a number", line + 2))
        };
        stiffness.push(num(ks, "stiffness")?);
        duty.push(num(ns, "duty")?);
    }
    impadm::policy::DutyMap::new(stiffness, duty).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file() -> WeightsFile {
        WeightsFile::new(
            PlantKind::Mass,
            (0..19).map(f64::from).collect(),
            Provenance {
                source: "test".into(),
                ..Default::default()
            },
        )
    }

    #[test]
    fn round_trips_and_checks_the_plant() {
        let f = file();
        let (back, net) = WeightsFile::parse(&f.to_json(), PlantKind::Mass).unwrap();
        assert_eq!(back, f);
        assert_eq!(net.params(), f.parameters);
        let e = WeightsFile::parse(&f.to_json(), PlantKind::Arm).unwrap_err();
        assert!(
            e.contains("plant = \"mass\"") && e.contains("\"arm\""),
            "{e}"
        );
    }

    #[test]
    fn mismatches_are_named() {
        let mut f = file();
        f.structure.inputs = 6;
        assert!(
            f.check(PlantKind::Mass)
                .unwrap_err()
                .contains("structure.inputs = 6")
        );
        let mut f = file();
        f.parameters.pop();
        assert!(f.check(PlantKind::Mass).unwrap_err().contains("18 values"));
        let mut f = file();
        f.version = 9;
        assert!(
            f.check(PlantKind::Mass)
                .unwrap_err()
                .contains("version = 9")
        );
        let mut f = file();
        f.structure.output = "tanh".into();
        assert!(
            f.check(PlantKind::Mass)
                .unwrap_err()
                .contains("structure.output")
        );
        assert!(
            WeightsFile::parse("{\"format\": 1}", PlantKind::Mass)
                .unwrap_err()
                .contains("not a weights file")
        );
    }

    #[test]
    fn map_csv_is_read_by_column_name() {
        let m = parse_map_csv("stiffness,duty,cost\n10,0.95,1e-6\n210,0.9,2e-6\n").unwrap();
        assert!((m.at(110.0) - 0.925).abs() < 1e-12);
        assert!(
            parse_map_csv("k,duty\n1,1\n")
                .unwrap_err()
                .contains("stiffness")
        );
        assert!(
            parse_map_csv("stiffness,duty\n1,x\n")
                .unwrap_err()
                .contains("row 2")
        );
    }
}
