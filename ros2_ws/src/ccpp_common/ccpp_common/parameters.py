"""Parameters documented once: a dataclass field per parameter, with its meaning, unit and range.

The dataclass is the single source. `ccpp_common.ros_parameters` declares its fields on a node
(descriptors, ranges, read-only flags) and applies run-time changes; `yaml_defaults` and
`markdown_table` write the YAML defaults and docs/parameters.md from it (ccpp-parameters), and a
test fails when the files in the tree disagree with the dataclasses. ROS-free on purpose: the
perception pipeline and the planner's runtime describe their settings with it too.
"""

from dataclasses import Field, field, fields, MISSING
from typing import Any, Dict, Iterator, List, Optional

import yaml


def parameter(default: Any, description: str, low: Optional[float] = None,
              high: Optional[float] = None, step: Optional[float] = None,
              read_only: bool = False) -> Any:
    """Describe one node parameter: its default, meaning (with units), range and mutability.

    `read_only`: the node reads it once at start-up (topics, frames, sizes); `ros2 param set`
    is refused. Every other parameter is applied when it changes at run time.
    """
    return field(default=default, metadata={
        'description': description, 'low': low, 'high': high, 'step': step,
        'read_only': read_only})


def parameter_fields(parameters_type: type) -> Iterator[Field]:
    """Yield the fields of `parameters_type` that are node parameters (they have a description)."""
    for spec in fields(parameters_type):
        if 'description' in spec.metadata and spec.default is not MISSING:
            yield spec


def yaml_defaults(node_name: str, *parameter_types: type,
                  overrides: Optional[Dict[str, object]] = None, header: bool = True) -> str:
    """Return the `config/<node>.yaml` text of `parameter_types`: defaults with their meaning.

    The section is keyed `/**/<node>`, so that the file applies to the node in any namespace.
    `overrides` replace defaults (the file then says which differ from the default).
    """
    overrides = overrides or {}
    unknown = set(overrides) - {spec.name for t in parameter_types for spec in parameter_fields(t)}
    if unknown:
        raise ValueError(f'{node_name}: no parameter {sorted(unknown)}')
    lines = (['# Generated from the parameter dataclasses (scripts/parameters.py): edit those.']
             if header else [])
    lines += [f'/**/{node_name}:', '  ros__parameters:']
    for parameters_type in parameter_types:
        for spec in parameter_fields(parameters_type):
            changed = spec.name in overrides
            value = yaml.safe_dump([overrides[spec.name] if changed else spec.default],
                                   default_flow_style=True).strip()[1:-1]
            note = ' (default ' + yaml.safe_dump([spec.default], default_flow_style=True).strip(
            )[1:-1] + ')' if changed else ''
            lines.append(f'    {spec.name}: {value}  # {spec.metadata["description"]}{note}')
    return '\n'.join(lines) + '\n'


def markdown_table(*parameter_types: type) -> str:
    """Return a Markdown table of `parameter_types`: name, default, range, run-time, meaning."""
    rows: List[str] = ['| parameter | default | range | set at run time | meaning |',
                       '|---|---|---|---|---|']
    for parameters_type in parameter_types:
        for spec in parameter_fields(parameters_type):
            meta = spec.metadata
            limits = ('' if meta.get('low') is None
                      else f'{meta["low"]:g} … {meta["high"]:g}')
            default = repr(spec.default) if isinstance(spec.default, str) else spec.default
            live = 'no (read-only)' if meta.get('read_only') else 'yes'
            rows.append(f'| `{spec.name}` | `{default}` | {limits} | {live} | '
                        f'{meta["description"]} |')
    return '\n'.join(rows) + '\n'
