"""ccpp-train-scale: the multi-scale (ccpp v3) network, by DAgger over areas of mixed size.

    ccpp-train-scale --run-name scale --rounds 6 --games 48 --jobs 2

Round 0 lets `warnsdorff-bt` drive (the network knows nothing yet); every later round lets the
network drive with its safety layer, with a little noise. In every state the teacher scores the
four moves: `privileged-rollout` (ccpp_learning.teachers.RolloutTeacher) plays warnsdorff-bt to
the end of the game on the *true* map after each move, so it knows the cost of a pocket left
behind; no robot could run it. `privileged-ties` (TieBreakTeacher) makes warnsdorff-bt's own
move and settles only its ties that way; a registered planner's name labels its own move. The
labels of all rounds are kept and the network is trained on them with DQfD's large-margin loss
against the set of best moves (ccpp_learning.dagger).

Maps of each round are fresh draws of the families in `--families` (seeds from 1000 up, never
the benchmark's held-out seeds 7 and 11). Each round saves labels-K.npz and network-K.pt and
appends a line to rounds.csv with a held-out evaluation (garden 32 x 32, seed 500) and the
agreement with the teacher on the round's fresh states before training on them, so a run
resumes after its last finished round and the best round is exported as policy.pt, or, with
`--ensemble 1,2,3`, the mean of those rounds' networks (ccpp_planner.dqn.networks.QEnsemble).
"""

import csv
from dataclasses import asdict, dataclass
from pathlib import Path
import re
import sys
import tempfile
import time
from typing import List, Optional, Sequence, Tuple

import numpy as np
import torch
from tqdm import tqdm

from ccpp_learning.dagger import agreement, fine_tune, Labels, load_labels, noisy, save_labels
from ccpp_learning.fanout import FanOut
from ccpp_learning.run_files import append_row, parse_config
from ccpp_learning.teachers import RolloutTeacher, TieBreakTeacher
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import MultiScaleObservation
from ccpp_planner.dqn.policy_file import export_policy
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import Episode, parse_map_spec
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.play import play_episode, play_games
from ccpp_planner.policies.registry import make_policy, takes_rule

DEFAULT_FAMILIES = 'thesis:10,garden:16,garden:24,garden:32,field:24,field:32,rooms:24,rooms:32'


@dataclass
class ScaleConfig:
    """One run of ccpp-train-scale."""

    run_name: str = 'scale'
    rounds: int = 6
    games: int = 48
    'Games labelled each round, spread evenly over the families.'
    families: str = DEFAULT_FAMILIES
    'KIND:SIZE list of the map families labelled.'
    teacher: str = 'privileged-rollout'
    ('Who labels: privileged-rollout (warnsdorff-bt played to the end on the true map after each '
     'move), privileged-ties (warnsdorff-bt with only its ties broken that way) or a registered '
     'planner (its own move, from what the robot knows); per size as '
     '"NAME@SIDE,...,NAME": the first whose SIDE is at least the longer side of the map, the '
     'last for the rest (warnsdorff-rollout@10,warnsdorff-bt).')
    tie_rule: str = ''
    ("warnsdorff-learned's rule file when it teaches (empty: the shipped rule); per map family as "
     '"KIND=FILE,...,FILE": the file of the family whose KIND names the map (rooms=a.json), the '
     'last for the rest.')
    explore: float = 0.05
    epochs: int = 8
    learning_rate: float = 3e-4
    margin: float = 0.2
    jobs: int = 1
    ray: str = ''
    'Label over Ray: auto, local or a cluster address (ccpp_learning.fanout); empty: the pool.'
    eval_maps: int = 10
    seed: int = 1
    ensemble: str = ''
    ('Rounds whose networks policy.pt averages (a QEnsemble), as 1,2,3; empty: the best round '
     'alone. A finished run re-exports with the rounds given.')


def round_episodes(config: ScaleConfig, round_index: int) -> List[Episode]:
    """Return the fresh games of round `round_index`: families in turn, seeds from 1000 up."""
    families = [f.split(':') for f in config.families.split(',') if f.strip()]
    episodes: List[Episode] = []
    per_family = int(np.ceil(config.games / len(families)))
    for number, (kind, size) in enumerate(families):
        seed = 1000 + 100 * round_index + number
        episodes.extend(parse_map_spec(f'{kind}:{per_family}:{seed}:{size}'))
    return episodes[:config.games] if len(episodes) > config.games else episodes


def teacher_for(spec: str, shape: Sequence[int]) -> str:
    """Return the teacher `spec` names for a map of `shape` ('NAME@SIDE,...,NAME')."""
    choices = [part.strip() for part in spec.split(',') if part.strip()]
    for choice in choices:
        name, _, side = choice.partition('@')
        if not side or max(shape) <= int(side):
            return name
    return choices[-1].partition('@')[0]


