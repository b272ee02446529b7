# The learner's answer to a WorkerHello (train/assignments, reliable, transient local):
# the episode seeds that worker run may use, first_seed .. first_seed + seed_count - 1.
# No two assignments of a learner overlap, and none reaches the evaluation seeds.
string worker
uint64 nonce
uint64 first_seed
uint64 seed_count
