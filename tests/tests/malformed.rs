//! Every decoder of outside data, fed thousands of seeded mutations of valid inputs
//! (bit flips, overwritten bytes, inflated length fields, truncations, extensions):
//! each input gives a value or an error, never a panic. A panic names the decoder and
//! the input (hex) so it can be replayed. Decoders: CDR for each message type the
//! nodes read, the MCAP bag reader, Image messages into the reward's extractor and the
//! policy's pipeline encoder, ONNX models through the contract check, scenario YAML,
//! and ROS arguments and parameter values.

use auv_bag::{BagReader, BagWriter, Compression, TopicSpec, WriterOptions};
use auv_msgs::auv::{CenterLine, EpisodeEvent, PolicyStep, Reward, RewardTerm};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cdr;
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::image::ImageView;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::rosgraph_msgs::Clock;
use auv_msgs::sensor_msgs::{CameraInfo, Image, Imu, LaserScan};
use auv_msgs::std_msgs::{Float64MultiArray, Header};
use auv_msgs::tf2_msgs::TFMessage;
use auv_tests::harness::repo_root;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::ops::ControlFlow;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// One mutation of `valid`: a few random edits of one of several kinds.
fn mutate(valid: &[u8], rng: &mut Pcg64Mcg) -> Vec<u8> {
    let mut v = valid.to_vec();
    for _ in 0..rng.random_range(1..4) {
        let n = v.len().max(1);
        match rng.random_range(0..6) {
            0 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                v[i] ^= 1 << rng.random_range(0..8);
            }
            1 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                v[i] = rng.random();
            }
            // A 4- or 8-byte length field made huge (CDR sequences, MCAP records).
            2 if v.len() >= 8 => {
                let i = rng.random_range(0..v.len() - 7) & !3;
                let big: [u8; 4] = [0xff, 0xff, 0xff, rng.random_range(0..0x80)];
                v[i..i + 4].copy_from_slice(&big);
            }
            3 => v.truncate(rng.random_range(0..n)),
            4 => v.extend((0..rng.random_range(1..16)).map(|_| rng.random::<u8>())),
            _ if v.len() > 2 => {
                let i = rng.random_range(0..v.len() - 1);
                v.swap(i, i + 1);
            }
            _ => v.push(0),
        }
    }
    v
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

/// Feeds `count` mutations of each valid input to `decode`; fails naming the input
/// that made it panic.
fn survives(name: &str, valid: &[Vec<u8>], count: usize, seed: u64, decode: impl Fn(&[u8])) {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    for v in valid {
        for _ in 0..count {
            let input = mutate(v, &mut rng);
            if catch_unwind(AssertUnwindSafe(|| decode(&input))).is_err() {
                panic!("{name} panicked on input {}", hex(&input));
            }
        }
    }
}

fn header() -> Header {
    Header::new(Time::from_nanos(1_234_567_890), "girona500/base_link")
}

#[test]
fn cdr_decoders_return_errors_on_malformed_payloads() {
    fn check<M: auv_msgs::RosMessage>(sample: M) {
        let valid = vec![cdr::encode(&sample).unwrap()];
        survives(M::TYPE_NAME, &valid, 3000, 1, |b| {
            let _ = cdr::decode::<M>(b);
        });
    }
    check(PolicyStep {
        header: header(),
        observation: vec![0.5; 13],
        action: vec![0.1, -0.2],
        log_prob: -1.0,
        value: 2.0,
        model_id: "obstacle.onnx@v1".into(),
    });
    check(Reward {
        header: header(),
        total: 1.0,
        terms: vec![RewardTerm {
            name: "alive".into(),
            value: 0.1,
        }],
    });
    check(EpisodeEvent {
        header: header(),
        kind: EpisodeEvent::DONE,
        waypoint_index: 2,
        episode_id: 7,
    });
    check(CenterLine {
        header: header(),
        detected: true,
        rho: 10.0,
        theta: 0.3,
        distance_to_center: 0.1,
        num_lines: 4,
    });
    check(LaserScan {
        header: header(),
        ranges: vec![1.0, 2.0, f32::INFINITY, 4.0, 5.0],
        range_max: 10.0,
        ..Default::default()
    });
    check(Image {
        header: header(),
        height: 2,
        width: 3,
        encoding: "rgb8".into(),
        step: 9,
        data: vec![7; 18],
        ..Default::default()
    });
    check(CameraInfo {
        header: header(),
        ..Default::default()
    });
    check(TwistStamped {
        header: header(),
        ..Default::default()
    });
    check(Imu {
        header: header(),
        ..Default::default()
    });
    check(Odometry {
        header: header(),
        ..Default::default()
    });
    check(Float64MultiArray::vector(
        "thrusters@1.000000000",
        vec![0.5; 5],
    ));
    check(Clock::default());
    check(TFMessage::default());
}