def rule_for(spec: str, map_id: str) -> str:
    """Return the rule file `spec` names for the map `map_id` ('KIND=FILE,...,FILE' or 'FILE').

    The teacher may know what the robot does not, the family of the map among them: the
    student has to tell a room from a garden by what it sees.
    """
    files = [part.strip() for part in spec.split(',') if part.strip()]
    rest = [part for part in files if '=' not in part]
    if len(rest) > 1 or any(not part.partition('=')[2] for part in files if '=' in part):
        raise ValueError(f'tie rule {spec!r}: KIND=FILE pairs and at most one FILE for the rest')
    kind = re.match(r'[a-z_]*', map_id).group(0)  # type: ignore[union-attr]
    for part in files:
        name, _, path = part.partition('=')
        if '=' in part and name == kind:
            return path
    return rest[0] if rest else ''


def teacher_scores(teacher, known: np.ndarray, robot, left: int) -> np.ndarray:
    """Return the teacher's move scores: a RolloutTeacher's, or 1 for a planner's own move."""
    if isinstance(teacher, RolloutTeacher):
        return teacher.move_scores(known, robot, left)
    scores = np.where(blocked_moves(known, robot), np.nan, 0.0)
    scores[teacher.act(known, robot, left)] = 1.0
    return scores


def label_share(model: Optional[str], episodes: Sequence[Episode], explore: float,
                seeds: Sequence[int], teacher_name: str = 'privileged-rollout',
                tie_rule: str = '') -> Labels:
    """Play `episodes` and label every state with the privileged teacher's move scores.

    The driver is dqn+safety of `model`, or warnsdorff-bt when `model` is None; `tie_rule` names
    the rule file of a teacher that takes one (warnsdorff-learned), per family (`rule_for`).
    """
    torch.set_num_threads(1)
    observation = MultiScaleObservation()
    planes_out: List[np.ndarray] = []
    features_out: List[np.ndarray] = []
    scores_out: List[np.ndarray] = []
    for episode, seed in zip(episodes, seeds):
        rng = np.random.default_rng(seed)
        driver = (make_policy('dqn+safety', model=Path(model)) if model
                  else make_policy('warnsdorff-bt'))
        name = teacher_for(teacher_name, episode.obstacles.shape)
        rule = rule_for(tie_rule, episode.map_id)
        teacher = (RolloutTeacher(episode.obstacles) if name == 'privileged-rollout'
                   else TieBreakTeacher(episode.obstacles) if name == 'privileged-ties'
                   else make_policy(name, **({'rule': Path(rule)}
                                             if rule and takes_rule(name) else {})))
        rows, cols = episode.obstacles.shape
        game = CoverageGames(1, rows, cols)
        game.reset_game(0, episode.obstacles, episode.start, episode.budget)
        start = tuple(int(v) for v in game.robot[0])
        driver.reset(game.known[0], start, episode.budget)
        teacher.reset(game.known[0], start, episode.budget)
        observation.reset([0])

        def decide(live: np.ndarray) -> np.ndarray:
            known, left = game.known[0], int(game.budget_left[0])
            robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
            planes, features = observation.build(known[None], game.robot[:1].copy(),
                                                 np.array([left]))
            planes_out.append(planes[0])
            features_out.append(features[0])
            scores = teacher_scores(teacher, known, robot, left)
            scores_out.append(scores.astype(np.float32))
            action = noisy(driver.act(known, robot, left), driver, known, robot, rng, explore)
            if not isinstance(teacher, RolloutTeacher) and scores[action] != 1.0:
                teacher.moved(action)  # the robot went elsewhere: the planner's plans follow it
            return np.array([action])
        play_games(game, decide)
    return np.stack(planes_out), np.stack(features_out), np.stack(scores_out)


def label_round(model: Optional[Path], episodes: List[Episode], explore: float, jobs: int,
                seed: int, ray: Optional[str] = None,
                teacher: str = 'privileged-rollout', tie_rule: str = '') -> Labels:
    """Label `episodes`, split over `jobs` processes; the same set of labels for any split."""
    seeds = [seed * 100_003 + index for index in range(len(episodes))]
    # Interleaved shares: the large maps are spread over the processes.
    shares = [(str(model) if model else None, episodes[j::jobs], explore, seeds[j::jobs],
               teacher, tie_rule)
              for j in range(jobs) if episodes[j::jobs]]
    fanout = FanOut(len(shares), ray)
    try:
        parts = fanout.run(label_share, shares)
    finally:
        fanout.close()
    return tuple(np.concatenate([part[i] for part in parts]) for i in range(3))  # type: ignore


def evaluate(model: Path, episodes: Sequence[Episode]) -> Tuple[float, float, float]:
    """Return (dqn+safety moves per cell, network-alone coverage, dqn+safety coverage)."""
    safe = [play_episode(make_policy('dqn+safety', model=model), e) for e in episodes]
    alone = [play_episode(make_policy('dqn', model=model), e) for e in episodes]
    full = [r.moves / max(r.reachable - 1, 1) for r in safe if r.complete]
    return (float(np.mean(full)) if full else float('nan'),
            float(np.mean([r.coverage for r in alone])),
            float(np.mean([r.coverage for r in safe])))


