//! Rebuilding metadata.yaml from what the files hold, like `ros2 bag reindex`: after a
//! killed recorder the bag directory has its .mcap files but no metadata, which
//! rosbag2 tools and rosbags need.

use crate::metadata::{
    BagMetadata, FileInformation, Nanoseconds, NanosecondsSinceEpoch, TopicInformation,
    TopicMetadata, VERSION,
};
use crate::{BagError, BagReader};

/// Reads every file of the bag at `dir` and writes its metadata.yaml.
pub fn reindex(dir: &std::path::Path) -> Result<BagMetadata, BagError> {
    let reader = BagReader::open(dir)?;
    let mut files = Vec::new();
    let mut topics: Vec<TopicInformation> = Vec::new();
    let (mut start, mut end, mut total) = (u64::MAX, 0u64, 0u64);
    for path in reader.files() {
        let report = BagReader::open(path)?.summarize()?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        files.push(FileInformation {
            path: name,
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: report.start_ns.unwrap_or(0),
            },
            duration: Nanoseconds {
                nanoseconds: report.duration_ns(),
            },
            message_count: report.messages,
        });
        if let (Some(s), Some(e)) = (report.start_ns, report.end_ns) {
            start = start.min(s);
            end = end.max(e);
        }
        total += report.messages;
        for t in report.topics {
            match topics.iter_mut().find(|x| x.topic_metadata.name == t.name) {
                Some(x) => x.message_count += t.count,
                None => topics.push(TopicInformation {
                    topic_metadata: TopicMetadata {
                        name: t.name,
                        type_name: t.type_name,
                        serialization_format: t.message_encoding,
                        offered_qos_profiles: t.offered_qos,
                        type_description_hash: t.type_hash,
                    },
                    message_count: t.count,
                }),
            }
        }
    }
    let start = if total == 0 { 0 } else { start };
    let metadata = BagMetadata {
        version: VERSION,
        storage_identifier: "mcap".into(),
        duration: Nanoseconds {
            nanoseconds: end.saturating_sub(start),
        },
        starting_time: NanosecondsSinceEpoch {
            nanoseconds_since_epoch: start,
        },
        message_count: total,
        topics_with_message_count: topics,
        compression_format: String::new(),
        compression_mode: String::new(),
        relative_file_paths: files.iter().map(|f| f.path.clone()).collect(),
        files,
        custom_data: None,
        ros_distro: "jazzy".into(),
    };
    metadata.write_dir(dir)?;
    Ok(metadata)
}
