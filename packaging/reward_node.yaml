# reward_node on a COLA2 vehicle (/etc/auv/reward_node.yaml): the rewards recorded with
# each decision, for training from the vehicle's bags. The task comes from AUV_TASK.
/**/reward_node:
  ros__parameters:
    interface: cola2
