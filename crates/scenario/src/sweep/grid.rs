//! Grid axes `KEY=START:STOP:STEP` (inclusive) or `KEY=v1,v2,…`, and the product grid they span.

use crate::{Override, ScenarioError};
use anyhow::{Result, anyhow, bail};
use toml::Value;

/// At most this many points in a grid (a typo in a step should fail, not fill the memory).
pub const MAX_POINTS: usize = 1_000_000;

/// The usage line every malformed axis repeats.
const EXPECTED: &str = "expected KEY=START:STOP:STEP (three numbers, inclusive) or KEY=v1,v2,…";

/// One axis of a sweep grid: a scenario key and the values it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The `--grid` argument as given.
    pub arg: String,
    /// The dotted scenario key (`environment.stiffness`, `runs.<name>.seed`, …).
    pub key: String,
    /// The value set at each point, as TOML.
    pub values: Vec<Value>,
    /// The value as written in `points.csv`.
    pub labels: Vec<String>,
    /// An override of `key` whose value is replaced at each point.
    template: Override,
}

impl Axis {
    /// Parses one `--grid` argument.
    pub fn parse(arg: &str) -> Result<Self> {
        let bad = |m: String| anyhow!("--grid {arg}: {m}");
        let (key, spec) = arg.split_once('=').ok_or_else(|| bad(EXPECTED.into()))?;
        let (key, spec) = (key.trim(), spec.trim());
        if key.is_empty() {
            return Err(bad(format!("the key is empty; {EXPECTED}")));
        }
        let template = Override::parse(&format!("{key}=0")).map_err(|e| match e {
            ScenarioError::Override { message, .. } => bad(message),
            other => bad(other.to_string()),
        })?;
        if spec.is_empty() {
            return Err(bad(format!("no values; {EXPECTED}")));
        }
        let (values, labels) = if spec.contains(',') || !spec.contains(':') {
            list(key, spec).map_err(bad)?
        } else {
            range(spec).map_err(bad)?
        };
        // Compared as values, so `0.5` and `0.50` or `10` and `10.0` are one point: a repeated
        // point would run twice and leave the cost map with two rows for one value.
        for (i, v) in values.iter().enumerate() {
            if let Some(j) = values[..i].iter().position(|w| same_value(v, w)) {
                return Err(bad(if labels[i] == labels[j] {
                    format!("the value `{}` is listed twice", labels[i])
                } else {
                    format!(
                        "`{}` is the same value as `{}` before it; give each value once",
                        labels[i], labels[j]
                    )
                }));
            }
        }
        Ok(Self {
            arg: arg.to_string(),
            key: key.to_string(),
            values,
            labels,
            template,
        })
    }

    /// Number of values (never 0: `parse` refuses an empty axis).
    #[allow(clippy::len_without_is_empty)]
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// The values as numbers, if every one is a number.
    pub fn numbers(&self) -> Option<Vec<f64>> {
        self.values
            .iter()
            .map(|v| match v {
                Value::Float(f) => Some(*f),
                Value::Integer(i) => Some(*i as f64),
                _ => None,
            })
            .collect()
    }

    /// The override that sets value number `i`.
    pub fn override_at(&self, i: usize) -> Override {
        Override {
            arg: format!("{}={}", self.key, self.labels[i]),
            value: self.values[i].clone(),
            ..self.template.clone()
        }
    }

    /// Whether the override `o` sets the same key (for every run or for the same run).
    pub fn same_key(&self, o: &Override) -> bool {
        o.path == self.template.path
            && (o.run.is_none() || self.template.run.is_none() || o.run == self.template.run)
    }

    /// The key path without a `runs.<name>.` prefix, and whether it targets one run.
    pub fn path(&self) -> (&[String], bool) {
        (&self.template.path, self.template.run.is_some())
    }
}

