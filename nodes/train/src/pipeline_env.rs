//! One pipeline-following environment in-process: the simulator, the camera renderer
//! with the episode's randomised look, the reward's Hough extraction and eq. 7, and
//! the policy's image encoder, each from its own crate, composed as the node graph
//! composes them (the frame is rendered at the pose the step ends in, seeded as
//! camera_publisher seeds it). An episode ends when the pipeline is lost (by the
//! [`LossRule`]), passes the pipe's end (or loses it within [`PIPE_END_MARGIN_M`] of
//! the end), or hits its time limit.

use crate::TrainConfig;
use crate::env::{EnvError, EpisodeStats, MotionInput, Obs, Seeds, Transition};
use crate::normalize::RunningStats;
use crate::rollout::ObsStats;
use auv_msgs::image::ImageView;
use auv_policy::contract::Stats;
use auv_policy::contract::{ActionMeta, PipelineEncoderMeta};
use auv_policy::decision::setpoints;
use auv_policy::encoder::{Motion, PipelineEncoder};
use auv_reward::extractor::{Extraction, Extractor, ExtractorParams};
use auv_reward::reward::pipeline::{PipelineReward, PipelineRewardParams};
use auv_sensors::camera::{Appearance, CameraConfig, ENCODING_RGB8, GroundTruth, Renderer};
use auv_sim::world::{PipeRelation, World};
use auv_sim::{Command, Ending, Scenario, Simulator, frames};
use auv_timing::dvl::DvlLost;

/// The model input the shipped pipeline policy uses: DQN's 84 x 84 grey frame.
pub const FRAME_PX: usize = 84;

/// A pipe lost this close to its end (along the centre line, m) ran out of view
/// rather than being lost: the camera looks 1-3 m ahead of the bow, so the last
/// metres leave the frame before the vehicle passes the end (the simulator's DONE).
pub const PIPE_END_MARGIN_M: f64 = 4.0;

/// The pipe relative to the vehicle after a step, from the world's geometry (what the
/// evaluation measures; the policy never sees it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipeTruth {
    pub relation: PipeRelation,
    /// Vehicle heading minus the pipe's direction, wrapped to [-pi, pi), rad.
    pub heading_error_rad: f64,
    /// Whether the pipe's axis is in the camera's view.
    pub in_view: bool,
}

/// What decides that the pipe is lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LossRule {
    /// The reward's extraction found no centre line in this many frames in a row
    /// (what training ends episodes on: by default the reward's `lost_frames`, when
    /// PIPELINE_LOST fires; longer leaves the policy time to find the pipe again).
    Unseen(u32),
    /// Never: the episode goes on to the pipe's end or the time limit, as girona_sim
    /// runs it (it does not end an episode on PIPELINE_LOST); what an evaluation
    /// measures the policy over.
    Never,
}

/// The pipeline-following environment.
pub struct PipelineEnv {
    sim: Simulator,
    renderer: Renderer,
    appearance: Appearance,
    extractor: Extractor,
    extraction: Extraction,
    reward: PipelineReward,
    encoder: PipelineEncoder,
    mapping: ActionMeta,
    seeds: Seeds,
    episodes: u64,
    /// The current frame, rgb8.
    frame: Vec<u8>,
    truth: GroundTruth,
    loss_rule: LossRule,
    ep_return: f64,
    ep_steps: u32,
    final_obs: Obs,
    navigation: MotionInput,
}

/// The camera of a scenario's vehicle and the scenario's look.
fn camera(scenario: &Scenario) -> Result<(CameraConfig, Appearance), EnvError> {
    let config = CameraConfig::from_sensors(&scenario.vehicle.sensors)?;
    let appearance = Appearance::from_mapping(&scenario.spec.appearance)?;
    Ok((config, appearance))
}

/// A rendered rgb8 frame as the reward and the encoder read it.
fn view<'a>(config: &CameraConfig, frame: &'a [u8]) -> ImageView<'a> {
    ImageView::new(
        ENCODING_RGB8,
        config.width,
        config.height,
        3 * config.width,
        frame,
    )
    .expect("the renderer's own frame")
}

/// How the pipeline task's reward is found: the centre-line extraction and eq. 7's
/// settings (reward_node's `extractor` and `pipeline` sections).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PipelineRewardSetup {
    pub extractor: ExtractorParams,
    pub reward: PipelineRewardParams,
}

