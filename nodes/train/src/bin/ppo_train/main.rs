//! ppo_train: train a PPO policy from a config file (resuming from its checkpoint),
//! and evaluate an exported model on held-out episodes.

use anyhow::{Context, Result, bail};
use auv_policy::Task;
use auv_reward::reward::obstacle::ObstacleRewardParams;
use auv_sim::navigation::NavigationNoise;
use auv_train::compute::Compute;
use auv_train::config::EVAL_SEED_FLOOR;
use auv_train::config::TaskKind;
use auv_train::eval::{Flyer, ObstacleReport, evaluate_obstacle, obstacle_recording};
use auv_train::offline::{OfflineData, OfflineReport};
use auv_train::pilot::Sight;
use auv_train::pipeline_env::PipelineRewardSetup;
use auv_train::pipeline_eval::{PipelineReport, evaluate_pipeline};
use auv_train::plain_net::PlainNet;
use auv_train::plot::learning_curve;
use auv_train::trainer::files;
use auv_train::{Metrics, TrainConfig, Trainer};
use clap::{Arg, ArgAction, value_parser};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

fn cli() -> clap::Command {
    let train = clap::Command::new("train")
        .about("Train from a config file; writes model.onnx, metrics.csv, curve.png, eval.json and a checkpoint into --out")
        .arg(Arg::new("config").long("config").value_parser(value_parser!(PathBuf)).help("training config YAML (not needed with --resume)"))
        .arg(Arg::new("out").long("out").required(true).value_parser(value_parser!(PathBuf)).help("output folder"))
        .arg(Arg::new("resume").long("resume").action(ArgAction::SetTrue).help("continue the run in --out from its checkpoint"))
        .arg(Arg::new("total-steps").long("total-steps").value_parser(value_parser!(u64)).help("override ppo.total_steps"))
        .arg(Arg::new("seed").long("seed").value_parser(value_parser!(u64)).help("override seed"))
        .arg(Arg::new("device").long("device").value_parser(|s: &str| s.parse::<Compute>().map_err(|e| e.to_string())).help("where the network trains: cpu (default), or a GPU in a build with its feature: vulkan[:N] (--features vulkan) or cuda[:N] (--features cuda); a run resumed with --resume keeps its own"))
        .arg(Arg::new("scenario").long("scenario").value_parser(value_parser!(PathBuf)).help("override scenario: train (and evaluate) in this scenario file"))
        .arg(Arg::new("navigation").long("navigation").value_parser(["scenario", "ideal", "vehicle"]).help("navigation sensors in training episodes: 'scenario' flies the scenario's navigation_noise (dropping the config's navigation), 'ideal' the exact state, 'vehicle' the vehicle file's noise models"))
        .arg(Arg::new("stop-at-steps").long("stop-at-steps").value_parser(value_parser!(u64)).help("stop (checkpoint, export, evaluate) once this many env steps are done, keeping the learning-rate schedule of ppo.total_steps; --resume goes on from there"))
        .arg(Arg::new("model-version").long("model-version").help("override model_version (the model's auv.model_version, part of policy/step's model id)"))
        .arg(Arg::new("no-one-hot").long("no-one-hot").action(ArgAction::SetTrue).help("ablation: no one-hot waypoint code in the motion input"))
        .arg(Arg::new("sparse-reward").long("sparse-reward").action(ArgAction::SetTrue).help("ablation: arrival bonus and collision penalty only, no shaping"))
        .arg(Arg::new("no-eval").long("no-eval").action(ArgAction::SetTrue).help("skip the held-out evaluation at the end"))
        .arg(Arg::new("init").long("init").value_parser(value_parser!(PathBuf)).help("start from this ONNX model (its weights and fixed normalisation) instead of fresh weights"))
        .arg(Arg::new("bag").long("bag").action(ArgAction::Append).value_parser(value_parser!(PathBuf)).help("train offline on this bag (policy/step, reward, episode/events; repeatable); needs --init, the model that recorded it"))
        .arg(Arg::new("iterations").long("iterations").value_parser(value_parser!(u64)).help("offline: updates over the bags (default 10)"))
        .arg(Arg::new("online").long("online").action(ArgAction::SetTrue).help("offline: also collect online rollouts each iteration and update on both"))
        .arg(Arg::new("behaviour-cloning").long("behaviour-cloning").action(ArgAction::SetTrue).help("offline: fit the recorded actions (maximum likelihood) instead of PPO"))
        .arg(Arg::new("learner").long("learner").action(ArgAction::SetTrue).conflicts_with_all(["bag", "online"]).help("distributed: train on the experience of rollout_worker processes over DDS instead of own rollouts, publishing each new model (docs/distributed.md)"))
        .arg(Arg::new("max-staleness").long("max-staleness").value_name("VERSIONS").default_value("1").value_parser(value_parser!(u64)).requires("learner").help("with --learner: take batches of models at most this many versions older than the current one"))
        .arg(Arg::new("pilot-episodes").long("pilot-episodes").value_name("N").value_parser(value_parser!(u64)).help("offline, obstacle task: also N demonstrations of the onboard pilot flown in-process on training seeds (with --behaviour-cloning: learn to fly as it does; needs --init)"));
    let eval = clap::Command::new("eval")
        .about("Evaluate an ONNX model on held-out episodes (mean actions, as policy_node's deterministic mode)")
        .arg(Arg::new("model").required_unless_present("map-pilot").value_parser(value_parser!(PathBuf)))
        .arg(Arg::new("map-pilot").long("map-pilot").action(ArgAction::SetTrue).conflicts_with_all(["model", "task"]).help("obstacle task: fly the map pilot instead of a model (it steers down the shortest free path on the simulator's map), the reference for what the vehicle can do in these mazes"))
        .arg(Arg::new("pilot-sight").long("pilot-sight").value_name("M|sonar|echoes|onboard").allow_hyphen_values(true).help("the map pilot knows only the obstacles that came within M metres of the vehicle, with 'sonar' those its sonar echoed from, with 'echoes' only the points the echoes came from (it remembers them); 'onboard' places those points at its dead-reckoned pose (DVL and IMU) and locates the waypoint from the beacon's fixes: only what the vehicle's own sensors give"))
        .arg(Arg::new("task").long("task").value_parser(["obstacle", "pipeline"]).help("the task the model must be for (default: the model's own)"))
        .arg(Arg::new("scenario").long("scenario").required(true).value_parser(value_parser!(PathBuf)))
        .arg(Arg::new("episodes").long("episodes").default_value("100").value_parser(value_parser!(usize)))
        .arg(Arg::new("seed").long("seed").value_parser(value_parser!(u64)).help("first episode seed (default 2^40; training seeds stay below)"))
        .arg(Arg::new("config").long("config").value_parser(value_parser!(PathBuf)).help("take the reward weights from this training config"))
        .arg(Arg::new("perturb-vehicle").long("perturb-vehicle").value_parser(value_parser!(f64)).help("scale the vehicle's added mass, damping, thrust and propeller lag by factors in [1 - F, 1 + F] drawn per episode (overrides the scenario's vehicle_randomization)"))
        .arg(Arg::new("navigation").long("navigation").value_parser(["ideal", "vehicle"]).help("navigation sensors: 'vehicle' reads dvl/twist, imu/data and pressure through the vehicle file's noise models, 'ideal' the exact state (overrides the scenario's navigation_noise)"))
        .arg(Arg::new("start-jitter").long("start-jitter").num_args(2).value_names(["M", "RAD"]).value_parser(value_parser!(f64)).help("start position and heading jitter in place of the scenario's (m, rad)"))
        .arg(Arg::new("appearance").long("appearance").value_name("KEY=VALUE").action(ArgAction::Append).help("pipeline task: set a key of the scenario's camera look (its appearance section), e.g. degradation.jpeg_quality=30 or mount_error.pitch_deg=10 (repeatable)"))
        .arg(Arg::new("draw-failures").long("draw-failures").value_name("DIR").value_parser(value_parser!(PathBuf)).help("obstacle task: draw every episode that did not finish (track over the maze, rewards, events) as DIR/seed_<seed>_<ending>.png"))
        .arg(Arg::new("json").long("json").action(ArgAction::SetTrue).help("print the whole report as JSON"));
    let bags = clap::Command::new("bags")
        .about("What bags hold for offline training: transitions, episodes, success, return, model ids, damage, and the gap to MODEL's log-probabilities")
        .arg(Arg::new("init").long("init").required(true).value_parser(value_parser!(PathBuf)).help("the model that recorded them"))
        .arg(Arg::new("bag").long("bag").required(true).action(ArgAction::Append).value_parser(value_parser!(PathBuf)))
        .arg(Arg::new("json").long("json").action(ArgAction::SetTrue).help("print the report as JSON"));
    let export = clap::Command::new("export")
        .about("Write model.onnx (and curve.png) from the last checkpoint of a run, e.g. one stopped early")
        .arg(Arg::new("out").long("out").required(true).value_parser(value_parser!(PathBuf)).help("the run's output folder"));
    clap::Command::new("ppo_train")
        .about("PPO training and evaluation of AUV policies (paper eq. 2-4)")
        .subcommand_required(true)
        .subcommand(train)
        .subcommand(eval)
        .subcommand(bags)
        .subcommand(export)
}

