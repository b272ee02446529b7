//! Message `k` of each interop topic, a pure function of `k`, so a subscriber in any
//! language can check every field it receives. Mirrored in interop_rclpy.py.

use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{Point, Pose, Quaternion, Twist, Vector3};
use auv_msgs::geometry_msgs::{PoseWithCovariance, TwistStamped, TwistWithCovariance};
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::rosgraph_msgs::Clock;
use auv_msgs::sensor_msgs::{Image, Imu, LaserScan};
use auv_msgs::std_msgs::{Float64MultiArray, Header};

pub fn stamp(k: u32) -> Time {
    Time {
        sec: k as i32,
        nanosec: k * 1000,
    }
}

fn header(k: u32, frame: &str) -> Header {
    Header::new(stamp(k), frame)
}

fn f(k: u32, i: usize) -> f64 {
    k as f64 + 0.25 * i as f64
}

pub fn laser_scan(k: u32) -> LaserScan {
    LaserScan {
        header: header(k, "girona500/sonar"),
        angle_min: -1.0,
        angle_max: 1.0,
        angle_increment: 0.5,
        time_increment: 0.0,
        scan_time: 0.1,
        range_min: 0.1,
        range_max: 10.0,
        ranges: (0..5).map(|i| f(k, i) as f32).collect(),
        intensities: vec![],
    }
}

/// An rgb8 image whose byte at (row, column, channel) is (row + column + channel + k) mod 251.
pub fn image(k: u32, width: u32, height: u32) -> Image {
    let step = width * 3;
    let mut data = Vec::with_capacity((step * height) as usize);
    for row in 0..height {
        for byte in 0..step {
            let (col, ch) = (byte / 3, byte % 3);
            data.push(((row + col + ch + k) % 251) as u8);
        }
    }
    Image {
        header: header(k, "girona500/camera_optical"),
        height,
        width,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step,
        data,
    }
}

pub fn odometry(k: u32) -> Odometry {
    let mut covariance = [0.0; 36];
    covariance
        .iter_mut()
        .enumerate()
        .for_each(|(i, c)| *c = f(k, i));
    Odometry {
        header: header(k, "world"),
        child_frame_id: "girona500/base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: f(k, 0),
                    y: f(k, 1),
                    z: f(k, 2),
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.6,
                    w: 0.8,
                },
            },
            covariance,
        },
        twist: TwistWithCovariance {
            twist: twist(k),
            covariance,
        },
    }
}

fn twist(k: u32) -> Twist {
    Twist {
        linear: Vector3 {
            x: f(k, 3),
            y: f(k, 4),
            z: f(k, 5),
        },
        angular: Vector3 {
            x: f(k, 6),
            y: f(k, 7),
            z: f(k, 8),
        },
    }
}

pub fn twist_stamped(k: u32) -> TwistStamped {
    TwistStamped {
        header: header(k, "girona500/base_link"),
        twist: twist(k),
    }
}

pub fn imu(k: u32) -> Imu {
    let cov = std::array::from_fn(|i| f(k, i));
    Imu {
        header: header(k, "girona500/imu"),
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.6,
            w: 0.8,
        },
        orientation_covariance: cov,
        angular_velocity: twist(k).angular,
        angular_velocity_covariance: cov,
        linear_acceleration: twist(k).linear,
        linear_acceleration_covariance: cov,
    }
}

pub fn setpoints(k: u32) -> Float64MultiArray {
    Float64MultiArray::vector("thrusters", (0..5).map(|i| f(k, i)).collect())
}

pub fn clock(k: u32) -> Clock {
    Clock { clock: stamp(k) }
}
