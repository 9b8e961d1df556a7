"""ccpp-train-scale: the multi-scale network (ccpp v3 or v4), by DAgger over areas of mixed size.

    ccpp-train-scale --run-name scale --rounds 6 --games 48 --jobs 2

Round 0 lets `warnsdorff-bt` drive (the network knows nothing yet); every later round lets the
network drive with its safety layer, with a little noise. In every state the teacher scores the
four moves: `privileged-rollout` (ccpp_learning.teachers.RolloutTeacher) plays warnsdorff-bt to
the end of the game on the *true* map after each move, so it knows the cost of a pocket left
behind; no robot could run it. `privileged-ties` (TieBreakTeacher) makes warnsdorff-bt's own
move and settles only its ties that way; a registered planner's name labels its own move. The
labels of all rounds are kept and the network is trained on them with DQfD's large-margin loss
against the set of best moves (ccpp_learning.dagger).

With `--regret-games 600,360`, regret rounds follow (ccpp_learning.regret, AggreVaTe at the
student's departures): in each, the latest network drives `regret_families`' games of round 40
up; wherever its move differs from the teacher's, the teacher plays on from both moves on the
true map, and the move that finishes sooner is the label. Each regret round fine-tunes the
network of DAgger round `regret_start` afresh on a sample of its DAgger labels and every regret
round's departures so far; it saves regret-K.npz (shares in regret-K-shares/ while it labels,
so an interrupted round resumes after its last share), regret-network-K.pt and
regret-policy-K.pt, and appends to regret_rounds.csv. policy.pt is the last regret round.

Maps of each round are fresh draws of the families in `--families` (seeds from 1000 up, never
the benchmark's held-out seeds 7 and 11). Each round saves labels-K.npz and network-K.pt and
appends a line to rounds.csv with a held-out evaluation (garden 32 x 32, seed 500) and the
agreement with the teacher on the round's fresh states before training on them, so a run
resumes after its last finished round and the best round is exported as policy.pt, or, with
`--ensemble 1,2,3`, the mean of those rounds' networks (ccpp_planner.dqn.networks.QEnsemble).
"""

import csv
from dataclasses import asdict, dataclass, replace
from pathlib import Path
import sys
import tempfile
import time
from typing import List, Optional, Sequence, Tuple

import numpy as np
import torch
from tqdm import tqdm

from ccpp_learning.dagger import agreement, fine_tune, Labels, load_labels, noisy, save_labels
from ccpp_learning.fanout import FanOut
from ccpp_learning.regret import departure_labels, shares_of
from ccpp_learning.run_files import append_row, parse_config
from ccpp_learning.teachers import (make_teacher, RolloutTeacher, rule_for, teacher_for,
                                    TieBreakTeacher)
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import (EgocentricFeatures, make_observation,
                                          MultiScaleObservation, ObservationSpec, TourObservation)
