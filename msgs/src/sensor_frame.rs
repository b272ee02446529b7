//! The sensor message a node's step is made on: a sonar scan (obstacle task) or a
//! camera frame (pipeline task). policy_node and reward_node take one or the other by
//! task, through the same type.

use crate::Stamped;
use crate::builtin_interfaces::Time;
use crate::sensor_msgs::{Image, LaserScan};
use crate::std_msgs::Header;

#[derive(Debug, Clone, PartialEq)]
pub enum SensorFrame {
    Scan(LaserScan),
    Image(Image),
}

impl SensorFrame {
    pub fn header(&self) -> &Header {
        match self {
            SensorFrame::Scan(s) => &s.header,
            SensorFrame::Image(i) => &i.header,
        }
    }
}

impl Stamped for SensorFrame {
    fn stamp(&self) -> Time {
        self.header().stamp
    }
}
