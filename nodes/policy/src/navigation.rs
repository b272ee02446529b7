//! The motion input as the vehicle's navigation sensors give it: surge and sway
//! from the DVL (through [`auv_timing::dvl`]'s hold of pings without bottom lock),
//! yaw rate from the AHRS gyro and heading from its orientation.

use crate::encoder::Motion;
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::sensor_msgs::Imu;
use auv_timing::dvl::{DvlHold, DvlLost};

/// The motion of dvl/twist and imu/data as policy_node receives them.
pub fn motion_of_messages(
    dvl: &mut DvlHold,
    twist: &TwistStamped,
    imu: &Imu,
) -> Result<Motion, DvlLost> {
    let q = &imu.orientation;
    let [surge_m_s, sway_m_s] = dvl.of_twist(twist)?;
    Ok(Motion {
        surge_m_s,
        sway_m_s,
        yaw_rate_rad_s: imu.angular_velocity.z,
        heading_rad: (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z)),
    })
}
