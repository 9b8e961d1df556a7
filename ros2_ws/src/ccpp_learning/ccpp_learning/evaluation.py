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


def ratio_to(results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult]) -> Dict:
    """Return the mean of moves / reference moves over the games both covered fully."""
    ratios = [r.moves / max(ref.moves, 1) for r, ref in zip(results, reference)
              if r.complete and ref.complete]
    return {'ratio': float(np.mean(ratios)) if ratios else float('nan'), 'games': len(ratios)}


def sign_test(results: Sequence[EpisodeResult], other: Sequence[EpisodeResult]) -> Dict:
    """Compare two policies game by game on the same episodes, with a two-sided sign test.

    A game is won by covering more cells, or as many in fewer moves; ties are left out.
    """
    from scipy.stats import binomtest
    better = worse = 0
    for a, b in zip(results, other):
        if (a.map_id, a.start) != (b.map_id, b.start):
            raise ValueError(f'episodes differ: {a.map_id} and {b.map_id}')
        key_a, key_b = (a.covered, -a.moves), (b.covered, -b.moves)
        better += key_a > key_b
        worse += key_a < key_b
    p_value = binomtest(better, better + worse).pvalue if better + worse else 1.0
    return {'better': int(better), 'worse': int(worse),
            'ties': len(results) - int(better) - int(worse), 'p_value': float(p_value)}
