//! Accuracy of the centre-line extraction on rendered frames against the camera's
//! ground truth, over poses, looks and turbidity levels.

mod frames;

use auv_msgs::image::ImageView;
use auv_reward::{Extraction, Extractor, ExtractorParams};
use frames::Frame;
use std::f64::consts::{FRAC_PI_2, PI};

/// A line as (heading from the image's vertical axis, signed offset from the image
/// centre) in pixel-corner coordinates, heading unwrapped to within pi/2 of `near`.
fn heading_offset(rho: f64, theta: f64, w: usize, h: usize, near: f64) -> (f64, f64) {
    let mut offset = rho - (w as f64 / 2.0 * theta.cos() + h as f64 / 2.0 * theta.sin());
    let mut heading = theta;
    while heading - near >= FRAC_PI_2 {
        heading -= PI;
        offset = -offset;
    }
    while heading - near < -FRAC_PI_2 {
        heading += PI;
        offset = -offset;
    }
    (heading, offset)
}

#[derive(Debug, Default)]
struct Stats {
    visible: usize,
    detected: usize,
    absent: usize,
    false_detections: usize,
    angle_err_deg: Vec<f64>,
    /// The heading errors of the frames on a straight stretch of pipe (turning less
    /// than [`STRAIGHT_DEG`] within sight), where the truth's one segment is the
    /// whole pipe in view.
    straight_err_deg: Vec<f64>,
    offset_err_px: Vec<f64>,
    /// The frame of the largest offset error, and that error.
    worst: Option<(String, f64)>,
}

impl Stats {
    fn add(&mut self, frame: &Frame, x: &Extraction) {
        let t = &frame.truth;
        if !t.visible {
            self.absent += 1;
            self.false_detections += usize::from(x.centre.detected);
            return;
        }
        self.visible += 1;
        if !x.centre.detected {
            return;
        }
        self.detected += 1;
        let (th, to) = heading_offset(t.rho_px, t.theta_rad, frame.width, frame.height, 0.0);
        let c = &x.centre;
        let (dh, d_o) = heading_offset(c.rho, c.theta, frame.width, frame.height, th);
        let angle_err = (dh - th).abs().to_degrees();
        self.angle_err_deg.push(angle_err);
        if frame.turn_in_view_deg < STRAIGHT_DEG {
            self.straight_err_deg.push(angle_err);
        }
        let err = (d_o - to).abs();
        self.offset_err_px.push(err);
        if self.worst.as_ref().is_none_or(|w| err > w.1) {
            self.worst = Some((frame.name.clone(), err));
        }
    }

    fn rate(&self) -> f64 {
        self.detected as f64 / self.visible.max(1) as f64
    }

