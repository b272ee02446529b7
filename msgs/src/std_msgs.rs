//! std_msgs: header, scalars and the multi-array used for thruster setpoints.

use crate::builtin_interfaces::Time;
use crate::ros_message;
use serde::{Deserialize, Serialize};

/// Stamp and coordinate frame of stamped data.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: std::string::String,
}
ros_message!(Header, "std_msgs/msg/Header");

impl Header {
    pub fn new(stamp: Time, frame_id: impl Into<std::string::String>) -> Header {
        Header {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Float32 {
    pub data: f32,
}
ros_message!(Float32, "std_msgs/msg/Float32");

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct UInt32 {
    pub data: u32,
}
ros_message!(UInt32, "std_msgs/msg/UInt32");

#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct String {
    pub data: std::string::String,
}
ros_message!(String, "std_msgs/msg/String");

/// One dimension of a multi-array layout.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    pub label: std::string::String,
    pub size: u32,
    pub stride: u32,
}
ros_message!(MultiArrayDimension, "std_msgs/msg/MultiArrayDimension");

#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    pub dim: Vec<MultiArrayDimension>,
    pub data_offset: u32,
}
ros_message!(MultiArrayLayout, "std_msgs/msg/MultiArrayLayout");

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    pub layout: MultiArrayLayout,
    pub data: Vec<f64>,
}
ros_message!(Float64MultiArray, "std_msgs/msg/Float64MultiArray");

impl Float64MultiArray {
    /// A one-dimensional array with its layout filled in (label, size, stride).
    pub fn vector(label: &str, data: Vec<f64>) -> Float64MultiArray {
        let n = data.len() as u32;
        let dim = vec![MultiArrayDimension {
            label: label.to_owned(),
            size: n,
            stride: n,
        }];
        Float64MultiArray {
            layout: MultiArrayLayout {
                dim,
                data_offset: 0,
            },
            data,
        }
    }
}