/// The encoder of a pipeline model trained with the reward's extraction `params`:
/// the frame in its grey weights, and with `centre_line_input` the centre line that
/// extraction finds.
pub fn pipeline_encoder_meta(
    params: &ExtractorParams,
    centre_line_input: bool,
) -> PipelineEncoderMeta {
    PipelineEncoderMeta {
        width: FRAME_PX,
        height: FRAME_PX,
        grey_weights: params.grey_weights,
        centre_line: centre_line_input.then(|| params.clone()),
    }
}

/// A config's `ppo.envs` environments: environment i's episode k is seeded
/// `first + k * envs + i`.
pub fn vectorised(
    scenario: &Scenario,
    config: &TrainConfig,
    first: u64,
) -> Result<Vec<PipelineEnv>, EnvError> {
    let n = config.ppo.envs as u64;
    (0..n)
        .map(|i| {
            let mut env = PipelineEnv::new(
                scenario,
                config.pipeline_setup(),
                config.centre_line_input,
                config.action.clone(),
                Seeds {
                    first: first + i,
                    stride: n,
                },
            )?;
            if let Some(frames) = config.end_after_unseen_frames {
                env.set_loss_rule(LossRule::Unseen(frames));
            }
            Ok(env)
        })
        .collect()
}

/// The observation statistics of a pipeline model with this encoder: frames pass
/// through as the encoder scales them ([0, 1]); u, v, r are normalised, the heading's
/// cos and sin and the centre line's inputs (each within [-1, 1]) pass through.
pub fn obs_stats(encoder: &PipelineEncoderMeta, clip: f32) -> ObsStats {
    ObsStats {
        sensor: RunningStats::frozen(&Stats {
            mean: vec![0.0],
            std: vec![1.0],
        }),
        motion: RunningStats::fixed_from(encoder.motion_len(), 3),
        clip,
        observed: None,
    }
}

impl PipelineEnv {
    /// An environment whose reward is found by `setup`, observed as a model of
    /// [`pipeline_encoder_meta`] sees it (with `centre_line_input`, the reward's own
    /// centre line of each frame).
    pub fn new(
        scenario: &Scenario,
        setup: PipelineRewardSetup,
        centre_line_input: bool,
        mapping: ActionMeta,
        seeds: Seeds,
    ) -> Result<PipelineEnv, EnvError> {
        let first = seeds.episode(0);
        let (sim, _) = Simulator::new(scenario.clone(), first)?;
        if !matches!(sim.world(), World::Pipeline(_)) {
            return Err(EnvError::NotAPipeline(scenario.spec.name.clone()));
        }
        let (config, appearance) = camera(scenario)?;
        let renderer = Renderer::new(&config, &appearance.for_episode(first))?;
        let PipelineRewardSetup {
            extractor: params,
            reward,
        } = setup;
        let encoder = PipelineEncoder::new(pipeline_encoder_meta(&params, centre_line_input));
        let loss_rule = LossRule::Unseen(reward.lost_frames);
        let mut env = PipelineEnv {
            sim,
            renderer,
            appearance,
            extractor: Extractor::new(params).map_err(|e| EnvError::Extractor(e.to_string()))?,
            extraction: Extraction::default(),
            reward: PipelineReward::new(reward).map_err(|e| EnvError::Extractor(e.to_string()))?,
            encoder,
            mapping,
            seeds,
            episodes: 0,
            frame: Vec::new(),
            truth: GroundTruth::NOT_VISIBLE,
            loss_rule,
            ep_return: 0.0,
            ep_steps: 0,
            final_obs: Obs::default(),
            navigation: MotionInput::default(),
        };
        env.render();
        Ok(env)
    }

    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// Decides that the pipe is lost by this rule from now on (default
    /// [`LossRule::Unseen`] the reward's `lost_frames`).
    pub fn set_loss_rule(&mut self, rule: LossRule) {
        self.loss_rule = rule;
    }

