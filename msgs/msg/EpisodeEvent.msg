# A change in the state of an episode, from the simulator or the reward node.
uint8 RESET=0
uint8 WAYPOINT_REACHED=1
uint8 COLLISION=2
uint8 TIMEOUT=3
uint8 PIPELINE_LOST=4
uint8 DONE=5

# header.stamp is the sim time at which the event happened.
std_msgs/Header header

# One of the constants above.
uint8 kind

# For WAYPOINT_REACHED: index of the waypoint just reached; otherwise the index of
# the current target waypoint.
uint32 waypoint_index

# Counts episodes from 0 since the simulator started.
uint32 episode_id
