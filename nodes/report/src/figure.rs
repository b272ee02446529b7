//! The report figure of one episode: the track over the world (obstacles,
//! waypoints and their arrival circles, pipe) on east/north axes in metres, the
//! reward, the return and the centre-line offset over sim time with the episode's
//! events, and a strip of camera frames with the detected (red) and true (green)
//! centre lines.

use crate::chart::{Chart, Marker, Panel, Series, axes, draw_panel, legend, min_max};
use crate::output::{FONT, Figure, Placed, Rgb, words};
use crate::recording::{Frame, Recording};
use auv_msgs::auv::{CenterLine, EpisodeEvent};
use auv_sim::geometry::Obstacle;
use auv_sim::world::World;
use plotters::coord::Shift;
use plotters::prelude::*;

const TRACK: Rgb = [31, 119, 180];
const WAYPOINT: Rgb = [44, 160, 44];
const COLLISION: Rgb = [214, 39, 40];
const OBSTACLE: Rgb = [110, 110, 110];
const DETECTED: Rgb = [230, 30, 30];
const TRUE_LINE: Rgb = [40, 220, 40];

/// Frames in the strip.
pub const STRIP_FRAMES: usize = 6;

const WIDTH: u32 = 1200;
/// The map's side and where it starts, px.
const MAP_SIDE: u32 = 600;
const TOP: u32 = 64;
/// Camera thumbnails, px.
const THUMB: (u32, u32) = (186, 140);
/// The map chart's label areas and margin, px: its plotting area is what is left.
const MAP_LABELS: (u32, u32) = (44, 56);
const MAP_MARGIN: u32 = 8;

fn rgb([r, g, b]: Rgb) -> RGBColor {
    RGBColor(r, g, b)
}

/// The (min, max) corners of the world and the track, m.
fn bounds(world: Option<&World>, rec: &Recording) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut add = |p: [f64; 2]| {
        if p[0].is_finite() && p[1].is_finite() {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    };
    match world {
        Some(World::Obstacles(f)) => {
            for b in f.index.aabbs() {
                add(b.min_m);
                add(b.max_m);
            }
            f.waypoints_m.iter().for_each(|&w| add(w));
        }
        Some(World::Pipeline(p)) => p.pipe.points_m.iter().for_each(|&w| add(w)),
        None => {}
    }
    rec.track.iter().for_each(|&(_, x, y)| add([x, y]));
    (lo, hi)
}

/// East and north ranges of a map whose plotting area is `w` x `h` px, holding
/// `lo`..`hi` with a margin, at the same metres per pixel on both axes.
fn square_ranges(mut lo: [f64; 2], mut hi: [f64; 2], (w, h): (f64, f64)) -> [(f64, f64); 2] {
    if !(lo[0].is_finite() && hi[0].is_finite()) {
        (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
    }
    let span = [(hi[0] - lo[0]).max(1.0), (hi[1] - lo[1]).max(1.0)];
    let margin = 0.05 * span[0].max(span[1]);
    let m_per_px = ((span[0] + 2.0 * margin) / w).max((span[1] + 2.0 * margin) / h);
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let half = [w * m_per_px / 2.0, h * m_per_px / 2.0];
    [
        (centre[0] - half[0], centre[0] + half[0]),
        (centre[1] - half[1], centre[1] + half[1]),
    ]
}

/// The track position closest in time to `t`, m.
fn position_at(track: &[(f64, f64, f64)], t: f64) -> Option<(f64, f64)> {
    let i = track.partition_point(|p| p.0 < t);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|k| track.get(k))
        .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        .map(|p| (p.1, p.2))
}

