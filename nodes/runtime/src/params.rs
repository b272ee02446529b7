//! Node parameters: declared specs (type, default, range), values resolved as rcl
//! does (defaults, then `--params-file` files in order, then `-p` overrides), and the
//! same checks for values set later from `ros2 param set` / rclpy.

use crate::args::RosArgs;
use ros2_client::ParameterValue;
use serde_yaml_ng::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// Why a parameter value was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("unknown parameter `{name}` (from {origin}); this node declares: {known}")]
    Unknown {
        name: String,
        origin: String,
        known: String,
    },
    #[error("parameter `{name}` (from {origin}) must be {expected}, got {found}")]
    WrongType {
        name: String,
        origin: String,
        expected: &'static str,
        found: String,
    },
    #[error("parameter `{name}` (from {origin}) = {value} is outside [{min}, {max}]")]
    OutOfRange {
        name: String,
        origin: String,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("parameter `{name}` (from {origin}) has a non-finite value {value}")]
    NotFinite {
        name: String,
        origin: String,
        value: f64,
    },
    #[error("cannot read parameters file {path}: {reason}")]
    File { path: String, reason: String },
    #[error("parameters file {path}: {reason}")]
    FileFormat { path: String, reason: String },
    #[error("parameter `{0}` is not declared by this node")]
    Undeclared(String),
}

/// The type of a parameter, as ROS 2 names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    Bool,
    Integer,
    Double,
    String,
    BoolArray,
    IntegerArray,
    DoubleArray,
    StringArray,
}

impl ParamType {
    fn of(value: &ParameterValue) -> Option<ParamType> {
        Some(match value {
            ParameterValue::Boolean(_) => ParamType::Bool,
            ParameterValue::Integer(_) => ParamType::Integer,
            ParameterValue::Double(_) => ParamType::Double,
            ParameterValue::String(_) => ParamType::String,
            ParameterValue::BooleanArray(_) => ParamType::BoolArray,
            ParameterValue::IntegerArray(_) => ParamType::IntegerArray,
            ParameterValue::DoubleArray(_) => ParamType::DoubleArray,
            ParameterValue::StringArray(_) => ParamType::StringArray,
            ParameterValue::NotSet | ParameterValue::ByteArray(_) => return None,
        })
    }

    fn name(self) -> &'static str {
        match self {
            ParamType::Bool => "a bool",
            ParamType::Integer => "an integer",
            ParamType::Double => "a double",
            ParamType::String => "a string",
            ParamType::BoolArray => "a bool array",
            ParamType::IntegerArray => "an integer array",
            ParamType::DoubleArray => "a double array",
            ParamType::StringArray => "a string array",
        }
    }
}

/// One declared parameter. Numbers may carry an inclusive range that applies to every
/// element of an array too.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub default: ParameterValue,
    pub description: &'static str,
    pub range: Option<(f64, f64)>,
}

impl ParamSpec {
    pub fn new(name: &'static str, default: ParameterValue, description: &'static str) -> Self {
        ParamSpec {
            name,
            default,
            description,
            range: None,
        }
    }
    pub fn bool(name: &'static str, default: bool, description: &'static str) -> Self {
        Self::new(name, ParameterValue::Boolean(default), description)
    }
    pub fn integer(name: &'static str, default: i64, description: &'static str) -> Self {
        Self::new(name, ParameterValue::Integer(default), description)
    }
    pub fn double(name: &'static str, default: f64, description: &'static str) -> Self {
        Self::new(name, ParameterValue::Double(default), description)
    }
    pub fn string(name: &'static str, default: &str, description: &'static str) -> Self {
        Self::new(
            name,
            ParameterValue::String(default.to_owned()),
            description,
        )
    }
    pub fn double_array(name: &'static str, default: &[f64], description: &'static str) -> Self {
        Self::new(
            name,
            ParameterValue::DoubleArray(default.to_vec()),
            description,
        )
    }
    pub fn string_array(name: &'static str, default: &[&str], description: &'static str) -> Self {
        let values = default.iter().map(|s| s.to_string()).collect();
        Self::new(name, ParameterValue::StringArray(values), description)
    }
    /// Inclusive bounds for a numeric parameter.
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }

    fn kind(&self) -> ParamType {
        ParamType::of(&self.default).unwrap_or(ParamType::String)
    }

    /// Its type in words ("a double", "an integer array").
    pub fn type_name(&self) -> &'static str {
        self.kind().name()
    }

    /// Checks `value` against this spec; an integer is accepted for a double (as a
    /// user writing `-p gain:=2` means 2.0).
    pub fn check(&self, value: ParameterValue, source: &str) -> Result<ParameterValue, ParamError> {
        let value = match (self.kind(), value) {
            (ParamType::Double, ParameterValue::Integer(i)) => ParameterValue::Double(i as f64),
            (ParamType::DoubleArray, ParameterValue::IntegerArray(v)) => {
                ParameterValue::DoubleArray(v.into_iter().map(|i| i as f64).collect())
            }
            (_, v) => v,
        };
        let found = ParamType::of(&value);
        if found != Some(self.kind()) {
            return Err(ParamError::WrongType {
                name: self.name.to_owned(),
                origin: source.to_owned(),
                expected: self.kind().name(),
                found: describe(&value),
            });
        }
        let numbers: Vec<f64> = match &value {
            ParameterValue::Integer(i) => vec![*i as f64],
            ParameterValue::Double(d) => vec![*d],
            ParameterValue::IntegerArray(v) => v.iter().map(|&i| i as f64).collect(),
            ParameterValue::DoubleArray(v) => v.clone(),
            _ => vec![],
        };
        for &x in &numbers {
            if !x.is_finite() {
                return Err(ParamError::NotFinite {
                    name: self.name.to_owned(),
                    origin: source.to_owned(),
                    value: x,
                });
            }
            if let Some((min, max)) = self.range
                && !(min..=max).contains(&x)
            {
                return Err(ParamError::OutOfRange {
                    name: self.name.to_owned(),
                    origin: source.to_owned(),
                    value: x,
                    min,
                    max,
                });
            }
        }
        Ok(value)
    }
}