from ccpp_planner.dqn.policy_file import export_policy, load_policy, policy_weights
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import Episode, parse_map_spec
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.dqn import model_set
from ccpp_planner.policies.play import play_episode, play_games
from ccpp_planner.policies.registry import make_policy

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
     'planner (its own move, from what the robot knows); per family and size as '
     '"KIND=NAME,...,NAME@SIDE,...,NAME": the family\'s own where KIND names the map, else the '
     'first whose SIDE is at least the longer side of the map, the last for the rest '
     '(rooms=known-tour,warnsdorff-rollout@10,warnsdorff-bt).')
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
    eval_size: int = 32
    'Side of the held-out gardens (seed 500) that score each round.'
    seed: int = 1
    ensemble: str = ''
    ('Rounds whose networks policy.pt averages (a QEnsemble), as 1,2,3; empty: the best round '
     'alone. A finished run re-exports with the rounds given.')
    regret_games: str = ''
    ('Games of each regret round after the DAgger rounds, as 600,360 (empty: none). The network '
     "drives; at each of its departures from the teacher's move the teacher plays on from both "
     'moves on the true map and the one that finishes sooner is the label '
     "(ccpp_learning.regret). policy.pt is then the last regret round's network.")
    regret_families: str = 'garden:32,rooms:40,field:48,rooms:32,garden:48,field:32'
    ('KIND:SIZE list of the families of the regret rounds (their games: round 40 up); per round '
     'as "LIST;LIST": round K plays the K-th list, the last for the rest.')
    regret_start: int = -1
    ('The DAgger round whose network every regret round fine-tunes afresh (-1: the best round, '
     'as policy.pt would be without regret rounds).')
    regret_sample: int = 120000
    'DAgger labels of rounds up to regret_start kept beside the departures (a random sample).'
    regret_repeat: int = 2
    "Times each regret round's departures are repeated among the labels."
    regret_epochs: int = 3
    regret_learning_rate: float = 0.0
    "Learning rate of the regret rounds' fine-tunes (0: learning_rate, the DAgger rounds' rate)."
    regret_keep: float = 1.0
    ('Share of the departures labelled, drawn per game (1: all). Its two rollouts from a '
     'departure early in a 40 x 40 room took a known-tour teacher 105 s on one core '
     '(docs/training.md), so a v4 run on floors labels a share.')
    observation: int = 3
    ('ccpp observation version of the network: 3 (the known map at four scales) or 4 (v3 plus '
     "the first move towards a known-tour plan's target, ccpp_planner.dqn.observation).")
    warm_start: str = ''
    ('A policy file (ccpp v3 or v4; a bare name is a shipped model) whose weights become round 0 '
     "in place of warnsdorff-bt's labels; the weights of features it lacks start at zero, so "
     'round 0 plays as it does. Empty: round 0 is labelled.')


def scale_spec(version: int) -> ObservationSpec:
    """Return the spec of a ccpp-train-scale network of observation `version` (3 or 4)."""
    if version == 3:
        return MultiScaleObservation().spec
    if version == 4:
        return TourObservation().spec
    raise SystemExit(f'--observation {version}: ccpp-train-scale trains v3 or v4')


def warm_network(model: Path, spec: ObservationSpec):
    """Return a network of `spec` holding the weights of the policy file `model`.

    The trunk's first layer reads the planes, then the features; features `spec` has beyond the
    file's (v4's tour move, read by a v3 file) get zero weights, so the network's Q-values are
    the file's in every state.
    """
    _, source_spec, sidecar = load_policy(model)
    if (source_spec.preset, source_spec.planes, source_spec.height) != (
            spec.preset, spec.planes, spec.height) or source_spec.features > spec.features:
        raise SystemExit(f'--warm-start {model}: its observation {source_spec.to_json()} does '
                         f'not extend to {spec.to_json()}')
    source = make_network(source_spec, int(sidecar.get('members', 1)))
    weights = policy_weights(model, source)
    network = make_network(spec)
    extra = spec.features - source_spec.features
    first = weights['trunk.0.weight']
    weights['trunk.0.weight'] = torch.cat([first, torch.zeros(first.shape[0], extra)], dim=1)
    network.load_state_dict(weights)
    return network


def round_episodes(config: ScaleConfig, round_index: int) -> List[Episode]:
    """Return the fresh games of round `round_index`: families in turn, seeds from 1000 up."""
    families = [f.split(':') for f in config.families.split(',') if f.strip()]
    episodes: List[Episode] = []
    per_family = int(np.ceil(config.games / len(families)))
    for number, (kind, size) in enumerate(families):
        seed = 1000 + 100 * round_index + number
        episodes.extend(parse_map_spec(f'{kind}:{per_family}:{seed}:{size}'))
    return episodes[:config.games] if len(episodes) > config.games else episodes


def teacher_scores(teacher, known: np.ndarray, robot, left: int) -> np.ndarray:
    """Return the teacher's move scores: a RolloutTeacher's, or 1 for a planner's own move."""
    if isinstance(teacher, RolloutTeacher):
        return teacher.move_scores(known, robot, left)
    scores = np.where(blocked_moves(known, robot), np.nan, 0.0)
    scores[teacher.act(known, robot, left)] = 1.0
    return scores


