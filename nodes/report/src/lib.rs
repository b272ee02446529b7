//! Pictures of runs: learning curves for the trainer and, from any bag, a report of
//! one episode (track over the world, reward over time, camera frames with the
//! detected centre line), drawn with plotters to PNG or SVG. Bin `bag_report` is the
//! shell over it.

pub mod chart;
pub mod figure;
pub mod output;
pub mod recording;