fn describe(value: &ParameterValue) -> String {
    match ParamType::of(value) {
        Some(t) => format!("{} {}", t.name(), plain(value)),
        None => plain(value),
    }
}

/// A parameter value as a user writes it: `0.5`, `true`, `"text"`, `[1, 2]`.
pub fn plain(value: &ParameterValue) -> String {
    fn list<T>(items: &[T], item: impl Fn(&T) -> String) -> String {
        format!(
            "[{}]",
            items.iter().map(item).collect::<Vec<_>>().join(", ")
        )
    }
    match value {
        ParameterValue::NotSet => "not set".to_owned(),
        ParameterValue::Boolean(b) => b.to_string(),
        ParameterValue::Integer(i) => i.to_string(),
        ParameterValue::Double(d) => format!("{d:?}"),
        ParameterValue::String(s) => format!("{s:?}"),
        ParameterValue::ByteArray(b) => list(b, u8::to_string),
        ParameterValue::BooleanArray(b) => list(b, bool::to_string),
        ParameterValue::IntegerArray(i) => list(i, i64::to_string),
        ParameterValue::DoubleArray(d) => list(d, |v| format!("{v:?}")),
        ParameterValue::StringArray(s) => list(s, |v| format!("{v:?}")),
    }
}

/// YAML (as rcl reads `-p` values and parameter files) to a parameter value.
fn from_yaml(value: &Value) -> Option<ParameterValue> {
    Some(match value {
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Number(n) if n.is_i64() => ParameterValue::Integer(n.as_i64()?),
        Value::Number(n) => ParameterValue::Double(n.as_f64()?),
        Value::String(s) => ParameterValue::String(s.clone()),
        Value::Sequence(items) => {
            let all = |f: fn(&Value) -> bool| items.iter().all(f);
            if all(Value::is_bool) {
                ParameterValue::BooleanArray(items.iter().filter_map(Value::as_bool).collect())
            } else if all(Value::is_i64) {
                ParameterValue::IntegerArray(items.iter().filter_map(Value::as_i64).collect())
            } else if all(Value::is_number) {
                ParameterValue::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
            } else if all(Value::is_string) {
                let strings = items.iter().filter_map(|v| v.as_str().map(str::to_owned));
                ParameterValue::StringArray(strings.collect())
            } else {
                return None;
            }
        }
        _ => return None,
    })
}

/// Parses a `-p` value the way rcl does: as a YAML scalar or flow sequence.
pub fn parse_value(text: &str) -> Option<ParameterValue> {
    if text.is_empty() {
        return Some(ParameterValue::String(String::new()));
    }
    from_yaml(&serde_yaml_ng::from_str(text).ok()?)
}

/// Whether a parameter-file node key (`/**`, `/ns/*`, `/ns/node`, `node`) matches the
/// fully qualified node name: `*` is one name segment, `**` any number; a key
/// without a leading `/` is taken from the root namespace, as rcl does.
pub fn node_key_matches(key: &str, fq_name: &str) -> bool {
    fn rec(pattern: &[&str], name: &[&str]) -> bool {
        match (pattern.first(), name.first()) {
            (None, None) => true,
            (Some(&"**"), _) => {
                rec(&pattern[1..], name) || (!name.is_empty() && rec(pattern, &name[1..]))
            }
            (Some(p), Some(n)) => (*p == "*" || p == n) && rec(&pattern[1..], &name[1..]),
            _ => false,
        }
    }
    let pattern: Vec<&str> = key.trim_start_matches('/').split('/').collect();
    let name: Vec<&str> = fq_name.trim_start_matches('/').split('/').collect();
    rec(&pattern, &name)
}

