//! Static transforms base_link -> sensor frame from the mounts in the vehicle file,
//! so visualisers and rclpy nodes can place the sensor data.

use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{Quaternion, Transform, TransformStamped, Vector3};
use auv_msgs::std_msgs::Header;
use auv_msgs::tf2_msgs::TFMessage;
use nalgebra::UnitQuaternion;

/// One latched transform from `parent` (base_link, FLU) to `child` at `position_flu_m`
/// with `rotation` (child coordinates -> parent coordinates).
pub fn static_mount(
    parent: &str,
    child: &str,
    position_flu_m: nalgebra::Vector3<f64>,
    rotation: UnitQuaternion<f64>,
) -> TFMessage {
    let p = position_flu_m;
    TFMessage {
        transforms: vec![TransformStamped {
            header: Header::new(Time::default(), parent),
            child_frame_id: child.to_owned(),
            transform: Transform {
                translation: Vector3 {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                },
                rotation: Quaternion {
                    x: rotation.i,
                    y: rotation.j,
                    z: rotation.k,
                    w: rotation.w,
                },
            },
        }],
    }
}
