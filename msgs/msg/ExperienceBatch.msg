# One rollout of a rollout_worker's environments, for the learner (train/experience).
# Rows are step-major: row k * envs + i is environment i's step k.
std_msgs/Header header

# The worker's node name, and a number it drew at start that tells its runs apart.
string worker
uint64 worker_nonce

# This worker run's batch number, from 0 (the learner drops repeats).
uint64 sequence

# The model version that chose every action of the batch.
uint64 model_version

uint32 envs
uint32 steps

# The normalised inputs the model was fed (rows of the model's sensor and motion
# input), the sampled actions, their log-probabilities and the critic's values.
float32[] sensor
float32[] motion
float32[] actions
float32[] log_probs
float32[] values

# Rewards, scaled as the training config scales them (ppo.norm_reward); the value to
# bootstrap from after each row (0 where an episode terminated); whether an episode
# ended at each row (terminated or truncated).
float32[] rewards
float32[] next_values
bool[] ended

# Episodes that ended in this batch: their seeds, endings (EpisodeEvent kinds DONE,
# COLLISION, TIMEOUT or PIPELINE_LOST), undiscounted returns, lengths in steps,
# waypoints reached and simulated durations [s].
uint64[] episode_seeds
uint8[] episode_endings
float64[] episode_returns
uint32[] episode_steps
uint32[] episode_waypoints
float64[] episode_time_s

# Moments of the raw (unnormalised) observations the batch saw, which the learner
# folds into the normalisation of its next model.
float64 observed_rows
float64[] sensor_mean
float64[] sensor_var
float64[] motion_mean
float64[] motion_var

# Mean reward per row before scaling.
float64 mean_reward
