# Source this from any shell to get the built workspace without a ROS
# installation:  source tools/env.sh   (then: tools/ros2run PKG EXE ...)
_TVC_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_TVC_ROOT/tools/env-venv.sh"
if [ -f "$_TVC_ROOT/ros2_ws/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$_TVC_ROOT/ros2_ws/install/setup.bash"
else
  echo "tools/env.sh: the workspace is not built yet; run 'make setup'" >&2
fi
unset _TVC_ROOT
