//! ROS arguments and parameter files, as every node resolves its parameters at start:
//! the input's first line is the command line after the program name, the rest a
//! `--params-file` YAML. Accepted values must satisfy their declared type and range.

use auv_runtime::ParameterValue;
use auv_runtime::RosArgs;
use auv_runtime::params::{ParamSpec, Params, parse_value};

const NODE: &str = "/girona500/girona_sim";

/// Declarations of each kind a node uses.
fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::double("rate_hz", 10.0, "publish rate [Hz]").range(0.1, 1000.0),
        ParamSpec::integer("seed", 0, "seed").range(0.0, 1e9),
        ParamSpec::string("scenario", "scenarios/maze_simple.yaml", "scenario file"),
        ParamSpec::bool("lockstep", false, "lockstep mode"),
        ParamSpec::double_array("beams", &[-60.0, 0.0, 60.0], "beam angles [deg]"),
        ParamSpec::string_array("topics", &["sonar/scan"], "topics"),
    ]
}

/// Accepted: the arguments parsed and every value resolved.
pub fn run(data: &[u8]) -> bool {
    let text = String::from_utf8_lossy(data);
    let (line, file) = text.split_once('\n').unwrap_or((&text, ""));
    for word in line.split(' ') {
        let _ = parse_value(word.rsplit(":=").next().unwrap_or(word));
    }
    let mut args: Vec<String> = line.split(' ').map(str::to_owned).collect();
    if !file.is_empty() {
        let path = crate::scratch_file("params", "yaml", file.as_bytes());
        args.extend(["--ros-args".into(), "--params-file".into()]);
        args.push(path.display().to_string());
    }
    let Ok(args) = RosArgs::parse(args) else {
        return false;
    };
    let specs = specs();
    let Ok(params) = Params::resolve(&specs, &args, NODE) else {
        return false;
    };
    for spec in &specs {
        let value = params.values[spec.name].clone();
        assert!(
            spec.check(value.clone(), "fuzz").is_ok(),
            "{} resolved to {value:?}, which its declaration refuses",
            spec.name
        );
        if let ParameterValue::Double(v) = value {
            assert!(v.is_finite(), "{} resolved to {v}", spec.name);
        }
    }
    true
}

pub fn seeds() -> Vec<Vec<u8>> {
    [
        "--ros-args -p scenario:=scenarios/maze_simple.yaml -p seed:=3 -r __ns:=/auv\n",
        "--ros-args -p rate_hz:=10.0 -p lockstep:=true --log-level debug\n",
        "--ros-args -p beams:=[-60.0,0.0,60.0]\n",
        "--seed 4 --ros-args -p rate_hz:=20\n/**:\n  ros__parameters:\n    rate_hz: 5.0\n    other: 1\n/girona500/girona_sim:\n  ros__parameters:\n    seed: 7\n    topics: [a, b]\n    beams: [1.0, 2.5]\n",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect()
}
