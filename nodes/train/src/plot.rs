//! The learning-curve PNG: mean return, success rate and episode length against
//! environment steps, one panel each.

use crate::trainer::Metrics;
use auv_report::chart::{Panel, Series, stacked};
use std::path::Path;

/// Draws the curves of `rows` into a PNG at `path`.
pub fn learning_curve(rows: &[Metrics], title: &str, path: &Path) -> std::io::Result<()> {
    type Value = fn(&Metrics) -> f64;
    let panels: [(&str, Value, [u8; 3]); 3] = [
        (
            "MEAN RETURN (LAST 100 EPISODES)",
            |m| m.mean_return,
            [31, 119, 180],
        ),
        ("SUCCESS RATE", |m| m.success_rate, [44, 160, 44]),
        ("EPISODE LENGTH (STEPS)", |m| m.mean_length, [214, 39, 40]),
    ];
    let panels: Vec<Panel> = panels
        .iter()
        .map(|&(name, value, colour)| Panel {
            title: name.into(),
            series: vec![Series {
                colour,
                points: rows
                    .iter()
                    .map(|m| (m.env_steps as f64, value(m)))
                    .collect(),
            }],
            markers: vec![],
        })
        .collect();
    let x_max = rows.last().map_or(1.0, |m| m.env_steps as f64).max(1.0);
    stacked(title, "ENV STEPS", &panels, (0.0, x_max)).write_png(path)
}
