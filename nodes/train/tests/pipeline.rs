//! The pipeline task end to end on small budgets: the environment composes the
//! camera, the Hough reward and the encoder; recurrent PPO runs and resumes; the
//! exported CNN-LSTM equals the burn network in tract step by step, the LSTM state
//! carried through the model's h/c inputs and outputs.

use auv_policy::contract::EncoderMeta;
use auv_policy::{Model, PipelineEncoder};
use auv_reward::ExtractorParams;
use auv_sim::{Ending, Scenario};
use auv_train::config::TrainConfig;
use auv_train::env::{Obs, Seeds};
use auv_train::pipeline_env::{PipelineEnv, vectorised};
use auv_train::pipeline_eval::evaluate_pipeline;
use auv_train::trainer::files;
use auv_train::{Metrics, Trainer};
use std::path::{Path, PathBuf};

mod support;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("auv_pipeline_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The shipped config, shrunk: 2 envs x 16 steps per batch, 2 sequences of 8 per
/// minibatch.
fn small(iterations: u64) -> TrainConfig {
    let mut c = TrainConfig::load(&root().join("nodes/train/configs/pipeline.yaml")).unwrap();
    c.ppo.envs = 2;
    c.ppo.steps_per_env = 16;
    c.ppo.minibatch = 16;
    c.ppo.epochs = 1;
    c.ppo.total_steps = 32 * iterations;
    c.eval.episodes = 1;
    c.model_version = "test".into();
    c
}

fn env(scenario: &str, seed: u64) -> PipelineEnv {
    env_of(&small(1), scenario, seed)
}

fn env_of(c: &TrainConfig, scenario: &str, seed: u64) -> PipelineEnv {
    let s = Scenario::load(&root().join(scenario)).unwrap();
    PipelineEnv::new(
        &s,
        c.pipeline_setup(),
        c.centre_line_input,
        c.action.clone(),
        Seeds {
            first: seed,
            stride: 1,
        },
    )
    .unwrap()
}

/// The shipped pipeline configs keep the extraction their models were trained with
/// (the paper's chain), so they still reproduce them; a config without the section
/// trains on reward_node's default.
#[test]
fn shipped_configs_pin_the_extraction_their_models_trained_with() {
    let configs = root().join("nodes/train/configs");
    for name in ["pipeline.yaml", "pipeline_noise.yaml"] {
        let c = TrainConfig::load(&configs.join(name)).unwrap();
        assert_eq!(
            c.pipeline_setup().extractor,
            ExtractorParams::paper(),
            "{name}"
        );
    }
    let c = TrainConfig::load(&configs.join("obstacle.yaml")).unwrap();
    assert_eq!(c.extractor, ExtractorParams::default());
}

#[test]
fn surging_along_a_straight_pipe_is_rewarded_and_turning_away_loses_it() {
    // Straight pipe along x, the vehicle starting above it heading along it.
    let mut e = env("scenarios/pipeline_straight.yaml", 3);
    let mut along = 0.0;
    for _ in 0..100 {
        let t = e.step_action(&[0.6, 0.0]).unwrap();
        assert!(t.episode.is_none());
        along += f64::from(t.reward);
    }
    let truth = e.truth();
    assert!(truth.in_view, "{truth:?}");
    assert!(along > 10.0, "return along the pipe {along}");
    // Full yaw: the pipe leaves the view, the episode ends PIPELINE_LOST (terminal).
    let mut ended = None;
    for k in 0..400 {
        let t = e.step_action(&[0.6, 1.0]).unwrap();
        if let Some(stats) = t.episode {
            assert!(t.terminated && !t.truncated);
            ended = Some((k, stats.ending));
            break;
        }
    }
    let (k, ending) = ended.expect("the pipe is lost");
    assert_eq!(ending, Ending::PipelineLost, "after {k} steps");
}

/// Training ends an episode after the config's number of frames in a row without a
/// pipe (by default the reward's `lost_frames`), so a longer setting leaves the policy
/// time to find it again.
#[test]
fn a_training_episode_ends_after_its_frames_without_a_pipe() {
    let s = Scenario::load(&root().join("scenarios/pipeline_straight.yaml")).unwrap();
    for (setting, frames) in [(None, 10), (Some(40), 40)] {
        let mut c = small(1);
        c.ppo.envs = 1;
        c.end_after_unseen_frames = setting;
        c.validate().unwrap();
        let mut e = vectorised(&s, &c, 3).unwrap().remove(0);
        let mut unseen = 0;
        let ending = (0..3000).find_map(|_| {
            let t = e.step_action(&[0.6, 1.0]).unwrap();
            // A frame without a pipe is worth exactly -lost_penalty (-1).
            unseen = if t.reward == -1.0 { unseen + 1 } else { 0 };
            t.episode.map(|stats| stats.ending)
        });
        assert_eq!(ending, Some(Ending::PipelineLost), "{setting:?}");
        assert_eq!(unseen, frames, "{setting:?}");
    }
    let mut c = small(1);
    c.end_after_unseen_frames = Some(0);
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("end_after_unseen_frames"), "{e}");
}

