"""ccpp-bench: play coverage policies on the same games and print the thesis' Table 4.3 analogue.

    ccpp-bench --policies random,spiral,boustrophedon,spiral-bt,boustrophedon-bt,greedy \
        --maps thesis:1000:7 --out out/bench

writes results.json (every episode with its full path), results.md (the table), trajectories.png
(example paths per policy, thesis Fig. 4.4) and coverage_vs_budget.png (thesis Fig. 4.2).
"""

import argparse
import json
import math
from pathlib import Path
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np
from tqdm import tqdm

from ccpp_learning.evaluation import ratio_to, sign_test, summarise
from ccpp_learning.fanout import FanOut
from ccpp_learning.game_web.session import map_rows, RESULTS_VERSION
from ccpp_planner.game.coverage_game import RewardConfig
from ccpp_planner.game.maps import Episode, load_scenarios, parse_map_spec
from ccpp_planner.policies.play import EpisodeResult, play_episode
from ccpp_planner.policies.registry import (CLASSICAL_POLICIES, LEARNED_POLICIES, make_policy,
                                            takes_model, takes_rule)

# The near-optimal walk on the true map (ccpp_learning.offline): every planner is measured
# against it.
REFERENCE = 'offline'


def make_bench_policy(name: str, seed: int, options: Dict):
    """Build policy `name`: a registered planner, or the benchmark's `offline` reference."""
    if name == REFERENCE:
        from ccpp_learning.offline import OfflineTour
        return OfflineTour(seed=seed, seconds=float(options.get('offline_seconds', 5.0)))
    return make_policy(name, seed=seed, **{k: v for k, v in options.items()
                                           if (k == 'model' and takes_model(name))
                                           or (k == 'rule' and takes_rule(name))})


def for_episode(policy, episode: Episode):
    """Return `policy` ready for `episode`: a privileged reference is handed the true map."""
    return policy.for_episode(episode) if getattr(policy, 'privileged', False) else policy


COLUMNS = [
    ('coverage %', lambda s: f'{100 * s["coverage_mean"]:.1f} ± {100 * s["coverage_std"]:.1f}'),
    ('revisit rate', lambda s: f'{s["revisit_rate"]:.3f}'),
    ('fully covered', lambda s: f'{100 * s["full_coverage_fraction"]:.1f} %'),
    ('moves / (reachable − 1) at full', lambda s: (
        '–' if math.isnan(s['moves_per_cell_at_full']) else f'{s["moves_per_cell_at_full"]:.3f}')),
    ('moves ÷ offline', lambda s: (
        '–' if math.isnan(s.get('offline_ratio', math.nan)) else f'{s["offline_ratio"]:.4f}')),
    ('bump rate', lambda s: f'{s["bump_rate"]:.3f}'),
    ('policy step µs', lambda s: f'{s["step_time_us"]:.0f}'),
]


def markdown_table(summary: Dict[str, Dict[str, float]]) -> str:
    """Render the per-policy summary as a Markdown table."""
    header = '| policy | ' + ' | '.join(name for name, _ in COLUMNS) + ' |'
    rule = '|' + '---|' * (len(COLUMNS) + 1)
    rows = [f'| {policy} | ' + ' | '.join(cell(s) for _, cell in COLUMNS) + ' |'
            for policy, s in summary.items()]
    return '\n'.join([header, rule] + rows)


