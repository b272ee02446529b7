# Reward of one control step and the named terms it is the sum of.
# header.stamp is the stamp of the sim state the reward was computed from.
std_msgs/Header header

# Sum of all terms (dimensionless).
float64 total

# The shaped terms, in the order the reward function computed them.
RewardTerm[] terms
