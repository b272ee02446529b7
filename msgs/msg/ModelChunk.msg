# One piece of a model the learner publishes on train/model (reliable, transient local,
# so a worker or a policy_node that joins late still gets the current model). A model
# file is `count` chunks of one version, sent in index order; a reader reassembles them
# and checks the size and the SHA-256 before it uses the model.

# The learner's model version, from 1; later versions replace earlier ones.
uint64 version

# True on the last model of a run: workers stop once they have it.
bool run_finished

# Lowercase hex SHA-256 of the whole ONNX file (what sha256sum prints).
string sha256

# Bytes of the whole ONNX file.
uint64 size

# This chunk's place among the version's chunks, from 0.
uint32 index
uint32 count

uint8[] data
