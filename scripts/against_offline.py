"""Compare policies of one ccpp-bench run with the offline walk and a classical planner of another.

    python scripts/against_offline.py NEW/results.json OLD/results.json [--against warnsdorff-bt]

For every policy of NEW: its summary, its moves over offline's on the games of OLD that both
covered fully, and a game-by-game sign test against `--against` from OLD. Games are matched by
map id and start, so OLD must hold the same maps (the same specs and seeds). Prints a Markdown
table; where OLD has no offline rows, the ratio column is nan. Used when a new model is
measured without replaying offline and the classical planners.
"""

import argparse
import json
from pathlib import Path
import sys

from ccpp_learning.evaluation import ratio_to, sign_test, summarise
from ccpp_planner.policies.play import EpisodeResult


def results(path: Path, policy: str):
    document = json.loads(Path(path).read_text())
    return {(e['map_id'], tuple(e['start'])): EpisodeResult(
        **{**e, 'start': tuple(e['start']), 'path': [tuple(c) for c in e['path']]})
        for e in document['episodes'][policy]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('new', type=Path)
    parser.add_argument('old', type=Path)
    parser.add_argument('--against', default='warnsdorff-bt')
    args = parser.parse_args()
    new = json.loads(args.new.read_text())
    old = json.loads(args.old.read_text())['episodes']
    offline = results(args.old, 'offline') if 'offline' in old else {}
    against = results(args.old, args.against)
    print('| policy | family | games | coverage % | fully covered % | moves / (reachable − 1) '
          f'at full | moves ÷ offline | against {args.against}: better / worse / level (p) |')
    print('|---|---|---|---|---|---|---|---|')
    for name in new['episodes']:
        mine = results(args.new, name)
        keys = [k for k in mine if k in against and (not offline or k in offline)]
        if not keys:
            continue
        family = keys[0][0].rsplit('-', 2)[0]
        ours = [mine[k] for k in keys]
        s = summarise(ours)
        ratio = (ratio_to(ours, [offline[k] for k in keys]) if offline
                 else {'ratio': float('nan')})  # OLD without offline: the column is nan
        test = sign_test(ours, [against[k] for k in keys])
        print(f'| {name} | {family} | {len(keys)} | {100 * s["coverage_mean"]:.1f} | '
              f'{100 * s["full_coverage_fraction"]:.1f} | {s["moves_per_cell_at_full"]:.4f} | '
              f'{ratio["ratio"]:.4f} | {test["better"]} / {test["worse"]} / {test["ties"]} '
              f'({test["p_value"]:.3g}) |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
