"""Bring ccpp up on a robot: perception_node and planner_node, optionally the ZED wrapper.

    ros2 launch ccpp_bringup robot.launch.py
    ros2 launch ccpp_bringup robot.launch.py namespace:=mower cmd_vel:=/diff_drive/cmd_vel
    ros2 launch ccpp_bringup robot.launch.py zed:=true camera_model:=zed2i lifecycle_manager:=true

The robot's own stack publishes odom -> base_link (wheel odometry or an EKF) and its URDF the
base_link -> camera frames; the ZED wrapper is started with publish_tf:=false so that it does not
publish a second odom -> camera transform. With lifecycle_manager:=true, nav2's lifecycle manager
configures and activates both nodes (they wait unconfigured until then); otherwise each
activates itself. The Fast DDS profile that HD720 clouds need is set for every node started here.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    share = FindPackageShare('ccpp_bringup')
    params_file = LaunchConfiguration('params_file')
    namespace = LaunchConfiguration('namespace')
    use_sim_time = LaunchConfiguration('use_sim_time')
    cmd_vel = LaunchConfiguration('cmd_vel')
    managed = LaunchConfiguration('lifecycle_manager')
    # Each node activates itself unless the lifecycle manager drives it.
    common = {'use_sim_time': use_sim_time,
              'activate_on_start': PythonExpression(['not ', managed])}
    profile = PathJoinSubstitution([share, 'dds', 'fastdds_profile.xml'])
    return LaunchDescription([
        DeclareLaunchArgument('params_file',
                              default_value=PathJoinSubstitution([share, 'config', 'robot.yaml']),
                              description='parameters of perception_node and planner_node'),
        DeclareLaunchArgument('namespace', default_value='', description='namespace of the nodes'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='use /clock (a bag played with --clock, a simulator)'),
        DeclareLaunchArgument('cmd_vel', default_value='cmd_vel',
                              description='topic the velocity commands go to'),
        DeclareLaunchArgument('zed', default_value='false',
                              description="also start the ZED wrapper's zed_camera.launch.py"),
        DeclareLaunchArgument('camera_model', default_value='zed2i',
                              description='ZED camera model, with zed:=true'),
        DeclareLaunchArgument('lifecycle_manager', default_value='false',
                              description="let nav2's lifecycle_manager configure and activate "
                                          'the nodes'),
        SetEnvironmentVariable('FASTDDS_DEFAULT_PROFILES_FILE', profile),
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', profile),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution(
                [FindPackageShare('zed_wrapper'), 'launch', 'zed_camera.launch.py'])),
            launch_arguments={'camera_model': LaunchConfiguration('camera_model'),
                              'publish_tf': 'false', 'use_sim_time': use_sim_time}.items(),
            condition=IfCondition(LaunchConfiguration('zed'))),
        Node(package='ccpp_perception', executable='perception_node', name='perception_node',
             namespace=namespace, output='screen', parameters=[params_file, common]),
        Node(package='ccpp_planner', executable='planner_node', name='planner_node',
             namespace=namespace, output='screen', parameters=[params_file, common],
             remappings=[('cmd_vel', cmd_vel)]),
        Node(package='nav2_lifecycle_manager', executable='lifecycle_manager',
             name='lifecycle_manager_ccpp', namespace=namespace, output='screen',
             parameters=[{'use_sim_time': use_sim_time, 'autostart': True,
                          'node_names': ['perception_node', 'planner_node'],
                          'bond_timeout': 0.0}],  # ccpp's nodes hold no bond
             condition=IfCondition(managed)),
    ])