/// An evaluation on pipes of every look says which families each episode drew and
/// sums each family up, so a user sees which looks a model fails on.
#[test]
fn an_evaluation_sums_up_each_look_family() {
    let mut scenario = Scenario::load(&root().join("scenarios/pipeline_looks.yaml")).unwrap();
    scenario.spec.episode.timeout_s = 2.0;
    let model = root().join("nodes/policy/models/pipeline.onnx");
    let r = evaluate_pipeline(&model, &scenario, &Default::default(), 6, 1 << 40).unwrap();
    let appearance =
        auv_sensors::camera::Appearance::from_mapping(&scenario.spec.appearance).unwrap();
    for e in &r.per_episode {
        let [pipe, seabed, light] = appearance.families(e.seed);
        assert_eq!(e.looks.pipe.as_deref(), pipe);
        assert_eq!(e.looks.seabed.as_deref(), seabed);
        assert_eq!(e.looks.light.as_deref(), light);
    }
    for kind in ["pipe", "seabed", "light"] {
        let of_kind: Vec<_> = r.by_look.iter().filter(|l| l.kind == kind).collect();
        assert_eq!(
            of_kind.iter().map(|l| l.episodes).sum::<usize>(),
            6,
            "{kind}"
        );
        assert!(of_kind.len() >= 2, "six episodes draw more than one {kind}");
    }
    let first = &r.by_look[0];
    let drew: Vec<_> = r
        .per_episode
        .iter()
        .filter(|e| e.looks.pipe.as_ref() == Some(&first.name))
        .collect();
    let lost = drew.iter().filter(|e| e.lost).count() as f64 / drew.len() as f64;
    assert_eq!((first.episodes, first.lost_rate), (drew.len(), lost));
    // A scenario without families has no breakdown.
    let mut plain = Scenario::load(&root().join("scenarios/pipeline_straight.yaml")).unwrap();
    plain.spec.episode.timeout_s = 1.0;
    let r = evaluate_pipeline(&model, &plain, &Default::default(), 1, 1 << 40).unwrap();
    assert!(r.by_look.is_empty() && r.per_episode[0].looks.pipe.is_none());
}

/// The pipe's end counts as reached only on the pipe: an episode that passes the line
/// beyond the end far off it (a vehicle that lost the pipe and flew on) ends as DONE
/// in the simulator, and the evaluation says it passed the end without reaching it.
#[test]
fn passing_the_pipes_end_off_the_pipe_is_not_reaching_it() {
    let model = root().join("nodes/policy/models/pipeline.onnx");
    let mut s = Scenario::load(&root().join("scenarios/pipeline_straight.yaml")).unwrap();
    // Beyond the 80 m pipe's end and 12 m to its side, facing on.
    s.spec.start.position_m = Some([84.0, 12.0]);
    s.spec.start.position_jitter_m = 0.0;
    let r = evaluate_pipeline(&model, &s, &Default::default(), 1, 1 << 40).unwrap();
    let e = &r.per_episode[0];
    assert_eq!(e.ending, "done", "{e:?}");
    assert!(e.end_offset_m > 10.0, "{e:?}");
    assert!(e.passed_end() && !e.reached_end(), "{e:?}");
    assert_eq!((r.passed_end_rate, r.done_rate), (1.0, 0.0));
    // Starting on the pipe 6 m before its end, surging along it, it is reached.
    s.spec.start.position_m = Some([74.0, 0.5]);
    s.spec.start.heading_jitter_rad = 0.0;
    let r = evaluate_pipeline(&model, &s, &Default::default(), 1, 1 << 40).unwrap();
    let e = &r.per_episode[0];
    assert!(e.reached_end() && e.end_offset_m < 1.5, "{e:?}");
    assert_eq!(r.done_rate, 1.0);
}

