"""ccpp_bringup's launch files, parameter files and layouts name only what is installed.

`launch` is not installable here, so the launch files are compiled and read: every package,
executable, file, launch argument and parameter they refer to is checked against the installed
workspace, the parameter dataclasses and the ZED wrapper's own launch file.
"""

import ast
import json
from pathlib import Path
from xml.etree import ElementTree

import pytest
import yaml

from ccpp_perception.lawn import LawnConfig
from ccpp_perception.parameters import PerceptionParameters
from ccpp_perception.pipeline import PipelineConfig
from ccpp_planner.parameters import PlannerParameters
from ccpp_sim.parameters import SimParameters

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'
INSTALL = ROOT / 'ros2_ws' / 'install'
BRINGUP = SRC / 'ccpp_bringup'
LAUNCH_FILES = sorted((BRINGUP / 'launch').glob('*.launch.py'))
PARAMETERS = {'perception_node': (PerceptionParameters, PipelineConfig, LawnConfig),
              'planner_node': (PlannerParameters,), 'sim_node': (SimParameters,)}
# Not in this workspace. nav2's lifecycle manager (Jazzy) and, read in
# stereolabs/zed-ros2-wrapper's zed_wrapper/launch/zed_camera.launch.py, what that file declares.
EXTERNAL_EXECUTABLES = {('nav2_lifecycle_manager', 'lifecycle_manager')}
EXTERNAL_FILES = {('zed_wrapper', 'launch', 'zed_camera.launch.py')}
ZED_LAUNCH_ARGUMENTS = {'camera_name', 'camera_model', 'node_name', 'config_path',
                        'ffmpeg_config_path', 'serial_number', 'publish_urdf', 'publish_tf',
                        'publish_map_tf', 'publish_imu_tf', 'xacro_path',
                        'ros_params_override_path', 'svo_path', 'enable_gnss',
                        'gnss_antenna_offset', 'use_sim_time', 'sim_mode', 'sim_address',
                        'sim_port', 'stream_address', 'stream_port', 'custom_baseline'}
# What the suite publishes (docs/nodes.md), as RViz and Foxglove name it without a namespace.
SUITE_TOPICS = {'/zed/zed_node/point_cloud/cloud_registered', '/perception/occupancy_grid',
                '/perception/lawn_grid', '/coverage_map', '/coverage_path', '/coverage_status',
                '/odom', '/diagnostics'}


def declared_names(node: str) -> set:
    from ccpp_common.parameters import parameter_fields
    return {spec.name for t in PARAMETERS[node] for spec in parameter_fields(t)} | {
        'use_sim_time'}


def calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == name]


def keyword(call, name):
    return next((k.value for k in call.keywords if k.arg == name), None)


def share_paths(tree):
    """Yield (package, *parts) of every PathJoinSubstitution([FindPackageShare(p), ...])."""
    for call in calls(tree, 'PathJoinSubstitution'):
        items = call.args[0].elts
        head = items[0]
        if isinstance(head, ast.Call) and head.func.id == 'FindPackageShare':
            package = head.args[0].value
        elif isinstance(head, ast.Name) and head.id == 'share':
            package = 'ccpp_bringup'
        else:
            continue
        yield (package, *[item.value for item in items[1:]])


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_each_launch_file_compiles_and_starts_only_installed_executables(path):
    source = path.read_text()
    tree = ast.parse(source)
    compile(source, str(path), 'exec')
    assert 'def generate_launch_description' in source
    nodes = calls(tree, 'Node')
    assert nodes
    for node in nodes:
        package, executable = keyword(node, 'package').value, keyword(node, 'executable').value
        if (package, executable) in EXTERNAL_EXECUTABLES:
            continue
        installed = INSTALL / package / 'lib' / package / executable
        assert installed.is_file(), f'{path.name}: {package}/{executable} is not installed'
        name = keyword(node, 'name').value
        assert name == executable
        for parameters in keyword(node, 'parameters').elts:
            if isinstance(parameters, ast.Dict):
                keys = {k.value for k in parameters.keys}
                assert keys <= declared_names(name), f'{name}: {keys - declared_names(name)}'


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_each_file_a_launch_file_names_is_installed(path):
    tree = ast.parse(path.read_text())
    for package, *parts in share_paths(tree):
        if (package, *parts) in EXTERNAL_FILES:
            continue
        if not parts:
            continue
        file = INSTALL / package / 'share' / package / Path(*parts)
        assert file.exists(), f'{path.name}: {file} is not installed'
    for include in calls(tree, 'IncludeLaunchDescription'):
        arguments = keyword(include, 'launch_arguments').func.value
        assert {k.value for k in arguments.keys} <= ZED_LAUNCH_ARGUMENTS


