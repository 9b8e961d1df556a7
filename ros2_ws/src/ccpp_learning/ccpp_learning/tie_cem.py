"""ccpp-train-ties: learn warnsdorff-learned's tie rule by the cross-entropy method on whole games.

    ccpp-train-ties --run-name ties --generations 30 --population 24 --games 8 --jobs 2

The rule (ccpp_planner.policies.tie_rule) scores each tied move by a weighted sum of features of
the known map. Its weights are found by the cross-entropy method (Rubinstein 1999; Szita and
Lőrincz 2006 learned Tetris this way): each generation draws `population` weight vectors around
the current mean, plays each on the same fresh games of every family, and moves the mean to the
quarter with the fewest moves. A candidate's fitness is the mean over games of its moves divided
by warnsdorff-bt's moves on the same game, so every game counts alike whatever its size, and an
incomplete game counts as three times warnsdorff-bt's moves.

Why not imitation: the rollout choices of warnsdorff-ties could not be learned from the map
(docs/benchmark.md section 1b); here the rule is scored on what it leads to, not on whom it
agrees with. Why not gradient RL: the decisions that matter are one or two in a hundred moves,
and a handful of weights scored on whole games needs no credit assignment.

The search starts from warnsdorff-bt itself (the turn order, every other weight zero), and the
first candidate of every generation is the current mean, so a generation's table shows the
mean's fitness on fresh games. Each generation's mean is also scored on fixed validation games
(seed 500 of every family); the run exports the generation with the best validation fitness
as rule.json. The maps are drawn from seeds that neither the benchmark (7, 11) nor the studies'
held-out seed (21) use. A run resumes after its last finished generation.

`--planner known-tour-ties` searches a rule for the ties of known-tour's tour instead
(`KnownTourPlanner(ties='learned')`), scored against known-tour-ties on the same games and
started from its own moves; with `--families indoor:32,rooms:24` a generation takes about 5
minutes on two cores (docs/benchmark.md, "Tried: a learned rule for the tour's ties").
"""

import csv
from dataclasses import dataclass
import json
from pathlib import Path
import shutil
import sys
import time
from typing import List, Optional, Sequence, Tuple

import numpy as np
from tqdm import tqdm

from ccpp_learning.fanout import FanOut
from ccpp_learning.run_files import append_row, parse_config
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy
from ccpp_planner.policies.tie_rule import (LearnedTiesPlanner, load_rule, save_rule, SETTLES,
                                            TIE_FEATURES, warnsdorff_order)
from ccpp_planner.policies.tour import KnownTourPlanner, warnsdorff_tour_rule

INCOMPLETE = 3.0  # the fitness of a game left incomplete, in warnsdorff-bt's moves on it
# The starting weight of the onward degree for a rule of every move: large enough that
# Warnsdorff's rule still decides most moves, small enough that the other features can outweigh it.
EVERY_MOVE_ONWARD = -6.0
NEW_FEATURE_SPREAD = 1.0  # the starting spread, from scratch, of a feature a start rule lacks


@dataclass
class TieRuleConfig:
    """One run of ccpp-train-ties."""

    run_name: str = 'ties'
    generations: int = 30
    population: int = 24
    'Weight vectors scored each generation (the first is the current mean).'
    games: int = 8
    'Fresh games of each family each generation.'
    families: str = 'garden:32,rooms:40,field:48'
    'KIND:SIZE list of the map families played.'
    validation_games: int = 8
    'Fixed games of each family (seed 500) on which each generation is chosen.'
    elite: float = 0.25
    'Share of the population the mean moves to.'
    spread: float = 1.0
    'Starting standard deviation of every weight but the fixed ones.'
    features: str = 'first'
    ('Comma-separated features the run searches: names, "first" for the 17 of the first rule '
     '(all but onward and left_behind) or "all"; the others keep their starting weight. A rule '
     'of every move always searches onward.')
    fixed: str = ''
    ('Comma-separated features kept at their starting weight (for instance '
     'map_down,map_left,map_right).')
    settles: str = 'ties'
    "What the rule decides: ties (of Warnsdorff's rule) or every-move."
    start: str = ''
    ('A rule file to start from instead of warnsdorff-bt (its weights are the first mean; a '
     'feature it does not weigh starts with spread 1).')
    planner: str = 'warnsdorff-bt'
    ('The planner whose ties the rule settles, and the fitness baseline: warnsdorff-bt '
     "(warnsdorff-learned's rule) or known-tour-ties (its tour's ties; the search starts from "
     "known-tour-ties' own moves).")
    seed: int = 5
    jobs: int = 1
    ray: str = ''


