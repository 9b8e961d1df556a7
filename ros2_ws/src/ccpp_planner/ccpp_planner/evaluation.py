"""Play policies on episodes and summarise the outcomes as the thesis' Table 4.3 does."""

from dataclasses import asdict, dataclass, field
import time
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ccpp_planner.baselines import Policy
from ccpp_planner.coverage_game import CoverageGames, RewardConfig
from ccpp_planner.maps import Episode


@dataclass
class EpisodeResult:
    """What one policy did on one episode; `path` lists every cell, a bump repeats the cell."""

    map_id: str
    start: Tuple[int, int]
    budget: int
    path: List[Tuple[int, int]]
    moves: int
    bumps: int
    covered: int
    reachable: int
    revisits: int
    reward: float
    seconds_per_step: float
    coverage_after_move: List[int] = field(default_factory=list, repr=False)

    @property
    def coverage(self) -> float:
        """Return the covered fraction of the reachable free cells."""
        return self.covered / self.reachable

    @property
    def complete(self) -> bool:
        """Return whether every reachable free cell was visited."""
        return self.covered == self.reachable

    def to_json(self) -> dict:
        """Return a JSON-ready dict (without the per-move coverage curve)."""
        data = asdict(self)
        data.pop('coverage_after_move')
        data['path'] = [list(cell) for cell in self.path]
        data['start'] = list(self.start)
        return data


def play(policy: Policy, episode: Episode, radius: int = 2,
         rewards: Optional[RewardConfig] = None, budget: Optional[int] = None) -> EpisodeResult:
    """Play one episode with `policy` until it is complete or the budget is spent."""
    budget = episode.budget if budget is None else budget
    rows, cols = episode.obstacles.shape
    game = CoverageGames(1, rows, cols, radius, rewards)
    game.reset_game(0, episode.obstacles, episode.start, budget)
    robot = tuple(int(v) for v in game.robot[0])
    policy.reset(game.known[0], robot, budget)
    path = [robot]
    covered_curve = [1]
    total_reward = 0.0
    thinking = 0.0
    while not game.done[0]:
        began = time.perf_counter()
        action = policy.act(game.known[0], robot, int(game.budget_left[0]))
        thinking += time.perf_counter() - began
        reward, _, _, _ = game.step(np.array([action]))
        total_reward += float(reward[0])
        robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
        path.append(robot)
        covered_curve.append(int(game.covered[0]))
    moves = int(game.moves[0])
    return EpisodeResult(
        map_id=episode.map_id, start=tuple(episode.start), budget=budget, path=path, moves=moves,
        bumps=int(game.bumps[0]), covered=int(game.covered[0]),
        reachable=int(game.reachable[0]), revisits=int(game.revisits[0]), reward=total_reward,
        seconds_per_step=thinking / max(moves, 1), coverage_after_move=covered_curve)


def summarise(results: Sequence[EpisodeResult]) -> Dict[str, float]:
    """Return the Table 4.3 figures of one policy over its episodes."""
    coverage = np.array([r.coverage for r in results])
    moves = np.array([r.moves for r in results])
    revisits = np.array([r.revisits for r in results])
    complete = [r for r in results if r.complete]
    efficiency = [r.moves / max(r.reachable - 1, 1) for r in complete]
    return {
        'episodes': len(results),
        'coverage_mean': float(coverage.mean()),
        'coverage_std': float(coverage.std()),
        'revisit_rate': float(revisits.sum() / max(moves.sum(), 1)),
        'full_coverage_fraction': len(complete) / len(results),
        'moves_per_cell_at_full': float(np.mean(efficiency)) if efficiency else float('nan'),
        'bump_rate': float(sum(r.bumps for r in results) / max(moves.sum(), 1)),
        'reward_mean': float(np.mean([r.reward for r in results])),
        'step_time_us': float(1e6 * np.mean([r.seconds_per_step for r in results])),
    }


def replay_path(episode: Episode, path: Sequence[Sequence[int]]) -> Dict[str, int]:
    """Re-derive covered cells, revisits and bumps from a recorded path, checking its legality.

    Raise ValueError when a step is not a 4-connected move or a repeat, or a cell is an obstacle.
    """
    obstacles = episode.obstacles
    cells = [tuple(int(v) for v in cell) for cell in path]
    if cells[0] != tuple(episode.start):
        raise ValueError(f'path starts at {cells[0]}, episode at {episode.start}')
    visited = {cells[0]}
    revisits = bumps = 0
    for before, after in zip(cells, cells[1:]):
        rows, cols = obstacles.shape
        if not (0 <= after[0] < rows and 0 <= after[1] < cols) or obstacles[after]:
            raise ValueError(f'path enters {after}, an obstacle or outside the map')
        distance = abs(after[0] - before[0]) + abs(after[1] - before[1])
        if distance == 0:
            bumps += 1
        elif distance != 1:
            raise ValueError(f'step {before} -> {after} is not a 4-connected move')
        elif after in visited:
            revisits += 1
        visited.add(after)
    return {'moves': len(cells) - 1, 'covered': len(visited), 'revisits': revisits,
            'bumps': bumps}
