//! When a message counts, with time injected: the stamp order of an input and its
//! freshness ([`recent`]), the hold of DVL pings without bottom lock ([`dvl`]),
//! episode events applied at the observation of their stamp ([`events`]), and the
//! rate limit of repeated warnings ([`throttle`]). Pure: the node
//! cores (policy, reward), the DDS runtime's subscribers and the trainer share these
//! rules, so a node and an in-process replay of its inputs decide alike.

pub mod dvl;
pub mod events;
pub mod recent;
pub mod throttle;

pub use events::EventQueue;
pub use recent::{OVERTAKEN_WITHIN, Recent, SYNC_HISTORY, supersedes};
pub use throttle::{Throttle, held_back};