def plot_trajectories(path: Path, episodes: Sequence[Episode],
                      results: Dict[str, List[EpisodeResult]]) -> None:
    """Draw example paths: one row per episode, one column per policy."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    policies = list(results)
    rows = len(episodes)
    figure, axes = plt.subplots(rows, len(policies), squeeze=False,
                                figsize=(2.6 * len(policies), 2.8 * rows))
    for row, episode in enumerate(episodes):
        for col, policy in enumerate(policies):
            result = results[policy][row]
            axis = axes[row][col]
            image = np.ones(episode.obstacles.shape + (3,))
            visited = np.zeros(episode.obstacles.shape, dtype=bool)
            for cell in result.path:
                visited[cell] = True
            image[visited] = (0.75, 0.92, 0.75)
            image[episode.obstacles] = (0.15, 0.15, 0.15)
            if episode.unknown is not None:
                image[episode.unknown] = (0.6, 0.6, 0.6)
            axis.imshow(image, interpolation='nearest')
            cells = np.array(result.path)
            axis.plot(cells[:, 1], cells[:, 0], '-', color='tab:blue', linewidth=1.0)
            axis.plot(cells[0, 1], cells[0, 0], 'o', color='tab:green', markersize=5)
            axis.plot(cells[-1, 1], cells[-1, 0], 's', color='tab:red', markersize=5)
            axis.set_xticks([])
            axis.set_yticks([])
            axis.set_title(f'{policy}\n{100 * result.coverage:.0f} % in {result.moves} moves',
                           fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_coverage_vs_budget(path: Path, budgets: Sequence[int],
                            curves: Dict[str, List[float]]) -> None:
    """Draw mean coverage against the movement budget, one line per policy."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figure, axis = plt.subplots(figsize=(6.4, 4.2))
    # tab20 in steps of two, then the lighter halves: distinct colours for up to 20 policies.
    colours = plt.get_cmap('tab20').colors
    for index, (policy, coverage) in enumerate(curves.items()):
        colour = colours[(2 * index) % 20 + (2 * index // 20) % 2]
        axis.plot(budgets, [100 * c for c in coverage], marker='osD^v<>'[index % 7],
                  color=colour, label=policy)
    axis.set_xlabel('movement budget (moves)')
    axis.set_ylabel('mean coverage of reachable cells (%)')
    axis.set_ylim(0, 101)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def compare_to_best_classical(names: Sequence[str], summary: Dict[str, Dict[str, float]],
                              results: Dict[str, List[EpisodeResult]]) -> List[Dict]:
    """Sign-test each learned policy against the best classical planner of this run.

    The best classical planner covers most on average, and on a tie needs fewest moves per cell.
    """
    classical = [n for n in names if n in CLASSICAL_POLICIES]
    if not classical:
        return []

    def rank(name: str):
        moves = summary[name]['moves_per_cell_at_full']
        return (-summary[name]['coverage_mean'], math.inf if math.isnan(moves) else moves)
    best = min(classical, key=rank)
    return [dict(policy=name, against=best, **sign_test(results[name], results[best]))
            for name in names if name in LEARNED_POLICIES]


def comparison_line(comparison: Dict) -> str:
    """Render one sign test as a sentence."""
    c = comparison
    return (f'{c["policy"]} against {c["against"]}, game by game: better in {c["better"]}, '
            f'worse in {c["worse"]}, level in {c["ties"]} (two-sided sign test p = '
            f'{c["p_value"]:.3g})')


def parse_arguments(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='ccpp-bench', description=__doc__.split('\n')[0])
    parser.add_argument('--policies', default=','.join(CLASSICAL_POLICIES),
                        help='comma-separated policy names (default: every classical planner)')
    parser.add_argument('--maps', action='append', default=[],
                        help='generated maps, KIND:COUNT:SEED[:SIZE] with KIND thesis, garden, '
                        'field, rooms or indoor; repeat the option for more than one family')
    parser.add_argument('--scenarios', type=Path, action='append', default=[],
                        help='YAML list of {map: map_server.yaml, start: [row, col], budget: B}')
    parser.add_argument('--cell-size', type=float, default=0.5,
                        help='cell size in metres for map_server maps (default 0.5)')
    parser.add_argument('--radius', type=int, default=2,
                        help='sensing radius in cells: a (2r+1)^2 window (default 2)')
    parser.add_argument('--rewards', type=Path, help='YAML with a rewards: mapping')
    parser.add_argument('--seed', type=int, default=0, help='seed of the stochastic policies')
    parser.add_argument('--out', type=Path, help='write results.json, results.md and PNGs here')
    parser.add_argument('--examples', type=int, default=3,
                        help='episodes drawn in trajectories.png (default 3; 0: no drawing)')
    parser.add_argument('--curve-budgets', default='20,40,60,80,100,120,150',
                        help='budgets of the coverage-vs-budget curve (empty: no curve)')
    parser.add_argument('--curve-maps', type=int, default=100,
                        help='episodes played at each curve budget (default 100)')
    parser.add_argument('--model', type=Path, help='TorchScript model for the dqn policies')
    parser.add_argument('--tie-rule', type=Path,
                        help="warnsdorff-learned's tie rule (ccpp-train-ties' rule.json)")
    parser.add_argument('--offline-seconds', type=float, default=5.0,
                        help="LKH-3's time limit per map for the offline reference (default 5)")
    parser.add_argument('--jobs', type=int, default=1,
                        help='processes that play episodes side by side (default 1; the '
                             'rollout planners take seconds a game). Deterministic policies give '
                             'the same paths with any split; random draws anew per share')
    parser.add_argument('--ray', metavar='auto|local|ADDRESS',
                        help='play the shares over Ray instead of the local process pool: '
                             "auto joins this machine's cluster, local starts one with --jobs "
                             'CPUs, or a cluster address')
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error('--jobs must be at least 1')
    return args


def play_chunk(name: str, seed: int, options: Dict, episodes: Sequence[Episode], radius: int,
               rewards: RewardConfig, budget: Optional[int] = None) -> List[EpisodeResult]:
    """Play `episodes` in order with a fresh policy `name` (one worker's share of the games)."""
    policy = make_bench_policy(name, seed, options)
    return [play_episode(for_episode(policy, episode), episode, radius, rewards, budget)
            for episode in episodes]


class Player:
    """Play a policy on a list of episodes, in this process or split over `jobs` processes.

    Each process builds its own policy: a policy's state is one game's, and TorchScript modules
    do not cross process boundaries. Results come back in episode order.
    """

    def __init__(self, jobs: int, seed: int, options: Dict, radius: int,
                 rewards: RewardConfig, ray: Optional[str] = None) -> None:
        self.jobs, self.seed, self.options = jobs, seed, options
        self.radius, self.rewards = radius, rewards
        self.fanout = FanOut(jobs, ray)

    def play(self, name: str, policy, episodes: Sequence[Episode],
             budget: Optional[int] = None, progress: Optional[tqdm] = None) -> List[EpisodeResult]:
        """Return the results of `policy` (called `name`) on `episodes`."""
        if not self.fanout.parallel:
            results = []
            for episode in episodes:
                results.append(play_episode(for_episode(policy, episode), episode, self.radius,
                                            self.rewards, budget))
                if progress is not None:
                    progress.update()
            return results
        options = self.options
        size = max(1, math.ceil(len(episodes) / (4 * self.jobs)))
        chunks = [episodes[i:i + size] for i in range(0, len(episodes), size)]
        getters = self.fanout.submit_all(play_chunk, [
            (name, self.seed, options, chunk, self.radius, self.rewards, budget)
            for chunk in chunks])
        results = []
        for get, chunk in zip(getters, chunks):
            results.extend(get())
            if progress is not None:
                progress.update(len(chunk))
        return results

    def close(self) -> None:
        self.fanout.close()


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the benchmark; return the process exit code."""
    args = parse_arguments(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        episodes: List[Episode] = []
        for spec in args.maps:
            episodes.extend(parse_map_spec(spec))
        for scenario in args.scenarios:
            episodes.extend(load_scenarios(scenario, args.cell_size))
        if not episodes:
            episodes = list(parse_map_spec('thesis:200:0'))
        rewards = RewardConfig.from_yaml(args.rewards) if args.rewards else RewardConfig()
        names = [name.strip() for name in args.policies.split(',') if name.strip()]
        options: Dict = {'offline_seconds': args.offline_seconds}
        if args.model:
            options['model'] = args.model
        if args.tie_rule:
            options['rule'] = args.tie_rule
        policies = {name: make_bench_policy(name, args.seed, options) for name in names}
    except (KeyError, ValueError, OSError) as error:
        print(f'ccpp-bench: {error}', file=sys.stderr)
        return 2

    began = time.time()
    try:
        player = Player(args.jobs, args.seed, options, args.radius, rewards, args.ray)
    except (ImportError, ConnectionError, RuntimeError, ValueError) as error:
        print(f'ccpp-bench: --ray {args.ray}: {error}', file=sys.stderr)
        return 2
    try:
        return report(args, episodes, rewards, names, policies, player, began)
    finally:
        player.close()


def report(args: argparse.Namespace, episodes: List[Episode], rewards: RewardConfig,
           names: List[str], policies: Dict, player: Player, began: float) -> int:
    """Play every policy, print the table and write the outputs; return the exit code."""
    results: Dict[str, List[EpisodeResult]] = {}
    with tqdm(total=len(names) * len(episodes), desc='episodes', unit='ep') as progress:
        for name, policy in policies.items():
            results[name] = player.play(name, policy, episodes, progress=progress)
    summary = {name: summarise(results[name]) for name in names}
    if REFERENCE in results:
        for name in names:
            ratio = ratio_to(results[name], results[REFERENCE])
            summary[name]['offline_ratio'] = ratio['ratio']
            summary[name]['offline_ratio_games'] = ratio['games']
    comparisons = compare_to_best_classical(names, summary, results)
    table = markdown_table(summary)
    lines = [comparison_line(c) for c in comparisons]
    print(table)
    print('\n'.join(lines))
    print(f'{len(episodes)} episodes per policy, sensing radius {args.radius}, '
          f'{time.time() - began:.1f} s')

    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        budgets = [int(b) for b in args.curve_budgets.split(',') if b.strip()]
        curves: Dict[str, List[float]] = {}
        curve_episodes = episodes[:args.curve_maps]
        if budgets:
            for name, policy in tqdm(policies.items(), desc='coverage vs budget', unit='policy'):
                curves[name] = [float(np.mean([r.coverage for r in player.play(
                    name, policy, curve_episodes, b)])) for b in budgets]
            plot_coverage_vs_budget(args.out / 'coverage_vs_budget.png', budgets, curves)
        if args.examples > 0:
            plot_trajectories(args.out / 'trajectories.png', episodes[:args.examples],
                              {name: results[name][:args.examples] for name in names})
        document = {
            'format_version': RESULTS_VERSION,
            'command': 'ccpp-bench ' + ' '.join(args.argv),
            'radius': args.radius, 'rewards': rewards.__dict__,
            'maps': args.maps, 'scenarios': [str(s) for s in args.scenarios],
            'summary': summary,
            'comparisons': comparisons,
            'coverage_vs_budget': {'budgets': budgets, 'episodes': len(curve_episodes),
                                   'coverage': curves},
            'episodes': {name: [r.to_json() for r in results[name]] for name in names},
            'map_grids': {e.map_id: map_rows(e.obstacles) for e in episodes},
        }
        (args.out / 'results.json').write_text(json.dumps(document))
        (args.out / 'results.md').write_text(
            f'# ccpp-bench\n\n`{document["command"]}`\n\n{table}\n\n'
            + ''.join(f'- {line}\n' for line in lines) + '\n'
            + f'{len(episodes)} episodes per policy; sensing radius {args.radius}.\n')
        print(f'results in {args.out.resolve()}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
