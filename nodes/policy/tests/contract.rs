//! The model contract on real ONNX files (made by tests/python/make_policy_models.py):
//! good models load and compute what onnxruntime computes, mismatched ones are refused
//! with the expected and found names and shapes, and the runner carries and resets
//! the LSTM state.

mod models;

use auv_msgs::image::ImageView;
use auv_policy::contract::EncoderMeta;
use auv_policy::{Mode, Model, Motion, Observation, Recurrent, Runner, Sampler, Task};

fn load(name: &str) -> Result<Model, String> {
    Model::load(&models::path(name)).map_err(|e| e.to_string())
}

#[test]
fn good_models_load_with_their_metadata() {
    let m = load("obstacle_mlp.onnx").unwrap();
    let meta = m.meta();
    assert_eq!(meta.task, Task::Obstacle);
    assert_eq!(meta.actions(), 3);
    assert_eq!(meta.motion_len(), 9);
    assert_eq!(m.id(), "obstacle_mlp.onnx@test-7");
    let EncoderMeta::Obstacle(e) = &meta.encoder else {
        panic!("{meta:?}")
    };
    assert_eq!((e.beams, e.waypoints, e.range_max_m), (5, 4, 10.0));
    assert!(!meta.recurrent());
    // An obstacle model with h_in is recurrent, with the state size h_in gives.
    let r = load("obstacle_mlp_lstm.onnx").unwrap();
    assert_eq!(
        (r.meta().task, r.meta().hidden, r.meta().recurrent()),
        (Task::Obstacle, 16, true)
    );
    let p = load("pipeline_cnn_lstm.onnx").unwrap();
    assert_eq!(
        (p.meta().task, p.meta().hidden, p.meta().actions()),
        (Task::Pipeline, 64, 2)
    );
    // The centre-line input: five more motion inputs, and the extraction's parameters
    // (those left out are reward_node's defaults).
    let c = load("pipeline_cnn_lstm_centre_line.onnx").unwrap();
    assert_eq!(c.meta().motion_len(), 10);
    let EncoderMeta::Pipeline(e) = &c.meta().encoder else {
        panic!("{:?}", c.meta())
    };
    assert_eq!(
        e.centre_line,
        Some(auv_reward::ExtractorParams {
            canny_low: 10.0,
            canny_high: 30.0,
            ..Default::default()
        })
    );
}

#[test]
fn outputs_equal_onnxruntimes() {
    let reference = models::reference();
    for name in [
        "obstacle_mlp.onnx",
        "obstacle_mlp_lstm.onnx",
        "pipeline_cnn_lstm.onnx",
        "pipeline_cnn_lstm_centre_line.onnx",
    ] {
        let mut m = load(name).unwrap();
        let steps = reference[name]["steps"].as_array().unwrap();
        let mut state = Recurrent::zeros(m.meta());
        for (k, step) in steps.iter().enumerate() {
            let i = &step["inputs"];
            if m.meta().hidden > 0 && k == 0 {
                state.h = models::floats(&i["h_in"]);
                state.c = models::floats(&i["c_in"]);
            }
            if k > 0 {
                // The reference fed back its own h_out/c_out: so do we.
                assert_eq!(state.h.len(), m.meta().hidden);
            }
            let out = m
                .run(
                    &models::floats(&i["sensor"]),
                    &models::floats(&i["motion"]),
                    &mut state,
                )
                .unwrap();
            let o = &step["outputs"];
            let close = |what: &str, got: &[f32]| {
                let want = models::floats(&o[what]);
                assert_eq!(got.len(), want.len(), "{name} {what}");
                for (a, b) in got.iter().zip(&want) {
                    assert!(
                        (a - b).abs() <= 1e-4 + 1e-4 * b.abs(),
                        "{name} step {k} {what}: {a} vs {b}"
                    );
                }
            };
            close("action_mean", &out.action_mean);
            close("action_log_std", &out.action_log_std);
            close("value", &[out.value]);
            if m.meta().hidden > 0 {
                close("h_out", &state.h);
                close("c_out", &state.c);
            }
        }
    }
}

#[test]
fn a_graph_output_no_node_computes_is_refused() {
    // Fuzzing found that tract panics on such a file; the contract refuses it first.
    use tract_onnx::prelude::Framework;
    let shipped = auv_tests::harness::repo_root().join("nodes/policy/models/obstacle.onnx");
    let bytes = std::fs::read(shipped).unwrap();
    let mut proto = tract_onnx::onnx()
        .proto_model_for_read(&mut &bytes[..])
        .unwrap();
    assert!(auv_policy::contract::check(&proto).is_ok());
    let graph = proto.graph.as_mut().unwrap();
    for output in graph.node.iter_mut().flat_map(|n| n.output.iter_mut()) {
        if output == "value" {
            *output = "value_renamed".into();
        }
    }
    let err = auv_policy::contract::check(&proto).unwrap_err().to_string();
    assert_eq!(
        err,
        "graph output `value` is not computed by any node, input or initializer"
    );
}

