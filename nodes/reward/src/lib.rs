//! Rewards: Hough centre-line extraction from camera frames (paper IV.C.1) and the
//! obstacle-task shaped reward (paper eq. 5-6); the `reward_node` wires them to topics.