def feature_scores(features: np.ndarray, known: np.ndarray, robot) -> np.ndarray:
    """Return the move scores of a v4 feature's tour move: 1 for it, as `teacher_scores` would.

    The planner's own move is the feature's one-hot move, or 0 (up) where it holds no route.
    """
    scores = np.where(blocked_moves(known, robot), np.nan, 0.0)
    tour = features[EgocentricFeatures.TOUR_FIRST_MOVE]
    scores[int(np.argmax(tour)) if tour.any() else 0] = 1.0
    return scores


def label_share(model: Optional[str], episodes: Sequence[Episode], explore: float,
                seeds: Sequence[int], teacher_name: str = 'privileged-rollout',
                tie_rule: str = '', version: int = 3) -> Labels:
    """Play `episodes` and label every state with the privileged teacher's move scores.

    The driver is dqn+safety of `model`, or warnsdorff-bt when `model` is None; `tie_rule` names
    the rule file of a teacher that takes one (warnsdorff-learned), per family (`rule_for`).
    The states are the driver's own observations (of observation `version` without a model).
    """
    torch.set_num_threads(1)
    observation = make_observation(scale_spec(version))
    planes_out: List[np.ndarray] = []
    features_out: List[np.ndarray] = []
    scores_out: List[np.ndarray] = []
    for episode, seed in zip(episodes, seeds):
        rng = np.random.default_rng(seed)
        driver = (make_policy('dqn+safety', model=Path(model)) if model
                  else make_policy('warnsdorff-bt'))
        name = teacher_for(teacher_name, episode.obstacles.shape, episode.map_id)
        rule = rule_for(tie_rule, episode.map_id)
        rows, cols = episode.obstacles.shape
        game = CoverageGames(1, rows, cols)
        game.reset_game(0, episode.obstacles, episode.start, episode.budget)
        start = tuple(int(v) for v in game.robot[0])
        driver.reset(game.known[0], start, episode.budget)
        observation.reset([0])
        # The driver's own observation where it has one: each v4 observation plans a tour.
        seen = driver.observation if model else observation
        # known-tour's move is the v4 feature's: its planner teaches, one plan a state, and the
        # label is read from the feature just built (asking the planner again would plan again)
        own_tour = name == 'known-tour' and isinstance(seen, TourObservation)
        teacher = (RolloutTeacher(episode.obstacles) if name == 'privileged-rollout'
                   else TieBreakTeacher(episode.obstacles) if name == 'privileged-ties'
                   else seen.tour(0) if own_tour
                   else make_teacher(name, rule))
        teacher.reset(game.known[0], start, episode.budget)

        def decide(live: np.ndarray) -> np.ndarray:
            known, left = game.known[0], int(game.budget_left[0])
            robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
            if model:
                planes, features, q = driver.observe(known, robot, left)
                chosen = driver.decide(q, known, robot)
            else:
                built = observation.build(known[None], game.robot[:1].copy(), np.array([left]))
                planes, features = built[0][0], built[1][0]
                chosen = driver.act(known, robot, left)
            planes_out.append(planes)
            features_out.append(features)
            scores = (feature_scores(features, known, robot) if own_tour
                      else teacher_scores(teacher, known, robot, left))
            scores_out.append(scores.astype(np.float32))
            action = noisy(chosen, driver, known, robot, rng, explore)
            if not isinstance(teacher, RolloutTeacher) and scores[action] != 1.0:
                teacher.moved(action)  # the robot went elsewhere: the planner's plans follow it
            return np.array([action])
        play_games(game, decide)
    return np.stack(planes_out), np.stack(features_out), np.stack(scores_out)