/// Nested maps under `ros__parameters` become dotted names (`a: {b: 1}` is `a.b`).
fn flatten(prefix: &str, value: &Value, out: &mut Vec<(String, Value)>) {
    match value {
        Value::Mapping(map) => {
            for (k, v) in map {
                let key = match k {
                    Value::String(s) => s.clone(),
                    other => serde_yaml_ng::to_string(other)
                        .unwrap_or_default()
                        .trim()
                        .to_owned(),
                };
                let name = if prefix.is_empty() {
                    key
                } else {
                    format!("{prefix}.{key}")
                };
                flatten(&name, v, out);
            }
        }
        _ => out.push((prefix.to_owned(), value.clone())),
    }
}

/// Parameter assignments of one file that apply to `fq_name`, each with whether it
/// came from a section naming this node (rather than a wildcard).
fn file_assignments(path: &Path, fq_name: &str) -> Result<Vec<(String, Value, bool)>, ParamError> {
    let display = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ParamError::File {
        path: display.clone(),
        reason: e.to_string(),
    })?;
    let format = |reason: String| ParamError::FileFormat {
        path: display.clone(),
        reason,
    };
    let root: Value = serde_yaml_ng::from_str(&text).map_err(|e| format(e.to_string()))?;
    let Value::Mapping(nodes) = root else {
        return Err(format(
            "top level must map node names to `ros__parameters`".into(),
        ));
    };
    let mut out = Vec::new();
    for (key, section) in &nodes {
        let key = key
            .as_str()
            .ok_or_else(|| format(format!("node key {key:?} is not a string")))?;
        if !node_key_matches(key, fq_name) {
            continue;
        }
        let params = section
            .get("ros__parameters")
            .ok_or_else(|| format(format!("section `{key}` has no `ros__parameters`")))?;
        let mut flat = Vec::new();
        flatten("", params, &mut flat);
        let specific = !key.contains('*');
        out.extend(flat.into_iter().map(|(n, v)| (n, v, specific)));
    }
    Ok(out)
}

/// Resolved, checked values of every declared parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub values: BTreeMap<String, ParameterValue>,
    /// Names set in wildcard sections (`/**`) that this node does not declare: other
    /// nodes' parameters, reported as a warning rather than an error.
    pub ignored: Vec<String>,
}

impl Params {
    /// Defaults, then each `--params-file`, then each `-p`, every value checked.
    pub fn resolve(
        specs: &[ParamSpec],
        args: &RosArgs,
        fq_name: &str,
    ) -> Result<Params, ParamError> {
        let mut values: BTreeMap<String, ParameterValue> = specs
            .iter()
            .map(|s| (s.name.to_owned(), s.default.clone()))
            .collect();
        let mut ignored = Vec::new();
        let known = || specs.iter().map(|s| s.name).collect::<Vec<_>>().join(", ");
        let mut assign = |name: &str,
                          value: Option<ParameterValue>,
                          raw: String,
                          source: String,
                          specific: bool| {
            let Some(spec) = specs.iter().find(|s| s.name == name) else {
                if specific {
                    return Err(ParamError::Unknown {
                        name: name.to_owned(),
                        origin: source,
                        known: known(),
                    });
                }
                ignored.push(name.to_owned());
                return Ok(());
            };
            let value = value.ok_or_else(|| ParamError::WrongType {
                name: name.to_owned(),
                origin: source.clone(),
                expected: spec.kind().name(),
                found: raw,
            })?;
            values.insert(name.to_owned(), spec.check(value, &source)?);
            Ok(())
        };
        for path in &args.params_files {
            for (name, value, specific) in file_assignments(path, fq_name)? {
                let raw = serde_yaml_ng::to_string(&value)
                    .unwrap_or_default()
                    .trim()
                    .to_owned();
                assign(
                    &name,
                    from_yaml(&value),
                    raw,
                    path.display().to_string(),
                    specific,
                )?;
            }
        }
        for (name, raw) in &args.params {
            assign(
                name,
                parse_value(raw),
                raw.clone(),
                format!("-p {name}:={raw}"),
                true,
            )?;
        }
        Ok(Params { values, ignored })
    }
}

