//! Side by side with OpenCV: our centre-line extraction and OpenCV's cvtColor +
//! GaussianBlur + Canny + HoughLines (one thread, through the test venv's
//! tests/python/hough_opencv.py) on the same rendered frames at 128x128, 320x240 and
//! 640x480, in one run, with the same parameters. Prints per-stage medians and the
//! ratio (OpenCV time / ours: above 1 means we are faster).
//!
//! Run it with `launch_scripts/bench_hough.sh` (creates the venv), or
//! `AUV_VENV=... cargo bench -p auv_reward --bench extract [-- --frames N --repeat N]`.
//!
//! The comparison is the paper's chain (`ExtractorParams::paper`: one grey frame,
//! OpenCV's own stages). Both sides get the same grey data: each frame's grey (the
//! chain's blue-channel conversion) is stored as a PNG with the grey in all three
//! channels, which OpenCV reads and converts with COLOR_BGR2GRAY and we convert with
//! the same BT.601 weights, so the grey stages do the same work and give the same
//! bytes. After each size, the default chain (three opponent-colour planes, the band
//! check) is timed on the colour frames themselves, as a ratio to the paper's chain:
//! OpenCV has no counterpart of it.

#[path = "../tests/frames/mod.rs"]
mod frames;

use auv_msgs::image::ImageView;
use auv_reward::{Extraction, Extractor, ExtractorParams, StageTimes};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const STAGES: [&str; 5] = ["grey", "blur", "canny", "hough", "total"];