FIRST_RULE = TIE_FEATURES[:TIE_FEATURES.index('onward')]  # the 17 features of the first rule
# "all": every feature but tour_first, which only known-tour's ties have (named, it is searched).
WARNSDORFF_FEATURES = TIE_FEATURES[:TIE_FEATURES.index('tour_first')]


def searched_features(spec: str) -> np.ndarray:
    """Return, per feature of TIE_FEATURES, whether the `--features` list `spec` searches it."""
    names = set()
    for name in (part.strip() for part in spec.split(',') if part.strip()):
        names |= ({'first': set(FIRST_RULE), 'all': set(WARNSDORFF_FEATURES)}.get(name)
                  or {name})
    unknown = sorted(names - set(TIE_FEATURES))
    if unknown:
        raise SystemExit(f'--features: unknown {unknown}; known: {TIE_FEATURES}')
    return np.array([name in names for name in TIE_FEATURES])


def noise(rng: np.random.Generator, searched: np.ndarray) -> np.ndarray:
    """Return a standard normal draw for each searched feature, 0 for the others.

    Only the searched features draw, so a run searching the first rule's features draws the
    same numbers as before features were added (the shipped rules' runs replay exactly).
    """
    draw = np.zeros(len(searched))
    draw[searched] = rng.standard_normal(int(searched.sum()))
    return draw


def family_specs(families: str, seed: int, games: int) -> List[str]:
    """Return one single-map spec per game: `games` of each KIND:SIZE family, from `seed`."""
    specs = []
    for number, family in enumerate(families.split(',')):
        kind, side = family.split(':')
        specs += [f'{kind}:1:{seed * 1000 + 100 * number + game}:{side}' for game in range(games)]
    return specs


PLANNERS = ('warnsdorff-bt', 'known-tour-ties')
# The planners whose ties a rule can settle.


def moves_per_cell(weights: Optional[Sequence[float]], spec: str, settles: str = 'ties',
                   planner: str = 'warnsdorff-bt') -> float:
    """Play `spec`'s one game with rule `weights` (None: `planner` itself); its moves per cell."""
    if weights is None:
        policy = make_policy(planner)
    elif planner == 'known-tour-ties':
        policy = KnownTourPlanner(ties='learned', weights=weights)
    else:
        policy = LearnedTiesPlanner(weights=weights, settles=settles)
    (episode,) = parse_map_spec(spec)
    result = play_episode(policy, episode)
    if not result.complete:
        return float('nan')
    return result.moves / max(result.reachable - 1, 1)


def fitness(fan: FanOut, population: Sequence[np.ndarray], specs: List[str],
            desc: str, settles: str = 'ties',
            planner: str = 'warnsdorff-bt') -> Tuple[np.ndarray, float]:
    """Return each candidate's mean ratio to `planner` on `specs`, and `planner`'s mean."""
    jobs = [(None, spec, settles, planner) for spec in specs]
    jobs += [(list(w), spec, settles, planner) for w in population for spec in specs]
    getters = fan.submit_all(moves_per_cell, jobs)
    values = np.array([get() for get in tqdm(getters, desc=desc, leave=False)])
    base, played = values[:len(specs)], values[len(specs):].reshape(len(population), len(specs))
    ratios = np.where(np.isnan(played), INCOMPLETE, played / base)
    return ratios.mean(axis=1), float(np.nanmean(base))