fn progress_line(m: &Metrics, iterations: u64, online: bool, task: TaskKind) -> String {
    if !online {
        return format!(
            "iter {}/{} | offline | policy loss {:.4} | value loss {:.4} | kl {:.4} | clipped {:.0}%",
            m.iteration,
            iterations,
            m.policy_loss,
            m.value_loss,
            m.approx_kl,
            100.0 * m.clip_fraction
        );
    }
    if m.episodes == 0 {
        return format!(
            "iter {}/{} | {} steps | {:.0} steps/s | no episode has ended yet | kl {:.4}",
            m.iteration, iterations, m.env_steps, m.steps_per_s, m.approx_kl
        );
    }
    if task == TaskKind::Pipeline {
        return format!(
            "iter {}/{} | {} steps | {:.0} steps/s | return {:.1} | pipe end reached {:.0}% | len {:.0} | kl {:.4}",
            m.iteration,
            iterations,
            m.env_steps,
            m.steps_per_s,
            m.mean_return,
            100.0 * m.success_rate,
            m.mean_length,
            m.approx_kl
        );
    }
    format!(
        "iter {}/{} | {} steps | {:.0} steps/s | return {:.1} | success {:.0}% | collision {:.0}% | waypoints {:.2} | len {:.0} | kl {:.4}",
        m.iteration,
        iterations,
        m.env_steps,
        m.steps_per_s,
        m.mean_return,
        100.0 * m.success_rate,
        100.0 * m.collision_rate,
        m.mean_waypoints,
        m.mean_length,
        m.approx_kl
    )
}