fn draw_world<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    px_per_m: f64,
    world: &World,
) -> Result<(), String> {
    let grey = rgb(OBSTACLE);
    let pt = |p: [f64; 2]| (p[0], p[1]);
    match world {
        World::Obstacles(field) => {
            for o in field.index.obstacles() {
                match o {
                    Obstacle::Circle { center_m, radius_m } => chart
                        .draw_series(std::iter::once(Circle::new(
                            pt(*center_m),
                            radius_m * px_per_m,
                            grey.filled(),
                        )))
                        .map(|_| ()),
                    Obstacle::Polygon { points_m } => chart
                        .draw_series(std::iter::once(Polygon::new(
                            points_m.iter().map(|&p| pt(p)).collect::<Vec<_>>(),
                            grey.filled(),
                        )))
                        .map(|_| ()),
                    Obstacle::Segment { a_m, b_m } => chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![pt(*a_m), pt(*b_m)],
                            grey.stroke_width(3),
                        )))
                        .map(|_| ()),
                }
                .map_err(words)?;
            }
            let green = rgb(WAYPOINT);
            for (k, &w) in field.waypoints_m.iter().enumerate() {
                let p = pt(w);
                let r = field.arrival_radius_m * px_per_m;
                chart
                    .draw_series([
                        Circle::new(p, r, green.stroke_width(1)),
                        Circle::new(p, 2.0, green.filled()),
                    ])
                    .map_err(words)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("W{k}"),
                        p,
                        (FONT, 14).into_font().color(&green),
                    )))
                    .map_err(words)?;
            }
        }
        World::Pipeline(p) => {
            let [r, g, b] = p.pipe.color_rgb.map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8);
            let width = (p.pipe.diameter_m * px_per_m).clamp(2.0, 40.0) as u32;
            let path: Vec<(f64, f64)> = p.pipe.points_m.iter().map(|&q| pt(q)).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    path,
                    RGBColor(r, g, b).stroke_width(width),
                )))
                .map_err(words)?
                .label("pipe")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(r, g, b).stroke_width(4))
                });
        }
    }
    Ok(())
}

fn draw_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    world: Option<&World>,
    rec: &Recording,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let plot = (
        f64::from(w - 2 * MAP_MARGIN - MAP_LABELS.1),
        f64::from(h - 2 * MAP_MARGIN - MAP_LABELS.0),
    );
    let (lo, hi) = bounds(world, rec);
    let [east, north] = square_ranges(lo, hi, plot);
    let px_per_m = plot.0 / (east.1 - east.0);
    let mut chart = ChartBuilder::on(area)
        .margin(MAP_MARGIN)
        .x_label_area_size(MAP_LABELS.0)
        .y_label_area_size(MAP_LABELS.1)
        .build_cartesian_2d(east.0..east.1, north.0..north.1)
        .map_err(words)?;
    axes(&mut chart, ("east (m)", east), ("north (m)", north))?;
    match world {
        Some(w) => draw_world(&mut chart, px_per_m, w)?,
        None => {
            let note = Text::new(
                "no world: give --scenario",
                (
                    east.0 + 0.03 * (east.1 - east.0),
                    north.1 - 0.03 * (north.1 - north.0),
                ),
                (FONT, 15),
            );
            chart.draw_series(std::iter::once(note)).map_err(words)?;
        }
    }
    let blue = rgb(TRACK);
    let track = rec.track.iter().map(|&(_, x, y)| (x, y));
    chart
        .draw_series(LineSeries::new(track, blue.stroke_width(2)))
        .map_err(words)?
        .label("track")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2)));
    if let Some(&(_, x, y)) = rec.track.first() {
        chart
            .draw_series(std::iter::once(Circle::new((x, y), 5.0, blue.filled())))
            .map_err(words)?;
    }
    for (kind, colour, name) in [
        (EpisodeEvent::WAYPOINT_REACHED, WAYPOINT, "waypoint reached"),
        (EpisodeEvent::COLLISION, COLLISION, "collision"),
    ] {
        let at: Vec<(f64, f64)> = rec
            .events
            .iter()
            .filter(|(_, e)| e.kind == kind)
            .filter_map(|(t, _)| position_at(&rec.track, *t))
            .collect();
        if at.is_empty() {
            continue;
        }
        let c = rgb(colour);
        chart
            .draw_series(at.iter().flat_map(|&p| {
                [
                    Circle::new(p, 6.0, c.filled()),
                    Circle::new(p, 8.0, BLACK.stroke_width(1)),
                ]
            }))
            .map_err(words)?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)
}

/// Where the Hough line x cos(theta) + y sin(theta) = rho crosses the border of a
/// `w` x `h` px image, px.
fn line_ends(l: &CenterLine, w: f64, h: f64) -> Option<((f64, f64), (f64, f64))> {
    let (cos, sin) = (l.theta.cos(), l.theta.sin());
    let mut hits: Vec<(f64, f64)> = Vec::new();
    if sin.abs() > 1e-9 {
        for x in [0.0, w] {
            let y = (l.rho - x * cos) / sin;
            if (0.0..=h).contains(&y) {
                hits.push((x, y));
            }
        }
    }
    if cos.abs() > 1e-9 {
        for y in [0.0, h] {
            let x = (l.rho - y * sin) / cos;
            if (0.0..=w).contains(&x) {
                hits.push((x, y));
            }
        }
    }
    let a = *hits.first()?;
    let b = hits.iter().copied().max_by(|p, q| {
        (p.0 - a.0)
            .hypot(p.1 - a.1)
            .total_cmp(&(q.0 - a.0).hypot(q.1 - a.1))
    })?;
    ((b.0 - a.0).hypot(b.1 - a.1) > 1.0).then_some((a, b))
}