    fn quantile(v: &[f64], q: f64) -> f64 {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v.get(((v.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    }

    fn mean(v: &[f64]) -> f64 {
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }

    fn report(&self, label: &str) {
        eprintln!(
            "{label}: detected {}/{} ({:.1} %), false {}/{}; angle err mean {:.2} median {:.2} p90 {:.2} max {:.2} deg, on {} straight frames mean {:.2} max {:.2} deg; offset err mean {:.2} median {:.2} p90 {:.2} max {:.2} px (worst {:?})",
            self.detected,
            self.visible,
            100.0 * self.rate(),
            self.false_detections,
            self.absent,
            Self::mean(&self.angle_err_deg),
            Self::quantile(&self.angle_err_deg, 0.5),
            Self::quantile(&self.angle_err_deg, 0.9),
            Self::quantile(&self.angle_err_deg, 1.0),
            self.straight_err_deg.len(),
            Self::mean(&self.straight_err_deg),
            Self::quantile(&self.straight_err_deg, 1.0),
            Self::mean(&self.offset_err_px),
            Self::quantile(&self.offset_err_px, 0.5),
            Self::quantile(&self.offset_err_px, 0.9),
            Self::quantile(&self.offset_err_px, 1.0),
            self.worst.as_ref().map(|w| &w.0),
        );
    }
}

/// A pipe turning less than this within sight of a frame's pose is straight there,
/// deg.
const STRAIGHT_DEG: f64 = 3.0;

/// Grey frame of the extractor's configured conversion.
fn grey_of(extractor: &mut Extractor, f: &Frame, out: &mut Extraction) -> Vec<u8> {
    let view = ImageView::new(
        "rgb8",
        f.width as u32,
        f.height as u32,
        3 * f.width as u32,
        &f.rgb,
    )
    .expect("rendered frame");
    extractor.extract(&view, out);
    extractor.grey().to_vec()
}

fn evaluate<'a>(frames: impl IntoIterator<Item = &'a Frame>, params: &ExtractorParams) -> Stats {
    let mut extractor = Extractor::new(params.clone()).unwrap();
    let mut out = Extraction::default();
    let mut stats = Stats::default();
    for f in frames {
        grey_of(&mut extractor, f, &mut out);
        stats.add(f, &out);
    }
    stats
}

/// The same chain built from imageproc (the reference): its Gaussian blur, its Canny
/// (L2 magnitude; it blurs again internally with sigma 1.4), its Hough (4-neighbour
/// suppression, no vote order), then our histogram. Thresholds are converted from L1
/// to L2 magnitude units (x 1 / 1.2, the mean ratio for edges at random angles).
fn imageproc_centre(
    grey: &[u8],
    w: usize,
    h: usize,
    p: &ExtractorParams,
) -> auv_reward::CentreLine {
    use imageproc::hough::{LineDetectionOptions, detect_lines};
    let image = imageproc::image::GrayImage::from_raw(w as u32, h as u32, grey.to_vec()).unwrap();
    let blurred = imageproc::filter::gaussian_blur_f32(&image, 1.1);
    let edges = imageproc::edges::canny(
        &blurred,
        (p.canny_low / 1.2) as f32,
        (p.canny_high / 1.2) as f32,
    );
    let options = LineDetectionOptions {
        vote_threshold: p.hough_threshold(w, h) + 1,
        suppression_radius: 1,
    };
    let lines: Vec<auv_reward::hough::Line> = detect_lines(&edges, options)
        .into_iter()
        .map(|l| auv_reward::hough::Line {
            rho: f64::from(l.r),
            theta: f64::from(l.angle_in_degrees).to_radians(),
            votes: 1,
        })
        .collect();
    let histogram = auv_reward::CentreLineParams {
        bins: p.histogram_bins,
        window_bins: p.window_bins,
    };
    auv_reward::centre_line::centre_line(&lines, w, h, &histogram)
}

const TURBIDITIES: [f64; 4] = [0.5, 1.0, 2.0, 3.0];

/// Detection rate and errors per size and turbidity of the default chain and the
/// paper's, against set floors; and the imageproc reference, given the paper's
/// chain's grey frames, is no more accurate than that chain.
#[test]
fn accuracy_on_rendered_frames() {
    let paper = ExtractorParams::paper();
    // (width, height, frames per turbidity, min detection rate, max median offset
    // error px)
    let sizes = [
        (128, 128, 30, 0.85, 2.0),
        (320, 240, 30, 0.85, 2.0),
        (640, 480, 15, 0.75, 4.0),
    ];
    for (w, h, n, min_rate, max_offset_px) in sizes {
        let frames = frames::render(w, h, n, &TURBIDITIES, 1.5, 11 + u64::from(w));
        let mut reference = Stats::default();
        let mut extractor = Extractor::new(paper.clone()).unwrap();
        let mut out = Extraction::default();
        let mut agree = (0usize, 0usize);
        for f in &frames {
            let grey = grey_of(&mut extractor, f, &mut out);
            let centre = imageproc_centre(&grey, f.width, f.height, &paper);
            let ours = out.centre;
            out.centre = centre;
            reference.add(f, &out);
            if ours.detected && centre.detected {
                agree.1 += 1;
                let (oh, oo) = heading_offset(ours.rho, ours.theta, f.width, f.height, 0.0);
                let (rh, ro) = heading_offset(centre.rho, centre.theta, f.width, f.height, oh);
                agree.0 +=
                    usize::from((oh - rh).abs() < 3f64.to_radians() && (oo - ro).abs() < 4.0);
            }
        }
        for t in TURBIDITIES {
            let subset = frames.iter().filter(|f| f.turbidity == t);
            evaluate(subset, &ExtractorParams::default()).report(&format!("{w}x{h} turbidity {t}"));
        }
        let ours = evaluate(&frames, &ExtractorParams::default());
        ours.report(&format!("{w}x{h} all"));
        let chain = evaluate(&frames, &paper);
        chain.report(&format!("{w}x{h} the paper's chain"));
        reference.report(&format!("{w}x{h} imageproc reference"));
        eprintln!(
            "{w}x{h}: the paper's chain and imageproc agree (3 deg, 4 px) on {}/{} frames both detect",
            agree.0, agree.1
        );
        let median = |v: &[f64]| Stats::quantile(v, 0.5);
        // The default chain finds bands of seabed texture in more of the small frames
        // without a pipe (long enough at 128 px).
        let floors = [
            ("default", &ours, min_rate, 0.4),
            ("paper", &chain, min_rate, 0.25),
        ];
        for (name, stats, min_rate, max_false) in floors {
            assert!(
                stats.rate() >= min_rate,
                "{w}x{h} {name}: detection rate {:.3}",
                stats.rate()
            );
            assert!(
                median(&stats.angle_err_deg) <= 1.5,
                "{w}x{h} {name}: {stats:?}"
            );
            assert!(
                median(&stats.offset_err_px) <= max_offset_px,
                "{w}x{h} {name}: {stats:?}"
            );
            assert!(
                stats.false_detections as f64 <= max_false * stats.absent.max(4) as f64,
                "{w}x{h} {name}: {stats:?}"
            );
        }
        // On straight stretches, no worse than the paper's chain by more than the
        // frames of a pipe cut by the border it detects besides (their centre line is
        // the one edge, off the axis by the edges' convergence).
        let mean = |v: &[f64]| Stats::mean(v);
        assert!(
            mean(&ours.straight_err_deg) <= mean(&chain.straight_err_deg) + 0.5,
            "{w}x{h}: {ours:?} vs {chain:?}"
        );
        // The paper's chain is at least as good as the reference.
        assert!(
            chain.rate() >= reference.rate() - 0.02,
            "{w}x{h}: {chain:?} vs {reference:?}"
        );
        assert!(median(&chain.angle_err_deg) <= median(&reference.angle_err_deg) + 0.25);
        assert!(median(&chain.offset_err_px) <= median(&reference.offset_err_px) + 0.5);
        assert!(agree.0 * 10 >= agree.1 * 6, "{w}x{h}: agreement {agree:?}");
    }
}

/// Frames per appearance scenario: enough that one missed frame moves the rate by
/// under a point.
const FAMILY_FRAMES: usize = 240;

/// Validation seeds (2^39), as for every constant chosen by measurement.
const VALIDATION_SEED: u64 = 1 << 39;

/// The extraction on the camera policy's training looks (pipeline_looks) and its
/// held-out family (pipeline_looks_heldout), from poses of a vehicle following the
/// pipe, broken down by family to say which look fails, beside the paper's chain on
/// the same frames. Issue 27 asks for >= 95 % detection and a mean heading error <= 2
/// deg on both. The floors are the levels measured on 2026-12-24 (96.6 % and 91.4 %
/// detected; on straight stretches, mean heading errors of 0.33 and 1.90 deg), so a
/// change that loses ground fails while the extraction is improved towards the
/// target.
#[test]
fn accuracy_on_every_appearance_family() {
    let params = ExtractorParams::default();
    // (scenario, min detection rate, max mean heading error on straight stretches
    // deg)
    let floors = [
        ("pipeline_looks", 0.96, 0.4),
        ("pipeline_looks_heldout", 0.91, 2.0),
    ];
    for (scenario, min_rate, max_straight_deg) in floors {
        let frames = frames::render_scenario(scenario, FAMILY_FRAMES, VALIDATION_SEED);
        let all = evaluate(&frames, &params);
        all.report(scenario);
        let paper = evaluate(&frames, &ExtractorParams::paper());
        paper.report(&format!("{scenario}, the paper's chain"));
        for (kind, k) in [("pipe", 0), ("seabed", 1), ("light", 2)] {
            let mut names: Vec<&str> = frames.iter().map(|f| f.families[k].as_str()).collect();
            names.sort_unstable();
            names.dedup();
            for name in names {
                let subset = frames.iter().filter(|f| f.families[k] == name);
                evaluate(subset, &params).report(&format!("{scenario} {kind} {name}"));
            }
        }
        assert!(all.visible >= FAMILY_FRAMES * 3 / 4, "{scenario}: {all:?}");
        assert!(
            all.rate() >= min_rate,
            "{scenario}: detection rate {:.3}",
            all.rate()
        );
        let straight = Stats::mean(&all.straight_err_deg);
        assert!(
            all.straight_err_deg.len() >= FAMILY_FRAMES / 4 && straight <= max_straight_deg,
            "{scenario}: mean heading error on {} straight frames {straight:.2} deg",
            all.straight_err_deg.len()
        );
        // Better than the paper's chain on both counts.
        assert!(
            all.rate() > paper.rate(),
            "{scenario}: {all:?} vs {paper:?}"
        );
        assert!(
            straight < Stats::mean(&paper.straight_err_deg),
            "{scenario}: {all:?} vs {paper:?}"
        );
    }
}

/// The default grey weights are the best of the candidates on the training looks
/// (validation seeds) for the chain that finds edges in one grey frame (the
/// paper's); the frame the camera policy sees is made with them too.
#[test]
fn default_grey_weights_are_the_best_measured() {
    let frames = frames::render_scenario("pipeline_looks", FAMILY_FRAMES, VALIDATION_SEED);
    let candidates: [(&str, [f64; 3]); 5] = [
        ("blue", [0.0, 0.0, 1.0]),
        ("green", [0.0, 1.0, 0.0]),
        ("red", [1.0, 0.0, 0.0]),
        ("luma (BT.601)", [0.299, 0.587, 0.114]),
        ("mean", [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0]),
    ];
    let default = ExtractorParams::default().grey_weights;
    let score = |weights: [f64; 3]| {
        let params = ExtractorParams {
            grey_weights: weights,
            ..ExtractorParams::paper()
        };
        let stats = evaluate(&frames, &params);
        stats.report(&format!("grey weights {weights:?}"));
        stats.rate()
    };
    let best = candidates
        .iter()
        .map(|&(name, w)| (name, w, score(w)))
        .fold(None, |best: Option<(&str, [f64; 3], f64)>, c| match best {
            Some(b) if b.2 >= c.2 => Some(b),
            _ => Some(c),
        })
        .expect("candidates");
    let ours = score(default);
    assert!(
        ours >= best.2 - 0.005,
        "default grey weights {default:?} detect {ours:.3}; {} {:?} detects {:.3}",
        best.0,
        best.1,
        best.2
    );
}
