//! The report figure of one episode: the track over the world (obstacles,
//! waypoints and their arrival circles, pipe), the reward over time with the
//! episode's events, the centre-line offset where the bag has one, and a strip of
//! camera frames with the detected (red) and true (green) centre lines.

use crate::canvas::{BLACK, Canvas, Rgb};
use crate::chart::{Area, Panel, Series, draw_panel, min_max, x_axis};
use crate::recording::{Frame, Recording};
use auv_msgs::auv::{CenterLine, EpisodeEvent};
use auv_sim::geometry::Obstacle;
use auv_sim::world::World;

const TRACK: Rgb = [31, 119, 180];
const WAYPOINT: Rgb = [44, 160, 44];
const COLLISION: Rgb = [214, 39, 40];
const OBSTACLE: Rgb = [110, 110, 110];
const DETECTED: Rgb = [230, 30, 30];
const TRUE_LINE: Rgb = [40, 220, 40];

/// Frames in the strip.
pub const STRIP_FRAMES: usize = 6;

/// World-to-pixel mapping of the map panel: equal scale on both axes, ENU y up.
struct MapScale {
    min: [f64; 2],
    px_per_m: f64,
    origin: (f64, f64),
}

impl MapScale {
    fn new(area: Area, mut lo: [f64; 2], mut hi: [f64; 2]) -> MapScale {
        if !(lo[0].is_finite() && hi[0].is_finite()) {
            (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
        }
        let span = [(hi[0] - lo[0]).max(1.0), (hi[1] - lo[1]).max(1.0)];
        let margin = 0.05 * span[0].max(span[1]);
        let min = [lo[0] - margin, lo[1] - margin];
        let size = [span[0] + 2.0 * margin, span[1] + 2.0 * margin];
        let px_per_m = (area.w as f64 / size[0]).min(area.h as f64 / size[1]);
        // Centred in the area.
        let origin = (
            area.x as f64 + (area.w as f64 - size[0] * px_per_m) / 2.0,
            area.y as f64 + (area.h as f64 + size[1] * px_per_m) / 2.0,
        );
        MapScale {
            min,
            px_per_m,
            origin,
        }
    }

    fn px(&self, [x, y]: [f64; 2]) -> (f64, f64) {
        (
            self.origin.0 + (x - self.min[0]) * self.px_per_m,
            self.origin.1 - (y - self.min[1]) * self.px_per_m,
        )
    }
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

fn draw_world(c: &mut Canvas, s: &MapScale, world: &World) {
    match world {
        World::Obstacles(field) => {
            for o in field.index.obstacles() {
                match o {
                    Obstacle::Circle { center_m, radius_m } => {
                        c.disc(s.px(*center_m), radius_m * s.px_per_m, OBSTACLE)
                    }
                    Obstacle::Polygon { points_m } => {
                        let pts: Vec<(f64, f64)> = points_m.iter().map(|&p| s.px(p)).collect();
                        c.polygon(&pts, OBSTACLE);
                    }
                    Obstacle::Segment { a_m, b_m } => c.line(s.px(*a_m), s.px(*b_m), 3, OBSTACLE),
                }
            }
            for (k, &w) in field.waypoints_m.iter().enumerate() {
                let p = s.px(w);
                c.ring(p, field.arrival_radius_m * s.px_per_m, WAYPOINT);
                c.disc(p, 2.0, WAYPOINT);
                c.text(
                    p.0 as i64 + 5,
                    p.1 as i64 - 14,
                    &format!("W{k}"),
                    2,
                    WAYPOINT,
                );
            }
        }
        World::Pipeline(p) => {
            let colour = p.pipe.color_rgb.map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8);
            let width = (p.pipe.diameter_m * s.px_per_m).clamp(2.0, 40.0) as i64;
            for pair in p.pipe.points_m.windows(2) {
                c.line(s.px(pair[0]), s.px(pair[1]), width, colour);
            }
        }
    }
}

/// The track position closest in time to `t`, m.
fn position_at(track: &[(f64, f64, f64)], t: f64) -> Option<[f64; 2]> {
    let i = track.partition_point(|p| p.0 < t);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|k| track.get(k))
        .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        .map(|p| [p.1, p.2])
}

