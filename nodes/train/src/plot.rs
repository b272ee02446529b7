//! The learning curves: mean return, success rate and episode length against
//! environment steps, one panel each, as a PNG or SVG.

use crate::trainer::Metrics;
use auv_report::chart::{Panel, Series, Stacked};
use auv_report::output::{OutputError, write};
use std::path::Path;

/// Draws the curves of `rows` into `path` (.png or .svg).
pub fn learning_curve(rows: &[Metrics], title: &str, path: &Path) -> Result<(), OutputError> {
    type Value = fn(&Metrics) -> f64;
    let panels: [(&str, &str, Value, [u8; 3]); 3] = [
        (
            "mean return of the last 100 episodes",
            "return",
            |m| m.mean_return,
            [31, 119, 180],
        ),
        (
            "success rate of the last 100 episodes",
            "episodes done (fraction)",
            |m| m.success_rate,
            [44, 160, 44],
        ),
        (
            "mean episode length of the last 100 episodes",
            "length (steps)",
            |m| m.mean_length,
            [214, 39, 40],
        ),
    ];
    let panels: Vec<Panel> = panels
        .iter()
        .map(|&(title, y_label, value, colour)| Panel {
            title: title.into(),
            y_label: y_label.into(),
            series: vec![Series {
                name: y_label.into(),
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
    let figure = Stacked {
        title: title.into(),
        x_label: "environment steps".into(),
        panels,
        x_range: (0.0, x_max),
    };
    write(&figure, path)
}
