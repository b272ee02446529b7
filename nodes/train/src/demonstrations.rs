//! Demonstrations flown in-process by the onboard pilot ([`crate::pilot`] with
//! [`Sight::Onboard`]: nothing from the simulator but the vehicle's own sensors), as
//! offline data for behaviour cloning: each step's observation encoded and normalised
//! for the model being trained, and the pilot's action. For a beacon model with the
//! planner input the pilot's choice is a function of what the model sees (its own
//! planner runs on the same inputs as the environment's), so cloning it is well posed.

use crate::config::TrainConfig;
use crate::env::{EnvError, Obs, ObstacleEnv, Seeds};
use crate::offline::{BagEpisode, OfflineData};
use crate::pilot::{self, MapPilot, Sight};
use auv_policy::contract::ModelMeta;
use auv_policy::encoder::normalize_observation;
use auv_sim::Scenario;
use rayon::prelude::*;

/// Why demonstrations could not be flown.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(
        "the pilot's actions (surge, yaw on the surge pair) are not the model's \
         mapping {0:?}: behaviour cloning needs the same actions"
    )]
    Mapping(String),
}

/// `episodes` pilot episodes seeded `first_seed`, `first_seed + 1`, ... in the
/// config's scenario, encoded for `model` (its normalisation is kept).
pub fn pilot_demonstrations(
    scenario: &Scenario,
    config: &TrainConfig,
    model: &ModelMeta,
    episodes: u64,
    first_seed: u64,
) -> Result<OfflineData, DemoError> {
    if model.action != pilot::action_meta() {
        return Err(DemoError::Mapping(format!("{:?}", model.action)));
    }
    let flown: Vec<OfflineData> = (0..episodes)
        .into_par_iter()
        .map(|k| episode(scenario, config, model, first_seed + k))
        .collect::<Result<_, _>>()?;
    let mut all = OfflineData {
        sensor_len: model.sensor_len(),
        motion_len: model.motion_len(),
        actions_len: model.actions(),
        ..Default::default()
    };
    for d in flown {
        all.append(d);
    }
    Ok(all)
}

/// One pilot episode.
fn episode(
    scenario: &Scenario,
    config: &TrainConfig,
    model: &ModelMeta,
    seed: u64,
) -> Result<OfflineData, DemoError> {
    let seeds = Seeds {
        first: seed,
        stride: 1,
    };
    let mut env = ObstacleEnv::new(
        scenario,
        config.reward.clone(),
        &config.strategies,
        pilot::action_meta(),
        seeds,
    )?;
    let mut pilot = MapPilot::new(Sight::Onboard, &env);
    pilot.reset(&env);
    let mut d = OfflineData {
        sensor_len: model.sensor_len(),
        motion_len: model.motion_len(),
        actions_len: model.actions(),
        ..Default::default()
    };
    let mut obs = Obs::default();
    let mut summary = BagEpisode {
        bag: format!("onboard pilot, seed {seed}"),
        ending: None,
        started_in_bag: true,
        steps: 0,
        return_: 0.0,
        waypoints_reached: 0,
    };
    loop {
        env.observe(&mut obs)?;
        normalize_observation(&model.normalization, &mut obs.sensor, &mut obs.motion);
        let action = pilot.action(&env).unwrap_or([0.0; 2]);
        let before = env.waypoint();
        let t = env.step_action(&action)?;
        d.sensor.extend_from_slice(&obs.sensor);
        d.motion.extend_from_slice(&obs.motion);
        d.actions.extend_from_slice(&action);
        d.log_probs.push(0.0);
        d.rewards.push(t.reward);
        summary.steps += 1;
        summary.return_ += f64::from(t.reward);
        if let Some(stats) = t.episode {
            summary.ending = Some(stats.ending);
            summary.waypoints_reached = stats.waypoints_reached;
            d.terminal.push(stats.ending != auv_sim::Ending::Timeout);
            d.truncated.push(stats.ending == auv_sim::Ending::Timeout);
            d.episodes.push(summary);
            d.model_ids.insert("onboard-pilot".into(), d.rewards.len());
            return Ok(d);
        }
        d.terminal.push(false);
        d.truncated.push(false);
        if env.waypoint() != before {
            pilot.retarget(&env);
        }
    }
}