    /// The current camera frame.
    pub fn image(&self) -> ImageView<'_> {
        view(self.renderer.config(), &self.frame)
    }

    /// The current body velocities and heading, as dvl/twist and imu/data give them.
    pub fn motion(&self) -> Motion {
        self.navigation.motion()
    }

    /// Whether the DVL velocity is lost at this step (the step flies on zero thrust).
    pub fn dvl_lost(&self) -> Option<&DvlLost> {
        self.navigation.lost()
    }

    /// Where the pipe is, from the world's geometry.
    pub fn truth(&self) -> PipeTruth {
        let World::Pipeline(field) = self.sim.world() else {
            unreachable!("checked at construction");
        };
        let p = self.sim.position_enu();
        let relation = field.relate([p.x, p.y]);
        let yaw = frames::yaw_of(&self.sim.attitude_enu());
        let d = yaw - relation.direction_rad;
        let heading_error_rad =
            (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        PipeTruth {
            relation,
            heading_error_rad,
            in_view: self.truth.visible,
        }
    }

    /// The current observation, encoded.
    pub fn observe(&mut self, obs: &mut Obs) -> Result<(), EnvError> {
        let image = view(self.renderer.config(), &self.frame);
        let motion = self.motion();
        self.encoder.encode_extracted(
            &image,
            &motion,
            Some(&self.extraction.centre),
            &mut obs.sensor,
            &mut obs.motion,
        )?;
        Ok(())
    }

    /// The observation the last finished episode ended in.
    pub fn final_obs(&self) -> &Obs {
        &self.final_obs
    }

    /// Maps `action` through the model's thruster mapping and steps one control period.
    pub fn step_action(&mut self, action: &[f32]) -> Result<Transition, EnvError> {
        let s = setpoints(&self.mapping, action);
        self.step(&s)
    }

    /// Steps one control period with these thruster setpoints; resets when the
    /// episode ends.
    pub fn step(&mut self, setpoints: &[f64]) -> Result<Transition, EnvError> {
        let setpoints = self.navigation.setpoints(setpoints);
        self.sim.step(Command::Setpoints(&setpoints))?;
        self.render();
        let (w, h) = (self.extraction.width, self.extraction.height);
        let outcome = self
            .reward
            .step(&self.extraction.centre, w, h, self.motion().surge_m_s)?;
        let r = outcome.terms.total;
        self.ep_return += r;
        self.ep_steps += 1;
        let lost = self.loss_rule == LossRule::Unseen(self.reward.unseen_frames());
        let ending = if lost {
            let World::Pipeline(field) = self.sim.world() else {
                unreachable!("checked at construction");
            };
            let at_end = self.truth().relation.along_m >= field.length_m() - PIPE_END_MARGIN_M;
            Some(if at_end {
                Ending::Done
            } else {
                Ending::PipelineLost
            })
        } else {
            self.sim.episode().ended
        };
        let Some(ending) = ending else {
            return Ok(Transition::going_on(r));
        };
        let mut final_obs = std::mem::take(&mut self.final_obs);
        self.observe(&mut final_obs)?;
        self.final_obs = final_obs;
        let stats = EpisodeStats::of(&self.sim, ending, self.ep_steps, self.ep_return, 0);
        self.reset()?;
        Ok(Transition::ended(r, stats))
    }

    /// Jumps to this environment's episode `k` (a resumed run goes on past the seeds
    /// it has used).
    pub fn start_at_episode(&mut self, k: u64) -> Result<(), EnvError> {
        self.episodes = k.saturating_sub(1);
        self.reset()
    }

    /// Starts this environment's next episode, with its own look of the water.
    pub fn reset(&mut self) -> Result<(), EnvError> {
        self.episodes += 1;
        let seed = self.seeds.episode(self.episodes);
        self.sim.reset(seed)?;
        self.renderer
            .set_appearance(&self.appearance.for_episode(seed))?;
        self.reward.reset();
        self.navigation.reset();
        self.ep_return = 0.0;
        self.ep_steps = 0;
        self.render();
        Ok(())
    }

    /// Reads the navigation sensors, renders the frame at the current pose, seeded as
    /// camera_publisher seeds it, and finds its centre line.
    fn render(&mut self) {
        self.navigation.measure(&self.sim);
        let World::Pipeline(field) = self.sim.world() else {
            unreachable!("checked at construction");
        };
        let seed = self.sim.episode().seed;
        let frame_seed = self.sim.time_ns() ^ seed.rotate_left(32);
        self.truth = self.renderer.render(
            field,
            self.sim.position_enu(),
            self.sim.attitude_enu(),
            frame_seed,
            &mut self.frame,
        );
        let image = view(self.renderer.config(), &self.frame);
        self.extractor.extract(&image, &mut self.extraction);
    }
}
