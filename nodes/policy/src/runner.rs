//! One policy decision per observation, end to end: encode, normalise, run, decide;
//! with the episode state a policy keeps (the waypoint being tracked, the LSTM state)
//! and the model swap of a hot reload. What policy_node runs per message.

use crate::contract::{EncoderMeta, Task};
use crate::decision::{Decision, OutputError, Sampler};
use crate::encoder::{
    EncodeError, Guidance, Motion, ObstacleEncoder, PipelineEncoder, normalize_observation,
};
use crate::model::{Model, ModelError, Recurrent};
use crate::planner::Planner;
use crate::target::{Retarget, Target};
use auv_geometry::reckoning::Pose;
use auv_msgs::auv::EpisodeEvent;
use auv_msgs::image::ImageView;
use auv_reward::CentreLine;
use thiserror::Error;

/// One step's inputs.
#[derive(Debug, Clone, Copy)]
pub enum Observation<'a> {
    Obstacle {
        /// The scan's stamp, ns (the planner's clock).
        stamp_ns: u64,
        ranges: &'a [f32],
        motion: Motion,
        /// The beacon fix in use (see [`crate::encoder::BeaconHold`]), for beacon models.
        beacon: Option<[f64; 2]>,
    },
    Pipeline {
        image: ImageView<'a>,
        motion: Motion,
    },
}

/// Why a step gave no decision (the caller then commands zero thrust).
#[derive(Debug, Error)]
pub enum StepError {
    #[error("{0}")]
    Encode(#[from] EncodeError),
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("{0}")]
    Output(#[from] OutputError),
    #[error("a {given} observation for a {model} model")]
    WrongTask {
        given: &'static str,
        model: &'static str,
    },
}

/// A model that cannot replace the running one.
#[derive(Debug, Error)]
#[error("new model {new} is not compatible with the running {old}: {why}")]
pub struct SwapError {
    pub old: String,
    pub new: String,
    pub why: String,
}

enum Encoder {
    /// With the onboard planner, for models that take its heading.
    Obstacle(ObstacleEncoder, Option<Box<Planner>>),
    Pipeline(Box<PipelineEncoder>),
}

impl Encoder {
    fn for_model(model: &Model) -> Encoder {
        match &model.meta().encoder {
            EncoderMeta::Obstacle(e) => Encoder::Obstacle(
                ObstacleEncoder::new(e.clone()),
                e.planner.as_ref().map(|p| Box::new(Planner::new(p))),
            ),
            EncoderMeta::Pipeline(e) => {
                Encoder::Pipeline(Box::new(PipelineEncoder::new(e.clone())))
            }
        }
    }

    fn planner(&mut self) -> Option<&mut Planner> {
        match self {
            Encoder::Obstacle(_, p) => p.as_deref_mut(),
            Encoder::Pipeline(_) => None,
        }
    }

