//! Sensor models: the 5-beam sonar ray caster and the underwater camera renderer;
//! the `sonar_publisher` and `camera_publisher` nodes wire them to topics.