def test_the_launch_files_take_the_arguments_a_robot_engineer_expects():
    expected = {'params_file', 'namespace', 'use_sim_time', 'cmd_vel'}
    for path in LAUNCH_FILES:
        tree = ast.parse(path.read_text())
        arguments = {c.args[0].value for c in calls(tree, 'DeclareLaunchArgument')}
        assert expected <= arguments, f'{path.name}: {expected - arguments}'
        assert 'FASTDDS_DEFAULT_PROFILES_FILE' in path.read_text()
    robot = ast.parse((BRINGUP / 'launch' / 'robot.launch.py').read_text())
    assert {'zed', 'camera_model', 'lifecycle_manager'} <= {
        c.args[0].value for c in calls(robot, 'DeclareLaunchArgument')}


@pytest.mark.parametrize('name', ['robot.yaml', 'sim.yaml'])
def test_parameter_files_are_keyed_for_any_namespace_and_name_only_declared_parameters(name):
    document = yaml.safe_load((BRINGUP / 'config' / name).read_text())
    assert document and all(key.startswith('/**/') for key in document)
    for key, section in document.items():
        node = key[len('/**/'):]
        names = set(section['ros__parameters'])
        assert names <= declared_names(node), f'{name} {node}: {names - declared_names(node)}'
    installed = INSTALL / 'ccpp_bringup' / 'share' / 'ccpp_bringup' / 'config' / name
    assert installed.read_text() == (BRINGUP / 'config' / name).read_text()


def test_rviz_and_foxglove_show_the_suite_s_own_topics():
    rviz = yaml.safe_load((BRINGUP / 'rviz' / 'ccpp.rviz').read_text())
    displays = rviz['Visualization Manager']['Displays']
    topics = {d['Topic']['Value'] for d in displays if 'Topic' in d}
    assert topics <= SUITE_TOPICS and len(topics) == 6
    assert rviz['Visualization Manager']['Global Options']['Fixed Frame'] == 'odom'
    layout = json.loads((BRINGUP / 'foxglove' / 'ccpp_layout.json').read_text())
    shown = set(layout['configById']['3D!ccpp']['topics'])
    assert shown <= SUITE_TOPICS and topics == shown


def test_the_bringup_manifest_declares_every_package_its_launch_files_use():
    manifest = ElementTree.parse(BRINGUP / 'package.xml').getroot()
    declared = {e.text for e in manifest if e.tag.endswith('depend')}
    used = {'launch', 'launch_ros'}
    for path in LAUNCH_FILES:
        tree = ast.parse(path.read_text())
        used |= {keyword(n, 'package').value for n in calls(tree, 'Node')}
        used |= {p for p, *_ in share_paths(tree)} - {'ccpp_bringup', 'zed_wrapper'}
    assert used <= declared, used - declared
    profile = INSTALL / 'ccpp_bringup' / 'share' / 'ccpp_bringup' / 'dds' / 'fastdds_profile.xml'
    assert '67108864' in profile.read_text()  # the 64 MB segment HD720 clouds need
