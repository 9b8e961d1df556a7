"""Declare a node's parameters from one dataclass: names, defaults, descriptions and ranges."""

from dataclasses import dataclass, field, fields
from typing import Any, Optional, Type, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

P = TypeVar('P')


def parameter(default: Any, description: str, low: Optional[float] = None,
              high: Optional[float] = None, step: Optional[float] = None) -> Any:
    """Describe one node parameter: its default, what it means (with units) and its range."""
    return field(default=default, metadata={
        'description': description, 'low': low, 'high': high, 'step': step})


def declare_parameters(node, parameters_type: Type[P]) -> P:
    """Declare every field of `parameters_type` on `node` and return the values in force."""
    values = {}
    for spec in fields(parameters_type):
        meta = spec.metadata
        descriptor = ParameterDescriptor(description=meta.get('description', ''))
        if meta.get('low') is not None:
            if isinstance(spec.default, bool):
                pass
            elif isinstance(spec.default, int):
                descriptor.integer_range = [IntegerRange(
                    from_value=int(meta['low']), to_value=int(meta['high']),
                    step=int(meta['step'] or 1))]
            else:
                descriptor.floating_point_range = [FloatingPointRange(
                    from_value=float(meta['low']), to_value=float(meta['high']),
                    step=float(meta['step'] or 0.0))]
        node.declare_parameter(spec.name, spec.default, descriptor)
        values[spec.name] = node.get_parameter(spec.name).value
    return parameters_type(**values)


__all__ = ['dataclass', 'declare_parameters', 'parameter']
