#!/usr/bin/env bash
# Builds our ROS interface packages with colcon and the rosidl generators from the
# Python venv (PyPI wheels only, no apt ROS): auv_msgs (msgs/: EpisodeEvent, Reward,
# CenterLine, PolicyStep) and cola2_msgs (msgs/cola2_msgs/: NavSts, Setpoints, ...),
# so rclpy and every ROS 2 tool can read our topics; and, into the venv only (no
# wheel has it; a ROS installation does), tf2_msgs's TFMessage for /tf.
#
#   launch_scripts/build_overlay.sh [--install-base DIR]
#
# Without --install-base the packages go into the venv itself ($AUV_VENV, default
# ~/.cache/auv/venv; what the tests use: its python imports auv_msgs.msg and
# cola2_msgs.msg with no environment to set). With it they go to DIR as a colcon
# overlay for your own workspace; use it with
#
#   export AMENT_PREFIX_PATH=$AUV_VENV; source DIR/setup.bash
#
# (the venv is the underlay: it has no setup files of its own). Rebuilds only when
# the package sources change.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export AUV_VENV=${AUV_VENV:-$HOME/.cache/auv/venv}
install=$AUV_VENV
while [[ $# -gt 0 ]]; do
    case "$1" in
        --install-base) install=$(realpath -m "$2"); shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "build_overlay.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
[[ -x $AUV_VENV/bin/colcon ]] || {
    echo "build_overlay.sh: no colcon in $AUV_VENV; run launch_scripts/setup_venv.sh first" >&2
    exit 1
}
packages=(msgs msgs/cola2_msgs)
[[ $install == "$AUV_VENV" ]] && packages+=(msgs/ros/tf2_msgs)
sources() {
    (cd "$repo" && find msgs/package.xml msgs/CMakeLists.txt msgs/msg msgs/cola2_msgs msgs/ros/tf2_msgs \
        launch_scripts/pypi_ros_fixups.cmake -type f | sort | xargs sha256sum) | sha256sum | cut -d' ' -f1
}
want=$(sources)
stamp="$install/.auv_overlay.sha256"
if [[ "$(cat "$stamp" 2>/dev/null)" == "$want" ]]; then
    exit 0
fi
echo "build_overlay: building auv_msgs and cola2_msgs into $install" >&2
build=${AUV_OVERLAY_BUILD:-$HOME/.cache/auv/overlay-build}/$(echo -n "$install" | sha256sum | cut -c1-12)
mkdir -p "$build"
# The venv's bin first: its cmake and colcon, and the python that runs the generators.
# AMENT_PREFIX_PATH names the venv as the ROS prefix the generators are found in.
(cd "$build" && env -u PYTHONPATH -u LD_LIBRARY_PATH \
    PATH="$AUV_VENV/bin:$PATH" AMENT_PREFIX_PATH="$AUV_VENV" CMAKE_PREFIX_PATH="$AUV_VENV" \
    colcon --log-base "$build/log" build --merge-install \
        --paths "${packages[@]/#/$repo/}" \
        --build-base "$build/build" --install-base "$install" \
        --event-handlers console_direct- \
        --cmake-args -DCMAKE_PROJECT_INCLUDE="$repo/launch_scripts/pypi_ros_fixups.cmake" \
                     -DPython3_EXECUTABLE="$AUV_VENV/bin/python3" -DBUILD_TESTING=OFF) \
    > "$build/colcon.out" 2>&1 || {
    tail -40 "$build/colcon.out" >&2
    echo "build_overlay: colcon build failed; the whole log is $build/colcon.out" >&2
    exit 1
}
echo "$want" > "$stamp"
