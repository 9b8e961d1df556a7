# Source this file (from bash) to use ccpp here: the venv, the ROS 2 wheels' ament prefix, the built
# workspace, and a Fast DDS profile with shared-memory segments big enough for HD720 clouds.
_ccpp_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export CCPP_ROOT=$_ccpp_root
export VIRTUAL_ENV=$_ccpp_root/.venv
export PATH=$VIRTUAL_ENV/bin:$PATH
# The venv root is an ament prefix; it must be known before the workspace's setup is sourced.
export AMENT_PREFIX_PATH=$VIRTUAL_ENV
export CMAKE_PREFIX_PATH=$VIRTUAL_ENV
export RMW_IMPLEMENTATION=${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}
export FASTRTPS_DEFAULT_PROFILES_FILE=${FASTRTPS_DEFAULT_PROFILES_FILE:-$_ccpp_root/ros2_ws/src/ccpp_bringup/dds/fastdds_profile.xml}
export FASTDDS_DEFAULT_PROFILES_FILE=$FASTRTPS_DEFAULT_PROFILES_FILE
if [ -f "$_ccpp_root/ros2_ws/install/setup.bash" ]; then
    # shellcheck disable=SC1091
    . "$_ccpp_root/ros2_ws/install/setup.bash"
fi
unset _ccpp_root
# Where `ros2 run PKG EXE` would look; here the executables are run by name.
for _ccpp_lib in "$CCPP_ROOT"/ros2_ws/install/*/lib/ccpp_*; do
    [ -d "$_ccpp_lib" ] && PATH=$_ccpp_lib:$PATH
done
unset _ccpp_lib
