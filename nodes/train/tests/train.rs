//! Whole-trainer tests on small budgets: a short run raises the return, the exported
//! ONNX file equals the burn network in tract, a checkpoint resumes, and evaluation
//! runs the exported file through the policy crate.

use auv_msgs::auv::EpisodeEvent;
use auv_policy::{Model, Recurrent};
use auv_train::config::TrainConfig;
use auv_train::trainer::files;
use auv_train::{Metrics, Trainer};
use burn::prelude::*;
use std::path::{Path, PathBuf};

mod support;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("auv_train_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The shipped config, shrunk: 8 envs x 64 steps per batch.
fn small(total_steps: u64) -> TrainConfig {
    let mut c = TrainConfig::load(&root().join("nodes/train/configs/obstacle_ideal.yaml")).unwrap();
    c.ppo.envs = 8;
    c.ppo.steps_per_env = 64;
    c.ppo.minibatch = 128;
    c.ppo.total_steps = total_steps;
    c.eval.episodes = 4;
    c.model_version = "test".into();
    c
}

#[test]
fn a_short_run_raises_the_return_per_step() {
    // In open water the velocity term (eq. 6) rewards surging at 0.5 m/s and holding
    // the heading: within a few thousand steps the policy learns to move, and the
    // reward per step rises from the -0.25 of standing still.
    let out = tmp("learns");
    let mut c = small(8 * 64 * 24);
    c.scenario = root().join("scenarios/open_water.yaml");
    let mut t = Trainer::new(c, &out).unwrap();
    while !t.done() {
        t.iterate().unwrap();
    }
    let rows = Metrics::read_csv(&out.join(files::METRICS)).unwrap();
    assert_eq!(rows.len(), 24);
    let first = rows[0].mean_reward;
    let last = rows[23].mean_reward;
    assert!(
        last > first + 0.05,
        "reward per step {first:.3} -> {last:.3}: {rows:#?}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn export_equals_the_burn_network_in_tract() {
    let out = tmp("export");
    let mut t = Trainer::new(small(8 * 64 * 2), &out).unwrap();
    t.iterate().unwrap();
    let path = out.join(files::MODEL);
    t.export(&path).unwrap();
    let mut model = Model::load(&path).unwrap();
    assert_eq!(model.meta().version, "test");
    let net = t.obstacle_net().unwrap().valid();
    let sizes = net.sizes();
    let d = Device::flex();
    let mut worst = 0.0f32;
    for k in 0..20 {
        let sensor: Vec<f32> = (0..sizes.sensor)
            .map(|i| ((i * 7 + k) % 11) as f32 * 0.3 - 1.5)
            .collect();
        let motion: Vec<f32> = (0..sizes.motion)
            .map(|i| ((i * 5 + k * 3) % 13) as f32 * 0.25 - 1.5)
            .collect();
        let o = model
            .run(&sensor, &motion, &mut Recurrent::default())
            .unwrap();
        let h = net.forward(
            Tensor::from_data(TensorData::new(sensor, [1, sizes.sensor]), &d),
            Tensor::from_data(TensorData::new(motion, [1, sizes.motion]), &d),
        );
        let mean = h.mean.into_data().try_to_vec::<f32>().unwrap();
        let value = h.value.into_data().try_to_vec::<f32>().unwrap();
        let log_std = net.log_std.val().into_data().try_to_vec::<f32>().unwrap();
        for (a, b) in o
            .action_mean
            .iter()
            .zip(&mean)
            .chain(o.action_log_std.iter().zip(&log_std))
        {
            worst = worst.max((a - b).abs());
        }
        worst = worst.max((o.value - value[0]).abs());
    }
    assert!(worst < 1e-5, "tract vs burn: {worst}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_recurrent_obstacle_network_trains_resumes_exports_and_evaluates() {
    // network.recurrent puts an LSTM after the sonar encoder: recurrent PPO over
    // sequences of 8 steps, an export with h_in/c_in that tract runs step by step
    // like the burn network, and the evaluation carries the state per episode.
    let out = tmp("recurrent");
    let mut c = small(8 * 64 * 3);
    c.network.recurrent = true;
    c.network.lstm = 8;
    c.ppo.sequence = 8;
    let mut t = Trainer::new(c.clone(), &out).unwrap();
    assert!(t.obstacle_net().is_none());
    t.iterate().unwrap();
    t.checkpoint().unwrap();
    let path = out.join(files::MODEL);
    t.export(&path).unwrap();
    let gap = support::lstm_export_gap(&t, &path, 6);
    assert!(gap < 1e-5, "tract vs burn over 6 steps: {gap}");
    let model = Model::load(&path).unwrap();
    assert_eq!(model.meta().task, auv_policy::Task::Obstacle);
    assert_eq!(model.meta().hidden, 8);
    drop(t);
    let mut r = support::resume_exporting(&out, &path);
    r.iterate().unwrap();
    let report =
        auv_train::eval::evaluate_obstacle(&path, r.scenario(), &c.reward, 2, c.eval.seed).unwrap();
    assert_eq!(report.per_episode.len(), 2);
    // The recurrent model is where a further run starts (its weights as tract runs
    // them); a feed-forward model, or bags, are refused by name.
    let again = tmp("recurrent_init");
    let mut from = c.clone();
    from.init = Some(path.clone());
    let t = Trainer::new(from, &again).unwrap();
    let gap = support::lstm_export_gap(&t, &path, 6);
    assert!(
        gap < 1e-5,
        "tract on the file vs the imported network: {gap}"
    );
    drop(t);
    c.init = Some(root().join("nodes/policy/models/obstacle.onnx"));
    let e = Trainer::new(c.clone(), &again).err().unwrap().to_string();
    assert!(
        e.contains("obstacle.onnx: a feed-forward obstacle model; a recurrent network"),
        "{e}"
    );
    c.offline = Some(auv_train::config::OfflineConfig {
        bags: vec![out.clone()],
        iterations: 1,
        online: false,
        behaviour_cloning: false,
        pilot_episodes: 0,
    });
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("network.recurrent") && e.contains("bags"), "{e}");
    std::fs::remove_dir_all(&again).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_checkpoint_resumes_the_same_network() {
    let out = tmp("resume");
    let mut t = Trainer::new(small(8 * 64 * 3), &out).unwrap();
    t.iterate().unwrap();
    t.checkpoint().unwrap();
    let before = out.join("before.onnx");
    t.export(&before).unwrap();
    drop(t);
    let mut r = support::resume_exporting(&out, &before);
    r.iterate().unwrap();
    let rows = Metrics::read_csv(&out.join(files::METRICS)).unwrap();
    assert_eq!(rows.iter().map(|m| m.iteration).collect::<Vec<_>>(), [1, 2]);
    assert!(!r.done());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_configs_are_refused_by_name() {
    let mut c = small(1000);
    c.ppo.minibatch = 100_000;
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("ppo.minibatch"), "{e}");
    let mut c = small(1000);
    c.action.thrusters.pop();
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("action.thrusters"), "{e}");
    let mut c = small(1000);
    c.eval.seed = 5;
    assert!(c.validate().unwrap_err().to_string().contains("eval.seed"));
    let mut c = small(1000);
    c.end_after_unseen_frames = Some(40);
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("end_after_unseen_frames") && e.contains("pipeline"),
        "{e}"
    );
    let dir = tmp("badyaml");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("c.yaml");
    std::fs::write(&p, "task: obstacle\nscenario: x.yaml\nseed: 1\nppo: {epochz: 3}\naction: {names: [a], thrusters: [[1],[1],[0],[0],[0]]}\n").unwrap();
    let e = TrainConfig::load(&p).unwrap_err().to_string();
    assert!(e.contains("epochz"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_environment_composes_sim_sonar_reward_and_encoder() {
    use auv_sim::Scenario;
    use auv_train::config::Strategies;
    use auv_train::env::{Obs, ObstacleEnv, Seeds};
    let c = small(1000);
    let scenario = Scenario::load(&c.scenario).unwrap();
    let seeds = Seeds {
        first: 5,
        stride: 1,
    };
    let mut env = ObstacleEnv::new(
        &scenario,
        c.reward.clone(),
        &Strategies::default(),
        c.action.clone(),
        seeds,
    )
    .unwrap();
    let mut obs = Obs::default();
    env.observe(&mut obs).unwrap();
    // Five ranges in [0, 1], u v r cos sin and the one-hot code of waypoint 0 of 3.
    assert_eq!(obs.sensor.len(), 5);
    assert!(obs.sensor.iter().all(|r| (0.0..=1.0).contains(r)));
    assert_eq!(obs.motion[5..], [1.0, 0.0, 0.0]);
    // At rest the velocity term is -(0.5)^2; the first steps are neither terminal nor
    // truncated.
    let t = env.step_action(&[0.0, 0.0]).unwrap();
    assert!(!t.terminated && !t.truncated && t.episode.is_none());
    // The arrival bonus: every scan of the first steps sees the walls, and waypoint 0
    // is not reached yet.
    assert!(t.reward < 1.0, "{t:?}");
    assert_eq!(env.waypoint(), 0);
    env.start_at_episode(1).unwrap();
    assert_eq!(env.simulator().episode().seed, 6);
}

#[test]
fn the_configs_vehicle_randomisation_reaches_the_training_scenario() {
    use auv_sim::perturb::VehicleRandomization;
    let out = tmp("randomised");
    let mut c = small(8 * 64);
    c.vehicle_randomization = Some(VehicleRandomization {
        damping_fraction: 0.2,
        thrust_fraction: 0.1,
        ..Default::default()
    });
    let t = Trainer::new(c.clone(), &out).unwrap();
    let v = &t.scenario().spec.vehicle_randomization;
    assert_eq!((v.damping_fraction, v.thrust_fraction), (0.2, 0.1));
    drop(t);
    // The run's config.yaml keeps it, so a resumed run trains the same way.
    let r = Trainer::resume(&out);
    assert!(r.is_err(), "no checkpoint yet");
    let written = TrainConfig::load(&out.join(files::CONFIG)).unwrap();
    assert_eq!(written.vehicle_randomization, c.vehicle_randomization);
    c.vehicle_randomization = Some(VehicleRandomization {
        damping_fraction: 1.5,
        ..Default::default()
    });
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("vehicle_randomization.damping_fraction"), "{e}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_beacon_environment_sees_the_previous_steps_fix() {
    use auv_sensors::beacon::{Beacon, BeaconNoise};
    use auv_sim::Scenario;
    use auv_train::config::Strategies;
    use auv_train::env::{Obs, ObstacleEnv, Seeds, beacon_config};
    let scenario = Scenario::load(&root().join("scenarios/maze_generated.yaml")).unwrap();
    let c = small(1000);
    let reward = auv_reward::reward::obstacle::ObstacleRewardParams {
        approach_per_m: 1.0,
        ..c.reward.clone()
    };
    let strategies = Strategies {
        one_hot_target: false,
        beacon: true,
        ..Strategies::default()
    };
    let seeds = Seeds {
        first: 11,
        stride: 1,
    };
    let mut env =
        ObstacleEnv::new(&scenario, reward, &strategies, c.action.clone(), seeds).unwrap();
    let mut obs = Obs::default();
    env.observe(&mut obs).unwrap();
    // u v r cos sin, then no fix yet at the first step: the episode's first fix is
    // only usable from the next step on.
    assert_eq!(obs.motion.len(), 9);
    assert_eq!(obs.motion[5..], [0.0; 4]);
    // The receiver with the episode's seeded noise, replayed beside the environment.
    let beacon = Beacon::new(beacon_config(&scenario).unwrap()).unwrap();
    let mut noise = BeaconNoise::new(env.simulator().episode().seed);
    let measure = |env: &ObstacleEnv, noise: &mut BeaconNoise| {
        let sim = env.simulator();
        let p = sim.position_enu();
        let yaw = auv_sim::frames::yaw_of(&sim.attitude_enu());
        let target = sim.world().waypoints()[sim.episode().target];
        beacon.measure([p.x, p.y], yaw, target, noise)
    };
    let mut expected = measure(&env, &mut noise);
    let mut fixes = 0;
    // Slowly ahead for 5 s: no obstacle is reached (the generator keeps the start clear).
    for _ in 0..50 {
        let t = env.step_action(&[0.2, 0.0]).unwrap();
        assert!(t.episode.is_none());
        assert_eq!(
            env.beacon_in_use().is_some(),
            expected.is_some() || fixes > 0
        );
        if let Some(f) = expected {
            assert_eq!(env.beacon_in_use(), Some(f), "the previous step's fix");
            fixes += 1;
        }
        expected = measure(&env, &mut noise);
    }
    assert!(fixes > 38, "10% dropouts: {fixes} fixes of 50");
    env.observe(&mut obs).unwrap();
    assert_eq!(obs.motion[8], 1.0, "a fix present");
    let r = obs.motion[5];
    assert!(r > 0.0 && r < 1.0, "range / 150 m: {r}");
}

#[test]
fn an_evaluated_episode_is_drawn_as_it_was_flown() {
    // The shipped beacon model on held-out mazes 31 and 32 (vehicle noise, the
    // scenario's default): the first it finishes, the second it crashes in
    // (nodes/policy/models/obstacle_beacon_eval.json).
    let model = root().join("nodes/policy/models/obstacle_beacon.onnx");
    let config =
        TrainConfig::load(&root().join("nodes/train/configs/obstacle_beacon_noise.yaml")).unwrap();
    let scenario = auv_sim::Scenario::load(&root().join("scenarios/maze_generated.yaml")).unwrap();
    let seed = auv_train::config::EVAL_SEED_FLOOR + 31;
    let report =
        auv_train::eval::evaluate_obstacle(&model, &scenario, &config.reward, 2, seed).unwrap();
    let out = tmp("drawn");
    std::fs::create_dir_all(&out).unwrap();
    for e in &report.per_episode {
        let (rec, world) =
            auv_train::eval::obstacle_recording(&model, &scenario, &config.reward, e.seed).unwrap();
        let track =
            auv_train::eval::obstacle_track(&model, &scenario, &config.reward, e.seed).unwrap();
        assert_eq!(rec.track, track);
        let kinds: Vec<u8> = rec.events.iter().map(|(_, ev)| ev.kind).collect();
        let reached = kinds
            .iter()
            .filter(|&&k| k == EpisodeEvent::WAYPOINT_REACHED)
            .count();
        assert_eq!(reached as u32, e.waypoints_reached, "{kinds:?}");
        let ending = match e.ending {
            "done" => EpisodeEvent::DONE,
            "collision" => EpisodeEvent::COLLISION,
            _ => EpisodeEvent::TIMEOUT,
        };
        assert_eq!(
            (kinds[0], *kinds.last().unwrap()),
            (EpisodeEvent::RESET, ending)
        );
        let sum: f64 = rec.rewards.iter().map(|r| r.1).sum();
        assert!(
            (sum - e.return_).abs() < 1e-3 * e.return_.abs().max(1.0),
            "{sum} vs {}",
            e.return_
        );
        assert_eq!(rec.rewards.last().unwrap().0, e.time_s);
        let png = out.join(format!("{}.png", e.seed));
        let report = auv_report::figure::Report {
            title: "t",
            world: Some(&world),
            rec: &rec,
        };
        auv_report::output::write(&report, &png).unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }
    let endings: Vec<&str> = report.per_episode.iter().map(|e| e.ending).collect();
    assert_eq!(endings, ["done", "collision"]);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_map_pilot_finishes_the_default_maze_keeping_clear_and_needs_to_see_ahead_or_onboard() {
    use auv_sim::navigation::NavigationNoise;
    use auv_sim::world::World;
    use auv_train::eval::{Flyer, evaluate_obstacle, obstacle_track};
    use auv_train::pilot::Sight;
    let noisy = auv_sim::Scenario::load(&root().join("scenarios/maze_simple.yaml")).unwrap();
    let mut scenario = noisy.clone();
    scenario.spec.navigation_noise = NavigationNoise::Ideal;
    let seed = auv_train::config::EVAL_SEED_FLOOR;
    let reward = Default::default();
    let report =
        evaluate_obstacle(Flyer::MapPilot(Sight::Map), &scenario, &reward, 4, seed).unwrap();
    assert_eq!(
        (report.model.as_str(), report.model_version.as_str()),
        ("map pilot", "map-pilot")
    );
    assert_eq!(report.success_rate, 1.0, "{report:?}");
    // Its path keeps 2.5 m where it can; the track stays well clear of the hull's
    // half-length (0.75 m) everywhere.
    let track = obstacle_track(Flyer::MapPilot(Sight::Map), &scenario, &reward, seed).unwrap();
    let World::Obstacles(field) = World::for_episode(&scenario.spec.world, seed)
        .unwrap()
        .world
    else {
        panic!("maze_simple is a maze");
    };
    let nearest = track
        .iter()
        .map(|&(_, x, y)| field.index.clearance([x, y], 10.0))
        .fold(f64::INFINITY, f64::min);
    assert!(nearest > 1.5, "came within {nearest} m of an obstacle");
    // Knowing only what came within 10 m, or only the points its sonar's echoes came
    // from, it still finishes; within 2 m it learns of the rocks too late to turn away
    // (the hull turns at about 0.5 rad/s).
    let sighted = |sight| {
        evaluate_obstacle(Flyer::MapPilot(sight), &scenario, &reward, 4, seed)
            .unwrap()
            .success_rate
    };
    assert_eq!(sighted(Sight::Within(10.0)), 1.0);
    assert_eq!(sighted(Sight::Echoes), 1.0);
    assert_eq!(sighted(Sight::Within(2.0)), 0.0);
    // Onboard (echo points at the dead-reckoned pose, waypoints from the beacon's
    // fixes) it finishes too. On ideal navigation the reckoning is off only by its
    // integration: millimetres.
    let onboard =
        evaluate_obstacle(Flyer::MapPilot(Sight::Onboard), &scenario, &reward, 4, seed).unwrap();
    assert_eq!(onboard.success_rate, 1.0, "{onboard:?}");
    let drift = onboard.worst_reckoning_error_m.unwrap();
    assert!(
        drift > 0.0 && drift < 0.05,
        "dead reckoning off by {drift} m"
    );
    assert!(report.worst_reckoning_error_m.is_none());
    // On the vehicle's noisy DVL and AHRS (the scenario's default) it drifts by
    // decimetres to a metre or two over the 60 m route (measured: median 0.72 m,
    // worst 1.32 m), and still finishes.
    let onboard =
        evaluate_obstacle(Flyer::MapPilot(Sight::Onboard), &noisy, &reward, 4, seed).unwrap();
    let (worst, median) = (
        onboard.worst_reckoning_error_m.unwrap(),
        onboard.median_reckoning_error_m.unwrap(),
    );
    assert!(
        (0.1..3.0).contains(&median) && median <= worst && worst < 5.0,
        "dead reckoning off by {median} m (median), {worst} m (worst)"
    );
    assert_eq!(onboard.success_rate, 1.0, "{onboard:?}");
}

#[test]
fn onboard_pilot_demonstrations_are_its_episodes_encoded_for_the_model() {
    use auv_train::demonstrations::pilot_demonstrations;
    use auv_train::eval::evaluate_obstacle;
    use auv_train::pilot::Sight;
    let mut scenario =
        auv_sim::Scenario::load(&root().join("scenarios/maze_generated.yaml")).unwrap();
    // 8 s episodes: long enough for fixes and echoes, short for a debug build.
    scenario.spec.episode.timeout_s = 8.0;
    let config =
        TrainConfig::load(&root().join("nodes/train/configs/obstacle_beacon.yaml")).unwrap();
    let model =
        auv_policy::Model::load(&root().join("nodes/policy/models/obstacle_beacon.onnx")).unwrap();
    let meta = model.meta();
    let seed = 77;
    let d = pilot_demonstrations(&scenario, &config, meta, 2, seed).unwrap();
    // The same episodes as the pilot's evaluation on those seeds.
    let flown = evaluate_obstacle(
        auv_train::eval::Flyer::MapPilot(Sight::Onboard),
        &scenario,
        &config.reward,
        2,
        seed,
    )
    .unwrap();
    assert_eq!(d.episodes.len(), 2);
    for (demo, eval) in d.episodes.iter().zip(&flown.per_episode) {
        let ending = demo.ending.map(|e| format!("{e:?}").to_lowercase());
        assert_eq!(ending.as_deref(), Some(eval.ending), "{demo:?} vs {eval:?}");
        assert_eq!(demo.waypoints_reached, eval.waypoints_reached);
        assert!(
            (demo.return_ - eval.return_).abs() < 1e-3,
            "{demo:?} vs {eval:?}"
        );
        assert!(
            (f64::from(demo.steps) * 0.1 - eval.time_s).abs() < 0.15,
            "{demo:?} vs {eval:?}"
        );
    }
    assert_eq!(
        d.len(),
        d.episodes.iter().map(|e| e.steps as usize).sum::<usize>()
    );
    assert_eq!(d.motion.len(), d.len() * meta.motion_len());
    assert_eq!(d.actions.len(), d.len() * 2);
    // The pilot moves: surge on most steps, and it turns.
    let surges = d.actions.chunks(2).filter(|a| a[0] > 0.1).count();
    assert!(surges > d.len() / 2, "{surges} of {}", d.len());
    assert!(d.actions.chunks(2).any(|a| a[1].abs() > 0.1));
    // A model whose actions are not the pilot's is refused.
    let mut other = meta.clone();
    other.action.thrusters[0][0] = 0.5;
    let e = pilot_demonstrations(&scenario, &config, &other, 1, seed).unwrap_err();
    assert!(
        e.to_string()
            .contains("behaviour cloning needs the same actions"),
        "{e}"
    );
}
