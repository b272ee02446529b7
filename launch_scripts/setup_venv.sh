#!/usr/bin/env bash
# Creates (or updates) the Python venv the tests use: rclpy Jazzy on Fast DDS, the
# standard interfaces and the third-party bag readers, from tests/python/requirements.txt,
# and our own interface packages (auv_msgs, cola2_msgs) built into it with colcon
# (launch_scripts/build_overlay.sh).
# The venv lives outside the clone ($AUV_VENV, default ~/.cache/auv/venv) so repeated
# runs reuse it; it is rebuilt whenever the requirements change.
# Source it to get AUV_VENV exported, or run it to just install.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export AUV_VENV=${AUV_VENV:-$HOME/.cache/auv/venv}
req="$repo/tests/python/requirements.txt"
stamp="$AUV_VENV/.requirements.sha256"
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x "$AUV_VENV/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "setup_venv: installing test venv in $AUV_VENV" >&2
    python3 -m venv "$AUV_VENV"
    "$AUV_VENV/bin/pip" install --quiet --disable-pip-version-check -r "$req"
    echo "$want" > "$stamp"
fi
AUV_VENV=$AUV_VENV "$repo/launch_scripts/build_overlay.sh"
"$AUV_VENV/bin/python" -c 'import rclpy, mcap_ros2, rosbags, cv2, onnx, onnxruntime, auv_msgs.msg, cola2_msgs.msg' \
    || { echo "setup_venv: venv in $AUV_VENV is broken; delete it and rerun" >&2; exit 1; }