fn train(args: &clap::ArgMatches) -> Result<()> {
    let out = args.get_one::<PathBuf>("out").expect("required");
    let mut trainer = if args.get_flag("resume") {
        Trainer::resume(out).with_context(|| format!("resuming {}", out.display()))?
    } else {
        let Some(path) = args.get_one::<PathBuf>("config") else {
            bail!(
                "--config FILE is needed (or --resume to continue {})",
                out.display()
            );
        };
        let mut config = TrainConfig::load(path)?;
        if let Some(&n) = args.get_one::<u64>("total-steps") {
            config.ppo.total_steps = n;
        }
        if let Some(&s) = args.get_one::<u64>("seed") {
            config.seed = s;
        }
        if let Some(&d) = args.get_one::<Compute>("device") {
            config.device = d;
        }
        if let Some(p) = args.get_one::<PathBuf>("scenario") {
            config.scenario = p.clone();
        }
        match args.get_one::<String>("navigation").map(String::as_str) {
            Some("scenario") => config.navigation = None,
            Some("ideal") => config.navigation = Some(NavigationNoise::Ideal),
            Some("vehicle") => config.navigation = Some(NavigationNoise::Vehicle),
            _ => {}
        }
        if let Some(v) = args.get_one::<String>("model-version") {
            config.model_version = v.clone();
        }
        if args.get_flag("no-one-hot") {
            config.strategies.one_hot_target = false;
            config.model_version.push_str("-no-one-hot");
        }
        if args.get_flag("sparse-reward") {
            config.strategies.shaped_reward = false;
            config.model_version.push_str("-sparse-reward");
        }
        offline_args(args, &mut config)?;
        config.validate()?;
        Trainer::new(config, out)?
    };
    if let Some(r) = trainer.offline_report() {
        print_offline_report(&r);
    }
    let online = trainer.config.online();
    let iterations = trainer.config.iterations();
    let tty = std::io::stderr().is_terminal();
    eprintln!(
        "training {} on {} ({} envs x {} steps per batch, {} iterations) into {}",
        trainer.config.model_version,
        trainer.scenario().spec.name,
        trainer.config.ppo.envs,
        trainer.config.ppo.steps_per_env,
        iterations,
        out.display()
    );
    let stop = args
        .get_one::<u64>("stop-at-steps")
        .copied()
        .unwrap_or(u64::MAX);
    if args.get_flag("learner") && !learn_from_workers(&mut trainer, args, stop)? {
        return Ok(());
    }
    let mut steps = 0;
    while !args.get_flag("learner") && !trainer.done() && steps < stop {
        let m = trainer.iterate()?;
        steps = m.env_steps;
        let line = progress_line(&m, iterations, online, trainer.config.task);
        if tty {
            eprint!("\r{line}\x1b[K");
        } else if m.iteration % 10 == 0 || m.iteration == iterations {
            eprintln!("{line}");
        }
        if m.iteration % 20 == 0 {
            trainer.checkpoint()?;
        }
    }
    if tty {
        eprintln!();
    }
    trainer.checkpoint()?;
    let model = write_outputs(&trainer)?;
    if !args.get_flag("no-eval") {
        let c = &trainer.config;
        let path = out.join("eval.json");
        let task = match c.task {
            TaskKind::Obstacle => Task::Obstacle,
            TaskKind::Pipeline => Task::Pipeline,
        };
        let rewards = (c.reward.clone(), c.pipeline_setup());
        // The scenario as written, without the training's vehicle randomisation.
        let scenario = auv_sim::Scenario::load(&c.scenario)?;
        let report = Report::of(
            Flyer::Model(&model),
            task,
            &scenario,
            &rewards,
            c.eval.episodes,
            c.eval.seed,
        )?;
        std::fs::write(&path, report.json()?)?;
        report.print_summary();
    }
    Ok(())
}

