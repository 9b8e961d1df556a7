"""ccpp-game: play the coverage game in a browser, and compare the plays with the planners.

    ccpp-game --maps thesis:20:7 --port 8765            serve http://127.0.0.1:8765/
    ccpp-game --results out/bench/results.json          ... with a benchmark open for replay
    ccpp-game report out/plays.jsonl --out out/game     the Table 4.2 analogue and the paths

The server listens on 127.0.0.1 only and opens no browser. Each finished game is appended to
the plays file (--plays, default out/plays.jsonl).
"""

import argparse
import json
from pathlib import Path
import sys
from typing import Dict, List, Optional, Sequence

import numpy as np

from ccpp_learning.game_web.session import (check_record, episode_of, GameError, PlayBook,
                                            read_plays, Replay)
from ccpp_planner.game.maps import Episode, load_scenarios, parse_map_spec

REPORT_POLICIES = 'dqn+safety,warnsdorff-bt,greedy'


def serve_arguments(argv: Sequence[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='ccpp-game', description=__doc__.split('\n')[0])
    parser.add_argument('--port', type=int, default=8765, help='port on 127.0.0.1 (default 8765)')
    parser.add_argument('--maps', action='append', default=[],
                        help='maps as ccpp-bench takes them: thesis:COUNT:SEED[:SIZE], '
                             'garden:..., field:..., rooms:... (default thesis:20:7)')
    parser.add_argument('--scenarios', type=Path, action='append', default=[],
                        help='YAML list of {map: map_server.yaml, start, budget}')
    parser.add_argument('--cell-size', type=float, default=0.5,
                        help='cell size in metres for map_server maps (default 0.5)')
    parser.add_argument('--radius', type=int, default=2, help='sensing radius (default 2: 5 x 5)')
    parser.add_argument('--plays', type=Path, default=Path('out/plays.jsonl'),
                        help='JSONL file each finished game is appended to')
    parser.add_argument('--player', default='human', help='name recorded with each game')
    parser.add_argument('--results', type=Path, help='a ccpp-bench results.json to replay')
    return parser.parse_args(argv)


def load_episodes(maps: Sequence[str], scenarios: Sequence[Path], cell_size: float
                  ) -> List[Episode]:
    """Return the episodes of the map specs and scenario files (ValueError on a bad one)."""
    episodes: List[Episode] = []
    for spec in maps:
        episodes.extend(parse_map_spec(spec))
    for scenario in scenarios:
        episodes.extend(load_scenarios(scenario, cell_size))
    return episodes


def serve(argv: Sequence[str]) -> int:
    args = serve_arguments(argv)
    try:
        episodes = load_episodes(args.maps or ['thesis:20:7'], args.scenarios, args.cell_size)
        book = PlayBook(episodes, args.plays, args.radius, args.player)
        replay = Replay(json.loads(args.results.read_text())) if args.results else None
    except (ValueError, OSError, KeyError, GameError) as error:
        print(f'ccpp-game: {error}', file=sys.stderr)
        return 2
    from ccpp_learning.game_web.server import create_app
    print(f'ccpp-game: http://127.0.0.1:{args.port}/ ({len(episodes)} maps; plays appended '
          f'to {args.plays})', flush=True)
    create_app(book, replay).run(host='127.0.0.1', port=args.port, threaded=True)
    return 0


def report_arguments(argv: Sequence[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='ccpp-game report',
                                     description='compare plays with planners on the same games')
    parser.add_argument('plays', type=Path, help='JSONL file written by ccpp-game')
    parser.add_argument('--policies', default=REPORT_POLICIES,
                        help=f'planners to play the same games (default {REPORT_POLICIES})')
    parser.add_argument('--radius', type=int, default=2, help='sensing radius (default 2)')
    parser.add_argument('--out', type=Path, default=Path('out/game-report'),
                        help='folder for report.md, report.json and paths.png')
    parser.add_argument('--figure-games', type=int, default=4,
                        help='games drawn side by side in paths.png (default 4)')
    return parser.parse_args(argv)


def player_summary(results: Sequence, times: Sequence[float]) -> Dict[str, float]:
    """Return the Table 4.2 figures of one player over its games."""
    return {'games': len(results),
            'coverage_mean': float(np.mean([r.coverage for r in results])),
            'moves_mean': float(np.mean([r.moves for r in results])),
            'revisits_mean': float(np.mean([r.revisits for r in results])),
            'bumps_mean': float(np.mean([r.bumps for r in results])),
            'time_s_mean': float(np.mean(times))}


def report(argv: Sequence[str]) -> int:
    args = report_arguments(argv)
    from ccpp_learning.bench import make_bench_policy, plot_trajectories
    from ccpp_planner.policies.play import EpisodeResult, play_episode
    try:
        records = [r for r in read_plays(args.plays) if r['ended'] != 'abandoned']
        if not records:
            raise ValueError(f'{args.plays}: no finished game')
        for record in records:
            check_record(record)
        names = [n.strip() for n in args.policies.split(',') if n.strip()]
        policies = {n: make_bench_policy(n, 0, {}) for n in names}
    except (ValueError, OSError, KeyError) as error:
        print(f'ccpp-game report: {error}', file=sys.stderr)
        return 2
    episodes = [episode_of(r) for r in records]
    players: Dict[str, List] = {}
    times: Dict[str, List[float]] = {}
    for record, episode in zip(records, episodes):
        players.setdefault(record['player'], []).append(EpisodeResult(
            map_id=record['map_id'], start=tuple(record['start']), budget=record['budget'],
            path=[tuple(c) for c in record['path']], moves=record['moves'],
            bumps=record['bumps'], covered=record['covered'], reachable=record['reachable'],
            revisits=record['revisits'], reward=0.0,
            seconds_per_step=record['time_s'] / max(record['moves'], 1)))
        times.setdefault(record['player'], []).append(record['time_s'])
    for name, policy in policies.items():
        results = [play_episode(policy, episode, args.radius) for episode in episodes]
        players[name] = results
        times[name] = [r.seconds_per_step * r.moves for r in results]
    summary = {name: player_summary(players[name], times[name]) for name in players}
    header = '| player | games | coverage % | moves | revisits | bumps | time s |'
    rows = [f'| {name} | {s["games"]} | {100 * s["coverage_mean"]:.1f} | {s["moves_mean"]:.1f} '
            f'| {s["revisits_mean"]:.1f} | {s["bumps_mean"]:.2f} | {s["time_s_mean"]:.2f} |'
            for name, s in summary.items()]
    table = '\n'.join([header, '|---|---|---|---|---|---|---|'] + rows)
    print(table)
    args.out.mkdir(parents=True, exist_ok=True)
    command = 'ccpp-game report ' + ' '.join(argv)
    (args.out / 'report.md').write_text(
        f'# ccpp-game report\n\n`{command}`\n\n{table}\n\n'
        "A planner's time is its thinking time; a person's runs from the first key to the last "
        'move.\n')
    (args.out / 'report.json').write_text(json.dumps(
        {'command': command, 'summary': summary,
         'games': [{'map_id': r['map_id'], 'start': r['start'], 'budget': r['budget']}
                   for r in records]}, indent=1))
    shown = slice(0, args.figure_games)
    plot_trajectories(args.out / 'paths.png', episodes[shown],
                      {name: results[shown] for name, results in players.items()})
    print(f'report in {args.out.resolve()}')
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Serve the game, or with `report` first, compare the plays; return the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ['report']:
        return report(argv[1:])
    return serve(argv)


if __name__ == '__main__':
    sys.exit(main())
