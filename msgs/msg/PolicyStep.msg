# One decision of the policy node, recorded for offline training.
# header.stamp is the stamp of the observation the decision was made from.
std_msgs/Header header

# Encoded (normalised) observation the model was fed, flattened.
float32[] observation

# Action in the model's output space, before mapping to thruster setpoints.
float32[] action

# Log-probability of the action under the policy (0 in deterministic mode).
float32 log_prob

# Critic's value estimate of the observation.
float32 value

# Identifier of the model that decided (e.g. file name plus version metadata).
string model_id