#[cfg(feature = "ros")]
mod learner;

#[cfg(feature = "ros")]
fn learn_from_workers(trainer: &mut Trainer, args: &clap::ArgMatches, stop: u64) -> Result<bool> {
    let settings = learner::Settings {
        max_staleness: *args.get_one::<u64>("max-staleness").expect("default"),
        stop_at_steps: stop,
    };
    learner::run(trainer, &settings)
}

#[cfg(not(feature = "ros"))]
fn learn_from_workers(_: &mut Trainer, _: &clap::ArgMatches, _: u64) -> Result<bool> {
    bail!("--learner needs DDS: this ppo_train was built without auv_train's `ros` feature")
}

fn print_offline_report(r: &OfflineReport) {
    let s = &r.summary;
    eprintln!(
        "bags: {} transitions, {} whole episodes: success {:.0}%, collisions {:.0}%, timeouts {:.0}%, mean return {:.1}, mean waypoints {:.2}",
        s.transitions,
        s.episodes,
        100.0 * s.success_rate,
        100.0 * s.collision_rate,
        100.0 * s.timeout_rate,
        s.mean_return,
        s.mean_waypoints
    );
    for (id, n) in &r.model_ids {
        eprintln!("bags: {n} decisions by {id}");
    }
    for p in &r.problems {
        eprintln!("warning: {p}");
    }
    eprintln!(
        "bags: recorded log-probabilities are {:.2e} from the starting model's on average{}",
        r.log_prob_gap,
        if r.log_prob_gap > 1e-3 {
            " (recorded by another model: PPO's ratio corrects for it, but its observation normalisation must be the same)"
        } else {
            ""
        }
    );
}

