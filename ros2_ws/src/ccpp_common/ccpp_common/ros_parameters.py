"""Declare a node's parameters from one dataclass, and apply their changes at run time."""

from dataclasses import replace
from typing import Callable, Set, Type, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from ccpp_common.parameters import parameter_fields

P = TypeVar('P')


def descriptor_of(spec) -> ParameterDescriptor:
    """Return the ROS descriptor of one parameter field: description, range, read-only flag."""
    meta = spec.metadata
    descriptor = ParameterDescriptor(description=meta['description'],
                                     read_only=bool(meta.get('read_only', False)))
    if meta.get('low') is not None and not isinstance(spec.default, bool):
        if isinstance(spec.default, int):
            descriptor.integer_range = [IntegerRange(
                from_value=int(meta['low']), to_value=int(meta['high']),
                step=int(meta.get('step') or 1))]
        else:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(meta['low']), to_value=float(meta['high']),
                step=float(meta.get('step') or 0.0))]
    return descriptor


def declare_parameters(node, parameters_type: Type[P], **fixed) -> P:
    """Declare every parameter field of `parameters_type` on `node`; return the values in force.

    `fixed` gives fields that are not node parameters (a nested config the node builds itself).
    """
    values = dict(fixed)
    for spec in parameter_fields(parameters_type):
        node.declare_parameter(spec.name, spec.default, descriptor_of(spec))
        values[spec.name] = node.get_parameter(spec.name).value
    return parameters_type(**values)


def apply_parameter_changes(node, parameters_type: type, current: Callable[[], P],
                            apply: Callable[[P, Set[str]], None]) -> None:
    """Apply every accepted `ros2 param set` of a `parameters_type` field at run time.

    rclpy refuses read-only parameters and values out of range before this runs; after a change
    is accepted, `apply(new_values, changed_names)` puts it in force, so that a reported success
    always changes what the node does.
    """
    names = {spec.name for spec in parameter_fields(parameters_type)}

    def on_set(parameters) -> None:
        changed = {p.name: p.value for p in parameters if p.name in names}
        if changed:
            apply(replace(current(), **changed), set(changed))
    node.add_post_set_parameters_callback(on_set)
