"""Write each node's YAML defaults and docs/parameters.md from its parameter dataclasses.

    python scripts/parameters.py           # rewrite the files
    python scripts/parameters.py --check   # exit 1 when a file differs from the dataclasses

The dataclasses are the one place a parameter is documented; tests/test_parameters.py fails
when the files in the tree disagree with them. Expects scripts/env.sh sourced.
"""

import argparse
from pathlib import Path
import sys
from typing import Dict

from ccpp_common.parameters import markdown_table, yaml_defaults
from ccpp_perception.parameters import PerceptionParameters
from ccpp_perception.pipeline import PipelineConfig
from ccpp_planner.parameters import PlannerParameters
from ccpp_sim.parameters import SimParameters

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'
NODES = (
    ('planner_node', 'ccpp_planner', (PlannerParameters,)),
    ('perception_node', 'ccpp_perception', (PerceptionParameters, PipelineConfig)),
    ('sim_node', 'ccpp_sim', (SimParameters,)),
)


def generated() -> Dict[Path, str]:
    """Return every generated file's path and the text it must hold."""
    files = {}
    doc = ['# Node parameters', '',
           'Generated from the parameter dataclasses by `python scripts/parameters.py`; the',
           'dataclasses are the one place a parameter is documented. A parameter marked',
           'read-only is read once at start-up and `ros2 param set` refuses it; every other',
           'parameter takes effect when it is set at run time.', '']
    for node, package, types in NODES:
        files[SRC / package / 'config' / f'{node}.yaml'] = yaml_defaults(node, *types)
        doc += [f'## {node} (`{package}`)', '',
                f'Defaults: `ros2_ws/src/{package}/config/{node}.yaml`.', '',
                markdown_table(*types)]
    files[ROOT / 'docs' / 'parameters.md'] = '\n'.join(doc)
    return files


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--check', action='store_true', help='compare, do not write')
    args = parser.parse_args()
    stale = []
    for path, text in generated().items():
        if path.is_file() and path.read_text() == text:
            continue
        stale.append(path)
        if not args.check:
            path.write_text(text)
    for path in stale:
        print(f'{"differs" if args.check else "wrote"}: {path.relative_to(ROOT)}')
    return 1 if args.check and stale else 0


if __name__ == '__main__':
    sys.exit(main())
