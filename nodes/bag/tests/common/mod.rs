//! Shared by the bag tests: fresh scratch directories and the sample's messages.
#![allow(dead_code)]

use std::path::PathBuf;

/// An empty scratch directory for `name`, unique to this process; the bag goes in
/// `<it>/bag` (which must not exist yet, as for `ros2 bag record -o`).
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("auv_bag_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every message of `steps` sample steps: (topic, CDR), in write order.
pub fn sample_messages(steps: u64) -> Vec<(String, Vec<u8>)> {
    (0..steps)
        .flat_map(|i| auv_bag::sample::step(i).unwrap())
        .map(|(topic, _, data)| (topic.to_owned(), data))
        .collect()
}

/// The single .mcap file of a one-file bag.
pub fn only_file(bag: &std::path::Path) -> PathBuf {
    let files: Vec<PathBuf> = std::fs::read_dir(bag)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files[0].clone()
}
