// Shared by the policy tests; each uses part of it.
#![allow(dead_code)]

//! Step k of the policy tests' synthetic run: 0.1 s of sim time a step, its sonar
//! ranges, motion, and the messages carrying them.

use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{Quaternion, Twist, TwistStamped, Vector3};
use auv_msgs::sensor_msgs::{Imu, LaserScan};
use auv_msgs::std_msgs::Header;
use auv_policy::Motion;

pub fn stamp(k: u32) -> Time {
    Time::from_nanos(i64::from(k) * 100_000_000)
}

/// Step k's sonar ranges, m.
pub fn ranges(k: u32) -> Vec<f32> {
    (0..5).map(|i| 1.0 + ((k + i) % 9) as f32).collect()
}

pub fn motion(k: u32) -> Motion {
    Motion {
        surge_m_s: 0.05 * f64::from(k % 10),
        sway_m_s: 0.01,
        yaw_rate_rad_s: -0.02,
        heading_rad: 0.3,
    }
}

/// Step k's scan with these ranges.
pub fn scan_of(k: u32, ranges: Vec<f32>) -> LaserScan {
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

pub fn twist(k: u32) -> TwistStamped {
    let m = motion(k);
    TwistStamped {
        header: Header::new(stamp(k), "girona500/base_link"),
        twist: Twist {
            linear: Vector3 {
                x: m.surge_m_s,
                y: m.sway_m_s,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: m.yaw_rate_rad_s,
            },
        },
    }
}

pub fn imu(k: u32) -> Imu {
    let h = motion(k).heading_rad;
    Imu {
        header: Header::new(stamp(k), "girona500/base_link"),
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: (h / 2.0).sin(),
            w: (h / 2.0).cos(),
        },
        // The yaw rate comes from the gyro, as girona_sim's AHRS gives it.
        angular_velocity: Vector3 {
            x: 0.0,
            y: 0.0,
            z: motion(k).yaw_rate_rad_s,
        },
        ..Default::default()
    }
}

/// `policy_node decide --json` with `args` (the model, inputs and options): its rows.
pub fn decide_json(args: &[std::ffi::OsString]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_policy_node"))
        .args(["decide", "--json"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}
