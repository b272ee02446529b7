//! QoS presets, matching rclcpp/rclpy's profiles so rclpy peers connect by default.

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};

/// Best effort, volatile, keep last 5: `rmw_qos_profile_sensor_data`. For high-rate
/// sensor streams where the latest sample matters more than every sample.
pub fn sensor_data() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 5 })
}

/// History depth for reliable topics kept for training (policy/step, reward): 10 s
/// at the 10 Hz control rate, 75 ms at the fastest lockstep, where the control
/// topics' 10 leave a stalled recorder 7 ms. (It did not stop the rare runs of 10-14
/// messages the soak loses on these topics: that loss lies elsewhere.)
pub const RECORDED_DEPTH: usize = 100;

/// Reliable, volatile, keep last `depth`: the rclpy default with depth 10. Never
/// KeepAll: RustDDS readers with KeepAll silently drop past 64 samples.
pub fn reliable(depth: usize) -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Reliable, transient local, keep last 1: late joiners get the last value (like
/// `/tf_static` or a latched map).
pub fn latched() -> QosProfile {
    transient_local(1)
}

/// Reliable, transient local, keep last `depth`: late joiners get the last `depth`
/// messages (a model in chunks, the assignments of every worker).
pub fn transient_local(depth: usize) -> QosProfile {
    reliable(depth).durability(Durability::TransientLocal)
}