/// The parameter list `<node> --help` prints: name, default and description, one
/// per line, names aligned.
pub fn help_table(specs: &[ParamSpec]) -> String {
    let width = specs.iter().map(|s| s.name.len()).max().unwrap_or(0);
    specs
        .iter()
        .map(|s| {
            let default = plain(&s.default);
            format!(
                "  {:<width$}  {}  (default {default})\n",
                s.name, s.description
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn specs() -> Vec<ParamSpec> {
        vec![
            ParamSpec::double("rate_hz", 10.0, "publish rate [Hz]").range(0.1, 1000.0),
            ParamSpec::integer("beams", 5, "number of beams").range(1.0, 64.0),
            ParamSpec::string("frame_id", "girona500/sonar", "frame"),
            ParamSpec::bool("use_sim_time", false, "follow /clock"),
            ParamSpec::double_array("angles_deg", &[-60.0, 0.0, 60.0], "beam angles [deg]"),
        ]
    }

    fn args(ros: &str) -> RosArgs {
        RosArgs::parse(ros.split_whitespace().map(str::to_owned)).unwrap()
    }

    #[test]
    fn values_parse_as_yaml() {
        assert_eq!(parse_value("3"), Some(ParameterValue::Integer(3)));
        assert_eq!(parse_value("3.5"), Some(ParameterValue::Double(3.5)));
        assert_eq!(parse_value("true"), Some(ParameterValue::Boolean(true)));
        assert_eq!(parse_value("'3'"), Some(ParameterValue::String("3".into())));
        assert_eq!(
            parse_value("[1, 2.5]"),
            Some(ParameterValue::DoubleArray(vec![1.0, 2.5]))
        );
        assert_eq!(
            parse_value("[a, b]"),
            Some(ParameterValue::StringArray(vec!["a".into(), "b".into()]))
        );
        assert_eq!(parse_value("[1, a]"), None);
    }

    #[test]
    fn overrides_apply_in_rcl_order_and_coerce_integers() {
        let dir = std::env::temp_dir().join(format!("auv_params_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("p.yaml");
        std::fs::write(
            &file,
            "/**:\n  ros__parameters:\n    use_sim_time: true\n    other_node_param: 1\n\
             /girona500/sonar:\n  ros__parameters:\n    rate_hz: 20\n    beams: 7\n",
        )
        .unwrap();
        let a = args(&format!(
            "--ros-args --params-file {} -p beams:=9",
            file.display()
        ));
        let p = Params::resolve(&specs(), &a, "/girona500/sonar").unwrap();
        assert_eq!(p.values["rate_hz"], ParameterValue::Double(20.0));
        assert_eq!(p.values["beams"], ParameterValue::Integer(9));
        assert_eq!(p.values["use_sim_time"], ParameterValue::Boolean(true));
        assert_eq!(p.ignored, ["other_node_param"]);
        let other = Params::resolve(&specs(), &a, "/other/sonar").unwrap();
        assert_eq!(other.values["rate_hz"], ParameterValue::Double(10.0));
    }

    #[test]
    fn wrong_parameters_are_named_errors() {
        let e = Params::resolve(&specs(), &args("--ros-args -p rte_hz:=3"), "/n").unwrap_err();
        assert!(
            matches!(e, ParamError::Unknown { ref name, .. } if name == "rte_hz"),
            "{e}"
        );
        assert!(e.to_string().contains("rate_hz"), "{e}");
        let e = Params::resolve(&specs(), &args("--ros-args -p beams:=many"), "/n").unwrap_err();
        assert!(
            matches!(
                e,
                ParamError::WrongType {
                    expected: "an integer",
                    ..
                }
            ),
            "{e}"
        );
        let e = Params::resolve(&specs(), &args("--ros-args -p rate_hz:=0.0"), "/n").unwrap_err();
        assert!(matches!(e, ParamError::OutOfRange { .. }), "{e}");
        let e = Params::resolve(&specs(), &args("--ros-args -p rate_hz:=.nan"), "/n").unwrap_err();
        assert!(matches!(e, ParamError::NotFinite { .. }), "{e}");
        let e = Params::resolve(
            &specs(),
            &args("--ros-args --params-file /nonexistent.yaml"),
            "/n",
        )
        .unwrap_err();
        assert!(matches!(e, ParamError::File { .. }), "{e}");
    }

    #[test]
    fn node_keys_match_like_rcl() {
        assert!(node_key_matches("/**", "/girona500/sim"));
        assert!(node_key_matches("/girona500/*", "/girona500/sim"));
        assert!(node_key_matches("/**/sim", "/a/b/sim"));
        assert!(node_key_matches("sim", "/sim"));
        assert!(!node_key_matches("sim", "/girona500/sim"));
        assert!(!node_key_matches("/girona500/*", "/girona500/a/sim"));
    }
}
