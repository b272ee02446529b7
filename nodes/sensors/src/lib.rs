//! Sensor models: the 5-beam sonar ray caster and the underwater camera renderer, pure
//! and deterministic given a seed; the `sonar_publisher` and `camera_publisher` nodes
//! wire them to topics around [`follow`] and [`node`].

pub mod beacon;
pub mod camera;
pub mod follow;
#[cfg(feature = "ros")]
pub mod node;
pub mod sonar;
pub mod tf;
