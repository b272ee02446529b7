//! Bit-exactness against OpenCV (the venv's opencv-python-headless, through
//! tests/python/hough_opencv.py): on rendered frames at three sizes, OpenCV's
//! GaussianBlur + Canny give exactly our edge map and its HoughLines exactly our
//! lines, in the same order.

mod frames;

use auv_msgs::image::ImageView;
use auv_reward::{Extraction, Extractor, ExtractorParams};
use auv_tests::harness::{repo_root, venv_python};
use std::io::Write;
use std::path::Path;
use std::process::Command;

fn write_pgm(path: &Path, grey: &[u8], w: usize, h: usize) {
    let mut f = std::fs::File::create(path).unwrap();
    write!(f, "P5\n{w} {h}\n255\n").unwrap();
    f.write_all(grey).unwrap();
}

fn read_pgm(path: &Path) -> (usize, usize, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    // "P5\n<w> <h>\n255\n" then the pixels.
    let mut fields = Vec::new();
    let mut i = 0;
    while fields.len() < 4 {
        while bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        let start = i;
        while !bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        fields.push(String::from_utf8_lossy(&bytes[start..i]).into_owned());
    }
    let (w, h) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    (w, h, bytes[i + 1..].to_vec())
}

#[test]
fn edges_and_lines_match_opencv_exactly() {
    // The paper's chain: one grey frame in, OpenCV's edges and lines out. The default
    // chain runs the same kernels on each of its three planes.
    check_against_opencv(ExtractorParams::paper(), "l1");
}

#[test]
fn l2_gradient_and_another_kernel_match_opencv_exactly() {
    let params = ExtractorParams {
        l2_gradient: true,
        canny_low: 12.0,
        canny_high: 36.0,
        blur_ksize: 7,
        ..ExtractorParams::paper()
    };
    check_against_opencv(params, "l2");
}

fn check_against_opencv(params: ExtractorParams, label: &str) {
    let dir =
        std::env::temp_dir().join(format!("auv_reward_opencv_{label}_{}", std::process::id()));
    let (frames_dir, edges_dir) = (dir.join("frames"), dir.join("edges"));
    std::fs::create_dir_all(&frames_dir).unwrap();
    std::fs::create_dir_all(&edges_dir).unwrap();
    let mut extractor = Extractor::new(params.clone()).unwrap();
    let mut ours = std::collections::BTreeMap::new();
    let mut frames = Vec::new();
    for (w, h) in [(128, 128), (320, 240), (640, 480)] {
        frames.extend(frames::render(w, h, 4, &[0.5, 2.0], 1.5, 3));
    }
    // OpenCV takes one threshold for all sizes: group by size.
    let mut by_size: std::collections::BTreeMap<(usize, usize), Vec<&frames::Frame>> =
        Default::default();
    for f in &frames {
        by_size.entry((f.width, f.height)).or_default().push(f);
    }
    let mut checked = 0;
    for ((w, h), group) in by_size {
        let sub = frames_dir.join(format!("{w}x{h}"));
        std::fs::create_dir_all(&sub).unwrap();
        for f in &group {
            let view = ImageView::new("rgb8", w as u32, h as u32, 3 * w as u32, &f.rgb).unwrap();
            let mut out = Extraction::default();
            extractor.extract(&view, &mut out);
            write_pgm(&sub.join(format!("{}.pgm", f.name)), extractor.grey(), w, h);
            ours.insert(f.name.clone(), out);
        }
        let cv_params = serde_json::json!({
            "blur_ksize": params.blur_ksize, "blur_sigma": params.blur_sigma,
            "canny_low": params.canny_low, "canny_high": params.canny_high,
            "l2_gradient": params.l2_gradient, "hough_rho": params.hough_rho_px,
            "hough_theta_deg": params.hough_theta_deg,
            "hough_threshold": params.hough_threshold(w, h), "max_lines": params.max_lines,
        });
        let json_out = dir.join(format!("{w}x{h}.json"));
        let status = Command::new(venv_python())
            .arg(repo_root().join("tests/python/hough_opencv.py"))
            .args(["--frames".as_ref(), sub.as_os_str()])
            .args(["--params", &cv_params.to_string(), "--repeat", "1"])
            .args(["--out".as_ref(), json_out.as_os_str()])
            .args(["--edges-out".as_ref(), edges_dir.as_os_str()])
            .status()
            .expect("run hough_opencv.py");
        assert!(status.success(), "hough_opencv.py failed: {status}");
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&json_out).unwrap()).unwrap();
        for frame in report["frames"].as_array().unwrap() {
            let name = frame["name"].as_str().unwrap();
            let stem = name.trim_end_matches(".pgm");
            let out = &ours[stem];
            let (ew, eh, cv_edges) = read_pgm(&edges_dir.join(format!("{stem}.pgm")));
            assert_eq!((ew, eh), (w, h));
            let mine = out.edges.to_image();
            let differ = mine.iter().zip(&cv_edges).filter(|(a, b)| a != b).count();
            assert_eq!(
                differ, 0,
                "{stem}: {differ} edge pixels differ from OpenCV's"
            );
            let cv_lines: Vec<(f64, f64)> = frame["lines"]
                .as_array()
                .unwrap()
                .iter()
                .map(|l| (l[0].as_f64().unwrap(), l[1].as_f64().unwrap()))
                .collect();
            let my_lines: Vec<(f64, f64)> = out.lines.iter().map(|l| (l.rho, l.theta)).collect();
            assert_eq!(
                cv_lines.len(),
                my_lines.len(),
                "{stem}: {cv_lines:?} vs {my_lines:?}"
            );
            for (a, b) in cv_lines.iter().zip(&my_lines) {
                // OpenCV returns float32 rho and theta.
                assert!(
                    (a.0 - b.0).abs() < 1e-3 && (a.1 - b.1).abs() < 1e-5,
                    "{stem}: {cv_lines:?} vs {my_lines:?}"
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, frames.len());
    let _ = std::fs::remove_dir_all(&dir);
}
