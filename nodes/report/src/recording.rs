//! What a report draws, read from a bag: the vehicle's track, rewards, episode
//! events and a few camera frames with their centre lines, for one episode.

use auv_bag::{BagError, BagReader};
use auv_msgs::RosMessage;
use auv_msgs::auv::{CenterLine, EpisodeEvent, Reward};
use auv_msgs::cdr;
use auv_msgs::image::ImageView;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::sensor_msgs::Image;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;

/// Which episode of the bag to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeChoice {
    /// The first episode with an event in the bag (the whole bag if it has none).
    First,
    Id(u32),
}

/// A camera frame decoded to packed RGB, with the centre lines of its stamp.
pub struct Frame {
    pub t_s: f64,
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
    /// The reward node's extraction (`hough/center_line`).
    pub detected: Option<CenterLine>,
    /// The camera's ground truth (`camera/center_line_truth`).
    pub truth: Option<CenterLine>,
}

/// One episode of a bag, times in sim seconds (header stamps).
#[derive(Default)]
pub struct Recording {
    /// The episode read, if the bag has episode events.
    pub episode: Option<u32>,
    /// Every episode id the bag has events of.
    pub episodes: Vec<u32>,
    /// (t [s], x [m], y [m]) in world ENU.
    pub track: Vec<(f64, f64, f64)>,
    /// (t [s], total reward).
    pub rewards: Vec<(f64, f64)>,
    pub events: Vec<(f64, EpisodeEvent)>,
    /// (t [s], line) of `hough/center_line`.
    pub lines: Vec<(f64, CenterLine)>,
    pub frames: Vec<Frame>,
    /// Camera frames in the episode (`frames` holds a few of them).
    pub frame_count: usize,
    /// Topic -> (messages that failed to decode, first error).
    pub undecodable: BTreeMap<String, (usize, String)>,
}

#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error("episode {wanted} is not in the bag (it has events of episodes {have:?})")]
    NoSuchEpisode { wanted: u32, have: Vec<u32> },
}

const IMAGE: &str = "camera/image_raw";
const DETECTED: &str = "hough/center_line";
const TRUTH: &str = "camera/center_line_truth";

fn secs(stamp_ns: i64) -> f64 {
    stamp_ns as f64 * 1e-9
}

/// Episode id -> [start, end) in sim seconds: from its first event (its RESET) to the
/// first event of the next episode; the first episode reaches back to the bag's start.
fn windows(events: &[(f64, EpisodeEvent)]) -> BTreeMap<u32, (f64, f64)> {
    let mut first: BTreeMap<u32, f64> = BTreeMap::new();
    for (t, e) in events {
        let s = first.entry(e.episode_id).or_insert(*t);
        *s = s.min(*t);
    }
    let starts: Vec<(u32, f64)> = first.into_iter().collect();
    starts
        .iter()
        .enumerate()
        .map(|(k, &(id, t))| {
            let start = if k == 0 { f64::NEG_INFINITY } else { t };
            let end = starts.get(k + 1).map_or(f64::INFINITY, |n| n.1);
            (id, (start, end))
        })
        .collect()
}

/// Reads episode `choice` of the bag at `path`, keeping up to `max_frames` camera
/// frames spread evenly over it.
pub fn read(
    path: &Path,
    choice: EpisodeChoice,
    max_frames: usize,
) -> Result<Recording, RecordingError> {
    let reader = BagReader::open(path)?;
    let mut all = Recording::default();
    let mut image_stamps: Vec<f64> = Vec::new();
    let mut truths: Vec<(f64, CenterLine)> = Vec::new();
    reader.read(|m| {
        let topic = m.topic();
        let mut fail = |e: &dyn std::fmt::Display| {
            all.undecodable
                .entry(topic.to_owned())
                .or_insert_with(|| (0, format!("{}: {e}", m.location())))
                .0 += 1;
        };
        match m.type_name() {
            Odometry::TYPE_NAME => match cdr::decode::<Odometry>(m.data) {
                Ok(o) => {
                    let p = o.pose.pose.position;
                    all.track.push((secs(o.header.stamp.to_nanos()), p.x, p.y));
                }
                Err(e) => fail(&e),
            },
            Reward::TYPE_NAME => match cdr::decode::<Reward>(m.data) {
                Ok(r) => all.rewards.push((secs(r.header.stamp.to_nanos()), r.total)),
                Err(e) => fail(&e),
            },
            EpisodeEvent::TYPE_NAME => match cdr::decode::<EpisodeEvent>(m.data) {
                Ok(e) => all.events.push((secs(e.header.stamp.to_nanos()), e)),
                Err(e) => fail(&e),
            },
            CenterLine::TYPE_NAME if topic.ends_with(DETECTED) || topic.ends_with(TRUTH) => {
                match cdr::decode::<CenterLine>(m.data) {
                    Ok(l) => {
                        let t = secs(l.header.stamp.to_nanos());
                        match topic.ends_with(DETECTED) {
                            true => all.lines.push((t, l)),
                            false => truths.push((t, l)),
                        }
                    }
                    Err(e) => fail(&e),
                }
            }
            Image::TYPE_NAME if topic.ends_with(IMAGE) => {
                match auv_bag::types::header_stamp_nanos(m.data) {
                    Some(ns) => image_stamps.push(secs(ns as i64)),
                    None => fail(&"no header stamp"),
                }
            }
            _ => {}
        }
        ControlFlow::Continue(())
    })?;
    all.events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let windows = windows(&all.events);
    all.episodes = windows.keys().copied().collect();
    let (episode, (start, end)) = match (choice, windows.first_key_value()) {
        (_, None) => (None, (f64::NEG_INFINITY, f64::INFINITY)),
        (EpisodeChoice::First, Some((&id, &w))) => (Some(id), w),
        (EpisodeChoice::Id(id), Some(_)) => match windows.get(&id) {
            Some(&w) => (Some(id), w),
            None => {
                return Err(RecordingError::NoSuchEpisode {
                    wanted: id,
                    have: all.episodes.clone(),
                });
            }
        },
    };
    let inside = |t: f64| t >= start && t < end;
    all.episode = episode;
    all.track.retain(|p| inside(p.0));
    all.track.sort_by(|a, b| a.0.total_cmp(&b.0));
    all.rewards.retain(|p| inside(p.0));
    all.rewards.sort_by(|a, b| a.0.total_cmp(&b.0));
    all.events
        .retain(|(t, e)| inside(*t) && episode.is_none_or(|id| e.episode_id == id));
    all.lines.retain(|p| inside(p.0));
    truths.retain(|p| inside(p.0));
    image_stamps.retain(|t| inside(*t));
    image_stamps.sort_by(f64::total_cmp);
    all.frame_count = image_stamps.len();
    let picked = spread(&image_stamps, max_frames);
    if !picked.is_empty() {
        let lines = std::mem::take(&mut all.lines);
        read_frames(&reader, &picked, &lines, &truths, &mut all)?;
        all.lines = lines;
    }
    Ok(all)
}

