//! Vehicle tracks: the odometry a graph run recorded, and how far it strays from the
//! track the trainer's in-process evaluation flies for the same seed.

use auv_bag::BagReader;
use auv_msgs::RosMessage;
use auv_msgs::cdr;
use auv_msgs::nav_msgs::Odometry;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;

/// Odometry positions of a bag by stamp: ns -> (x, y), m.
pub fn odometry_track(bag: &Path) -> BTreeMap<i64, (f64, f64)> {
    let mut track = BTreeMap::new();
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            if m.type_name() == Odometry::TYPE_NAME {
                let o = cdr::decode::<Odometry>(m.data).unwrap();
                let p = o.pose.pose.position;
                track.insert(o.header.stamp.to_nanos(), (p.x, p.y));
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    track
}

/// The graph's distance from each (sim time s, x m, y m) of `track` at the same stamp:
/// (mean m, worst m, time of the worst s). Panics when a stamp has no odometry.
pub fn track_errors(
    graph: &BTreeMap<i64, (f64, f64)>,
    track: &[(f64, f64, f64)],
) -> (f64, f64, f64) {
    let mut worst = (0.0, 0.0);
    let mut sum = 0.0;
    for &(t, x, y) in track {
        let stamp = (t * 1e9).round() as i64;
        let &(gx, gy) = graph
            .get(&stamp)
            .unwrap_or_else(|| panic!("no odometry stamped {stamp} ns in the graph's bag"));
        let e = (gx - x).hypot(gy - y);
        sum += e;
        if e > worst.1 {
            worst = (t, e);
        }
    }
    (sum / track.len().max(1) as f64, worst.1, worst.0)
}