fn bags(args: &clap::ArgMatches) -> Result<()> {
    let model = args.get_one::<PathBuf>("init").expect("required");
    let bags: Vec<PathBuf> = args
        .get_many::<PathBuf>("bag")
        .expect("required")
        .cloned()
        .collect();
    let device = burn::prelude::Device::flex();
    let (net, meta) = auv_train::import::obstacle_net(model, &device)?;
    let data = OfflineData::read_for(&bags, &meta, false)?;
    let report = OfflineReport::of(&data, &PlainNet::of(&net));
    if args.get_flag("json") {
        let mut out = std::io::stdout().lock();
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_offline_report(&report);
    }
    Ok(())
}

/// --init, --bag and the offline switches into the config.
fn offline_args(args: &clap::ArgMatches, config: &mut TrainConfig) -> Result<()> {
    let absolute = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
    if let Some(p) = args.get_one::<PathBuf>("init") {
        config.init = Some(absolute(p));
    }
    let bags: Vec<PathBuf> = args
        .get_many::<PathBuf>("bag")
        .map(|b| b.map(absolute).collect())
        .unwrap_or_default();
    let switches = ["iterations", "online", "behaviour-cloning"];
    let used = switches
        .iter()
        .find(|s| args.value_source(s) == Some(clap::parser::ValueSource::CommandLine));
    let pilot = args.get_one::<u64>("pilot-episodes").copied();
    if bags.is_empty() && pilot.is_none() {
        if let (Some(s), None) = (used, &config.offline) {
            bail!(
                "--{s} is for offline training: give the bags with --bag DIR (or \
                 --pilot-episodes N)"
            );
        }
    } else {
        let o = config
            .offline
            .get_or_insert(auv_train::config::OfflineConfig {
                bags: Vec::new(),
                iterations: 10,
                online: false,
                behaviour_cloning: false,
                pilot_episodes: 0,
            });
        if !bags.is_empty() {
            o.bags = bags;
        }
        if let Some(n) = pilot {
            o.pilot_episodes = n;
        }
    }
    if let Some(o) = &mut config.offline {
        if let Some(&n) = args.get_one::<u64>("iterations") {
            o.iterations = n;
        }
        o.online |= args.get_flag("online");
        o.behaviour_cloning |= args.get_flag("behaviour-cloning");
    }
    Ok(())
}

/// model.onnx and the learning curves (curve.png, curve.svg) of a run.
fn write_outputs(trainer: &Trainer) -> Result<PathBuf> {
    let out = trainer.out_dir();
    let model = out.join(files::MODEL);
    trainer.export(&model)?;
    let rows = Metrics::read_csv(&out.join(files::METRICS))?;
    let title = format!(
        "PPO {} on {}",
        trainer.config.model_version,
        trainer.scenario().spec.name
    );
    for file in ["curve.png", "curve.svg"] {
        learning_curve(&rows, &title, &out.join(file))
            .with_context(|| format!("writing {file}"))?;
    }
    eprintln!("wrote {}", model.display());
    Ok(model)
}

fn export(args: &clap::ArgMatches) -> Result<()> {
    let out = args.get_one::<PathBuf>("out").expect("required");
    let trainer = Trainer::resume(out).with_context(|| format!("reading {}", out.display()))?;
    write_outputs(&trainer)?;
    Ok(())
}

/// An evaluation of either task.
enum Report {
    Obstacle(ObstacleReport),
    Pipeline(PipelineReport),
}

impl Report {
    /// Evaluates `flyer` (a model, or the map pilot) for `task` with these reward
    /// settings of the two tasks.
    fn of(
        flyer: Flyer,
        task: Task,
        scenario: &auv_sim::Scenario,
        (reward, pipeline_reward): &(ObstacleRewardParams, PipelineRewardSetup),
        episodes: usize,
        seed: u64,
    ) -> Result<Report> {
        Ok(match task {
            Task::Obstacle => {
                Report::Obstacle(evaluate_obstacle(flyer, scenario, reward, episodes, seed)?)
            }
            Task::Pipeline => Report::Pipeline(evaluate_pipeline(
                match flyer {
                    Flyer::Model(model) => model,
                    Flyer::MapPilot(_) => bail!("the map pilot flies the obstacle task only"),
                },
                scenario,
                pipeline_reward,
                episodes,
                seed,
            )?),
        })
    }