    fn planner_ref(&self) -> Option<&Planner> {
        match self {
            Encoder::Obstacle(_, p) => p.as_deref(),
            Encoder::Pipeline(_) => None,
        }
    }
}

/// A decision and the normalised observation it was made from (sensor then motion),
/// for policy/step.
#[derive(Debug, Clone)]
pub struct Step {
    pub decision: Decision,
    pub observation: Vec<f32>,
}

/// The running policy.
pub struct Runner {
    model: Model,
    encoder: Encoder,
    sampler: Sampler,
    recurrent: Recurrent,
    target: Target,
    sensor: Vec<f32>,
    motion: Vec<f32>,
}

impl Runner {
    pub fn new(model: Model, sampler: Sampler) -> Runner {
        let encoder = Encoder::for_model(&model);
        let waypoints = match &encoder {
            Encoder::Obstacle(e, _) => e.waypoints(),
            Encoder::Pipeline(_) => 0,
        };
        Runner {
            encoder,
            recurrent: Recurrent::zeros(model.meta()),
            model,
            sampler,
            target: Target::new(waypoints),
            sensor: Vec::new(),
            motion: Vec::new(),
        }
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The waypoint whose one-hot code the obstacle observation carries.
    pub fn waypoint(&self) -> usize {
        self.target.waypoint()
    }

    /// The pipe's centre line in the last frame encoded, for pipeline models with the
    /// centre-line input.
    pub fn centre_line(&self) -> Option<&CentreLine> {
        match &self.encoder {
            Encoder::Pipeline(e) => e.centre_line(),
            Encoder::Obstacle(..) => None,
        }
    }

    /// The onboard planner's dead-reckoned pose at the last step (origin where the
    /// episode started), for models that take its heading.
    pub fn planner_pose(&self) -> Option<Pose> {
        self.encoder.planner_ref()?.pose()
    }

    /// The LSTM state that the next step starts from.
    pub fn recurrent(&self) -> &Recurrent {
        &self.recurrent
    }

    /// Applies an episode event (an `EpisodeEvent` kind and its waypoint index): a
    /// RESET starts a new episode (zero LSTM state, the planner afresh, tracking its
    /// waypoint); a WAYPOINT_REACHED tracks the next one (an index past the model's
    /// count makes the next step fail with that error) and the planner retargets.
    pub fn on_event(&mut self, kind: u8, index: u32) -> Option<Retarget> {
        let change = self.target.apply(kind, index)?;
        if change == Retarget::NewEpisode {
            self.recurrent = Recurrent::zeros(self.model.meta());
        }
        if let Some(p) = self.encoder.planner() {
            match change {
                Retarget::NewEpisode => p.reset(),
                Retarget::NextWaypoint => p.retarget(),
            }
        }
        Some(change)
    }

    /// A new episode tracking waypoint `target` (as a RESET event naming it).
    pub fn reset(&mut self, target: usize) {
        self.on_event(EpisodeEvent::RESET, target as u32);
    }

    /// Waypoint `index` was reached (as a WAYPOINT_REACHED event naming it).
    pub fn waypoint_reached(&mut self, index: usize) {
        self.on_event(EpisodeEvent::WAYPOINT_REACHED, index as u32);
    }

    /// Replaces the model by one for the same task and observation encoding; the LSTM
    /// state restarts from zero (it belongs to the old weights), the planner goes on
    /// (what it knows is of the world). Returns the old one.
    pub fn swap(&mut self, model: Model) -> Result<Model, SwapError> {
        let (old, new) = (self.model.meta(), model.meta());
        let why = if old.task != new.task {
            Some(format!("task {} vs {}", new.task.name(), old.task.name()))
        } else if old.encoder != new.encoder {
            Some(
                "its observation encoder (the contract's auv.encoder) is not the running model's"
                    .to_owned(),
            )
        } else {
            None
        };
        if let Some(why) = why {
            return Err(SwapError {
                old: self.model.id().to_owned(),
                new: model.id().to_owned(),
                why,
            });
        }
        self.recurrent = Recurrent::zeros(model.meta());
        Ok(std::mem::replace(&mut self.model, model))
    }

    /// A step the caller holds on (zero thrust, an input unusable) instead of
    /// deciding: a model with the planner input still steps its planner, since the
    /// vehicle moves while it holds; others do nothing.
    pub fn track(&mut self, observation: Observation) -> Result<(), StepError> {
        if let (
            Encoder::Obstacle(_, Some(p)),
            Observation::Obstacle {
                stamp_ns,
                ranges,
                motion,
                beacon,
            },
        ) = (&mut self.encoder, observation)
        {
            p.step(stamp_ns, &motion, ranges, beacon)?;
        }
        Ok(())
    }

    /// One decision. On an error the LSTM state is unchanged (it is only advanced by a
    /// successful step); the planner takes every step whose motion is finite, since
    /// the vehicle moved whether or not a decision came of it.
    pub fn step(&mut self, observation: Observation) -> Result<Step, StepError> {
        let task = self.model.meta().task;
        match (&mut self.encoder, observation) {
            (
                Encoder::Obstacle(e, planner),
                Observation::Obstacle {
                    stamp_ns,
                    ranges,
                    motion,
                    beacon,
                },
            ) => {
                let planner = match planner {
                    Some(p) => p.step(stamp_ns, &motion, ranges, beacon)?,
                    None => None,
                };
                let guidance = Guidance {
                    waypoint: self.target.waypoint(),
                    beacon,
                    planner,
                };
                e.encode(
                    ranges,
                    &motion,
                    guidance,
                    &mut self.sensor,
                    &mut self.motion,
                )?
            }
            (Encoder::Pipeline(e), Observation::Pipeline { image, motion }) => {
                e.encode(&image, &motion, &mut self.sensor, &mut self.motion)?
            }
            (_, o) => {
                return Err(StepError::WrongTask {
                    given: match o {
                        Observation::Obstacle { .. } => Task::Obstacle.name(),
                        Observation::Pipeline { .. } => Task::Pipeline.name(),
                    },
                    model: task.name(),
                });
            }
        }
        normalize_observation(
            &self.model.meta().normalization,
            &mut self.sensor,
            &mut self.motion,
        );
        let mut next = self.recurrent.clone();
        let out = self.model.run(&self.sensor, &self.motion, &mut next)?;
        let decision = self.sampler.decide(&out, &self.model.meta().action)?;
        if next.h.iter().chain(&next.c).any(|v| !v.is_finite()) {
            return Err(StepError::Output(OutputError {
                what: "h_out/c_out",
                values: next.h.clone(),
            }));
        }
        self.recurrent = next;
        let mut observation = self.sensor.clone();
        observation.extend_from_slice(&self.motion);
        Ok(Step {
            decision,
            observation,
        })
    }
}