/// Whether two grid values are the same point: numbers compared as numbers (an integer and a
/// float too), anything else as TOML values.
#[allow(clippy::float_cmp)] // the same number, exactly: 0.5 and 0.50 parse to one f64
fn same_value(a: &Value, b: &Value) -> bool {
    let num = |v: &Value| match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    };
    match (a, b, num(a), num(b)) {
        // Two integers as integers: past 2^53 distinct ones share an f64.
        (Value::Integer(i), Value::Integer(j), _, _) => i == j,
        (_, _, Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// `v1,v2,…`: each item a TOML value (or a bare string); [`Axis::parse`] checks they differ.
fn list(key: &str, spec: &str) -> Result<(Vec<Value>, Vec<String>), String> {
    let mut values = Vec::new();
    let mut labels: Vec<String> = Vec::new();
    for item in spec.split(',').map(str::trim) {
        if item.is_empty() {
            return Err(format!("an empty value in the list; {EXPECTED}"));
        }
        let o = Override::parse(&format!("{key}={item}")).map_err(|e| e.to_string())?;
        values.push(o.value);
        labels.push(item.to_string());
    }
    Ok((values, labels))
}

/// Digits after the decimal point of a plain decimal literal (`None` for exponent notation).
fn decimals(s: &str) -> Option<usize> {
    if s.contains(['e', 'E']) {
        return None;
    }
    Some(s.split_once('.').map_or(0, |(_, frac)| frac.len()))
}

/// `START:STOP:STEP`: `START + i·STEP` for `i = 0 … ⌊(STOP − START)/STEP⌋` (with a tolerance of
/// 1e-9 steps, so `0:1:0.05` ends at 1), each rounded to the literals' decimals so that
/// `0.15` is written `0.15`, not `0.15000000000000002`; integers if all three literals are.
fn range(spec: &str) -> Result<(Vec<Value>, Vec<String>), String> {
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    if parts.len() != 3 || parts.iter().any(|p| p.is_empty()) {
        return Err(format!("{EXPECTED}; got `{spec}`"));
    }
    let names = ["START", "STOP", "STEP"];
    let mut num = [0.0; 3];
    for (i, p) in parts.iter().enumerate() {
        num[i] = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{} `{p}` is not a finite number; {EXPECTED}", names[i]))?;
    }
    let [start, stop, step] = num;
    if step <= 0.0 {
        return Err(format!("STEP must be positive, got {step}"));
    }
    if stop < start {
        return Err(format!("STOP ({stop}) is below START ({start})"));
    }
    let ratio = (stop - start) / step;
    let steps = (ratio + 1e-9 * ratio.max(1.0)).floor();
    if steps + 1.0 > MAX_POINTS as f64 {
        return Err(format!(
            "{} values; at most {MAX_POINTS} are allowed",
            steps + 1.0
        ));
    }
    let digits = parts
        .iter()
        .map(|p| decimals(p))
        .collect::<Option<Vec<_>>>()
        .map(|d| d.into_iter().max().unwrap_or(0));
    let values: Vec<f64> = (0..=steps as usize)
        .map(|i| {
            let v = start + i as f64 * step;
            match digits {
                Some(d) => format!("{v:.d$}").parse().unwrap_or(v),
                None => v,
            }
        })
        .collect();
    let labels = values.iter().map(|v| format!("{v}")).collect();
    // Whole-number literals give TOML integers (for keys such as `seed`); floats otherwise.
    let integral = parts.iter().all(|p| p.parse::<i64>().is_ok());
    // Past 2^53 an f64 no longer holds every integer: `START + i·STEP` would collapse
    // neighbouring values onto one (or skip some), so such a range is refused.
    const EXACT: f64 = 9_007_199_254_740_992.0; // 2^53
    if integral
        && let Some((name, p)) = names
            .iter()
            .zip(&parts)
            .find(|(_, p)| p.parse::<i64>().is_ok_and(|v| v.unsigned_abs() > 1 << 53))
    {
        return Err(format!(
            "{name} `{p}` is beyond 2^53 = {EXACT}, where a range's values are not exact; \
             list the values instead (KEY=v1,v2,…)"
        ));
    }
    let value = |v: f64| {
        if integral {
            Value::Integer(v as i64)
        } else {
            Value::Float(v)
        }
    };
    Ok((values.into_iter().map(value).collect(), labels))
}

/// The product of the axes; point `i` in row-major order (the first axis varies slowest).
#[derive(Debug, Clone)]
pub struct Grid {
    /// The axes, in the order given.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// Checks that the axes have distinct keys and span at most [`MAX_POINTS`] points.
    pub fn new(axes: Vec<Axis>) -> Result<Self> {
        if axes.is_empty() {
            bail!("give at least one --grid KEY=START:STOP:STEP");
        }
        for (i, a) in axes.iter().enumerate() {
            if let Some(b) = axes[..i].iter().find(|b| b.same_key(&a.template)) {
                bail!(
                    "--grid {}: the key is already swept by --grid {}",
                    a.arg,
                    b.arg
                );
            }
        }
        let total = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.len()))
            .filter(|&n| n <= MAX_POINTS)
            .ok_or_else(|| anyhow!("the grid has more than {MAX_POINTS} points"))?;
        debug_assert!(total > 0);
        Ok(Self { axes })
    }

    /// Number of points (never 0: `new` refuses an empty grid).
    #[allow(clippy::len_without_is_empty)]
    pub fn len(&self) -> usize {
        self.axes.iter().map(Axis::len).product()
    }

    /// The value index on each axis of point `i`.
    pub fn coords(&self, mut i: usize) -> Vec<usize> {
        let mut c = vec![0; self.axes.len()];
        for (a, axis) in self.axes.iter().enumerate().rev() {
            c[a] = i % axis.len();
            i /= axis.len();
        }
        c
    }

    /// The overrides that make point `i`.
    pub fn overrides(&self, i: usize) -> Vec<Override> {
        self.coords(i)
            .iter()
            .zip(&self.axes)
            .map(|(&j, a)| a.override_at(j))
            .collect()
    }

    /// `key=value, …` of point `i`, for messages.
    pub fn describe(&self, i: usize) -> String {
        self.coords(i)
            .iter()
            .zip(&self.axes)
            .map(|(&j, a)| format!("{}={}", a.key, a.labels[j]))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floats(a: &Axis) -> Vec<f64> {
        a.numbers().unwrap()
    }

    #[test]
    fn ranges_are_inclusive_with_a_robust_count() {
        let k = Axis::parse("environment.stiffness=10:3210:20").unwrap();
        assert_eq!(k.len(), 161);
        assert_eq!(k.labels[0], "10");
        assert_eq!(k.labels[160], "3210");
        let n = Axis::parse("controller.duty=0:1:0.05").unwrap();
        assert_eq!(n.len(), 21, "{:?}", n.labels);
        assert_eq!(n.labels[3], "0.15");
        assert_eq!(n.labels[20], "1");
        assert_eq!(
            floats(&Axis::parse("x=0:0.3:0.1").unwrap()),
            vec![0.0, 0.1, 0.2, 0.3]
        );
        // A STOP between two steps is not reached.
        assert_eq!(floats(&Axis::parse("x=0:1:0.3").unwrap()).len(), 4);
        assert_eq!(floats(&Axis::parse("x=5:5:1").unwrap()), vec![5.0]);
        assert_eq!(Axis::parse("x=1e-3:3e-3:1e-3").unwrap().len(), 3);
        // Whole numbers are TOML integers, so integer keys (seed) can be swept.
        assert_eq!(
            Axis::parse("seed=1:3:1").unwrap().values[2],
            Value::Integer(3)
        );
        assert_eq!(k.values[1], Value::Integer(30));
        assert_eq!(n.values[1], Value::Float(0.05));
    }

    /// Issue 11 item 7: `seed=9007199254740993:9007199254740995:1` gave 9007199254740992 and
    /// 9007199254740994 twice each (f64 arithmetic past 2^53); such a range is refused.
    #[test]
    fn integer_ranges_beyond_2_pow_53_are_refused() {
        let e = Axis::parse("seed=9007199254740993:9007199254740995:1").unwrap_err();
        let m = e.to_string();
        assert!(m.contains("9007199254740993") && m.contains("2^53"), "{m}");
        assert!(Axis::parse("seed=-9007199254740999:-9007199254740997:1").is_err());
        // Listed, they are distinct integers.
        assert_eq!(
            Axis::parse("seed=9007199254740993,9007199254740992")
                .unwrap()
                .len(),
            2
        );
        // Up to 2^53 every integer is exact.
        let a = Axis::parse("seed=9007199254740990:9007199254740992:1").unwrap();
        assert_eq!(a.values[2], Value::Integer(9_007_199_254_740_992));
        assert_eq!(a.values[1], Value::Integer(9_007_199_254_740_991));
    }

    #[test]
    fn lists_take_toml_values_or_strings() {
        let a = Axis::parse("controller.kind=impedance, admittance").unwrap();
        assert_eq!(a.labels, vec!["impedance", "admittance"]);
        assert_eq!(a.values[0], Value::String("impedance".into()));
        assert!(a.numbers().is_none());
        let b = Axis::parse("environment.stiffness=10,1500,3200").unwrap();
        assert_eq!(b.numbers().unwrap(), vec![10.0, 1500.0, 3200.0]);
        let one = Axis::parse("controller.duty=0.5").unwrap();
        assert_eq!(one.numbers().unwrap(), vec![0.5]);
        let o = Axis::parse("runs.up.seed=1,2").unwrap().override_at(1);
        assert_eq!(
            (o.run.as_deref(), o.value.clone()),
            (Some("up"), Value::Integer(2))
        );
    }

    #[test]
    fn malformed_axes_name_the_argument() {
        for (arg, needle) in [
            ("controller.duty=0:1", "expected KEY=START:STOP:STEP"),
            ("controller.duty", "expected KEY=START:STOP:STEP"),
            ("=0:1:0.1", "the key is empty"),
            ("controller.duty=", "no values"),
            ("controller.duty=0:a:0.1", "STOP `a` is not a finite number"),
            ("controller.duty=0:1:0", "STEP must be positive"),
            ("controller.duty=0:1:-0.1", "STEP must be positive"),
            ("controller.duty=1:0:0.1", "below START"),
            ("controller.duty=0:1:1e-9", "at most"),
            ("controller.duty=0.1,,0.2", "empty value"),
            ("controller.duty=0.1,0.1", "listed twice"),
            // Equal as numbers, written differently: refused naming the value as written.
            (
                "controller.duty=0,0.5,0.50,1",
                "`0.50` is the same value as `0.5`",
            ),
            (
                "environment.stiffness=10,10.0,1500",
                "`10.0` is the same value as `10`",
            ),
            (
                "environment.stiffness=1e1,10",
                "`10` is the same value as `1e1`",
            ),
            ("controller.duty=0,-0", "`-0` is the same value as `0`"),
            (
                "controller.kind=impedance,\"impedance\"",
                "the same value as `impedance`",
            ),
            ("controller..duty=0:1:0.1", "empty component"),
        ] {
            let e = Axis::parse(arg).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--grid {arg}:")) && e.contains(needle),
                "{arg}: {e}"
            );
        }
    }

    #[test]
    fn points_are_row_major_and_keys_distinct() {
        let g = Grid::new(vec![
            Axis::parse("environment.stiffness=10,20").unwrap(),
            Axis::parse("controller.duty=0:1:0.5").unwrap(),
        ])
        .unwrap();
        assert_eq!(g.len(), 6);
        assert_eq!(g.coords(4), vec![1, 1]);
        assert_eq!(g.describe(5), "environment.stiffness=20, controller.duty=1");
        let dup = Grid::new(vec![
            Axis::parse("controller.duty=0,1").unwrap(),
            Axis::parse("controller.duty=0:1:0.5").unwrap(),
        ]);
        assert!(dup.unwrap_err().to_string().contains("already swept"));
    }
}
