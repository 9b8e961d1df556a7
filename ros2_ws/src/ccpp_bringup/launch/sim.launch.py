"""The closed loop of `make demo` under ros2 launch: sim_node, perception_node, planner_node.

    ros2 launch ccpp_bringup sim.launch.py
    ros2 launch ccpp_bringup sim.launch.py world:=/path/to/world.txt namespace:=sim

sim_node integrates cmd_vel on the bundled small garden, publishes odometry and renders
ZED-layout clouds; the planner starts covering at once (autostart). Open rviz/ccpp.rviz or the
Foxglove layout beside it (fixed frame odom).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    share = FindPackageShare('ccpp_bringup')
    params_file = LaunchConfiguration('params_file')
    namespace = LaunchConfiguration('namespace')
    use_sim_time = LaunchConfiguration('use_sim_time')
    profile = PathJoinSubstitution([share, 'dds', 'fastdds_profile.xml'])
    common = {'use_sim_time': use_sim_time}
    return LaunchDescription([
        DeclareLaunchArgument('params_file',
                              default_value=PathJoinSubstitution([share, 'config', 'sim.yaml']),
                              description='parameters of sim_node, perception_node, planner_node'),
        DeclareLaunchArgument('namespace', default_value='', description='namespace of the nodes'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='use /clock'),
        DeclareLaunchArgument('world', default_value=PathJoinSubstitution(
            [FindPackageShare('ccpp_sim'), 'worlds', 'small_garden.txt']),
            description='the simulated world (a text grid, ccpp_sim/worlds)'),
        DeclareLaunchArgument('cmd_vel', default_value='cmd_vel',
                              description='topic the velocity commands go to'),
        SetEnvironmentVariable('FASTDDS_DEFAULT_PROFILES_FILE', profile),
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', profile),
        Node(package='ccpp_sim', executable='sim_node', name='sim_node', namespace=namespace,
             output='screen',
             parameters=[params_file, common, {'world': LaunchConfiguration('world')}],
             remappings=[('cmd_vel', LaunchConfiguration('cmd_vel'))]),
        Node(package='ccpp_perception', executable='perception_node', name='perception_node',
             namespace=namespace, output='screen', parameters=[params_file, common]),
        Node(package='ccpp_planner', executable='planner_node', name='planner_node',
             namespace=namespace, output='screen', parameters=[params_file, common],
             remappings=[('cmd_vel', LaunchConfiguration('cmd_vel'))]),
    ])
