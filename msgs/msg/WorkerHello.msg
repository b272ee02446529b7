# A rollout_worker asking the learner for episode seeds (train/hello), once a second
# until a WorkerAssignment with its nonce arrives.
string worker

# Drawn at the worker's start: a restarted worker is a new run with new seeds.
uint64 nonce

# Environments the worker steps at once.
uint32 envs
