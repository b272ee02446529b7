//! Shared pieces of the workspace-level tests: the deterministic payloads the interop
//! probe publishes (tests/python/interop_rclpy.py recomputes the same formulas), and
//! the harness that runs processes inside the private network namespace.

pub mod echo;
pub mod harness;
pub mod payloads;
pub mod tracks;