    fn json(&self) -> Result<String> {
        Ok(match self {
            Report::Obstacle(r) => serde_json::to_string_pretty(r)?,
            Report::Pipeline(r) => serde_json::to_string_pretty(r)?,
        })
    }

    fn print_summary(&self) {
        match self {
            Report::Obstacle(r) => print_obstacle_summary(r),
            Report::Pipeline(r) => {
                println!(
                    "{} on {}: {} episodes from seed {}: mean |heading error| {:.1} deg, mean offset {:.2} m, pipe in view {:.1}%, followed {:.1} m on average, pipe end reached on the pipe {:.0}% (passed its end {:.0}%, on the pipe or not), lost {:.0}%, mean return {:.1}",
                    r.model,
                    r.scenario,
                    r.episodes,
                    r.first_seed,
                    r.mean_abs_heading_error_deg,
                    r.mean_offset_m,
                    100.0 * r.in_view_fraction,
                    r.mean_distance_followed_m,
                    100.0 * r.done_rate,
                    100.0 * r.passed_end_rate,
                    100.0 * r.lost_rate,
                    r.mean_return
                );
                for l in &r.by_look {
                    println!(
                        "  {} {}: {} episodes, pipe in view {:.1}%, pipe end reached {:.0}%, lost {:.0}%",
                        l.kind,
                        l.name,
                        l.episodes,
                        100.0 * l.in_view_fraction,
                        100.0 * l.done_rate,
                        100.0 * l.lost_rate
                    );
                }
            }
        }
    }
}

fn print_obstacle_summary(r: &ObstacleReport) {
    println!(
        "{} on {}: {} episodes from seed {}: success {:.1}%, collisions {:.1}%, timeouts {:.1}%, mean time to finish {}, mean waypoints reached {:.2}, mean return {:.1}",
        r.model,
        r.scenario,
        r.episodes,
        r.first_seed,
        100.0 * r.success_rate,
        100.0 * r.collision_rate,
        100.0 * r.timeout_rate,
        r.mean_time_to_finish_s
            .map_or("-".into(), |t| format!("{t:.1} s")),
        r.mean_waypoints_reached,
        r.mean_return
    );
    if let (Some(worst), Some(median)) = (r.worst_reckoning_error_m, r.median_reckoning_error_m) {
        println!(
            "dead reckoning off by at most {worst:.3} m over the episodes (median episode's worst {median:.3} m)"
        );
    }
}