def train_scale(config: ScaleConfig, runs: Path = Path('runs')) -> Path:
    """Run (or resume) the rounds; return the exported best policy."""
    run_dir = runs / config.run_name
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(config.seed)
    torch.set_num_threads(1)
    spec = MultiScaleObservation().spec
    network = make_network(spec)
    held_out = list(parse_map_spec(f'garden:{config.eval_maps}:500:32'))
    log_path = run_dir / 'rounds.csv'
    done = sorted(int(p.stem.split('-')[1]) for p in run_dir.glob('network-*.pt'))
    labels: List[Labels] = []
    for index in done:
        labels.append(load_labels(run_dir / f'labels-{index}.npz'))
    if done:
        network.load_state_dict(torch.load(run_dir / f'network-{done[-1]}.pt'))
        print(f'resuming after round {done[-1]}')
    start = done[-1] + 1 if done else 0
    for round_index in tqdm(range(start, config.rounds), desc='rounds', initial=start,
                            total=config.rounds):
        began = time.time()
        episodes = round_episodes(config, round_index)
        with tempfile.TemporaryDirectory() as folder:
            model = None
            if round_index > 0:
                model = export_policy(network, spec, Path(folder) / 'student.pt')
            new = label_round(model, episodes, config.explore if model else 0.0, config.jobs,
                              config.seed + round_index, config.ray or None, config.teacher,
                              config.tie_rule)
        save_labels(run_dir / f'labels-{round_index}.npz', new)
        # Before training on them: how well the network imitates its teacher on states it has
        # not seen, its own (the training agreement below is on labels it has just fitted).
        unseen = agreement(network, new)
        labels.append(new)
        every = tuple(np.concatenate([part[i] for part in labels]) for i in range(3))
        losses = fine_tune(network, every, config.epochs, config.learning_rate, config.margin,
                           seed=config.seed + round_index)
        torch.save(network.state_dict(), run_dir / f'network-{round_index}.pt')
        exported = export_policy(network, spec, run_dir / f'policy-{round_index}.pt',
                                 {'trained_by': 'ccpp-train-scale', 'round': round_index,
                                  'config': asdict(config)})
        moves, alone, safe = evaluate(exported, held_out)
        row = {'round': round_index, 'labels': len(every[2]), 'new_labels': len(new[2]),
               'agreement': round(agreement(network, new), 4), 'loss': round(losses[-1], 5),
               'eval_moves_per_cell': round(moves, 4), 'eval_alone_coverage': round(alone, 4),
               'eval_safe_coverage': round(safe, 4), 'seconds': round(time.time() - began, 1),
               'unseen_agreement': round(unseen, 4)}
        append_row(log_path, row)
        tqdm.write(str(row))
    return export_best(run_dir, spec, config.ensemble)


def export_best(run_dir: Path, spec, ensemble: str = '') -> Path:
    """Copy the best round to policy.pt: most held-out coverage, then fewest moves per cell.

    With `ensemble` ('1,2,3'), policy.pt is the mean of those rounds' networks instead.
    """
    with open(run_dir / 'rounds.csv') as stream:
        rows = list(csv.DictReader(stream))
    if ensemble:
        rounds = [int(part) for part in ensemble.split(',') if part.strip()]
        missing = [r for r in rounds if not (run_dir / f'network-{r}.pt').is_file()]
        if missing:
            raise SystemExit(f'--ensemble {ensemble}: no network of round(s) {missing} in '
                             f'{run_dir}')
        network = make_network(spec, len(rounds))
        for member, index in zip(network.members if len(rounds) > 1 else [network], rounds):
            member.load_state_dict(torch.load(run_dir / f'network-{index}.pt'))
        path = export_policy(network, spec, run_dir / 'policy.pt',
                             {'trained_by': 'ccpp-train-scale', 'rounds': rounds})
        print(f'exported {path}: the mean of rounds {rounds}')
        return path

    def rank(row):
        moves = float(row['eval_moves_per_cell'])
        return (-float(row['eval_safe_coverage']), moves if moves == moves else float('inf'))
    best = min(rows, key=rank)
    network = make_network(spec)
    network.load_state_dict(torch.load(run_dir / f'network-{best["round"]}.pt'))
    path = export_policy(network, spec, run_dir / 'policy.pt',
                         {'trained_by': 'ccpp-train-scale', 'round': int(best['round'])})
    print(f'best round {best["round"]}: {best["eval_moves_per_cell"]} moves per cell on the '
          f'held-out gardens; exported {path}')
    return path


def main(argv: Optional[Sequence[str]] = None) -> int:
    config, runs = parse_config(ScaleConfig, 'ccpp-train-scale', __doc__, argv)
    train_scale(config, runs)
    return 0


if __name__ == '__main__':
    sys.exit(main())