fn draw_map(c: &mut Canvas, area: Area, world: Option<&World>, rec: &Recording) {
    let (lo, hi) = bounds(world, rec);
    let s = MapScale::new(area, lo, hi);
    c.line(
        (area.x as f64, area.y as f64),
        ((area.x + area.w) as f64, area.y as f64),
        1,
        BLACK,
    );
    if let Some(w) = world {
        draw_world(c, &s, w);
    }
    for pair in rec.track.windows(2) {
        c.line(
            s.px([pair[0].1, pair[0].2]),
            s.px([pair[1].1, pair[1].2]),
            2,
            TRACK,
        );
    }
    if let Some(&(_, x, y)) = rec.track.first() {
        c.disc(s.px([x, y]), 5.0, TRACK);
    }
    for (t, e) in &rec.events {
        let colour = match e.kind {
            EpisodeEvent::WAYPOINT_REACHED => WAYPOINT,
            EpisodeEvent::COLLISION => COLLISION,
            _ => continue,
        };
        if let Some(p) = position_at(&rec.track, *t) {
            c.disc(s.px(p), 6.0, colour);
            c.ring(s.px(p), 8.0, BLACK);
        }
    }
    // Scale bar: the largest of 1, 2, 5 x 10^k m under a fifth of the panel.
    let target_m = area.w as f64 / 5.0 / s.px_per_m;
    let decade = 10f64.powf(target_m.log10().floor());
    let bar_m = [5.0, 2.0, 1.0]
        .into_iter()
        .map(|k| k * decade)
        .find(|&m| m <= target_m)
        .unwrap_or(decade);
    let (x0, y0) = ((area.x + 10) as f64, (area.y + area.h - 12) as f64);
    c.line((x0, y0), (x0 + bar_m * s.px_per_m, y0), 3, BLACK);
    c.text(x0 as i64, y0 as i64 - 16, &format!("{bar_m} M"), 2, BLACK);
    if world.is_none() {
        c.text(
            area.x + 10,
            area.y + 8,
            "NO WORLD: GIVE --SCENARIO",
            2,
            BLACK,
        );
    }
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

fn draw_frame(c: &mut Canvas, f: &Frame, (x, y): (i64, i64), (bw, bh): (usize, usize)) {
    c.blit(&f.rgb, (f.width, f.height), (x, y), (bw, bh));
    let (sx, sy) = (bw as f64 / f.width as f64, bh as f64 / f.height as f64);
    // The true line wide under the detected one, so both show where they agree.
    for (line, colour, width) in [(&f.truth, TRUE_LINE, 6), (&f.detected, DETECTED, 2)] {
        let Some(l) = line.as_ref().filter(|l| l.detected) else {
            continue;
        };
        if let Some((a, b)) = line_ends(l, f.width as f64, f.height as f64) {
            let at = |p: (f64, f64)| (x as f64 + p.0 * sx, y as f64 + p.1 * sy);
            c.line(at(a), at(b), width, colour);
        }
    }
    let caption = match &f.detected {
        Some(l) if l.detected => format!("T {:.1} S", f.t_s),
        Some(_) => format!("T {:.1} S NO LINE", f.t_s),
        None => format!("T {:.1} S", f.t_s),
    };
    c.text(x, y + bh as i64 + 4, &caption, 2, BLACK);
}

/// One-line account of the episode: outcome, duration, return, waypoints (upper
/// case, for the built-in font).
pub fn summary(rec: &Recording) -> String {
    let outcome = rec
        .events
        .iter()
        .rev()
        .map(|(_, e)| e.kind)
        .find(|&k| k != EpisodeEvent::WAYPOINT_REACHED && k != EpisodeEvent::RESET)
        .and_then(EpisodeEvent::kind_name)
        .unwrap_or("UNFINISHED IN BAG");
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
        .map_or("WHOLE BAG".to_owned(), |e| format!("EPISODE {e}"));
    format!("{episode}: {outcome}, {duration:.1} S, RETURN {ret:.1}, {waypoints} WAYPOINTS REACHED")
}

/// Draws the report of `rec` over `world`, titled `title`.
pub fn draw(title: &str, world: Option<&World>, rec: &Recording) -> Canvas {
    let (w, map_side) = (1200i64, 600i64);
    let strip = !rec.frames.is_empty();
    let thumb = (186usize, 140usize);
    let h = 60 + map_side + 20 + if strip { thumb.1 as i64 + 50 } else { 0 };
    let mut c = Canvas::new(w as usize, h as usize);
    c.text(10, 8, title, 3, BLACK);
    c.text(10, 32, &summary(rec), 2, BLACK);
    let map = Area {
        x: 10,
        y: 60,
        w: map_side,
        h: map_side,
    };
    draw_map(&mut c, map, world, rec);

    let times = rec
        .track
        .iter()
        .map(|p| p.0)
        .chain(rec.rewards.iter().map(|p| p.0))
        .chain(rec.lines.iter().map(|p| p.0));
    let x_range = min_max(times).unwrap_or((0.0, 1.0));
    let markers: Vec<(f64, Rgb)> = rec
        .events
        .iter()
        .filter_map(|(t, e)| match e.kind {
            EpisodeEvent::WAYPOINT_REACHED => Some((*t, WAYPOINT)),
            EpisodeEvent::COLLISION | EpisodeEvent::PIPELINE_LOST => Some((*t, COLLISION)),
            _ => None,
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
            title: "REWARD PER STEP".into(),
            series: vec![Series {
                colour: TRACK,
                points: rec.rewards.clone(),
            }],
            markers: markers.clone(),
        },
        Panel {
            title: "RETURN SO FAR".into(),
            series: vec![Series {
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
                "CENTRE LINE OFFSET (PX), DETECTED IN {:.0}% OF FRAMES",
                100.0 * found as f64 / rec.lines.len() as f64
            ),
            series: vec![Series {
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
    let right = Area {
        x: 630,
        y: 60,
        w: w - 640,
        h: map_side - 30,
    };
    let panel_h = right.h / panels.len() as i64;
    for (k, panel) in panels.iter().enumerate() {
        let area = Area {
            y: right.y + k as i64 * panel_h,
            h: panel_h - 24,
            ..right
        };
        draw_panel(&mut c, area, panel, x_range);
        x_axis(&mut c, area, x_range, "SIM TIME (S)");
    }
    if strip {
        let y = 60 + map_side + 30;
        c.text(
            10,
            y - 16,
            &format!(
                "CAMERA: {} OF {} FRAMES, DETECTED LINE RED, TRUE LINE GREEN",
                rec.frames.len(),
                rec.frame_count
            ),
            2,
            BLACK,
        );
        for (k, f) in rec.frames.iter().enumerate() {
            let x = 10 + k as i64 * (thumb.0 as i64 + 10);
            if x + thumb.0 as i64 > w {
                break;
            }
            draw_frame(&mut c, f, (x, y), thumb);
        }
    }
    if let Some((topic, (n, first))) = rec.undecodable.iter().next() {
        let text = format!("{n} UNDECODABLE ON {topic}: {first}");
        c.text(10, h - 10, &text, 1, COLLISION);
    }
    c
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
    fn the_map_keeps_metres_square_and_y_up() {
        let area = Area {
            x: 0,
            y: 0,
            w: 200,
            h: 100,
        };
        let s = MapScale::new(area, [0.0, 0.0], [10.0, 10.0]);
        let (a, b) = (s.px([0.0, 0.0]), s.px([10.0, 10.0]));
        assert!((b.0 - a.0 - (a.1 - b.1)).abs() < 1e-9, "{a:?} {b:?}");
        assert!(b.1 < a.1);
        assert!(a.1 <= 100.0 && b.1 >= 0.0);
    }
}