#[test]
fn the_bag_reader_reports_damage_instead_of_panicking() {
    let dir = std::env::temp_dir().join(format!("auv_malformed_bag_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut valid = Vec::new();
    for (k, compression) in [Compression::None, Compression::Zstd, Compression::Lz4]
        .into_iter()
        .enumerate()
    {
        let bag = dir.join(format!("bag{k}"));
        let mut w = BagWriter::create(
            &bag,
            WriterOptions {
                compression,
                chunk_size_bytes: 600,
                ..Default::default()
            },
        )
        .unwrap();
        let t = w
            .add_topic(TopicSpec::known("/girona500/reward", "auv_msgs/msg/Reward"))
            .unwrap();
        for i in 0..20u64 {
            let r = Reward {
                header: header(),
                total: i as f64,
                terms: vec![],
            };
            w.write(t, i * 1000, i * 1000, &cdr::encode(&r).unwrap())
                .unwrap();
        }
        w.finish().unwrap();
        let file = std::fs::read_dir(&bag)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.extension().is_some_and(|e| e == "mcap"))
            .unwrap();
        valid.push(std::fs::read(file).unwrap());
    }
    let input = dir.join("input.mcap");
    survives("the MCAP reader", &valid, 700, 2, |bytes| {
        std::fs::write(&input, bytes).unwrap();
        if let Ok(reader) = BagReader::open(&input) {
            let _ = reader.read(|m| {
                let _ = cdr::decode::<Reward>(m.data);
                ControlFlow::Continue(())
            });
        }
    });
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn images_of_any_shape_and_encoding_are_refused_or_processed() {
    use auv_policy::contract::PipelineEncoderMeta;
    use auv_policy::{Motion, PipelineEncoder};
    use auv_reward::{Extraction, Extractor, ExtractorParams};
    let mut extractor = Extractor::new(ExtractorParams::default()).unwrap();
    let mut encoder = PipelineEncoder::new(PipelineEncoderMeta {
        width: 84,
        height: 84,
        grey_weights: [0.299, 0.587, 0.114],
    });
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let encodings = [
        "rgb8", "bgr8", "mono8", "rgba8", "bgra8", "mono16", "yuv422", "", "rgb8\0",
    ];
    let (mut out, mut sensor, mut motion) = (Extraction::default(), Vec::new(), Vec::new());
    for _ in 0..3000 {
        let width = rng.random_range(0..70u32);
        let height = rng.random_range(0..50u32);
        let channels = rng.random_range(0..5u32);
        let step = match rng.random_range(0..3) {
            0 => width * channels,
            1 => rng.random_range(0..300),
            _ => u32::MAX - rng.random_range(0..8),
        };
        let len = match rng.random_range(0..3) {
            0 => (step as usize).saturating_mul(height as usize).min(1 << 16),
            _ => rng.random_range(0..20_000),
        };
        let image = Image {
            header: header(),
            height,
            width,
            encoding: encodings[rng.random_range(0..encodings.len())].into(),
            is_bigendian: rng.random_range(0..2),
            step,
            data: (0..len).map(|_| rng.random()).collect(),
        };
        let run = catch_unwind(AssertUnwindSafe(|| {
            if let Ok(view) = ImageView::of(&image) {
                extractor.extract(&view, &mut out);
                let _ = encoder.encode(&view, &Motion::default(), &mut sensor, &mut motion);
            }
        }));
        assert!(
            run.is_ok(),
            "an image {width}x{height}, step {step}, {} bytes, encoding {:?} panicked",
            len,
            image.encoding
        );
    }
}

#[test]
fn model_files_that_break_the_contract_are_refused() {
    let valid = vec![std::fs::read(repo_root().join("nodes/policy/models/obstacle.onnx")).unwrap()];
    survives("the ONNX model loader", &valid, 400, 4, |bytes| {
        let _ = auv_policy::Model::from_bytes(bytes, "mutated.onnx");
    });
}

#[test]
fn scenario_files_that_do_not_parse_or_validate_are_refused() {
    let root = repo_root();
    let text = std::fs::read_to_string(root.join("scenarios/maze_simple.yaml"))
        .unwrap()
        .replace("../vehicles", &root.join("vehicles").display().to_string());
    let dir = std::env::temp_dir().join(format!("auv_malformed_yaml_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("scenario.yaml");
    survives(
        "the scenario loader",
        &[text.into_bytes()],
        1500,
        5,
        |bytes| {
            std::fs::write(&path, bytes).unwrap();
            let _ = auv_sim::Scenario::load(&path);
        },
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ros_arguments_and_parameter_values_are_parsed_or_refused() {
    let valid: Vec<Vec<u8>> = [
        "--ros-args -p scenario:=scenarios/maze_simple.yaml -p seed:=3 -r __ns:=/auv",
        "--ros-args -p rate_hz:=10.0 -p mode:=lockstep --log-level debug",
        "--ros-args -p beams:=[-60.0, 0.0, 60.0] -p enabled:=true",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect();
    survives("ROS argument parsing", &valid, 3000, 6, |bytes| {
        let text = String::from_utf8_lossy(bytes);
        let args: Vec<String> = text.split(' ').map(str::to_owned).collect();
        let _ = auv_runtime::RosArgs::parse(args);
        for word in text.split(' ') {
            let value = word.rsplit(":=").next().unwrap_or(word);
            let _ = auv_runtime::params::parse_value(value);
        }
    });
}