/// Up to `n` of `stamps`, evenly spaced, first and last included.
fn spread(stamps: &[f64], n: usize) -> Vec<f64> {
    match (stamps.len(), n) {
        (0, _) | (_, 0) => vec![],
        (len, n) if len <= n => stamps.to_vec(),
        (_, 1) => vec![stamps[0]],
        (len, n) => (0..n).map(|k| stamps[k * (len - 1) / (n - 1)]).collect(),
    }
}

fn at(lines: &[(f64, CenterLine)], t: f64) -> Option<CenterLine> {
    lines.iter().find(|l| l.0 == t).map(|l| l.1.clone())
}

/// Second pass: decodes the picked frames to RGB.
fn read_frames(
    reader: &BagReader,
    picked: &[f64],
    lines: &[(f64, CenterLine)],
    truths: &[(f64, CenterLine)],
    out: &mut Recording,
) -> Result<(), BagError> {
    reader.read(|m| {
        if m.type_name() != Image::TYPE_NAME || !m.topic().ends_with(IMAGE) {
            return ControlFlow::Continue(());
        }
        let Some(ns) = auv_bag::types::header_stamp_nanos(m.data) else {
            return ControlFlow::Continue(());
        };
        let t = secs(ns as i64);
        if !picked.contains(&t) || out.frames.iter().any(|f| f.t_s == t) {
            return ControlFlow::Continue(());
        }
        let failed = match cdr::decode::<Image>(m.data) {
            Ok(image) => match ImageView::of(&image) {
                Ok(view) => {
                    out.frames.push(Frame {
                        t_s: t,
                        width: view.width,
                        height: view.height,
                        rgb: view.to_rgb(),
                        detected: at(lines, t),
                        truth: at(truths, t),
                    });
                    None
                }
                Err(e) => Some(e.to_string()),
            },
            Err(e) => Some(e.to_string()),
        };
        if let Some(e) = failed {
            out.undecodable
                .entry(m.topic().to_owned())
                .or_insert_with(|| (0, format!("{}: {e}", m.location())))
                .0 += 1;
        }
        match out.frames.len() == picked.len() {
            true => ControlFlow::Break(()),
            false => ControlFlow::Continue(()),
        }
    })?;
    out.frames.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(t_s: i64, kind: u8, episode_id: u32) -> (f64, EpisodeEvent) {
        let mut e = EpisodeEvent {
            kind,
            episode_id,
            ..Default::default()
        };
        e.header.stamp = auv_msgs::builtin_interfaces::Time::from_nanos(t_s * 1_000_000_000);
        (t_s as f64, e)
    }

    #[test]
    fn episodes_span_from_their_first_event_to_the_next_episode() {
        let events = [
            event(3, EpisodeEvent::WAYPOINT_REACHED, 4),
            event(9, EpisodeEvent::COLLISION, 4),
            event(10, EpisodeEvent::RESET, 5),
            event(25, EpisodeEvent::DONE, 5),
        ];
        let w = windows(&events);
        assert_eq!(w[&4], (f64::NEG_INFINITY, 10.0));
        assert_eq!(w[&5], (10.0, f64::INFINITY));
    }

    #[test]
    fn frames_are_spread_over_the_episode_ends_included() {
        let stamps: Vec<f64> = (0..10).map(f64::from).collect();
        assert_eq!(spread(&stamps, 4), vec![0.0, 3.0, 6.0, 9.0]);
        assert_eq!(spread(&stamps[..3], 4), vec![0.0, 1.0, 2.0]);
        assert!(spread(&stamps, 0).is_empty());
    }
}
