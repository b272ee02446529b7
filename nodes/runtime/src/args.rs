//! The `--ros-args` command-line conventions of ROS 2 (rcl), so our binaries take the
//! same arguments as any ROS node: `-p name:=value`, `--params-file FILE`,
//! `-r from:=to`, `-r __ns:=/ns`, `-r __node:=name`, `--log-level LEVEL`.

use std::path::PathBuf;

/// Why the command line could not be understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ArgsError {
    #[error("`{flag}` needs a value after it")]
    MissingValue { flag: String },
    #[error("`{0}` is not of the form NAME:=VALUE")]
    NotAssignment(String),
    #[error(
        "unknown ROS argument `{0}` (supported: -p/--param, --params-file, -r/--remap, --log-level, --enclave, --disable-rosout-logs, --disable-stdout-logs)"
    )]
    Unknown(String),
    #[error("log level `{0}` is not one of debug, info, warn, error, fatal")]
    LogLevel(String),
}

/// One `-r FROM:=TO` rule, optionally limited to one node (`node:FROM:=TO`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remap {
    pub node: Option<String>,
    pub from: String,
    pub to: String,
}

/// Everything rcl would take from the command line, plus the arguments that are not
/// ROS arguments, left for the binary's own flags.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RosArgs {
    /// Arguments outside `--ros-args ... [--]`, without the program name.
    pub user: Vec<String>,
    pub remaps: Vec<Remap>,
    /// `-p NAME:=VALUE` in order; VALUE is YAML, as in rcl.
    pub params: Vec<(String, String)>,
    pub params_files: Vec<PathBuf>,
    pub log_level: Option<log::LevelFilter>,
    pub rosout_logs: bool,
    pub stdout_logs: bool,
}

fn assignment(s: &str) -> Result<(String, String), ArgsError> {
    s.split_once(":=")
        .filter(|(name, _)| !name.is_empty())
        .map(|(a, b)| (a.to_owned(), b.to_owned()))
        .ok_or_else(|| ArgsError::NotAssignment(s.to_owned()))
}

fn level(s: &str) -> Result<log::LevelFilter, ArgsError> {
    // `--log-level name:=level` sets a logger's level; we have one logger per node.
    let value = s.rsplit_once(":=").map_or(s, |(_, v)| v);
    match value.to_ascii_lowercase().as_str() {
        "debug" => Ok(log::LevelFilter::Debug),
        "info" => Ok(log::LevelFilter::Info),
        "warn" => Ok(log::LevelFilter::Warn),
        "error" | "fatal" => Ok(log::LevelFilter::Error),
        _ => Err(ArgsError::LogLevel(s.to_owned())),
    }
}

impl RosArgs {
    /// Parses arguments as they come from `std::env::args().skip(1)`.
    pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<RosArgs, ArgsError> {
        let mut out = RosArgs {
            rosout_logs: true,
            stdout_logs: true,
            ..RosArgs::default()
        };
        let mut args = args.into_iter();
        let mut in_ros = false;
        while let Some(arg) = args.next() {
            if arg == "--ros-args" {
                in_ros = true;
                continue;
            }
            if !in_ros {
                out.user.push(arg);
                continue;
            }
            let mut value = |flag: &str| {
                args.next().ok_or_else(|| ArgsError::MissingValue {
                    flag: flag.to_owned(),
                })
            };
            match arg.as_str() {
                "--" => in_ros = false,
                "-p" | "--param" => out.params.push(assignment(&value(&arg)?)?),
                "--params-file" => out.params_files.push(value(&arg)?.into()),
                "-r" | "--remap" => {
                    let rule = value(&arg)?;
                    let (lhs, to) = assignment(&rule)?;
                    let (node, from) = match lhs.split_once(':') {
                        Some((node, from)) => (Some(node.to_owned()), from.to_owned()),
                        None => (None, lhs),
                    };
                    out.remaps.push(Remap { node, from, to });
                }
                "--log-level" => out.log_level = Some(level(&value(&arg)?)?),
                "-e" | "--enclave" => drop(value(&arg)?),
                "--disable-rosout-logs" => out.rosout_logs = false,
                "--disable-stdout-logs" => out.stdout_logs = false,
                "--enable-rosout-logs" => out.rosout_logs = true,
                "--enable-stdout-logs" => out.stdout_logs = true,
                _ => return Err(ArgsError::Unknown(arg)),
            }
        }
        Ok(out)
    }

    /// The last `__<key>:=` special remap that applies to `node` (e.g. `__ns`).
    pub fn special(&self, key: &str, node: &str) -> Option<&str> {
        self.remaps
            .iter()
            .rev()
            .find(|r| r.from == key && r.node.as_deref().is_none_or(|n| n == node))
            .map(|r| r.to.as_str())
    }
}

/// Whether the process was asked for `--help`/`-h` before any `--ros-args`: checked
/// before a node starts, so help never touches the network.
pub fn help_requested() -> bool {
    std::env::args()
        .skip(1)
        .take_while(|a| a != "--ros-args")
        .any(|a| a == "--help" || a == "-h")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<RosArgs, ArgsError> {
        RosArgs::parse(s.split_whitespace().map(str::to_owned))
    }

    #[test]
    fn splits_user_and_ros_arguments() {
        let a = parse(
            "--help --ros-args -r __ns:=/test -p rate_hz:=3 --params-file p.yaml -- --seed 4",
        )
        .unwrap();
        assert_eq!(a.user, ["--help", "--seed", "4"]);
        assert_eq!(a.params, [("rate_hz".to_owned(), "3".to_owned())]);
        assert_eq!(a.params_files, [PathBuf::from("p.yaml")]);
        assert_eq!(a.special("__ns", "any"), Some("/test"));
    }

    #[test]
    fn node_targeted_remaps_apply_to_that_node_only() {
        let a = parse("--ros-args -r sim:__node:=sim2 -r odom:=/gt/odom -r other:odom:=x").unwrap();
        assert_eq!(a.special("__node", "sim"), Some("sim2"));
        assert_eq!(a.special("__node", "policy"), None);
        assert_eq!(
            a.remaps[1],
            Remap {
                node: None,
                from: "odom".into(),
                to: "/gt/odom".into()
            }
        );
    }

    #[test]
    fn log_levels_and_flags() {
        let a = parse("--ros-args --log-level DEBUG --disable-rosout-logs").unwrap();
        assert_eq!(a.log_level, Some(log::LevelFilter::Debug));
        assert!(!a.rosout_logs && a.stdout_logs);
        assert_eq!(
            parse("--ros-args --log-level loud"),
            Err(ArgsError::LogLevel("loud".into()))
        );
    }

    #[test]
    fn malformed_arguments_are_named() {
        assert_eq!(
            parse("--ros-args -p rate"),
            Err(ArgsError::NotAssignment("rate".into()))
        );
        assert_eq!(
            parse("--ros-args -p"),
            Err(ArgsError::MissingValue { flag: "-p".into() })
        );
        assert_eq!(
            parse("--ros-args --bogus"),
            Err(ArgsError::Unknown("--bogus".into()))
        );
    }
}
