//! builtin_interfaces: ROS time stamps and durations.

use crate::ros_message;
use serde::{Deserialize, Serialize};

const NANOS_PER_SEC: i64 = 1_000_000_000;

/// A point in time: seconds plus nanoseconds in [0, 1e9).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}
ros_message!(Time, "builtin_interfaces/msg/Time");

/// Seconds with all nine decimals, as a user reads a stamp: `12.300000000 s`.
impl std::fmt::Display for Time {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{:09} s", self.sec, self.nanosec)
    }
}

/// A span of time: seconds plus nanoseconds in [0, 1e9).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}
ros_message!(Duration, "builtin_interfaces/msg/Duration");

/// Splits nanoseconds into (sec, nanosec) with nanosec in [0, 1e9), saturating the
/// seconds at the i32 range.
fn split_nanos(nanos: i64) -> (i32, u32) {
    let sec = nanos
        .div_euclid(NANOS_PER_SEC)
        .clamp(i32::MIN as i64, i32::MAX as i64);
    (sec as i32, nanos.rem_euclid(NANOS_PER_SEC) as u32)
}

/// Conversions shared by [`Time`] and [`Duration`], which have the same layout.
macro_rules! nanos_conversions {
    ($ty:ident) => {
        impl $ty {
            /// From signed nanoseconds (since the epoch or sim start, for a time).
            pub fn from_nanos(nanos: i64) -> $ty {
                let (sec, nanosec) = split_nanos(nanos);
                $ty { sec, nanosec }
            }

            /// Signed nanoseconds.
            pub fn to_nanos(self) -> i64 {
                self.sec as i64 * NANOS_PER_SEC + self.nanosec as i64
            }

            /// Seconds as a float, for logs and plots. [s]
            pub fn as_secs_f64(self) -> f64 {
                self.sec as f64 + self.nanosec as f64 * 1e-9
            }
        }
    };
}
nanos_conversions!(Time);
nanos_conversions!(Duration);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_times_keep_nanosec_in_range() {
        let t = Time::from_nanos(-1_700_000_000);
        assert_eq!(
            t,
            Time {
                sec: -2,
                nanosec: 300_000_000
            }
        );
        assert_eq!(t.to_nanos(), -1_700_000_000);
    }

    #[test]
    fn round_trips_nanos() {
        for n in [0, 1, 999_999_999, 1_000_000_000, 12_345_678_901] {
            assert_eq!(Time::from_nanos(n).to_nanos(), n);
            assert_eq!(Duration::from_nanos(n).to_nanos(), n);
        }
    }
}
