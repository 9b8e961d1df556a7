"""Parameters are documented once, and a `ros2 param set` takes effect or is refused.

The YAML defaults and docs/parameters.md come from the dataclasses; no set is reported done and
then ignored.
"""

from dataclasses import fields
from pathlib import Path
import subprocess
import sys

from rclpy.parameter import Parameter
import yaml

from ccpp_common.parameters import parameter_fields
from ccpp_perception.lawn import LawnConfig
from ccpp_perception.parameters import PerceptionParameters
from ccpp_perception.perception_node import PerceptionNode
from ccpp_perception.pipeline import PipelineConfig
from ccpp_planner.parameters import PlannerParameters
from ccpp_planner.planner_node import PlannerNode

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'


def test_the_yaml_defaults_and_the_parameter_docs_are_generated_from_the_dataclasses():
    result = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'parameters.py'), '--check'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, f'run python scripts/parameters.py:\n{result.stdout}'


def test_every_yaml_default_is_the_dataclass_default():
    for node, package, types in (('planner_node', 'ccpp_planner', (PlannerParameters,)),
                                 ('perception_node', 'ccpp_perception',
                                  (PerceptionParameters, PipelineConfig, LawnConfig))):
        loaded = yaml.safe_load((SRC / package / 'config' / f'{node}.yaml').read_text())
        values = loaded[f'/**/{node}']['ros__parameters']
        expected = {spec.name: spec.default for t in types for spec in parameter_fields(t)}
        assert values == expected


def test_a_parameter_file_keyed_for_any_namespace_reaches_a_namespaced_node(ros, tmp_path):
    from ccpp_planner.planner_node import PlannerNode
    text = (SRC / 'ccpp_bringup' / 'config' / 'robot.yaml').read_text()
    assert '    budget: 150' in text
    (tmp_path / 'robot.yaml').write_text(text.replace('    budget: 150', '    budget: 77'))
    node = ros.add(PlannerNode(context=ros.context, namespace='mower', cli_args=[
        '--ros-args', '--params-file', str(tmp_path / 'robot.yaml')]))
    assert node.get_fully_qualified_name() == '/mower/planner_node'
    assert node.params.budget == 77 and node.get_parameter('budget').value == 77


def live_value(spec):
    """Return an in-range value that differs from the default of a parameter field."""
    meta, default = spec.metadata, spec.default
    if isinstance(default, bool):
        return not default
    if isinstance(default, int):
        return default + 1 if meta.get('high') is None or default < meta['high'] else default - 1
    if isinstance(default, float):
        new = default * 1.5 if default else 0.01
        return min(new, meta['high']) if meta.get('high') is not None else new
    return default + '_changed'


def test_planner_parameters_set_at_run_time_take_effect_and_read_only_ones_are_refused(ros):
    node = ros.add(PlannerNode(context=ros.context))
    for spec in parameter_fields(PlannerParameters):
        value = live_value(spec)
        result = node.set_parameters([Parameter(spec.name, value=value)])[0]
        if spec.metadata['read_only']:
            assert not result.successful, f'{spec.name} is read-only'
            assert getattr(node.params, spec.name) == spec.default
        else:
            assert result.successful, (spec.name, result.reason)
            assert getattr(node.params, spec.name) == value, f'{spec.name} not applied'
    assert node.run.limits.move_timeout == node.params.move_timeout
    assert node.run.controller.limits.max_linear == node.params.max_linear
    assert node.run.map.clear_after == node.params.clear_after
    assert node.run.counters.budget == node.params.budget
    assert node.poses.span == node.params.pose_history


def test_every_perception_and_sim_parameter_set_at_run_time_takes_effect_or_is_refused(ros):
    from ccpp_sim.parameters import SimParameters
    from ccpp_sim.sim_node import SimNode
    perception = ros.add(PerceptionNode(context=ros.context))
    sim = ros.add(SimNode(context=ros.context))
    for node, types, values in (
            (perception, (PerceptionParameters, PipelineConfig, LawnConfig),
             lambda: (perception.params, perception.pipeline.config, perception.lawn_config)),
            (sim, (SimParameters,), lambda: (sim.params,))):
        for spec in (spec for t in types for spec in parameter_fields(t)):
            value = live_value(spec)
            result = node.set_parameters([Parameter(spec.name, value=value)])[0]
            in_force = [getattr(v, spec.name) for v in values() if hasattr(v, spec.name)]
            if spec.metadata.get('read_only'):
                assert not result.successful and in_force == [spec.default], spec.name
            else:
                assert result.successful and in_force == [value], (spec.name, result.reason)


def test_perception_settings_set_at_run_time_rebuild_the_pipeline(ros):
    node = ros.add(PerceptionNode(context=ros.context))
    assert node.set_parameters([Parameter('voxel_size', value=0.08)])[0].successful
    assert node.pipeline.config.voxel_size == 0.08
    assert node.set_parameters([Parameter('camera_z', value=0.6)])[0].successful
    assert node.pipeline.config.mount.z == 0.6 and node.pipeline.config.voxel_size == 0.08
    assert not node.set_parameters([Parameter('cloud_topic', value='/other')])[0].successful
    assert {f.name for f in fields(PipelineConfig)} - {'mount'} <= set(node._parameters)