/// A change to a model's `auv.encoder` JSON.
type Edit<'a> = dyn Fn(&mut serde_json::Value) + 'a;

/// Why the shipped model `name` is refused once `edit` has changed its encoder.
fn refusal(name: &str, edit: &Edit<'_>) -> String {
    use tract_onnx::prelude::Framework;
    let shipped = auv_tests::harness::repo_root()
        .join("nodes/policy/models")
        .join(name);
    let bytes = std::fs::read(shipped).unwrap();
    let mut proto = tract_onnx::onnx()
        .proto_model_for_read(&mut &bytes[..])
        .unwrap();
    let entry = (proto.metadata_props.iter_mut())
        .find(|p| p.key == "auv.encoder")
        .unwrap();
    let mut encoder: serde_json::Value = serde_json::from_str(&entry.value).unwrap();
    edit(&mut encoder);
    entry.value = encoder.to_string();
    auv_policy::contract::check(&proto)
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

#[test]
fn a_planner_the_model_cannot_run_is_refused() {
    let planner = serde_json::json!({
        "sonar_mount_flu_m": [0.6, 0.0],
        "beam_bearings_deg": [-60.0, -30.0, 0.0, 30.0, 60.0],
        "echo_max_m": 9.85,
        "beacon_range_std_m": 0.5,
        "beacon_bearing_std_deg": 2.0,
    });
    let set = |e: &mut serde_json::Value, key: &str, value: serde_json::Value| {
        e["planner"] = planner.clone();
        e["planner"][key] = value;
    };
    let cases: [(&Edit<'_>, &str); 4] = [
        (
            &|e| {
                e["planner"] = planner.clone();
                e.as_object_mut().unwrap().remove("beacon");
            },
            "a planner needs the beacon input",
        ),
        (
            &|e| set(e, "beam_bearings_deg", serde_json::json!([0.0, 30.0])),
            "planner beam_bearings_deg must give one bearing per beam",
        ),
        (
            &|e| set(e, "echo_max_m", serde_json::json!(-1.0)),
            "planner echo_max_m must be > 0",
        ),
        // The planner's three motion inputs are part of the graph's shape: a model
        // trained with (without) them is refused without (with) them.
        (
            &|e| match e.as_object_mut().unwrap().remove("planner") {
                Some(_) => {}
                None => e["planner"] = planner.clone(),
            },
            "input `motion`: expected shape [1, ",
        ),
    ];
    for (edit, expected) in cases {
        let err = refusal("obstacle_beacon.onnx", edit);
        assert!(err.contains(expected), "{expected}: {err}");
    }
}

#[test]
fn a_centre_line_input_the_model_cannot_run_is_refused() {
    let with = |e: &mut serde_json::Value, params: serde_json::Value| e["centre_line"] = params;
    let cases: [(&Edit<'_>, &str); 3] = [
        (
            &|e| with(e, serde_json::json!({"blur_ksize": 4})),
            "centre_line: extractor.blur_ksize = 4",
        ),
        (
            &|e| with(e, serde_json::json!({"canny_lo": 4})),
            "unknown field `canny_lo`",
        ),
        // The centre line's five motion inputs are part of the graph's shape: the
        // shipped model, trained on the frame alone, has five motion inputs, not ten.
        (
            &|e| with(e, serde_json::json!({})),
            "input `motion`: expected shape [1, 10] float32, found [1, 5]",
        ),
    ];
    for (edit, expected) in cases {
        let err = refusal("pipeline.onnx", edit);
        assert!(err.contains(expected), "{expected}: {err}");
    }
}

#[test]
fn mismatched_models_are_refused_with_what_was_expected() {
    let cases = [
        (
            "bad_input_name.onnx",
            "input names: expected [\"sensor\", \"motion\"], found [\"ranges\", \"motion\"]",
        ),
        (
            "bad_shape.onnx",
            "input `sensor`: expected shape [1, 5] float32, found [1, 7] float",
        ),
        ("missing_metadata.onnx", "metadata `auv.action` is missing"),
        (
            "bad_metadata.onnx",
            "metadata `auv.normalization` is not valid",
        ),
        ("truncated.onnx", "not an ONNX model"),
    ];
    for (file, expected) in cases {
        let err = load(file).unwrap_err();
        assert!(err.contains(expected), "{file}: {err}");
        assert!(
            err.contains(file),
            "{file}: the message names the file: {err}"
        );
    }
    let err = Model::load(std::path::Path::new("/nonexistent/model.onnx")).unwrap_err();
    assert!(err.to_string().contains("cannot read"), "{err}");
}

fn frame() -> Vec<u8> {
    (0..84 * 84).map(|i| (i % 251) as u8).collect()
}

/// Steps `runner` twice on `obs` (the state must change the action), resets it
/// (the state is zeroed and the first action comes again); returns the first step.
fn carries_and_resets(runner: &mut Runner, obs: Observation) -> auv_policy::Step {
    let first = runner.step(obs).unwrap();
    assert!(runner.recurrent().h.iter().any(|&v| v != 0.0));
    let second = runner.step(obs).unwrap();
    assert_ne!(
        first.decision.action, second.decision.action,
        "state carried"
    );
    runner.reset(0);
    assert!(runner.recurrent().h.iter().all(|&v| v == 0.0));
    let again = runner.step(obs).unwrap();
    assert_eq!(
        first.decision.action, again.decision.action,
        "reset to the episode start"
    );
    first
}

#[test]
fn the_lstm_state_is_carried_and_reset() {
    let model = load("obstacle_mlp_lstm.onnx").unwrap();
    let mut runner = Runner::new(model, Sampler::new(Mode::Deterministic, 0));
    let ranges = [2.0, 4.0, 10.0, 6.0, 8.0];
    let motion = Motion {
        surge_m_s: 0.4,
        ..Default::default()
    };
    let obs = Observation::Obstacle {
        stamp_ns: 0,
        ranges: &ranges,
        motion,
        beacon: None,
    };
    assert_eq!(
        carries_and_resets(&mut runner, obs).observation.len(),
        5 + 9
    );
    let model = load("pipeline_cnn_lstm.onnx").unwrap();
    let mut runner = Runner::new(model, Sampler::new(Mode::Deterministic, 0));
    let data = frame();
    let image = ImageView::new("mono8", 84, 84, 84, &data).unwrap();
    let obs = Observation::Pipeline { image, motion };
    let first = carries_and_resets(&mut runner, obs);
    assert_eq!(first.observation.len(), 84 * 84 + 5);
    // A wrong task's observation is refused without touching the state.
    let before = runner.recurrent().clone();
    let err = runner
        .step(Observation::Obstacle {
            stamp_ns: 0,
            ranges: &[1.0; 5],
            motion,
            beacon: None,
        })
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "a obstacle observation for a pipeline model"
    );
    assert_eq!(runner.recurrent(), &before);
}

#[test]
fn obstacle_runner_tracks_waypoints_and_swaps_models() {
    let model = load("obstacle_mlp.onnx").unwrap();
    let mut runner = Runner::new(model, Sampler::new(Mode::Stochastic, 3));
    let motion = Motion::default();
    let obs = Observation::Obstacle {
        stamp_ns: 0,
        ranges: &[2.0, 4.0, 10.0, 6.0, 8.0],
        motion,
        beacon: None,
    };
    let s = runner.step(obs).unwrap();
    // Normalised motion: the one-hot sits at index 5 (waypoint 0).
    assert_eq!(s.observation.len(), 5 + 9);
    assert!(s.decision.log_prob < 0.0 && s.decision.setpoints.iter().all(|v| v.abs() <= 1.0));
    for (reached, tracked) in [(0, 1), (1, 2), (2, 3), (3, 3)] {
        runner.waypoint_reached(reached);
        assert_eq!(runner.waypoint(), tracked);
    }
    runner.reset(0);
    assert_eq!(runner.waypoint(), 0);
    // Same contract, new weights: accepted.
    let v2 = load("obstacle_mlp_v2.onnx").unwrap();
    let old = runner.swap(v2).unwrap();
    assert_eq!(old.id(), "obstacle_mlp.onnx@test-7");
    assert_eq!(runner.model().id(), "obstacle_mlp_v2.onnx@test-8");
    // Another task: refused, the running model stays.
    let err = runner
        .swap(load("pipeline_cnn_lstm.onnx").unwrap())
        .unwrap_err();
    assert!(
        err.to_string().contains("task pipeline vs obstacle"),
        "{err}"
    );
    assert_eq!(runner.model().id(), "obstacle_mlp_v2.onnx@test-8");
    // A scan with the wrong beam count: a named error.
    let err = runner
        .step(Observation::Obstacle {
            stamp_ns: 0,
            ranges: &[1.0; 3],
            motion,
            beacon: None,
        })
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "sonar scan has 3 ranges, the model expects 5 beams"
    );
}
