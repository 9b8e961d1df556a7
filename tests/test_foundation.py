"""The workspace builds, its interfaces travel over DDS, its executables behave as nodes."""

import ast
import os
from pathlib import Path
import signal
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

from ccpp_msgs.msg import CoverageStatus
import pytest
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from sensor_msgs.msg import PointCloud2

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'ros2_ws' / 'install'
HELPERS = Path(__file__).resolve().parent / 'helpers'


def test_coverage_status_travels_between_two_nodes_in_one_process(ros):
    talker, listener = ros.node('status_talker'), ros.node('status_listener')
    received = []
    listener.create_subscription(CoverageStatus, 'coverage_status', received.append,
                                 QoSProfile(depth=10))
    publisher = talker.create_publisher(CoverageStatus, 'coverage_status', QoSProfile(depth=10))
    sent = CoverageStatus(state=CoverageStatus.STATE_DONE, reason='complete',
                          coverage_ratio=1.0, covered_cells=84, known_free_cells=84,
                          reachable_known_cells=84, moves_made=90, revisits=6, budget_left=10)

    def heard() -> bool:
        publisher.publish(sent)
        return bool(received)

    assert ros.spin_until(heard, timeout=5.0)
    got = received[0]
    assert (got.state, got.reason, got.covered_cells, got.revisits, got.budget_left) == (
        CoverageStatus.STATE_DONE, 'complete', 84, 6, 10)
    assert got.coverage_ratio == pytest.approx(1.0)


def test_coverage_status_travels_between_two_processes(ros_multiprocess, processes):
    received = []
    listener = ros_multiprocess.node('status_listener')
    listener.create_subscription(CoverageStatus, 'coverage_status', received.append,
                                 QoSProfile(depth=10))
    processes.append(subprocess.Popen(
        [sys.executable, str(HELPERS / 'publish_until_heard.py'), 'status', 'coverage_status',
         '15']))
    assert ros_multiprocess.spin_until(lambda: bool(received), timeout=15.0)
    assert received[0].covered_cells == 42
    assert received[0].state == CoverageStatus.STATE_COVERING


@pytest.mark.parametrize('kind, width, height', [('cloud', 1280, 720), ('hd2k', 2208, 1242)],
                         ids=['HD720', 'HD2K'])
def test_a_zed_cloud_crosses_processes_on_best_effort_qos(ros_multiprocess, processes, kind,
                                                          width, height):
    received = []
    listener = ros_multiprocess.node('cloud_listener')
    listener.create_subscription(PointCloud2, 'big_cloud', received.append,
                                 qos_profile_sensor_data)
    processes.append(subprocess.Popen(
        [sys.executable, str(HELPERS / 'publish_until_heard.py'), kind, 'big_cloud', '20']))
    assert ros_multiprocess.spin_until(lambda: bool(received), timeout=20.0)
    cloud = received[0]
    assert len(cloud.data) == width * height * 16  # HD2K: 43.9 MB
    assert (cloud.width, cloud.height) == (width, height)


@pytest.mark.slow
@pytest.mark.parametrize('kind', ['cloud', 'hd2k', 'hd2k-reliable'],
                         ids=['HD720', 'HD2K', 'HD2K-reliable'])