def label_round(model: Optional[Path], episodes: List[Episode], explore: float, jobs: int,
                seed: int, ray: Optional[str] = None,
                teacher: str = 'privileged-rollout', tie_rule: str = '',
                version: int = 3) -> Labels:
    """Label `episodes`, split over `jobs` processes; the same set of labels for any split."""
    seeds = [seed * 100_003 + index for index in range(len(episodes))]
    # Interleaved shares: the large maps are spread over the processes.
    shares = [(str(model) if model else None, episodes[j::jobs], explore, seeds[j::jobs],
               teacher, tie_rule, version)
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
    if config.regret_learning_rate < 0:
        raise SystemExit(f'--regret-learning-rate {config.regret_learning_rate}: not below 0')
    if regret_rounds(config) and not 0.0 < config.regret_keep <= 1.0:
        raise SystemExit(f'--regret-keep {config.regret_keep}: a share in (0, 1]')
    if regret_rounds(config) and 'privileged' in config.teacher:
        raise SystemExit(f'--regret-games: the teacher plays on from both moves, so it must be a '
                         f'registered planner, not {config.teacher}')
    run_dir = runs / config.run_name
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(config.seed)
    torch.set_num_threads(1)
    spec = scale_spec(config.observation)
    network = make_network(spec)
    held_out = list(parse_map_spec(f'garden:{config.eval_maps}:500:{config.eval_size}'))
    log_path = run_dir / 'rounds.csv'
    done = sorted(int(p.stem.split('-')[1]) for p in run_dir.glob('network-*.pt'))
    if config.warm_start and not done:
        # A bare name that is not a file here is a shipped model (ccpp_v3_scale.pt).
        torch.save(warm_network(model_set(config.warm_start)[-1][1], spec).state_dict(),
                   run_dir / 'network-0.pt')
        empty = (np.zeros((0, spec.planes, spec.height, spec.width), np.uint8),
                 np.zeros((0, spec.features), np.float32), np.zeros((0, 4), np.float32))
        save_labels(run_dir / 'labels-0.npz', empty)
        print(f'round 0 is {config.warm_start}, warm-started')
        done = [0]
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
                              config.tie_rule, config.observation)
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
    if regret_rounds(config):
        return train_regret(config, run_dir, held_out, labels)
    return export_best(run_dir, spec, config.ensemble)


REGRET_ROUND_ZERO = 40
'Regret round K plays the games of round 40 + K: seeds no DAgger round of a run shares.'


def regret_rounds(config: ScaleConfig) -> List[int]:
    """Return the games of each regret round `config` asks for."""
    return [int(part) for part in config.regret_games.split(',') if part.strip()]


def regret_episodes(config: ScaleConfig, index: int) -> List[Episode]:
    """Return the games of regret round `index`."""
    games = regret_rounds(config)[index]
    per_round = [part for part in config.regret_families.split(';') if part.strip()]
    if not per_round:
        raise SystemExit('--regret-families: no family given (KIND:SIZE,...[;KIND:SIZE,...])')
    families = per_round[min(index, len(per_round) - 1)]
    return round_episodes(replace(config, games=games, families=families),
                          REGRET_ROUND_ZERO + index)


def best_round(run_dir: Path) -> int:
    """Return the DAgger round export_best would export alone."""
    with open(run_dir / 'rounds.csv') as stream:
        rows = list(csv.DictReader(stream))
    return int(min(rows, key=_rank)['round'])


def _rank(row):
    moves = float(row['eval_moves_per_cell'])
    return (-float(row['eval_safe_coverage']), moves if moves == moves else float('inf'))


def label_departures(config: ScaleConfig, run_dir: Path, index: int, driver: Path) -> Labels:
    """Label regret round `index`'s departures of `driver`; return and save regret-K.npz.

    Each share's labels are kept in regret-K-shares/ as it finishes, so an interrupted round
    labels only the shares it lacks. The shares are fixed (ccpp_learning.regret.SHARES), so the
    labels are the same for any --jobs.
    """
    path = run_dir / f'regret-{index}.npz'
    if path.is_file():
        return load_labels(path)
    parts_dir = run_dir / f'regret-{index}-shares'
    parts_dir.mkdir(exist_ok=True)
    shares = shares_of(regret_episodes(config, index))
    todo = [j for j in range(len(shares)) if not (parts_dir / f'{j:02d}.npz').is_file()]
    fanout = FanOut(config.jobs, config.ray or None)
    try:
        getters = fanout.submit_all(departure_labels, [
            (str(driver), config.teacher, shares[j], config.tie_rule, config.regret_keep)
            for j in todo])
        for j, get in tqdm(zip(todo, getters), desc=f'regret round {index}', total=len(shares),
                           initial=len(shares) - len(todo), unit='share'):
            part = get()  # (planes, features, scores, ...): training reads the first three
            names = ('planes', 'features', 'scores')
            with open(parts_dir / f'{j:02d}.npz.tmp', 'wb') as handle:
                np.savez(handle, **(dict(zip(names, part[:3])) if part else {'empty': True}))
            (parts_dir / f'{j:02d}.npz.tmp').replace(parts_dir / f'{j:02d}.npz')
    finally:
        fanout.close()
    parts = []
    for j in range(len(shares)):
        with np.load(parts_dir / f'{j:02d}.npz') as data:
            if 'empty' not in data:
                parts.append((data['planes'], data['features'], data['scores']))
    labels = tuple(np.concatenate([part[i] for part in parts]) for i in range(3))
    save_labels(path, labels)  # type: ignore[arg-type]
    for share in parts_dir.glob('*.npz'):
        share.unlink()
    parts_dir.rmdir()
    return labels  # type: ignore[return-value]


