//! `metadata.yaml` of a bag directory, version 9 (Jazzy), as `ros2 bag record` leaves
//! it; the same document (without the `rosbag2_bagfile_information` wrapper) goes
//! into each MCAP file's `rosbag2` metadata record. Reading accepts versions 4-9 (the
//! QoS profiles were a YAML string before 9), so bags of other writers open too.

use crate::qos::QosProfile;
use crate::{BagError, qos};
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The version this crate writes (Jazzy's).
pub const VERSION: u32 = 9;
pub const FILE_NAME: &str = "metadata.yaml";

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Nanoseconds {
    pub nanoseconds: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct NanosecondsSinceEpoch {
    pub nanoseconds_since_epoch: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    pub serialization_format: String,
    #[serde(deserialize_with = "qos_any_version")]
    pub offered_qos_profiles: Vec<QosProfile>,
    #[serde(default)]
    pub type_description_hash: String,
}

/// Version 9 writes a list; 4-8 a YAML string holding one.
fn qos_any_version<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<QosProfile>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Raw {
        List(Vec<QosProfile>),
        Text(String),
    }
    match Raw::deserialize(d)? {
        Raw::List(l) => Ok(l),
        Raw::Text(t) => qos::from_yaml_string(&t).map_err(serde::de::Error::custom),
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicInformation {
    pub topic_metadata: TopicMetadata,
    pub message_count: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInformation {
    pub path: String,
    pub starting_time: NanosecondsSinceEpoch,
    pub duration: Nanoseconds,
    pub message_count: u64,
}

/// `rosbag2_storage::BagMetadata`, field order as rosbag2 writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagMetadata {
    pub version: u32,
    pub storage_identifier: String,
    pub duration: Nanoseconds,
    pub starting_time: NanosecondsSinceEpoch,
    pub message_count: u64,
    pub topics_with_message_count: Vec<TopicInformation>,
    #[serde(default)]
    pub compression_format: String,
    #[serde(default)]
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    #[serde(default)]
    pub files: Vec<FileInformation>,
    /// rosbag2 writes `~` when empty.
    #[serde(default)]
    pub custom_data: Option<BTreeMap<String, String>>,
    #[serde(default)]
    pub ros_distro: String,
}

#[derive(Serialize, Deserialize)]
struct Wrapper {
    rosbag2_bagfile_information: BagMetadata,
}

impl BagMetadata {
    /// The document of metadata.yaml.
    pub fn to_yaml(&self) -> Result<String, serde_yaml_ng::Error> {
        serde_yaml_ng::to_string(&Wrapper {
            rosbag2_bagfile_information: self.clone(),
        })
    }

    /// The `serialized_metadata` value of the MCAP `rosbag2` metadata record.
    pub fn to_record_yaml(&self) -> Result<String, serde_yaml_ng::Error> {
        serde_yaml_ng::to_string(self)
    }

    /// Parses either form (wrapped, as in metadata.yaml, or bare, as in the record).
    pub fn from_yaml(text: &str) -> Result<BagMetadata, serde_yaml_ng::Error> {
        serde_yaml_ng::from_str::<Wrapper>(text)
            .map(|w| w.rosbag2_bagfile_information)
            .or_else(|_| serde_yaml_ng::from_str::<BagMetadata>(text))
    }

    /// Reads `dir/metadata.yaml`.
    pub fn read_dir(dir: &Path) -> Result<BagMetadata, BagError> {
        let path = dir.join(FILE_NAME);
        let text = std::fs::read_to_string(&path).map_err(|source| BagError::Io {
            path: path.clone(),
            source,
        })?;
        BagMetadata::from_yaml(&text).map_err(|source| BagError::Metadata { path, source })
    }

    /// Writes `dir/metadata.yaml` (through a temporary file, so a reader never sees
    /// half a document).
    pub fn write_dir(&self, dir: &Path) -> Result<(), BagError> {
        let path = dir.join(FILE_NAME);
        let text = self.to_yaml().map_err(|source| BagError::Metadata {
            path: path.clone(),
            source,
        })?;
        let tmp = dir.join(format!(".{FILE_NAME}.tmp"));
        let io = |source| BagError::Io {
            path: path.clone(),
            source,
        };
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, &path).map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> BagMetadata {
        BagMetadata {
            version: VERSION,
            storage_identifier: "mcap".into(),
            duration: Nanoseconds { nanoseconds: 5 },
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: 7,
            },
            message_count: 1,
            topics_with_message_count: vec![TopicInformation {
                topic_metadata: TopicMetadata {
                    name: "/a".into(),
                    type_name: "std_msgs/msg/String".into(),
                    serialization_format: "cdr".into(),
                    offered_qos_profiles: vec![QosProfile::publisher_default()],
                    type_description_hash: "RIHS01_x".into(),
                },
                message_count: 1,
            }],
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec!["b_0.mcap".into()],
            files: vec![],
            custom_data: None,
            ros_distro: "jazzy".into(),
        }
    }

    #[test]
    fn both_forms_round_trip() {
        let m = sample();
        let yaml = m.to_yaml().unwrap();
        assert!(yaml.starts_with("rosbag2_bagfile_information:\n  version: 9\n"));
        assert_eq!(BagMetadata::from_yaml(&yaml).unwrap(), m);
        assert_eq!(
            BagMetadata::from_yaml(&m.to_record_yaml().unwrap()).unwrap(),
            m
        );
    }

    #[test]
    fn version_8_qos_strings_are_read() {
        let mut yaml = sample().to_yaml().unwrap();
        let list = crate::qos::to_yaml_string(&[QosProfile::publisher_default()]);
        let start = yaml.find("offered_qos_profiles:").unwrap();
        let end = yaml.find("type_description_hash").unwrap();
        let line_start = yaml[..start].rfind('\n').unwrap() + 1;
        let indent = yaml[line_start..start].to_owned();
        let quoted = format!("offered_qos_profiles: {list:?}\n{indent}");
        yaml.replace_range(start..end, &quoted);
        let m = BagMetadata::from_yaml(&yaml).unwrap();
        assert_eq!(
            m.topics_with_message_count[0]
                .topic_metadata
                .offered_qos_profiles,
            vec![QosProfile::publisher_default()]
        );
    }
}