fn eval(args: &clap::ArgMatches) -> Result<()> {
    let sight = match args.get_one::<String>("pilot-sight").map(String::as_str) {
        None => None,
        Some("sonar") => Some(Sight::Sonar),
        Some("echoes") => Some(Sight::Echoes),
        Some("onboard") => Some(Sight::Onboard),
        Some(m) => match m.parse::<f64>() {
            Ok(m) if m.is_finite() && m > 0.0 => Some(Sight::Within(m)),
            _ => bail!("--pilot-sight {m}: a distance above 0 m, 'sonar', 'echoes' or 'onboard'"),
        },
    };
    let flyer = match (args.get_one::<PathBuf>("model"), sight) {
        (Some(_), Some(_)) => bail!("--pilot-sight is for --map-pilot, not a model"),
        (Some(model), None) => Flyer::Model(model),
        (None, sight) => Flyer::MapPilot(sight.unwrap_or(Sight::Map)),
    };
    let scenario_path = args.get_one::<PathBuf>("scenario").expect("required");
    let mut scenario = auv_sim::Scenario::load(scenario_path)?;
    if let Some(&f) = args.get_one::<f64>("perturb-vehicle") {
        let r = auv_sim::perturb::VehicleRandomization {
            added_mass_fraction: f,
            damping_fraction: f,
            thrust_fraction: f,
            time_constant_fraction: f,
        };
        r.validate()
            .map_err(|e| anyhow::anyhow!("--perturb-vehicle {f}: {e}"))?;
        scenario.spec.vehicle_randomization = r;
    }
    match args.get_one::<String>("navigation").map(String::as_str) {
        Some("vehicle") => scenario.spec.navigation_noise = NavigationNoise::Vehicle,
        Some(_) => scenario.spec.navigation_noise = NavigationNoise::Ideal,
        None => {}
    }
    if let Some(j) = args.get_many::<f64>("start-jitter") {
        let j: Vec<f64> = j.copied().collect();
        if !j.iter().all(|v| v.is_finite() && *v >= 0.0) {
            bail!("--start-jitter {j:?}: two finite values of at least 0 (m, rad)");
        }
        scenario.spec.start.position_jitter_m = j[0];
        scenario.spec.start.heading_jitter_rad = j[1];
    }
    let task = match (args.get_one::<String>("task").map(String::as_str), flyer) {
        (Some("pipeline"), _) => Task::Pipeline,
        (Some(_), _) | (None, Flyer::MapPilot(_)) => Task::Obstacle,
        (None, Flyer::Model(model)) => auv_policy::Model::load(model)?.meta().task,
    };
    let looks: Vec<&String> = args
        .get_many::<String>("appearance")
        .into_iter()
        .flatten()
        .collect();
    if !looks.is_empty() && task != Task::Pipeline {
        bail!("--appearance is for pipeline models (the camera's look)");
    }
    for set in looks {
        auv_sensors::camera::Appearance::set_in_mapping(&mut scenario.spec.appearance, set)
            .map_err(|e| anyhow::anyhow!("--appearance {set}: {e}"))?;
    }
    let rewards = match args.get_one::<PathBuf>("config") {
        Some(p) => {
            let c = TrainConfig::load(p)?;
            (c.reward.clone(), c.pipeline_setup())
        }
        None => Default::default(),
    };
    let seed = args
        .get_one::<u64>("seed")
        .copied()
        .unwrap_or(EVAL_SEED_FLOOR);
    let episodes = *args.get_one::<usize>("episodes").expect("default");
    if episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let draw = args.get_one::<PathBuf>("draw-failures");
    if draw.is_some() && task != Task::Obstacle {
        bail!("--draw-failures is for obstacle models (the track over the maze)");
    }
    let report = Report::of(flyer, task, &scenario, &rewards, episodes, seed)?;
    if args.get_flag("json") {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{}", report.json()?)?;
    } else {
        report.print_summary();
    }
    if let (Some(dir), Report::Obstacle(r)) = (draw, &report) {
        draw_failures(flyer, &scenario, &rewards.0, r, dir)?;
    }
    Ok(())
}

/// One PNG per episode of `report` that did not finish, into `dir`.
fn draw_failures(
    flyer: Flyer,
    scenario: &auv_sim::Scenario,
    reward: &ObstacleRewardParams,
    report: &ObstacleReport,
    dir: &Path,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("--draw-failures {}", dir.display()))?;
    for e in report.per_episode.iter().filter(|e| e.ending != "done") {
        let (rec, world) = obstacle_recording(flyer, scenario, reward, e.seed)?;
        let path = dir.join(format!("seed_{}_{}.png", e.seed, e.ending));
        let title = format!("{} seed {}", report.model_version, e.seed);
        let report = auv_report::figure::Report {
            title: &title,
            world: Some(&world),
            rec: &rec,
        };
        auv_report::output::write(&report, &path)?;
        eprintln!("drew {}", path.display());
    }
    Ok(())
}

fn main() -> Result<()> {
    let args = cli().get_matches();
    match args.subcommand() {
        Some(("train", a)) => train(a),
        Some(("eval", a)) => eval(a),
        Some(("bags", a)) => bags(a),
        Some(("export", a)) => export(a),
        _ => unreachable!("subcommand_required"),
    }
}
