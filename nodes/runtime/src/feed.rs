//! Moving messages from subscriptions into a node's I/O-free core, each with the
//! instant it was taken, and the sensor-frame subscription a core decides on: what
//! every node shell does, written once.

use crate::{RosNode, RuntimeError, Subscriber, qos};
use auv_msgs::RosMessage;
use auv_msgs::geometry_msgs::PointStamped;
use auv_msgs::sensor_frame::SensorFrame;
use auv_msgs::sensor_msgs::{Image, LaserScan};
use auv_msgs::std_msgs::Header;
use std::fmt::Display;
use std::time::{Duration, Instant};

/// Where a core is told of a message that could not be decoded.
pub type BadInput<C> = fn(&mut C, &dyn Display, Instant);

/// Hands every waiting message of `sub` to `core` through `feed`, with its arrival
/// instant; undecodable ones through `bad`.
pub fn drain_into<M: RosMessage, C>(
    sub: &Subscriber<M>,
    core: &mut C,
    feed: impl Fn(&mut C, M, Instant),
    bad: BadInput<C>,
) {
    loop {
        match sub.try_recv() {
            Ok(Some(m)) => feed(core, m, Instant::now()),
            Ok(None) => return,
            Err(e) => bad(core, &e, Instant::now()),
        }
    }
}

/// Waits up to `left` for the next message of `sub` and hands it to `core` as
/// [`drain_into`] does.
pub async fn recv_into<M: RosMessage, C>(
    sub: &Subscriber<M>,
    left: Duration,
    core: &mut C,
    feed: impl Fn(&mut C, M, Instant),
    bad: BadInput<C>,
) {
    match sub.recv_timeout(left).await {
        Ok(Some(m)) => feed(core, m, Instant::now()),
        Ok(None) => {}
        Err(e) => bad(core, &e, Instant::now()),
    }
}

/// The subscription of a node's sensor frames: sonar/scan or camera/image_raw.
pub enum FrameSub {
    Scan(Subscriber<LaserScan>),
    Image(Subscriber<Image>),
}

impl FrameSub {
    /// sonar/scan (depth 10) or, for `camera`, camera/image_raw (depth 5: frames are
    /// large and only the newest matter), reliable.
    pub fn new(node: &mut RosNode, camera: bool) -> Result<FrameSub, RuntimeError> {
        Ok(match camera {
            true => FrameSub::Image(node.subscriber("camera/image_raw", qos::reliable(5))?),
            false => FrameSub::Scan(node.subscriber("sonar/scan", qos::reliable(10))?),
        })
    }

    pub fn topic(&self) -> &str {
        match self {
            FrameSub::Scan(s) => s.topic(),
            FrameSub::Image(s) => s.topic(),
        }
    }

    /// The next frame within `timeout`, if any.
    pub async fn next(&self, timeout: Duration) -> Result<Option<SensorFrame>, RuntimeError> {
        Ok(match self {
            FrameSub::Scan(s) => s.recv_timeout(timeout).await?.map(SensorFrame::Scan),
            FrameSub::Image(s) => s.recv_timeout(timeout).await?.map(SensorFrame::Image),
        })
    }
}

/// beacon/relative and beacon/progress, for a node whose core wants the beacon.
pub struct BeaconSubs {
    pub fixes: Subscriber<PointStamped>,
    pub progress: Subscriber<Header>,
}

impl BeaconSubs {
    /// Both subscriptions when `wanted`, else none.
    pub fn new(node: &mut RosNode, wanted: bool) -> Result<Option<BeaconSubs>, RuntimeError> {
        if !wanted {
            return Ok(None);
        }
        Ok(Some(BeaconSubs {
            fixes: node.subscriber("beacon/relative", qos::reliable(10))?,
            progress: node.subscriber("beacon/progress", qos::reliable(10))?,
        }))
    }
}
