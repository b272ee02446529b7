//! Decision latency side by side with onnxruntime: tract's encode + infer + map for
//! the shipped obstacle policy (nodes/policy/models/obstacle.onnx, the model the
//! vehicle runs), the contract tests' obstacle MLP and 84x84 CNN-LSTM (from a 320x240
//! rgb8 frame of a pipe), the CNN-LSTM with the centre-line input (whose encoding
//! includes the centre-line extraction of that frame), against
//! onnxruntime (Python, one thread) running the same ONNX files, in one run. Ours
//! includes the encoding and the action mapping; onnxruntime's is inference alone.
//!
//! `launch_scripts/bench_policy.sh` (creates the venv), or
//! `AUV_VENV=... cargo bench -p auv_policy --bench decide [-- --runs N --rounds N]`.

#[path = "../tests/models/mod.rs"]
mod models;

use auv_msgs::image::ImageView;
use auv_policy::{Mode, Model, Motion, Observation, Recurrent, Runner, Sampler};
use auv_tests::harness::{repo_root, venv_python};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn p90(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() * 9 / 10]
}

/// Times `f` `runs` times after 50 warm-ups, us.
fn time(runs: usize, mut f: impl FnMut()) -> Vec<f64> {
    for _ in 0..50 {
        f();
    }
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect()
}

/// onnxruntime's (median, p90, Python call overhead) for `path`, us.
fn ort_latency(path: &std::path::Path, runs: usize) -> (f64, f64, f64) {
    let out = std::process::Command::new(venv_python())
        .arg(repo_root().join("tests/python/bench_policy_ort.py"))
        .arg(path)
        .args(["--runs", &runs.to_string(), "--json"])
        .output()
        .expect("run bench_policy_ort.py");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ort: serde_json::Value = serde_json::from_slice(&out.stdout).expect("ort JSON");
    let field = |k: &str| ort[k].as_f64().unwrap_or(f64::NAN);
    (
        field("median_us"),
        field("p90_us"),
        field("call_overhead_us"),
    )
}

fn main() {
    let mut runs = 1000;
    let mut rounds = 3;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => {
                runs = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|&n: &usize| n > 0)
                    .expect("--runs needs a positive integer")
            }
            "--rounds" => {
                rounds = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|&n: &usize| n > 0)
                    .expect("--rounds needs a positive integer")
            }
            "--bench" => {}
            other => panic!("unknown argument {other} (expected --runs N, --rounds N)"),
        }
    }
    println!(
        "Decision latency, one thread, best of {rounds} alternating rounds of {runs} runs (us): tract (ours) vs onnxruntime"
    );
    println!(
        "{:<24} {:>9} {:>9} {:>10} {:>10} {:>9} {:>9} {:>8}",
        "model", "ours", "p90", "infer", "encode", "ort", "ort p90", "ort/ours"
    );
    let motion = Motion {
        surge_m_s: 0.5,
        sway_m_s: 0.0,
        yaw_rate_rad_s: 0.1,
        heading_rad: 0.2,
    };
    // A rendered 320x240 frame of a pipe (what the centre-line extraction sees).
    let frame = image::open(repo_root().join("docs/images/camera_clear.png"))
        .expect("docs/images/camera_clear.png")
        .to_rgb8()
        .into_raw();
    assert_eq!(frame.len(), 320 * 240 * 3, "camera_clear.png is 320x240");
    let models = [
        (
            "obstacle.onnx (shipped)",
            repo_root().join("nodes/policy/models/obstacle.onnx"),
        ),
        ("obstacle_mlp.onnx", models::path("obstacle_mlp.onnx")),
        (
            "pipeline_cnn_lstm.onnx",
            models::path("pipeline_cnn_lstm.onnx"),
        ),
        (
            "... with the centre line",
            models::path("pipeline_cnn_lstm_centre_line.onnx"),
        ),
    ];
    for (name, path) in models {
        let mut runner = Runner::new(
            Model::load(&path).unwrap(),
            Sampler::new(Mode::Deterministic, 0),
        );
        let ranges = [2.0f32, 4.0, 10.0, 6.0, 8.0];
        let mut step = || {
            let obs = if name.starts_with("obstacle") {
                Observation::Obstacle {
                    stamp_ns: 0,
                    ranges: &ranges,
                    motion,
                    beacon: None,
                }
            } else {
                let image = ImageView::new("rgb8", 320, 240, 960, &frame).unwrap();
                Observation::Pipeline { image, motion }
            };
            std::hint::black_box(runner.step(obs).unwrap());
        };
        let mut model = Model::load(&path).unwrap();
        let (sensor, motion_in) = (
            vec![0.1f32; model.meta().sensor_len()],
            vec![0.1f32; model.meta().motion_len()],
        );
        let mut state = Recurrent::zeros(model.meta());
        let infer = time(runs, || {
            std::hint::black_box(model.run(&sensor, &motion_in, &mut state).unwrap());
        });
        // The encoding alone (pipeline: grey + area resize of the 320x240 frame).
        // (pipeline with the centre line: and the extraction of the frame.)
        let encode = if let auv_policy::contract::EncoderMeta::Pipeline(e) = &model.meta().encoder {
            let mut enc = auv_policy::PipelineEncoder::new(e.clone());
            let (mut s, mut m) = (Vec::new(), Vec::new());
            let image = ImageView::new("rgb8", 320, 240, 960, &frame).unwrap();
            median(time(runs, || {
                enc.encode(&image, &motion, &mut s, &mut m).unwrap();
                std::hint::black_box(&s);
            }))
        } else {
            f64::NAN
        };
        // Rounds alternate between the two runtimes; each side's best round counts,
        // so a burst of load on this shared machine hits neither side alone.
        let (mut best, mut best_ort) = ((f64::INFINITY, 0.0), (f64::INFINITY, 0.0, 0.0));
        for _ in 0..rounds {
            let ours = time(runs, &mut step);
            let m = median(ours.clone());
            if m < best.0 {
                best = (m, p90(ours));
            }
            let ort = ort_latency(&path, runs);
            if ort.0 < best_ort.0 {
                best_ort = ort;
            }
        }
        let ((m, p), (om, op, overhead)) = (best, best_ort);

        println!(
            "{:<24} {:>9.1} {:>9.1} {:>10.1} {:>10.1} {:>9.1} {:>9.1} {:>7.2}x",
            name,
            m,
            p,
            median(infer),
            encode,
            om,
            op,
            om / m
        );
        if name == "obstacle_mlp.onnx" {
            println!(
                "  (onnxruntime's Python call overhead: {:.1} us, included in its times)",
                overhead
            );
        }
    }
}