#[test]
fn generated_pipes_differ_per_episode_and_the_vehicle_starts_on_them() {
    let mut e = env("scenarios/pipeline_generated.yaml", 5);
    let mut ends = Vec::new();
    for _ in 0..3 {
        let auv_sim::world::World::Pipeline(f) = e.simulator().world() else {
            panic!("a pipeline world");
        };
        assert!(f.length_m() > 200.0, "{}", f.length_m());
        ends.push(*f.pipe.points_m.last().unwrap());
        assert!(e.truth().relation.distance_m < 1.5, "{:?}", e.truth());
        e.start_at_episode(ends.len() as u64 + 1).unwrap();
    }
    assert!(ends[0] != ends[1] && ends[1] != ends[2], "{ends:?}");
}

/// A recurrent init starts training where the shipped model is (as
/// configs/pipeline_looks.yaml does); a model that does not fit is refused by name.
#[test]
fn the_shipped_pipeline_model_is_where_a_fine_tune_starts() {
    let shipped = root().join("nodes/policy/models/pipeline.onnx");
    let out = tmp("init");
    let mut c = small(1);
    c.init = Some(shipped.clone());
    let t = Trainer::new(c.clone(), &out).unwrap();
    let worst = support::lstm_export_gap(&t, &shipped, 4);
    assert!(
        worst < 1e-5,
        "tract on the file vs the imported network: {worst}"
    );
    drop(t);
    let mut smaller = c.clone();
    smaller.network.lstm = 32;
    let e = Trainer::new(smaller, &out).err().unwrap().to_string();
    assert!(
        e.contains("pipeline.onnx: its LSTM state of 64 and hidden width 64 differ from the config's network.lstm 32"),
        "{e}"
    );
    let mut other = c;
    other.init = Some(root().join("nodes/policy/models/obstacle.onnx"));
    let e = Trainer::new(other, &out).err().unwrap().to_string();
    assert!(
        e.contains("obstacle.onnx: a feed-forward obstacle model; a recurrent network"),
        "{e}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn recurrent_ppo_runs_resumes_and_exports_what_tract_runs() {
    let out = tmp("train");
    let mut t = Trainer::new(small(3), &out).unwrap();
    t.iterate().unwrap();
    t.checkpoint().unwrap();
    let before = out.join("before.onnx");
    t.export(&before).unwrap();
    drop(t);
    let mut t = support::resume_exporting(&out, &before);
    t.iterate().unwrap();
    let rows = Metrics::read_csv(&out.join(files::METRICS)).unwrap();
    assert_eq!(rows.len(), 2);
    assert!(
        rows.iter()
            .all(|r| r.policy_loss.is_finite() && r.value_loss > 0.0),
        "{rows:#?}"
    );

    // The export, step by step with its LSTM state, against the burn network.
    let path = out.join(files::MODEL);
    t.export(&path).unwrap();
    assert_eq!(
        Model::load(&path).unwrap().meta().task,
        auv_policy::Task::Pipeline
    );
    let worst = support::lstm_export_gap(&t, &path, 4);
    assert!(worst < 1e-5, "tract vs burn over 4 steps: {worst}");

    // The evaluation runs the file as policy_node does, to the time limit or the
    // pipe's end, and measures from the world's geometry.
    let scenario = Scenario::load(&root().join("scenarios/pipeline_straight.yaml")).unwrap();
    let r = evaluate_pipeline(&path, &scenario, &Default::default(), 2, 1 << 40).unwrap();
    assert_eq!(r.per_episode.len(), 2);
    for e in &r.per_episode {
        assert!(
            ["done", "timeout", "collision"].contains(&e.ending),
            "{e:?}"
        );
        assert!((0.0..=1.0).contains(&e.in_view_fraction), "{e:?}");
        assert!(
            e.mean_abs_heading_error_deg.is_finite() && e.mean_offset_m >= 0.0,
            "{e:?}"
        );
    }
    // An obstacle model is refused by name.
    let obstacle = root().join("nodes/policy/models/obstacle.onnx");
    let e = evaluate_pipeline(&obstacle, &scenario, &Default::default(), 1, 1 << 40).unwrap_err();
    assert!(
        e.to_string()
            .contains("is a model for the obstacle task; this evaluation is for pipeline models"),
        "{e}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// A model with the centre-line input is fed the pipe's centre line as the reward
/// finds it; the node, running the extraction its metadata names, encodes each frame
/// to the observation the trainer made of it.
#[test]
fn a_centre_line_model_sees_what_the_reward_finds_and_the_node_encodes_the_same() {
    let mut c = small(1);
    c.centre_line_input = true;
    let out = tmp("centre");
    let mut t = Trainer::new(c.clone(), &out).unwrap();
    t.iterate().unwrap();
    let path = out.join(files::MODEL);
    t.export(&path).unwrap();
    let worst = support::lstm_export_gap(&t, &path, 4);
    assert!(worst < 1e-5, "tract vs burn over 4 steps: {worst}");
    let model = Model::load(&path).unwrap();
    assert_eq!(model.meta().motion_len(), 10);
    let EncoderMeta::Pipeline(meta) = &model.meta().encoder else {
        panic!("a pipeline model");
    };
    assert_eq!(meta.centre_line.as_ref(), Some(&c.extractor));
    assert!(
        (model.meta().encoder.to_string()).ends_with("and the centre line extracted from it"),
        "{}",
        model.meta().encoder
    );

    let mut e = env_of(&c, "scenarios/pipeline_straight.yaml", 1 << 40);
    let mut node = PipelineEncoder::new(meta.clone());
    let (mut obs, mut sensor, mut motion) = (Obs::default(), Vec::new(), Vec::new());
    let mut detected = 0;
    for _ in 0..20 {
        e.observe(&mut obs).unwrap();
        node.encode(&e.image(), &e.motion(), &mut sensor, &mut motion)
            .unwrap();
        assert_eq!(obs.sensor, sensor);
        assert_eq!(obs.motion, motion);
        assert!(motion[5] == 0.0 || motion[5] == 1.0, "{motion:?}");
        detected += usize::from(motion[5] == 1.0);
        e.step_action(&[0.5, 0.0]).unwrap();
    }
    // Starting on the straight pipe, surging along it, the pipe is found in nearly
    // every frame.
    assert!(detected >= 18, "the centre line in {detected} of 20 frames");
    std::fs::remove_dir_all(&out).unwrap();
}

/// A frame-only model starts a run with the centre-line input where it was: the new
/// inputs' weights start at zero, so the export decides as the init does whatever
/// centre line it is given, with the init's normalisation (the new inputs passed
/// through).
#[test]
fn a_frame_only_model_starts_a_centre_line_run_as_it_was() {
    let shipped = root().join("nodes/policy/models/pipeline.onnx");
    let out = tmp("widen");
    let mut c = small(1);
    c.init = Some(shipped.clone());
    c.centre_line_input = true;
    let mut t = Trainer::new(c, &out).unwrap();
    let widened = out.join("widened.onnx");
    t.export(&widened).unwrap();
    // Training gives the new inputs weight.
    t.iterate().unwrap();
    let w = t.lstm_net().unwrap().motion_encoder.weight.val();
    let new_rows: f32 = w.slice(5..10).abs().max().into_scalar();
    assert!(new_rows > 0.0, "the centre line's weights stayed at zero");
    drop(t);
    let (mut init, mut wide) = (
        Model::load(&shipped).unwrap(),
        Model::load(&widened).unwrap(),
    );
    assert_eq!(wide.meta().motion_len(), 10);
    let (n, m) = (&init.meta().normalization, &wide.meta().normalization);
    assert_eq!(m.motion.mean[..5], n.motion.mean[..]);
    assert_eq!(m.motion.std[..5], n.motion.std[..]);
    assert_eq!(m.motion.mean[5..], [0.0; 5]);
    assert_eq!(m.motion.std[5..], [1.0; 5]);
    let (mut ri, mut rw) = (
        auv_policy::Recurrent::zeros(init.meta()),
        auv_policy::Recurrent::zeros(wide.meta()),
    );
    for k in 0..4 {
        let sensor: Vec<f32> = (0..84 * 84)
            .map(|i| ((i * 31 + k * 17) % 97) as f32 / 96.0)
            .collect();
        let motion: Vec<f32> = (0..5)
            .map(|i| ((i * 5 + k * 3) % 13) as f32 * 0.25 - 1.5)
            .collect();
        let line = [1.0, 0.3 * k as f32, -0.5, 0.2, -0.1];
        let a = init.run(&sensor, &motion, &mut ri).unwrap();
        let wide_motion: Vec<f32> = motion.iter().chain(&line).copied().collect();
        let b = wide.run(&sensor, &wide_motion, &mut rw).unwrap();
        for (x, y) in a
            .action_mean
            .iter()
            .zip(&b.action_mean)
            .chain(ri.h.iter().zip(&rw.h))
        {
            assert!((x - y).abs() < 1e-5, "step {k}: {x} vs {y}");
        }
        assert!(
            (a.value - b.value).abs() < 1e-4,
            "step {k}: {} vs {}",
            a.value,
            b.value
        );
    }
    std::fs::remove_dir_all(&out).unwrap();
}