/// Where frame `k` of the strip goes, px.
fn thumb_at(k: usize) -> (i32, i32) {
    (
        10 + k as i32 * (THUMB.0 as i32 + 10),
        (TOP + MAP_SIDE + 40) as i32,
    )
}

/// The detected and true centre lines over the thumbnail of `f` at `at`, and its
/// caption.
fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Frame,
    (x, y): (i32, i32),
) -> Result<(), String> {
    let (sx, sy) = (
        f64::from(THUMB.0) / f.width as f64,
        f64::from(THUMB.1) / f.height as f64,
    );
    // The true line wide under the detected one, so both show where they agree.
    for (line, colour, width) in [(&f.truth, TRUE_LINE, 6), (&f.detected, DETECTED, 2)] {
        let Some(l) = line.as_ref().filter(|l| l.detected) else {
            continue;
        };
        if let Some((a, b)) = line_ends(l, f.width as f64, f.height as f64) {
            let at = |p: (f64, f64)| (x + (p.0 * sx) as i32, y + (p.1 * sy) as i32);
            root.draw(&PathElement::new(
                vec![at(a), at(b)],
                rgb(colour).stroke_width(width),
            ))
            .map_err(words)?;
        }
    }
    let caption = match &f.detected {
        Some(l) if !l.detected => format!("t = {:.1} s, no line", f.t_s),
        _ => format!("t = {:.1} s", f.t_s),
    };
    root.draw(&Text::new(caption, (x, y + THUMB.1 as i32 + 4), (FONT, 13)))
        .map_err(words)
}

/// One-line account of the episode: outcome, duration, return, waypoints.
pub fn summary(rec: &Recording) -> String {
    let outcome = rec
        .events
        .iter()
        .rev()
        .map(|(_, e)| e.kind)
        .find(|&k| k != EpisodeEvent::WAYPOINT_REACHED && k != EpisodeEvent::RESET)
        .and_then(EpisodeEvent::kind_name)
        .map_or("unfinished in bag".to_owned(), str::to_lowercase);
    let waypoints = rec
        .events
        .iter()
        .filter(|(_, e)| e.kind == EpisodeEvent::WAYPOINT_REACHED)
        .count();
    let times = rec
        .track
        .iter()
        .map(|p| p.0)
        .chain(rec.rewards.iter().map(|p| p.0));
    let duration = min_max(times).map_or(0.0, |(first, last)| last - first);
    let ret: f64 = rec.rewards.iter().map(|r| r.1).sum();
    let episode = rec
        .episode
        .map_or("whole bag".to_owned(), |e| format!("episode {e}"));
    format!("{episode}: {outcome}, {duration:.1} s, return {ret:.1}, {waypoints} waypoints reached")
}

/// The report of one episode of a recording, over its world when known.
pub struct Report<'a> {
    pub title: &'a str,
    pub world: Option<&'a World>,
    pub rec: &'a Recording,
}

impl Report<'_> {
    /// The time panels: reward, return so far, and the centre-line offset when the
    /// recording has one, each with the episode's events.
    fn panels(&self) -> Vec<Panel> {
        let rec = self.rec;
        let markers: Vec<Marker> = rec
            .events
            .iter()
            .filter_map(|(t, e)| {
                let (name, colour) = match e.kind {
                    EpisodeEvent::WAYPOINT_REACHED => ("waypoint reached", WAYPOINT),
                    EpisodeEvent::COLLISION => ("collision", COLLISION),
                    EpisodeEvent::PIPELINE_LOST => ("pipeline lost", COLLISION),
                    _ => return None,
                };
                Some(Marker {
                    x: *t,
                    name,
                    colour,
                })
            })
            .collect();
        let mut sum = 0.0;
        let returns = rec
            .rewards
            .iter()
            .map(|&(t, r)| {
                sum += r;
                (t, sum)
            })
            .collect();
        let mut panels = vec![
            Panel {
                title: "reward per step".into(),
                y_label: "reward".into(),
                series: vec![Series {
                    name: "reward".into(),
                    colour: TRACK,
                    points: rec.rewards.clone(),
                }],
                markers: markers.clone(),
            },
            Panel {
                title: "return so far".into(),
                y_label: "return".into(),
                series: vec![Series {
                    name: "return".into(),
                    colour: WAYPOINT,
                    points: returns,
                }],
                markers: markers.clone(),
            },
        ];
        if !rec.lines.is_empty() {
            let found = rec.lines.iter().filter(|l| l.1.detected).count();
            panels.push(Panel {
                title: format!(
                    "centre-line offset, detected in {:.0} % of frames",
                    100.0 * found as f64 / rec.lines.len() as f64
                ),
                y_label: "offset (px)".into(),
                series: vec![Series {
                    name: "detected".into(),
                    colour: DETECTED,
                    points: rec
                        .lines
                        .iter()
                        .filter(|l| l.1.detected)
                        .map(|l| (l.0, l.1.distance_to_center))
                        .collect(),
                }],
                markers,
            });
        }
        panels
    }

    /// Frames that fit in the strip.
    fn strip(&self) -> impl Iterator<Item = (usize, &Frame)> {
        self.rec
            .frames
            .iter()
            .enumerate()
            .take_while(|(k, _)| thumb_at(*k).0 + THUMB.0 as i32 <= WIDTH as i32)
    }
}