def test_perception_node_in_its_own_process_turns_a_zed_cloud_into_a_grid(
        ros_multiprocess, processes, kind):
    from nav_msgs.msg import OccupancyGrid
    grids = []
    listener = ros_multiprocess.node('grid_listener')
    listener.create_subscription(OccupancyGrid, 'perception/occupancy_grid', grids.append, 10)
    node = INSTALL / 'ccpp_perception' / 'lib' / 'ccpp_perception' / 'perception_node'
    processes.append(subprocess.Popen([str(node)], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
    # The node subscribes once configured; on a cold numba cache its warm-up compiles every
    # loop first (tens of seconds on a loaded machine).
    topic = '/zed/zed_node/point_cloud/cloud_registered'
    assert ros_multiprocess.spin_until(lambda: listener.count_subscribers(topic) > 0, 180.0)
    processes.append(subprocess.Popen(
        [sys.executable, str(HELPERS / 'publish_until_heard.py'), kind,
         '/zed/zed_node/point_cloud/cloud_registered', '30']))
    assert ros_multiprocess.spin_until(lambda: bool(grids), timeout=40.0), (
        f'no grid from a {kind} cloud')


@pytest.mark.parametrize('package, executable', [
    ('ccpp_planner', 'planner_node'),
    ('ccpp_perception', 'perception_node'),
    ('ccpp_sim', 'sim_node'),
])
def test_installed_executable_starts_a_node_and_exits_cleanly_on_sigint(
        ros_multiprocess, processes, package, executable):
    path = INSTALL / package / 'lib' / package / executable
    assert path.is_file(), f'{path} is not installed'
    assert os.access(path, os.X_OK), f'{path} is not executable'
    process = subprocess.Popen([str(path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    processes.append(process)
    observer = ros_multiprocess.node('graph_observer')
    assert ros_multiprocess.spin_until(
        lambda: executable in observer.get_node_names(), timeout=15.0), \
        f'{executable} never appeared in the ROS graph'
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=10)
    assert process.returncode == 0, output.decode(errors='replace')
    assert b'Traceback' not in output, output.decode(errors='replace')


# Python imports of the packages and the rosdep key that provides each.
ROSDEP_KEYS = {
    'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces',
    'builtin_interfaces': 'builtin_interfaces',
    'std_msgs': 'std_msgs', 'sensor_msgs': 'sensor_msgs', 'nav_msgs': 'nav_msgs',
    'geometry_msgs': 'geometry_msgs', 'diagnostic_msgs': 'diagnostic_msgs',
    'ccpp_msgs': 'ccpp_msgs', 'ament_index_python': 'ament_index_python',
    'ccpp_perception': 'ccpp_perception', 'ccpp_planner': 'ccpp_planner',
    'ccpp_common': 'ccpp_common', 'ccpp_learning': 'ccpp_learning',
    'rosgraph_msgs': 'rosgraph_msgs', 'tf2_msgs': 'tf2_msgs', 'tf2_ros': 'tf2_ros',
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy',
    'yaml': 'python3-yaml', 'PIL': 'python3-pil', 'matplotlib': 'python3-matplotlib',
    'tqdm': 'python3-tqdm', 'torch': 'python3-torch-pip', 'gymnasium': 'python3-gymnasium-pip',
    'open3d': 'python3-open3d-pip', 'cv2': 'python3-opencv', 'rosbags': 'python3-rosbags-pip',
    'mcap': 'python3-mcap-pip', 'tensorboard': 'python3-tensorboard-pip',
    'numba': 'python3-numba-pip', 'elkai': 'python3-elkai-pip',
    'flask': 'python3-flask', 'ray': 'python3-ray-pip',
    'threadpoolctl': 'python3-threadpoolctl-pip',
}


# Keys rosdistro resolves on Ubuntu noble (ROS 2 Jazzy), read in ros/rosdistro's rosdep/python.yaml
# on 2026-12-15: each has an Ubuntu entry for every release, noble included.
ROSDISTRO_KEYS = {'python3-numpy', 'python3-scipy', 'python3-yaml', 'python3-pil',
                  'python3-matplotlib', 'python3-tqdm', 'python3-opencv', 'python3-flask',
                  'python3-pytest', 'python3-hypothesis', 'python3-open3d-pip',
                  'python3-msgpack'}
# ROS 2 Jazzy packages: rosdep resolves them from the distribution's index (ros-jazzy-*).
ROS_PACKAGE_KEYS = {'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'sensor_msgs',
                    'nav_msgs', 'geometry_msgs', 'diagnostic_msgs', 'rosgraph_msgs',
                    'ament_index_python', 'ament_cmake', 'rosidl_default_generators',
                    'rosidl_default_runtime', 'launch', 'launch_ros',
                    'nav2_lifecycle_manager', 'tf2_ros', 'tf2_msgs'}
CCPP_ROSDEP = ROOT / 'rosdep' / 'ccpp.yaml'


PACKAGES = ['ccpp_common', 'ccpp_planner', 'ccpp_learning', 'ccpp_perception', 'ccpp_sim',
            'ccpp_bringup']
# What runs on the robot; training, benchmarking, plotting and tool libraries stay out of it.
# elkai (LKH-3) is not among them: the known-tour planner solves its tours with it on the robot.
ROBOT_PACKAGES = ['ccpp_common', 'ccpp_planner', 'ccpp_perception']
TOOL_ONLY_KEYS = {'python3-matplotlib', 'python3-tqdm', 'python3-gymnasium-pip',
                  'python3-tensorboard-pip', 'python3-open3d-pip', 'python3-flask',
                  'python3-ray-pip'}


def runtime_imports(package: str) -> set:
    """Return the top-level modules a package imports at run time (its tools/ folder excluded).

    `torch.utils.tensorboard` counts as `tensorboard`: the import needs that package.
    """
    package_dir = ROOT / 'ros2_ws' / 'src' / package
    imported = set()
    for source in (package_dir / package).rglob('*.py'):
        if 'tools' in source.relative_to(package_dir / package).parts:
            continue  # tools (benchmarks, converters) declare their imports as test_depend
        for node in ast.walk(ast.parse(source.read_text())):
            if isinstance(node, ast.Import):
                imported |= {alias.name.split('.')[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                imported.add(node.module.split('.')[0])
                if node.module.startswith('torch.utils.tensorboard'):
                    imported.add('tensorboard')
    return imported


def declared(package: str, tags=('depend', 'exec_depend')) -> set:
    manifest = ElementTree.parse(ROOT / 'ros2_ws' / 'src' / package / 'package.xml').getroot()
    return {e.text for e in manifest if e.tag in tags}


def test_every_declared_key_resolves_on_jazzy_and_is_listed_in_the_docs():
    import yaml
    ours = yaml.safe_load(CCPP_ROSDEP.read_text())
    for key, rule in ours.items():
        assert rule['ubuntu']['pip']['packages'], f'{key}: no pip package for Ubuntu'
    assert not set(ours) & ROSDISTRO_KEYS, 'rosdep/ccpp.yaml shadows a rosdistro key'
    workspace = {p.name for p in (ROOT / 'ros2_ws' / 'src').iterdir()
                 if (p / 'package.xml').is_file()}
    documented = (ROOT / 'docs' / 'dependencies.md').read_text()
    tags = ('depend', 'exec_depend', 'build_depend', 'buildtool_depend', 'test_depend')
    for package in sorted(workspace):
        for key in declared(package, tags):
            assert key in ROSDISTRO_KEYS | ROS_PACKAGE_KEYS | workspace | set(ours), (
                f'{package}: rosdep key {key} resolves nowhere on Jazzy/noble')
            assert f'`{key}`' in documented, f'{key} ({package}) is not in docs/dependencies.md'


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_declares_every_runtime_import(package):
    stdlib = set(sys.stdlib_module_names) | {package, 'setuptools'}
    third_party = runtime_imports(package) - stdlib
    unknown = third_party - set(ROSDEP_KEYS)
    assert not unknown, f'no rosdep key known for imports {unknown}: add them to ROSDEP_KEYS'
    missing = {ROSDEP_KEYS[name] for name in third_party} - declared(package)
    assert not missing, f'{package}/package.xml lacks {missing}'


@pytest.mark.parametrize('package', ROBOT_PACKAGES)
def test_no_robot_package_needs_a_training_plotting_or_tool_library(package):
    assert not declared(package) & TOOL_ONLY_KEYS
    tool_modules = {'matplotlib', 'tqdm', 'gymnasium', 'tensorboard', 'open3d'}
    assert not runtime_imports(package) & tool_modules
    assert 'ccpp_learning' not in runtime_imports(package), 'the robot never imports learning'


def modules_loaded_by(imports: str) -> set:
    """Return the modules a fresh interpreter holds after `import <imports>`."""
    code = f'import sys, {imports}; print(" ".join(sorted(sys.modules)))'
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    return set(result.stdout.split())


def test_the_simulator_and_perception_nodes_start_without_torch():
    assert 'torch' not in modules_loaded_by('ccpp_sim.sim_node, ccpp_perception.perception_node')


def test_the_planner_never_imports_learning():
    loaded = modules_loaded_by('ccpp_planner.planner_node')
    assert not {m for m in loaded if m.startswith('ccpp_learning')}


def test_no_module_of_the_suite_imports_itself_back_through_others():
    modules = {}
    for package in PACKAGES:
        root = ROOT / 'ros2_ws' / 'src' / package
        for source in (root / package).rglob('*.py'):
            name = '.'.join(source.relative_to(root).with_suffix('').parts).removesuffix(
                '.__init__')
            imported = set()
            for node in ast.walk(ast.parse(source.read_text())):
                if isinstance(node, ast.ImportFrom) and node.level == 0 and (
                        node.module.startswith('ccpp_')):
                    imported.add(node.module)
                elif isinstance(node, ast.Import):
                    imported |= {a.name for a in node.names if a.name.startswith('ccpp_')}
            modules[name] = imported
    for start in modules:
        stack, seen = [start], set()
        while stack:
            for imported in modules.get(stack.pop(), ()):
                assert imported != start, f'import cycle through {start}'
                if imported not in seen:
                    seen.add(imported)
                    stack.append(imported)
