//! Messages that carry a `std_msgs/Header`, by their stamp: what lets a node match
//! the inputs of one step across topics.

use crate::builtin_interfaces::Time;

/// A message with a header stamp.
pub trait Stamped {
    fn stamp(&self) -> Time;
}

macro_rules! stamped {
    ($($ty:ty),*) => {$(
        impl Stamped for $ty {
            fn stamp(&self) -> Time {
                self.header.stamp
            }
        }
    )*};
}

stamped!(
    crate::geometry_msgs::TwistStamped,
    crate::geometry_msgs::PointStamped,
    crate::sensor_msgs::Imu,
    crate::sensor_msgs::FluidPressure,
    crate::sensor_msgs::LaserScan,
    crate::sensor_msgs::Image,
    crate::nav_msgs::Odometry
);

/// A bare header on a topic of its own says "everything up to this stamp is sent"
/// (beacon/progress).
impl Stamped for crate::std_msgs::Header {
    fn stamp(&self) -> Time {
        self.stamp
    }
}
