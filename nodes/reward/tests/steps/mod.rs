// Shared by the reward tests; each uses part of it.
#![allow(dead_code)]

//! Step k of the reward tests' synthetic run: 0.1 s of sim time a step, its twist and
//! a scan of given ranges.

use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{Twist, TwistStamped, Vector3};
use auv_msgs::sensor_msgs::LaserScan;
use auv_msgs::std_msgs::Header;

pub fn stamp(k: u32) -> Time {
    Time::from_nanos(i64::from(k) * 100_000_000)
}

pub fn twist(k: u32) -> TwistStamped {
    let v = f64::from(k);
    TwistStamped {
        header: Header::new(stamp(k), "girona500/base_link"),
        twist: Twist {
            linear: Vector3 {
                x: 0.1 * v,
                y: -0.05,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: 0.02 * v,
            },
        },
    }
}

pub fn scan(k: u32, ranges: Vec<f32>) -> LaserScan {
    LaserScan {
        header: Header::new(stamp(k), "girona500/sonar"),
        angle_min: -1.05,
        angle_max: 1.05,
        angle_increment: 0.52,
        time_increment: 0.0,
        scan_time: 0.1,
        range_min: 0.1,
        range_max: 10.0,
        ranges,
        intensities: vec![],
    }
}