def train_regret(config: ScaleConfig, run_dir: Path, held_out: List[Episode],
                 dagger: List[Labels]) -> Path:
    """Run (or resume) the regret rounds after the DAgger rounds; export the last as policy.pt.

    `dagger` holds the labels of the DAgger rounds, in order.
    """
    spec = scale_spec(config.observation)
    start = config.regret_start if config.regret_start >= 0 else best_round(run_dir)
    if start >= len(dagger):
        raise SystemExit(f'--regret-start {start}: the run has {len(dagger)} DAgger rounds')
    pooled = tuple(np.concatenate([part[i] for part in dagger[:start + 1]]) for i in range(3))
    # The study's seeds (scripts/tie_study.py fine-tune): the sample and the batches.
    chosen = np.random.default_rng(5).choice(len(pooled[2]),
                                             min(config.regret_sample, len(pooled[2])),
                                             replace=False)
    sample = tuple(array[chosen] for array in pooled)
    del pooled
    log_path = run_dir / 'regret_rounds.csv'
    driver = run_dir / f'policy-{start}.pt'
    departures: List[Labels] = []
    rounds = regret_rounds(config)
    for index in range(len(rounds)):
        # regret-network-K.pt is written last: a round without it is (re)done from its labels.
        network_path = run_dir / f'regret-network-{index}.pt'
        exported = run_dir / f'regret-policy-{index}.pt'
        began = time.time()
        new = label_departures(config, run_dir, index, driver)
        departures.append(new)
        driver = exported
        if network_path.is_file():
            continue
        network = make_network(spec)
        network.load_state_dict(torch.load(run_dir / f'network-{start}.pt'))
        before = agreement(network, new)
        labels = tuple(np.concatenate([sample[i]] + [part[i] for part in departures]
                                      * config.regret_repeat) for i in range(3))
        losses = fine_tune(network, labels,  # type: ignore[arg-type]
                           config.regret_epochs,
                           config.regret_learning_rate or config.learning_rate, config.margin,
                           seed=7)
        export_policy(network, spec, exported,
                      {'trained_by': 'ccpp-train-scale', 'regret_round': index,
                       'fine_tunes_round': start, 'config': asdict(config)})
        moves, alone, safe = evaluate(exported, held_out)
        row = {'regret_round': index, 'games': rounds[index], 'departures': len(new[2]),
               'labels': len(labels[2]), 'agreement_before': round(before, 4),
               'agreement': round(agreement(network, new), 4), 'loss': round(losses[-1], 5),
               'eval_moves_per_cell': round(moves, 4), 'eval_alone_coverage': round(alone, 4),
               'eval_safe_coverage': round(safe, 4), 'seconds': round(time.time() - began, 1)}
        append_row(log_path, row)
        torch.save(network.state_dict(), network_path)
        tqdm.write(str(row))
    network = make_network(spec)
    network.load_state_dict(torch.load(run_dir / f'regret-network-{len(rounds) - 1}.pt'))
    path = export_policy(network, spec, run_dir / 'policy.pt',
                         {'trained_by': 'ccpp-train-scale', 'regret_round': len(rounds) - 1,
                          'fine_tunes_round': start, 'config': asdict(config)})
    print(f'exported {path}: regret round {len(rounds) - 1} (fine-tuned from round {start})')
    return path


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

    best = min(rows, key=_rank)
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
