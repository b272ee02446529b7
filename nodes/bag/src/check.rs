//! `bag_info --check`: decode every message of a type auv_msgs knows and report each
//! one that does not decode, with topic and location; also notice a schema text that
//! differs from ours for the same type name (a payload/schema mismatch waiting to
//! happen when the definitions drifted).

use crate::reader::BagReader;
use crate::{BagError, ReadReport, types};
use std::collections::BTreeMap;
use std::ops::ControlFlow;

/// A message that did not decode as its schema's type.
#[derive(Debug, Clone, PartialEq)]
pub struct BadMessage {
    pub topic: String,
    pub type_name: String,
    /// `file@offset[ (message i of the chunk)]`.
    pub location: String,
    pub log_time_ns: u64,
    pub reason: String,
}

impl std::fmt::Display for BadMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "topic {} ({}) at {}, log time {} ns: {}",
            self.topic, self.type_name, self.location, self.log_time_ns, self.reason
        )
    }
}

/// The outcome of a check.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    pub read: ReadReport,
    /// Messages decoded successfully.
    pub decoded: u64,
    pub bad: Vec<BadMessage>,
    /// Messages per type that were not decoded: types this stack does not know.
    pub unknown_types: BTreeMap<String, u64>,
    /// Topics whose schema text differs from auv_msgs' for the same type.
    pub schema_differs: Vec<String>,
}

impl CheckReport {
    /// Nothing wrong: every known message decoded and the files are intact.
    pub fn is_clean(&self) -> bool {
        self.bad.is_empty() && self.read.problems.is_empty()
    }
}

/// Decodes every message of `reader`'s bag.
pub fn check_bag(reader: &BagReader) -> Result<CheckReport, BagError> {
    let mut report = CheckReport::default();
    let mut schema_seen: BTreeMap<String, bool> = BTreeMap::new();
    let read = reader.read(|m| {
        let type_name = m.type_name();
        if !schema_seen.contains_key(m.topic()) {
            let ours = types::schema_text(type_name).ok();
            let differs = ours.is_some_and(|ours| ours.trim() != m.channel.schema_text.trim());
            schema_seen.insert(m.topic().to_owned(), differs);
            if differs {
                report.schema_differs.push(m.topic().to_owned());
            }
        }
        let decodable =
            m.channel.message_encoding == "cdr" && m.channel.schema_encoding == "ros2msg";
        match decodable
            .then(|| types::check_payload(type_name, m.data))
            .flatten()
        {
            Some(Ok(())) => report.decoded += 1,
            Some(Err(e)) => report.bad.push(BadMessage {
                topic: m.topic().to_owned(),
                type_name: type_name.to_owned(),
                location: m.location(),
                log_time_ns: m.log_time_ns,
                reason: e.to_string(),
            }),
            None => {
                *report
                    .unknown_types
                    .entry(type_name.to_owned())
                    .or_default() += 1
            }
        }
        ControlFlow::Continue(())
    })?;
    report.read = read;
    Ok(report)
}
