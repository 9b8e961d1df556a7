"""Summarise what policies did on their episodes as the thesis' Table 4.3 does."""

from typing import Dict, Sequence

import numpy as np

from ccpp_planner.policies.play import EpisodeResult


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