impl Figure for Report<'_> {
    fn size(&self) -> (u32, u32) {
        let strip = if self.rec.frames.is_empty() {
            0
        } else {
            THUMB.1 + 64
        };
        (WIDTH, TOP + MAP_SIDE + 16 + strip)
    }

    fn images(&self) -> Vec<Placed<'_>> {
        self.strip()
            .map(|(k, f)| Placed {
                at: thumb_at(k),
                size: THUMB,
                width: f.width as u32,
                height: f.height as u32,
                rgb: &f.rgb,
            })
            .collect()
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let rec = self.rec;
        root.draw(&Text::new(self.title, (10, 8), (FONT, 22)))
            .map_err(words)?;
        root.draw(&Text::new(summary(rec), (10, 36), (FONT, 15)))
            .map_err(words)?;
        let map = root.clone().shrink((0, TOP), (MAP_SIDE + 10, MAP_SIDE));
        draw_map(&map, self.world, rec)?;

        let times = rec
            .track
            .iter()
            .map(|p| p.0)
            .chain(rec.rewards.iter().map(|p| p.0))
            .chain(rec.lines.iter().map(|p| p.0));
        let x_range = min_max(times).unwrap_or((0.0, 1.0));
        let right = root
            .clone()
            .shrink((MAP_SIDE + 20, TOP), (WIDTH - MAP_SIDE - 20, MAP_SIDE));
        let panels = self.panels();
        for (area, panel) in right.split_evenly((panels.len(), 1)).iter().zip(&panels) {
            draw_panel(area, panel, x_range, "sim time (s)")?;
        }
        if !rec.frames.is_empty() {
            let label = format!(
                "camera: {} of {} frames; detected centre line red, true line green",
                rec.frames.len(),
                rec.frame_count
            );
            let y = thumb_at(0).1 - 22;
            root.draw(&Text::new(label, (10, y), (FONT, 15)))
                .map_err(words)?;
            for (k, f) in self.strip() {
                draw_frame(root, f, thumb_at(k))?;
            }
        }
        if let Some((topic, (n, first))) = rec.undecodable.iter().next() {
            let text = format!("{n} undecodable on {topic}: {first}");
            let (_, h) = self.size();
            root.draw(&Text::new(
                text,
                (10, h as i32 - 16),
                (FONT, 12).into_font().color(&rgb(COLLISION)),
            ))
            .map_err(words)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vertical_hough_line_crosses_top_and_bottom() {
        // theta 0: x = rho.
        let l = CenterLine {
            detected: true,
            rho: 40.0,
            theta: 0.0,
            ..Default::default()
        };
        let (a, b) = line_ends(&l, 100.0, 80.0).unwrap();
        assert_eq!((a, b), ((40.0, 0.0), (40.0, 80.0)));
        // A line outside the image has no ends.
        let off = CenterLine { rho: 500.0, ..l };
        assert!(line_ends(&off, 100.0, 80.0).is_none());
    }

    #[test]
    fn the_map_keeps_metres_square() {
        let [east, north] = square_ranges([0.0, 0.0], [10.0, 4.0], (200.0, 100.0));
        let (a, b) = ((east.1 - east.0) / 200.0, (north.1 - north.0) / 100.0);
        assert!((a - b).abs() < 1e-12, "{a} m/px east, {b} north");
        assert!(east.0 < 0.0 && east.1 > 10.0 && north.0 < 0.0 && north.1 > 4.0);
    }
}
