"""Plot moves per cell against area size, one line per planner, from ccpp-bench results.

    python -m ccpp_learning.scale_plot out/scale.png out/bench-thesis-1000 out/bench-garden-32 ...

Each results folder is one point per planner: x is the mean number of reachable cells of its
games, y the planner's moves per cell (moves / (reachable - 1)) over the games it covered fully.
A planner's points are joined within a family of maps (garden-32 and garden-64 are one family
at two sizes), not across families, whose difficulty differs; each family is named on the
figure. The points are also written as scale.json beside the figure.
"""

import json
from pathlib import Path
import sys
from typing import Dict, List, Optional, Sequence

import numpy as np


def scale_points(folders: Sequence[Path]) -> Dict[str, List[Dict]]:
    """Return, per planner, its (family, area, moves per cell, coverage) points."""
    points: Dict[str, List[Dict]] = {}
    for folder in folders:
        document = json.loads((Path(folder) / 'results.json').read_text())
        for name, episodes in document['episodes'].items():
            area = float(np.mean([e['reachable'] for e in episodes]))
            summary = document['summary'][name]
            points.setdefault(name, []).append({
                'family': Path(folder).name, 'area': area,
                'moves_per_cell': summary['moves_per_cell_at_full'],
                'coverage': summary['coverage_mean']})
    for series in points.values():
        series.sort(key=lambda p: p['area'])
    return points


def kind_of(family: str) -> str:
    """Return a results folder's map family without its size: bench-garden-32 -> garden."""
    name = family.replace('bench-', '')
    head, _, tail = name.rpartition('-')
    return head if tail.isdigit() and head else name


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write the figure and its points; return the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figure_path, folders = Path(args[0]), [Path(a) for a in args[1:]]
    points = scale_points(folders)
    figure, axis = plt.subplots(figsize=(9, 5.5))
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for index, (name, series) in enumerate(points.items()):
        full = [p for p in series if p['moves_per_cell'] == p['moves_per_cell']]  # not NaN
        colour = colours[index % len(colours)]
        for family in sorted({kind_of(p['family']) for p in full}):
            same = [p for p in full if kind_of(p['family']) == family]
            axis.plot([p['area'] for p in same], [p['moves_per_cell'] for p in same], 'o-',
                      color=colour, label=name if family == kind_of(full[0]['family']) else None)
    for folder in {p['family']: p['area'] for s in points.values() for p in s}.items():
        axis.annotate(folder[0].replace('bench-', ''), (folder[1], 1.0), rotation=90,
                      fontsize=7, color='gray', xytext=(2, 2), textcoords='offset points')
    axis.set_xscale('log')
    axis.set_xlabel('reachable cells (mean of the family)')
    axis.set_ylabel('moves per cell, fully covered games')
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure_path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(figure_path, dpi=110)
    figure_path.with_suffix('.json').write_text(json.dumps(points, indent=1))
    print(f'wrote {figure_path} and {figure_path.with_suffix(".json")}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
