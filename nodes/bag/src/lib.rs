//! Bags: rosbag2-compatible MCAP writer and reader; the `bag_record`, `bag_play` and
//! `bag_info` binaries are thin shells over it.