fn stage(t: &StageTimes, name: &str) -> Duration {
    match name {
        "grey" => t.grey,
        "blur" => t.blur,
        "canny" => t.canny,
        // Voting and peaks, plus our histogram (OpenCV's HoughLines has none; it costs
        // a few microseconds).
        "hough" => t.hough + t.centre_line,
        _ => t.total(),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn write_png(path: &Path, rgb: &[u8], w: usize, h: usize) {
    let file = BufWriter::new(File::create(path).expect("create frame file"));
    let mut encoder = png::Encoder::new(file, w as u32, h as u32);
    encoder.set_color(png::ColorType::Rgb);
    let mut writer = encoder.write_header().expect("png header");
    writer.write_image_data(rgb).expect("png data");
}

struct Args {
    frames: usize,
    repeat: usize,
}

fn args() -> Args {
    let mut a = Args {
        frames: 12,
        repeat: 50,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| -> usize {
            it.next()
                .and_then(|v| v.parse().ok())
                .filter(|&v| v > 0)
                .unwrap_or_else(|| panic!("{name} needs a positive integer"))
        };
        match arg.as_str() {
            "--frames" => a.frames = value("--frames"),
            "--repeat" => a.repeat = value("--repeat"),
            // cargo bench passes --bench.
            "--bench" => {}
            other => panic!("unknown argument {other} (expected --frames N, --repeat N)"),
        }
    }
    a
}

/// Our per-stage medians (us) over `frames` (rgb8), each the median of `repeat` runs.
fn time_ours(
    params: &ExtractorParams,
    frames: &[Vec<u8>],
    w: u32,
    h: u32,
    repeat: usize,
) -> (Vec<f64>, usize) {
    let mut extractor = Extractor::new(params.clone()).unwrap();
    let mut out = Extraction::default();
    let mut per_frame: Vec<Vec<f64>> = vec![Vec::new(); STAGES.len()];
    let mut edges = 0;
    for rgb in frames {
        let view = ImageView::new("rgb8", w, h, 3 * w, rgb).unwrap();
        for _ in 0..3 {
            extractor.extract(&view, &mut out);
        }
        let mut runs: Vec<Vec<f64>> = vec![Vec::new(); STAGES.len()];
        for _ in 0..repeat {
            extractor.extract(std::hint::black_box(&view), &mut out);
            for (i, s) in STAGES.iter().enumerate() {
                runs[i].push(stage(&out.times, s).as_secs_f64() * 1e6);
            }
        }
        edges += out.edges.len();
        for (i, v) in runs.into_iter().enumerate() {
            per_frame[i].push(median(v));
        }
    }
    (
        per_frame.into_iter().map(median).collect(),
        edges / frames.len(),
    )
}

fn main() {
    let args = args();
    let python = std::env::var("AUV_VENV")
        .map(|v| PathBuf::from(v).join("bin/python"))
        .unwrap_or_else(|_| {
            panic!("AUV_VENV is not set: run launch_scripts/bench_hough.sh, which creates the venv with OpenCV")
        });
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/hough_opencv.py");
    let dir = std::env::temp_dir().join(format!("auv_bench_hough_{}", std::process::id()));
    let params = ExtractorParams::paper();
    let luma = ExtractorParams {
        grey_weights: [0.299, 0.587, 0.114],
        ..params.clone()
    };
    println!(
        "Centre-line extraction vs OpenCV, one thread; per stage the median over {} frames of each frame's median of {} runs, us",
        args.frames, args.repeat
    );
    println!(
        "{:>8} {:>6} {:>10} {:>10} {:>8}",
        "size", "stage", "ours", "opencv", "ratio"
    );
    let mut opencv = String::new();
    for (w, h) in [(128u32, 128u32), (320, 240), (640, 480)] {
        let frames = frames::render(w, h, args.frames.div_ceil(2), &[1.0, 2.0], 1.5, 5);
        let sub = dir.join(format!("{w}x{h}"));
        std::fs::create_dir_all(&sub).expect("frame folder");
        let mut extractor = Extractor::new(params.clone()).unwrap();
        let mut out = Extraction::default();
        let grey_frames: Vec<Vec<u8>> = frames
            .iter()
            .map(|f| {
                let view = ImageView::new("rgb8", w, h, 3 * w, &f.rgb).unwrap();
                extractor.extract(&view, &mut out);
                let rgb: Vec<u8> = extractor.grey().iter().flat_map(|&g| [g, g, g]).collect();
                write_png(
                    &sub.join(format!("{}.png", f.name)),
                    &rgb,
                    f.width,
                    f.height,
                );
                rgb
            })
            .collect();
        let (ours, edges) = time_ours(&luma, &grey_frames, w, h, args.repeat);
        let cv_params = serde_json::json!({
            "blur_ksize": params.blur_ksize, "blur_sigma": params.blur_sigma,
            "canny_low": params.canny_low, "canny_high": params.canny_high,
            "l2_gradient": params.l2_gradient, "hough_rho": params.hough_rho_px,
            "hough_theta_deg": params.hough_theta_deg,
            "hough_threshold": params.hough_threshold(w as usize, h as usize),
            "max_lines": params.max_lines,
        });
        let report_path = dir.join(format!("{w}x{h}.json"));
        let status = Command::new(&python)
            .arg(&script)
            .args(["--frames".as_ref(), sub.as_os_str()])
            .args(["--params", &cv_params.to_string()])
            .args(["--repeat", &args.repeat.to_string()])
            .args(["--out".as_ref(), report_path.as_os_str()])
            .status()
            .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
        assert!(status.success(), "hough_opencv.py failed ({status})");
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&report_path).expect("OpenCV report"))
                .expect("OpenCV report JSON");
        opencv = format!(
            "OpenCV {} on {} thread(s), Python call overhead {:.2} us per call (in its times)",
            report["opencv_version"].as_str().unwrap_or("?"),
            report["threads"],
            report["call_overhead_us"].as_f64().unwrap_or(f64::NAN)
        );
        let cv = &report["sizes"][format!("{w}x{h}")];
        for (i, s) in STAGES.iter().enumerate() {
            let theirs = cv[format!("{s}_us")].as_f64().expect("OpenCV stage time");
            println!(
                "{:>8} {:>6} {:>10.1} {:>10.1} {:>7.2}x",
                format!("{w}x{h}"),
                s,
                ours[i],
                theirs,
                theirs / ours[i]
            );
        }
        println!(
            "{:>8} {edges} edge pixels per frame; at 30 Hz ours takes {:.2} % of one core",
            format!("{w}x{h}"),
            ours[STAGES.len() - 1] * 30.0 / 1e4
        );
        let colour: Vec<Vec<u8>> = frames.iter().map(|f| f.rgb.clone()).collect();
        let (default, edges) = time_ours(&ExtractorParams::default(), &colour, w, h, args.repeat);
        let (paper, _) = time_ours(&params, &colour, w, h, args.repeat);
        let total = STAGES.len() - 1;
        println!(
            "{:>8} default chain on the colour frames: {}; total {:.1} us, {:.2}x the paper's chain ({:.1} us) on the same frames; {edges} edge pixels",
            format!("{w}x{h}"),
            STAGES[..total]
                .iter()
                .zip(&default)
                .map(|(s, t)| format!("{s} {t:.1}"))
                .collect::<Vec<_>>()
                .join(", "),
            default[total],
            default[total] / paper[total],
            paper[total]
        );
    }
    println!("{opencv}");
    let _ = std::fs::remove_dir_all(&dir);
}
