//! ROS name resolution and remapping, as rcl does it: relative names live in the
//! node's namespace, `~/` names under the node itself, and `-r from:=to` rules
//! compare fully resolved names.

use crate::args::Remap;

/// Why a name is not a valid ROS name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{name}` is not a valid ROS {kind} name: {reason}")]
pub struct NameError {
    pub name: String,
    pub kind: &'static str,
    pub reason: &'static str,
}

/// Checks a node base name: letters, digits and `_`, not starting with a digit.
pub fn validate_node_name(name: &str) -> Result<(), NameError> {
    let err = |reason| {
        Err(NameError {
            name: name.to_owned(),
            kind: "node",
            reason,
        })
    };
    if name.is_empty() {
        return err("it is empty");
    }
    if name.starts_with(|c: char| c.is_ascii_digit()) {
        return err("it starts with a digit");
    }
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return err("only letters, digits and _ are allowed");
    }
    Ok(())
}

/// Checks and normalises a namespace to `/a/b` form (`/` for the root).
pub fn normalize_namespace(ns: &str) -> Result<String, NameError> {
    let trimmed = ns.trim_end_matches('/');
    let full = if trimmed.starts_with('/') {
        trimmed.to_owned()
    } else {
        format!("/{trimmed}")
    };
    if full == "/" {
        return Ok(full);
    }
    for segment in full[1..].split('/') {
        if segment.is_empty()
            || segment.starts_with(|c: char| c.is_ascii_digit())
            || !segment
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err(NameError {
                name: ns.to_owned(),
                kind: "namespace",
                reason: "each segment needs letters, digits or _, not starting with a digit",
            });
        }
    }
    Ok(full)
}

/// Expands a topic name to its absolute form in `namespace` for node `node`.
pub fn expand(name: &str, namespace: &str, node: &str) -> Result<String, NameError> {
    let bad = |reason| NameError {
        name: name.to_owned(),
        kind: "topic",
        reason,
    };
    let ns = namespace.trim_end_matches('/');
    let full = if let Some(private) = name.strip_prefix("~/") {
        format!("{ns}/{node}/{private}")
    } else if name == "~" {
        format!("{ns}/{node}")
    } else if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("{ns}/{name}")
    };
    if full.len() < 2 || full.ends_with('/') || full.contains("//") {
        return Err(bad("it is empty, ends with / or contains //"));
    }
    let ok = full[1..].split('/').all(|s| {
        !s.starts_with(|c: char| c.is_ascii_digit())
            && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    });
    if !ok {
        return Err(bad(
            "segments need letters, digits or _, not starting with a digit",
        ));
    }
    Ok(full)
}

/// Resolves a topic name: expand, then apply the first remap rule for this node
/// whose expanded `from` equals it.
pub fn resolve(
    name: &str,
    namespace: &str,
    node: &str,
    remaps: &[Remap],
) -> Result<String, NameError> {
    let full = expand(name, namespace, node)?;
    for rule in remaps {
        if rule.from.starts_with("__") || rule.node.as_deref().is_some_and(|n| n != node) {
            continue;
        }
        if expand(&rule.from, namespace, node)? == full {
            return expand(&rule.to, namespace, node);
        }
    }
    Ok(full)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn remap(from: &str, to: &str) -> Remap {
        Remap {
            node: None,
            from: from.into(),
            to: to.into(),
        }
    }

    #[test]
    fn expands_relative_private_and_absolute_names() {
        assert_eq!(
            expand("sonar/scan", "/girona500", "sonar").unwrap(),
            "/girona500/sonar/scan"
        );
        assert_eq!(
            expand("~/stats", "/girona500", "bag").unwrap(),
            "/girona500/bag/stats"
        );
        assert_eq!(expand("/clock", "/girona500", "sim").unwrap(), "/clock");
        assert_eq!(expand("chatter", "/", "talker").unwrap(), "/chatter");
        assert!(expand("a//b", "/", "n").is_err());
        assert!(expand("9lives", "/", "n").is_err());
    }

    #[test]
    fn remaps_compare_resolved_names() {
        let rules = [
            remap("/girona500/dvl/twist", "/other/twist"),
            remap("odom", "gt"),
        ];
        assert_eq!(
            resolve("dvl/twist", "/girona500", "p", &rules).unwrap(),
            "/other/twist"
        );
        assert_eq!(
            resolve("odom", "/girona500", "p", &rules).unwrap(),
            "/girona500/gt"
        );
        assert_eq!(
            resolve("imu", "/girona500", "p", &rules).unwrap(),
            "/girona500/imu"
        );
        let only_sim = [Remap {
            node: Some("sim".into()),
            from: "a".into(),
            to: "b".into(),
        }];
        assert_eq!(resolve("a", "/", "policy", &only_sim).unwrap(), "/a");
        assert_eq!(resolve("a", "/", "sim", &only_sim).unwrap(), "/b");
    }

    #[test]
    fn namespaces_and_node_names_are_checked() {
        assert_eq!(normalize_namespace("test").unwrap(), "/test");
        assert_eq!(normalize_namespace("/a/b/").unwrap(), "/a/b");
        assert_eq!(normalize_namespace("/").unwrap(), "/");
        assert!(normalize_namespace("/a-b").is_err());
        assert!(validate_node_name("girona_sim").is_ok());
        assert!(validate_node_name("1sim").is_err());
        assert!(validate_node_name("sim/x").is_err());
    }
}
