//! Training from bags: decisions paired with rewards and cut into episodes as the graph
//! stamps them (a bag written here by hand), a shipped model read back into burn, and
//! offline PPO, behaviour cloning and mixing with online rollouts on the sample bag
//! the graph recorded (bags/obstacle_stochastic).

use auv_bag::{BagWriter, TopicSpec, WriterOptions};
use auv_msgs::auv::{EpisodeEvent, PolicyStep, Reward};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cdr;
use auv_msgs::std_msgs::Header;
use auv_policy::{Model, Recurrent};
use auv_sim::Ending;
use auv_train::config::{OfflineConfig, TrainConfig};
use auv_train::offline::{OfflineData, Shapes};
use auv_train::rollout::Policy;
use auv_train::trainer::files;
use auv_train::{Metrics, Trainer};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("auv_offline_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The model the sample bag was recorded with: the obstacle policy's stage 1 (the
/// paper's PPO on the exact state), shipped beside the stage-2 model.
fn shipped_model() -> PathBuf {
    root().join("nodes/policy/models/obstacle_ideal.onnx")
}

fn sample_bag() -> PathBuf {
    root().join("bags/obstacle_stochastic")
}

/// The sample bag's decisions, for the shipped model's shapes.
fn sample_data() -> OfflineData {
    OfflineData::read(
        &[sample_bag()],
        Shapes {
            sensor: 5,
            motion: 8,
            actions: 2,
        },
    )
    .unwrap()
}

/// Stamp of control step k (10 Hz).
fn at(k: u32) -> Header {
    Header::new(Time::from_nanos(i64::from(k) * 100_000_000), "girona500")
}

/// A bag of decisions 0..=12, each with observation [k, k/2 | 1, ...], action
/// [k/10, ...] and log-prob `log_prob`, rewards k stamped at steps 1..=12 but 9, and
/// the events of two episodes as girona_sim sends them: RESET 0, waypoint at 3, DONE at
/// 5, RESET at 6 (the step after), TIMEOUT at 11, RESET at 12.
fn hand_bag(dir: &Path, shapes: Shapes, log_prob: f32) {
    hand_bag_with(dir, shapes, log_prob, WriterOptions::default());
}

fn hand_bag_with(dir: &Path, shapes: Shapes, log_prob: f32, options: WriterOptions) {
    let mut w = BagWriter::create(dir, options).unwrap();
    let steps = w
        .add_topic(TopicSpec::known(
            "/girona500/policy/step",
            "auv_msgs/msg/PolicyStep",
        ))
        .unwrap();
    let rewards = w
        .add_topic(TopicSpec::known("/girona500/reward", "auv_msgs/msg/Reward"))
        .unwrap();
    let events = w
        .add_topic(TopicSpec::known(
            "/girona500/episode/events",
            "auv_msgs/msg/EpisodeEvent",
        ))
        .unwrap();
    let event = |k: u32, kind: u8| EpisodeEvent {
        header: at(k),
        kind,
        waypoint_index: 0,
        episode_id: u32::from(k >= 6) + u32::from(k >= 12),
    };
    let timeline = [
        (0, EpisodeEvent::RESET),
        (3, EpisodeEvent::WAYPOINT_REACHED),
        (5, EpisodeEvent::DONE),
        (6, EpisodeEvent::RESET),
        (11, EpisodeEvent::TIMEOUT),
        (12, EpisodeEvent::RESET),
    ];
    let mut log = 0u64;
    let mut put = |w: &mut BagWriter, topic, data: Vec<u8>| {
        log += 1000;
        w.write(topic, log, log, &data).unwrap();
    };
    for k in 0..=12u32 {
        for &(_, kind) in timeline.iter().filter(|e| e.0 == k) {
            put(&mut w, events, cdr::encode(&event(k, kind)).unwrap());
        }
        if k > 0 && k != 9 {
            let r = Reward {
                header: at(k),
                total: f64::from(k),
                terms: vec![],
            };
            put(&mut w, rewards, cdr::encode(&r).unwrap());
        }
        let x = k as f32;
        let mut observation = vec![0.0; shapes.sensor + shapes.motion];
        observation[0] = x;
        observation[1] = x / 2.0;
        observation[shapes.sensor] = 1.0;
        let mut action = vec![0.0; shapes.actions];
        action[0] = x / 10.0;
        let s = PolicyStep {
            header: at(k),
            observation,
            action,
            log_prob,
            value: 0.0,
            model_id: "hand.onnx@1".into(),
        };
        put(&mut w, steps, cdr::encode(&s).unwrap());
    }
    w.finish().unwrap();
}

/// Values each row by its first sensor element.
struct FirstElement;

impl Policy for FirstElement {
    fn evaluate(&self, sensor: &[f32], _motion: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let n = sensor.len() / 2;
        (vec![0.0; n], sensor.chunks(2).map(|s| s[0]).collect())
    }
    fn log_std(&self) -> Vec<f32> {
        vec![0.0]
    }
}

const SMALL: Shapes = Shapes {
    sensor: 2,
    motion: 1,
    actions: 1,
};

#[test]
fn decisions_pair_with_the_next_reward_and_split_into_episodes() {
    let dir = tmp("hand");
    hand_bag(&dir, SMALL, -1.0);
    let d = OfflineData::read(std::slice::from_ref(&dir), SMALL).unwrap();
    // Decision 5 (on episode 0's final state, before its RESET) and 11 belong to no
    // episode; 8 has no reward (9 is missing) and cuts the data; 12's reward is past
    // the end of the bag.
    let kept: Vec<f32> = d.sensor.chunks(2).map(|s| s[0]).collect();
    assert_eq!(kept, [0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 7.0, 9.0, 10.0]);
    assert_eq!(d.rewards, [1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 8.0, 10.0, 11.0]);
    assert_eq!(d.actions[4], 0.4);
    assert_eq!(d.motion, [1.0; 9]);
    let flags = |v: &[bool]| {
        v.iter()
            .enumerate()
            .filter(|x| *x.1)
            .map(|x| x.0)
            .collect::<Vec<_>>()
    };
    assert_eq!(flags(&d.terminal), [4], "DONE at 5 ends decision 4's step");
    assert_eq!(
        flags(&d.truncated),
        [6, 8],
        "the gap after 7 and the timeout of 10"
    );
    assert_eq!(d.episodes.len(), 2, "{:?}", d.episodes);
    let (e0, e1) = (&d.episodes[0], &d.episodes[1]);
    assert_eq!(
        (e0.ending, e0.steps, e0.return_, e0.waypoints_reached),
        (Some(Ending::Done), 5, 15.0, 1)
    );
    assert_eq!(
        (e1.ending, e1.steps, e1.return_),
        (Some(Ending::Timeout), 4, 36.0)
    );
    assert!(e0.started_in_bag && e1.started_in_bag);
    let s = d.summary();
    assert_eq!(
        (s.episodes, s.success_rate, s.timeout_rate, s.mean_return),
        (2, 0.5, 0.5, 25.5)
    );
    assert_eq!(d.problems.len(), 1, "{:?}", d.problems);
    assert!(
        d.problems[0].contains("1 decisions had no reward"),
        "{:?}",
        d.problems
    );
    assert_eq!(d.model_ids.get("hand.onnx@1"), Some(&9));
    // Bootstraps: the next row within an episode, 0 after a terminal step, the row's
    // own value at a cut.
    let r = d.rollout(&FirstElement, &d.rewards);
    assert_eq!(r.values, kept);
    assert_eq!(
        r.next_values,
        [1.0, 2.0, 3.0, 4.0, 0.0, 7.0, 7.0, 10.0, 10.0]
    );
    assert_eq!(flags(&r.ended), [4, 6, 8]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bags_that_cannot_be_trained_from_are_refused_with_the_reason() {
    // The zero-thrust sample bag has no policy/step.
    let e = OfflineData::read(&[root().join("bags/obstacle_maze_simple")], SMALL)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no auv_msgs/msg/PolicyStep topic") && e.contains("policy_node"),
        "{e}"
    );
    let dir = tmp("shape");
    hand_bag(&dir, SMALL, -1.0);
    let wide = Shapes { sensor: 5, ..SMALL };
    let e = OfflineData::read(std::slice::from_ref(&dir), wide)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("observation of 3 values, the model takes 6"),
        "{e}"
    );
    let e = OfflineData::read(&[dir.join("missing")], SMALL)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    // A bag whose metadata says girona_sim ran with seed S holds episodes S + id:
    // below 2^39 they are training seeds; the last of these three is 2^39.
    let seeded = |seed: u64| {
        let dir = tmp(&format!("seed_{seed}"));
        let mut options = WriterOptions::default();
        options
            .custom_data
            .insert("auv.seed".to_owned(), seed.to_string());
        hand_bag_with(&dir, SMALL, -1.0, options);
        let read = OfflineData::read(std::slice::from_ref(&dir), SMALL).map(|_| ());
        std::fs::remove_dir_all(&dir).unwrap();
        read.map_err(|e| e.to_string())
    };
    assert_eq!(seeded(5000), Ok(()));
    let floor = auv_train::config::VALIDATION_SEED_FLOOR;
    let e = seeded(floor - 2).unwrap_err();
    assert!(
        e.contains(&format!("seeded {} to {floor}", floor - 2))
            && e.contains("inside the validation and evaluation seeds")
            && e.contains("--seed 5000"),
        "{e}"
    );
    let e = seeded(auv_train::config::EVAL_SEED_FLOOR).unwrap_err();
    assert!(
        e.contains("inside the validation and evaluation seeds"),
        "{e}"
    );
}

/// The shipped config on small batches, starting from the shipped model and training
/// on the sample bag.
fn offline(iterations: u64, online: bool, behaviour_cloning: bool) -> TrainConfig {
    let mut c = TrainConfig::load(&root().join("nodes/train/configs/obstacle_ideal.yaml")).unwrap();
    c.ppo.envs = 8;
    c.ppo.steps_per_env = 64;
    c.ppo.minibatch = 256;
    c.eval.episodes = 2;
    c.model_version = "offline-test".into();
    c.init = Some(shipped_model());
    c.offline = Some(OfflineConfig {
        bags: vec![sample_bag()],
        iterations,
        online,
        behaviour_cloning,
        pilot_episodes: 0,
    });
    c.validate().unwrap();
    c
}

/// Action means of a model file on the sample bag's first observations.
fn means(path: &Path, data: &OfflineData) -> Vec<f32> {
    let mut m = Model::load(path).unwrap();
    (0..50)
        .flat_map(|i| {
            let (b, k) = (data.sensor_len, data.motion_len);
            m.run(
                &data.sensor[i * b..(i + 1) * b],
                &data.motion[i * k..(i + 1) * k],
                &mut Recurrent::default(),
            )
            .unwrap()
            .action_mean
        })
        .collect()
}

#[test]
fn offline_ppo_on_the_sample_bag_changes_the_policy_and_keeps_its_normalisation() {
    let out = tmp("ppo");
    let mut t = Trainer::new(offline(2, false, false), &out).unwrap();
    let report = t.offline_report().unwrap();
    // The shipped model read back into burn gives the log-probabilities policy_node
    // recorded for its own sampled actions.
    assert!(report.log_prob_gap < 1e-4, "{}", report.log_prob_gap);
    assert_eq!(report.summary.episodes, 2);
    assert_eq!(report.summary.success_rate, 0.5);
    assert_eq!(report.model_ids.len(), 1);
    while !t.done() {
        t.iterate().unwrap();
    }
    let path = out.join(files::MODEL);
    t.export(&path).unwrap();
    let (new, old) = (
        Model::load(&path).unwrap(),
        Model::load(&shipped_model()).unwrap(),
    );
    assert_eq!(new.meta().normalization, old.meta().normalization);
    assert_eq!(new.meta().encoder, old.meta().encoder);
    let data = sample_data();
    let (a, b) = (means(&path, &data), means(&shipped_model(), &data));
    let moved = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    assert!(moved > 1e-4 && moved < 0.5, "action means moved by {moved}");
    let rows = Metrics::read_csv(&out.join(files::METRICS)).unwrap();
    assert_eq!(rows.len(), 2);
    assert!(
        rows.iter().all(|m| m.env_steps == 0 && m.approx_kl > 0.0),
        "{rows:?}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bag_data_mixes_with_online_rollouts() {
    let out = tmp("mixed");
    let mut t = Trainer::new(offline(1, true, false), &out).unwrap();
    let m = t.iterate().unwrap();
    assert_eq!(m.env_steps, 8 * 64);
    assert!(t.done());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn behaviour_cloning_raises_the_likelihood_of_the_recorded_actions() {
    let out = tmp("bc");
    let mut t = Trainer::new(offline(4, false, true), &out).unwrap();
    while !t.done() {
        t.iterate().unwrap();
    }
    let rows = Metrics::read_csv(&out.join(files::METRICS)).unwrap();
    // The policy term is the negative log-likelihood: it falls as the std shrinks to
    // the recorded actions' spread around the mean.
    assert!(rows[3].policy_loss < rows[0].policy_loss - 0.01, "{rows:?}");
    std::fs::remove_dir_all(&out).unwrap();
}

/// A model's weights are the start with `init`; its action std too unless
/// `network.reset_log_std` starts it afresh (what a behaviour clone needs for PPO).
#[test]
fn an_init_model_keeps_its_action_std_unless_reset() {
    let log_std = |reset: bool| {
        let mut c = offline(1, false, false);
        c.network.reset_log_std = reset;
        c.network.init_log_std = -1.6;
        let out = tmp(&format!("reset_{reset}"));
        let t = Trainer::new(c, &out).unwrap();
        let v: Vec<f32> = t
            .obstacle_net()
            .unwrap()
            .log_std
            .val()
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        std::fs::remove_dir_all(&out).unwrap();
        v
    };
    let kept = log_std(false);
    let device = burn::prelude::Device::flex();
    let (model, _) = auv_train::import::obstacle_net(&shipped_model(), &device).unwrap();
    let shipped: Vec<f32> = model.log_std.val().into_data().try_to_vec::<f32>().unwrap();
    assert_eq!(kept, shipped);
    assert!(kept.iter().all(|&v| v < -1.8), "{kept:?}");
    assert_eq!(log_std(true), [-1.6, -1.6]);
}

#[test]
fn offline_configs_that_cannot_work_are_refused() {
    let mut c = offline(1, false, false);
    c.init = None;
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("init") && e.contains("normalisation"), "{e}");
    let mut c = offline(1, false, true);
    c.offline.as_mut().unwrap().online = true;
    assert!(
        c.validate()
            .unwrap_err()
            .to_string()
            .contains("offline.online")
    );
    // The shipped model has the one-hot code; a config without it encodes otherwise.
    let mut c = offline(1, false, false);
    c.strategies.one_hot_target = false;
    let out = tmp("mismatch");
    let e = Trainer::new(c, &out).err().unwrap().to_string();
    assert!(
        e.contains("obstacle_ideal.onnx: its encoder (5 sonar beams to 10 m, a one-hot code of 3 waypoints) differs from the config's (5 sonar beams to 10 m, no one-hot waypoint code;"),
        "{e}"
    );
    // Deterministic runs record log-prob 0: PPO cannot use them.
    let dir = tmp("deterministic");
    hand_bag(
        &dir,
        Shapes {
            sensor: 5,
            motion: 8,
            actions: 2,
        },
        0.0,
    );
    let mut c = offline(1, false, false);
    c.offline.as_mut().unwrap().bags = vec![dir.clone()];
    let e = Trainer::new(c, &out).err().unwrap().to_string();
    assert!(
        e.contains("deterministic") && e.contains("behaviour_cloning"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_shipped_model_reads_back_into_burn_as_tract_runs_it() {
    use burn::prelude::*;
    let d = Device::flex();
    let (net, meta) = auv_train::import::obstacle_net(&shipped_model(), &d).unwrap();
    assert_eq!(meta.version, "obstacle-maze_simple-v1");
    let mut model = Model::load(&shipped_model()).unwrap();
    let data = sample_data();
    let mut worst = 0.0f32;
    for i in (0..data.len()).step_by(97) {
        let (s, m) = (
            &data.sensor[i * 5..(i + 1) * 5],
            &data.motion[i * 8..(i + 1) * 8],
        );
        let o = model.run(s, m, &mut Recurrent::default()).unwrap();
        let h = net.forward(
            Tensor::from_data(TensorData::new(s.to_vec(), [1, 5]), &d),
            Tensor::from_data(TensorData::new(m.to_vec(), [1, 8]), &d),
        );
        let mean = h.mean.into_data().try_to_vec::<f32>().unwrap();
        let value = h.value.into_data().try_to_vec::<f32>().unwrap();
        for (a, b) in o.action_mean.iter().zip(&mean) {
            worst = worst.max((a - b).abs());
        }
        worst = worst.max((o.value - value[0]).abs());
    }
    assert!(worst < 1e-5, "tract vs imported burn: {worst}");
    let bad = tmp("bad_model");
    std::fs::create_dir_all(&bad).unwrap();
    let f = bad.join("x.onnx");
    std::fs::write(&f, b"not a model").unwrap();
    let e = auv_train::import::obstacle_net(&f, &d)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("x.onnx") && e.contains("not an ONNX model"),
        "{e}"
    );
    // A weight between the fused Gemm's blocks (sensor row, motion encoder column):
    // not the layout our writer produces, so not a network it can be read into.
    use prost::Message;
    let mut proto =
        tract_onnx::pb::ModelProto::decode(&std::fs::read(shipped_model()).unwrap()[..]).unwrap();
    let encoders = proto
        .graph
        .as_mut()
        .unwrap()
        .initializer
        .iter_mut()
        .find(|t| t.name == "encoders.weight")
        .unwrap();
    let cols = encoders.dims[1] as usize;
    encoders.float_data[cols - 1] = 0.5;
    std::fs::write(&f, proto.encode_to_vec()).unwrap();
    let e = auv_train::import::obstacle_net(&f, &d)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("encoders.weight") && e.contains(&format!("[0, {}]", cols - 1)),
        "{e}"
    );
    std::fs::remove_dir_all(&bad).unwrap();
}

#[test]
fn decisions_rebuilt_from_sensors_and_commands_match_the_recorded_ones() {
    // The sample bag has both: policy/step, and the scans, twists, IMU messages, events
    // and setpoints the decisions were made from and gave.
    let model = Model::load(&shipped_model()).unwrap();
    let meta = model.meta();
    let recorded = OfflineData::read_for(&[sample_bag()], meta, false).unwrap();
    let rebuilt = OfflineData::read_for(&[sample_bag()], meta, true).unwrap();
    assert!(rebuilt.problems.is_empty(), "{:?}", rebuilt.problems);
    assert_eq!(rebuilt.len(), recorded.len());
    assert_eq!(rebuilt.terminal, recorded.terminal);
    assert_eq!(rebuilt.rewards, recorded.rewards);
    let worst = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max)
    };
    // The same encoder, waypoint tracking and normalisation as policy_node.
    assert!(worst(&rebuilt.sensor, &recorded.sensor) < 1e-6);
    assert!(worst(&rebuilt.motion, &recorded.motion) < 1e-6);
    // The rebuilt action gives the commands the recorded one gave (clipping loses the
    // rest of a sampled action), and equals it where nothing was clipped.
    let mapping = &meta.action;
    let mut exact = 0;
    for (a, b) in rebuilt.actions.chunks(2).zip(recorded.actions.chunks(2)) {
        let (sa, sb) = (
            auv_policy::decision::setpoints(mapping, a),
            auv_policy::decision::setpoints(mapping, b),
        );
        assert!(
            sa.iter().zip(&sb).all(|(x, y)| (x - y).abs() < 1e-5),
            "{a:?} vs {b:?}"
        );
        exact += usize::from(worst(a, b) < 1e-5);
    }
    assert!(
        exact > rebuilt.len() / 4,
        "{exact} of {} unclipped",
        rebuilt.len()
    );
    assert!(rebuilt.deterministic());
    assert_eq!(
        rebuilt.model_ids.keys().collect::<Vec<_>>(),
        [auv_train::offline::REBUILT]
    );
}