def train_tie_rule(config: TieRuleConfig, runs: Path = Path('runs')) -> Path:
    """Run (or resume) the search; return the exported rule file."""
    run_dir = runs / config.run_name
    run_dir.mkdir(parents=True, exist_ok=True)
    state_path, log_path = run_dir / 'state.json', run_dir / 'generations.csv'
    if config.settles not in SETTLES:
        raise SystemExit(f'--settles {config.settles!r}: one of {SETTLES}')
    if config.planner not in PLANNERS:
        raise SystemExit(f'--planner {config.planner!r}: one of {PLANNERS}')
    if config.planner != 'warnsdorff-bt' and config.settles != 'ties':
        raise SystemExit(f'--planner {config.planner}: its rule settles ties only')
    onward = TIE_FEATURES.index('onward')
    searched = searched_features(config.features)
    searched[onward] |= config.settles == 'every-move'  # a weight of its own
    free = searched & np.array([name not in config.fixed.split(',') for name in TIE_FEATURES])
    mean = (load_rule(Path(config.start)).weights if config.start
            else warnsdorff_tour_rule() if config.planner == 'known-tour-ties'
            else warnsdorff_order())
    if config.settles == 'every-move' and mean[onward] == 0:
        mean[onward] = EVERY_MOVE_ONWARD
    spread, start = np.where(free, config.spread, 0.0), 0
    if config.start:  # a feature the start rule does not weigh is searched as from scratch
        spread[free & (mean == 0)] = max(config.spread, NEW_FEATURE_SPREAD)
    if state_path.exists():
        state = json.loads(state_path.read_text())
        mean, spread, start = np.array(state['mean']), np.array(state['spread']), state['next']
        print(f'resuming at generation {start}')
    validation = family_specs(config.families, 500, config.validation_games)
    baseline = config.planner.replace('-', '_')  # the fitness baseline, in the log's names
    fan = FanOut(config.jobs, config.ray or None)
    try:
        for generation in tqdm(range(start, config.generations), desc='generations',
                               initial=start, total=config.generations):
            began = time.time()
            rng = np.random.default_rng([config.seed, generation])
            population = [mean] + [mean + spread * noise(rng, searched)
                                   for _ in range(config.population - 1)]
            specs = family_specs(config.families, config.seed * 1000 + generation, config.games)
            scores, base = fitness(fan, population, specs, f'generation {generation}',
                                   config.settles, config.planner)
            elite = np.argsort(scores, kind='stable')[:max(2, int(config.elite * len(population)))]
            chosen = np.array([population[i] for i in elite])
            mean = chosen.mean(axis=0)
            # Smoothed (Szita and Lőrincz's noisy CEM): the spread never collapses at once.
            spread = (0.7 * spread + 0.3 * chosen.std(axis=0) + 0.02) * free
            held, _ = fitness(fan, [mean], validation, 'validation', config.settles,
                              config.planner)
            save_rule(run_dir / f'rule-{generation}.json', mean,
                      {'trained_by': 'ccpp-train-ties', 'generation': generation,
                       'planner': config.planner,
                       f'validation_ratio_to_{baseline}': round(float(held[0]), 5)},
                      config.settles)
            row = {'generation': generation, f'{baseline}_moves_per_cell': round(base, 4),
                   'mean_ratio': round(float(scores[0]), 5),
                   'best_ratio': round(float(scores.min()), 5),
                   'new_mean_validation_ratio': round(float(held[0]), 5),
                   'seconds': round(time.time() - began, 1)}
            append_row(log_path, row)
            state_path.write_text(json.dumps({'mean': mean.tolist(), 'spread': spread.tolist(),
                                              'next': generation + 1}))
            tqdm.write(str(row))
    finally:
        fan.close()
    return export_best(run_dir)


def export_best(run_dir: Path) -> Path:
    """Copy the generation with the best validation ratio to rule.json."""
    with open(run_dir / 'generations.csv') as stream:
        rows = list(csv.DictReader(stream))
    best = min(rows, key=lambda row: float(row['new_mean_validation_ratio']))
    path = run_dir / 'rule.json'
    shutil.copyfile(run_dir / f'rule-{best["generation"]}.json', path)
    print(f'best generation {best["generation"]}: {best["new_mean_validation_ratio"]} of '
          f"warnsdorff-bt's moves on the validation games; exported {path}")
    return path


def main(argv: Optional[Sequence[str]] = None) -> int:
    config, runs = parse_config(TieRuleConfig, 'ccpp-train-ties', __doc__, argv)
    train_tie_rule(config, runs)
    return 0


if __name__ == '__main__':
    sys.exit(main())
