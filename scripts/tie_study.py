"""Can the network learn what warnsdorff-ties knows? The study behind docs/benchmark.md §1b.

Nine commands, each printing the figures the docs quote (all on training maps or the tuning seeds
21 and 22, never the benchmark's seeds 11 and 7):

    python scripts/tie_study.py dagger-round FAMILIES GAMES ROUND OUT.npz [--driver POLICY.pt]
        one DAgger round: the driver (dqn+safety, 5 % noise) plays ccpp-train-scale's games of
        ROUND, warnsdorff-ties labels every state it reaches (from what the robot knows)
    python scripts/tie_study.py fine-tune LABELS.npz[,...] NAME --maps SPEC,... [--lr --epochs]
        fine-tune the shipped v3 on those labels, then dqn+safety per map set against
        warnsdorff-bt and warnsdorff-ties, game by game
    python scripts/tie_study.py record FAMILIES GAMES SEED OUT.npz
        warnsdorff-ties plays; every tie it meets is kept with its observation, the rollout score
        of each tied move and warnsdorff-bt's own choice (the first in its order)
    python scripts/tie_study.py probe TIES.npz [--held-out-from 16 --loss margin|rank
                                               --train-games N --train-extra MORE.npz ...]
        fine-tune v3 on the ties of the first games of each family (and MORE); score the rest
    python scripts/tie_study.py probe-view TIES.npz [--radius 16 --symmetries ...]
        a CNN on the known map at full resolution around the robot, told warnsdorff-bt's own
        choice, trained on the same ties; and two simple rules (the longest or shortest ray)
    python scripts/tie_study.py escapes SPEC [--policies A,B]
        where each planner's extra moves go: its walks back over covered cells, by length
    python scripts/tie_study.py tour-teacher SPEC [--every 40 --seconds 1.0]
        the offline tour as a teacher: at states v3 drives to, the first move of an LKH-3 path
        through every unvisited cell of the true map, solved twice with two seeds

FAMILIES is 'garden:32,rooms:40,...' (kind:side). Nothing here is shipped; it is kept so that
every figure of the study can be rerun. The study's figures were measured with the v3 of that
time, trained by DAgger from warnsdorff-bt (`ccpp-train-scale --run-name scale-v3-big ...`,
docs/training.md); the shipped v3 is now trained from warnsdorff-learned, so pass the earlier
one's policy file as --driver, or export it to V3's place, to rerun them.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import json
from pathlib import Path
import time
from typing import List

import numpy as np
import torch

from ccpp_learning.bench import for_episode, make_bench_policy
from ccpp_learning.dagger import fine_tune, load_labels, save_labels, set_margin_loss
from ccpp_learning.evaluation import sign_test, summarise
from ccpp_learning.offline import grid_distances, route, solve_open_path
from ccpp_learning.regret import departure_labels, play_departures, shares_of
from ccpp_learning.scale_dagger import label_round, round_episodes, ScaleConfig
from ccpp_learning.tie_cem import family_specs
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import MultiScaleObservation
from ccpp_planner.dqn.policy_file import export_policy, policy_members, policy_weights
from ccpp_planner.game.coverage_game import reachable_cells
from ccpp_planner.game.grid import ACTION_STEPS, FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.game.search import action_towards
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.dqn import MODEL_SET, model_set
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy
from ccpp_planner.policies.rollout import WarnsdorffTiesPlanner

V3 = model_set(MODEL_SET['ccpp'])[-1][1]  # the shipped network for robot-sized areas
KNOWN_SIDE, OUTSIDE = 64, 255  # `record` keeps each tie's known map in a 64 × 64 square
MOVE_COST = 1e-3  # RolloutPlanner's: a rollout scores cells covered minus 1e-3 a move


def shipped_v3() -> torch.nn.Module:
    network = make_network(MultiScaleObservation().spec, policy_members(V3))
    network.load_state_dict(policy_weights(V3, network))
    network.eval()
    return network


# --- DAgger from warnsdorff-ties ------------------------------------------------------------

def dagger_round(args) -> None:
    episodes = round_episodes(ScaleConfig(games=args.games, families=args.families), args.round)
    start = time.time()
    labels = label_round(Path(args.driver), episodes, 0.05, args.jobs, 1 + args.round,
                         teacher=args.teacher)
    save_labels(Path(args.out), labels)
    print(f'{len(labels[2])} labels from {len(episodes)} games in {time.time() - start:.0f} s')


def fine_tune_and_score(args) -> None:
    torch.set_num_threads(args.jobs)
    network = shipped_v3()
    parts = [load_labels(Path(p)) for p in args.labels.split(',')]
    labels = tuple(np.concatenate([part[i] for part in parts]) for i in range(3))
    if args.sample:
        chosen = np.random.default_rng(5).choice(len(labels[2]), args.sample, replace=False)
        labels = tuple(array[chosen] for array in labels)
    extra = [load_labels(Path(p)) for p in args.extra.split(',') if p] * args.repeat
    labels = tuple(np.concatenate([labels[i]] + [part[i] for part in extra]) for i in range(3))
    losses = fine_tune(network, labels, args.epochs, args.lr, 0.2, seed=7)
    print(f'{args.name}: {len(labels[2])} labels, epoch losses {np.round(losses, 4).tolist()}')
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = export_policy(network, MultiScaleObservation().spec, out / f'{args.name}-policy.pt')
    torch.set_num_threads(1)
    for spec in args.maps.split(','):
        episodes = list(parse_map_spec(spec))
        mine = [play_episode(make_policy('dqn+safety', model=model), e) for e in episodes]
        alone = summarise([play_episode(make_policy('dqn', model=model), e)
                           for e in episodes])['coverage_mean']
        line = [f'{spec}: dqn+safety {summarise(mine)["moves_per_cell_at_full"]:.4f}, '
                f'alone {100 * alone:.1f} %']
        for reference in [r for r in args.references.split(',') if r]:
            theirs = [play_episode(make_policy(reference), e) for e in episodes]
            versus = sign_test(mine, theirs)
            line.append(f'{reference} {summarise(theirs)["moves_per_cell_at_full"]:.4f} '
                        f'(better {versus["better"]} / worse {versus["worse"]})')
        print('; '.join(line), flush=True)


# --- the ties alone -------------------------------------------------------------------------

class TieRecorder(WarnsdorffTiesPlanner):
    """warnsdorff-ties that keeps each tie: observation, tied moves' rollout scores, first."""

    def __init__(self) -> None:
        super().__init__(0)
        self.observation = MultiScaleObservation()
        self.ties_seen: List[tuple] = []

    def reset(self, known, robot, budget_left):
        self.observation = MultiScaleObservation()  # a fresh heading
        return super().reset(known, robot, budget_left)

    def act(self, known, robot, budget_left):
        self.current = self.observation.build(known[None], np.array([robot]),
                                              np.array([budget_left]))
        return super().act(known, robot, budget_left)

    def settle_tie(self, tied, known, robot):
        scores = self.tie_scores(known, robot, tied)
        kept = np.full(4, np.nan, dtype=np.float32)
        kept[tied] = scores[tied]
        self.ties_seen.append((self.current[0][0], self.current[1][0], kept, tied[0],
                               padded_known(known), tuple(robot)))
        return max(tied, key=lambda action: scores[action])


def record_game(spec: str) -> List[tuple]:
    recorder = TieRecorder()
    for episode in parse_map_spec(spec):
        play_episode(recorder, episode)
    return [tie + (spec,) for tie in recorder.ties_seen]


def padded_known(known: np.ndarray) -> np.ndarray:
    """Return the known map in a KNOWN_SIDE square from its top-left corner, OUTSIDE beyond."""
    square = np.full((KNOWN_SIDE, KNOWN_SIDE), OUTSIDE, dtype=np.uint8)
    square[:known.shape[0], :known.shape[1]] = known
    return square


def record(args) -> None:
    specs = family_specs(args.families, args.seed, args.games)
    start = time.time()
    with ProcessPoolExecutor(args.jobs) as pool:
        ties = [tie for part in pool.map(record_game, specs) for tie in part]
    scores, first = np.stack([t[2] for t in ties]), np.array([t[3] for t in ties])
    np.savez(args.out, planes=np.stack([t[0] for t in ties]),
             features=np.stack([t[1] for t in ties]), scores=scores, first=first,
             known=np.stack([t[4] for t in ties]), robot=np.array([t[5] for t in ties]),
             game=np.array([t[6] for t in ties]))
    best = np.nanmax(scores, axis=1)
    disputed = best - scores[np.arange(len(ties)), first] > 1e-6
    print(f'{len(ties)} ties in {len(specs)} games ({time.time() - start:.0f} s); the rollout '
          f'overrules the first in its order in {disputed.sum()} ({100 * disputed.mean():.1f} %)')


def tie_outcomes(scores: np.ndarray):
    """Return which moves of each tie are the rollout's best, and each move's regret.

    Regret is in moves, capped at 50 (a rollout that misses a cell scores 1000 moves worse);
    moves not in the tie get the cap.
    """
    best = np.nanmax(scores, axis=1, keepdims=True)
    played = np.nan_to_num(scores, nan=-1e9)
    return np.abs(played - best) < 1e-6, np.minimum(best - played, 0.05) / MOVE_COST


def score_ties(network, planes, features, scores, first, tag: str) -> None:
    with torch.no_grad():
        q = np.concatenate([network(torch.from_numpy(planes[i:i + 1024]).float(),
                                    torch.from_numpy(features[i:i + 1024])).numpy()
                            for i in range(0, len(scores), 1024)])
    q = np.where(np.isnan(scores), -np.inf, q)
    is_best, regret = tie_outcomes(scores)
    rows, pick = np.arange(len(scores)), q.argmax(axis=1)
    disputed = ~is_best[rows, first]
    print(f'{tag}: {len(scores)} ties, a best move {is_best[rows, pick].mean():.4f} (the first '
          f'in order: {is_best[rows, first].mean():.4f}); of {disputed.sum()} disputed '
          f'{is_best[rows, pick][disputed].mean():.4f}; leaves the first in '
          f'{(pick != first).mean():.4f}; regret {regret[rows, pick].mean():.3f} moves a tie '
          f'(the first: {regret[rows, first].mean():.3f})', flush=True)


def rank_loss(q: torch.Tensor, scores: torch.Tensor) -> torch.Tensor:
    """Each tied move's Q below the best tied move's by its rollout regret (moves / 10, ≤ 1)."""
    legal = ~torch.isnan(scores)
    value = torch.nan_to_num(scores, nan=0.0) / MOVE_COST
    best = torch.where(legal, value, torch.full_like(value, -1e9)).max(1, keepdim=True).values
    gap = torch.clamp(best - value, max=10.0) / 10.0
    q_best = torch.where(legal & (gap == 0), q, torch.full_like(q, -1e9)).max(1, keepdim=True)
    residual = q - (q_best.values.detach() - gap)
    return torch.where(legal, residual ** 2, torch.zeros_like(q)).sum(1).mean()


def probe(args) -> None:
    torch.set_num_threads(args.jobs)
    data = np.load(args.ties)
    planes, features, scores, first = (data[k] for k in ('planes', 'features', 'scores', 'first'))
    game_number = np.array([int(spec.split(':')[2]) % 100 for spec in data['game']])
    train_games = args.held_out_from if args.train_games is None else args.train_games
    train, test = game_number < train_games, game_number >= args.held_out_from
    for extra in args.train_extra:  # more training ties, from other seeds' games
        more = np.load(extra)
        planes, features, scores, first = (np.concatenate([a, more[k]]) for a, k in zip(
            (planes, features, scores, first), ('planes', 'features', 'scores', 'first')))
        train = np.concatenate([train, np.ones(len(more['first']), dtype=bool)])
        test = np.concatenate([test, np.zeros(len(more['first']), dtype=bool)])
    print(f'{train.sum()} training ties, {test.sum()} held-out')
    network = shipped_v3()
    score_ties(network, planes[test], features[test], scores[test], first[test], 'v3')
    tensors = [torch.from_numpy(a[train]) for a in (planes, features, scores)]
    optimizer = torch.optim.Adam(network.parameters(), lr=args.lr)
    generator = torch.Generator().manual_seed(0)
    for epoch in range(args.epochs):
        network.train()
        order = torch.randperm(len(tensors[2]), generator=generator)
        for begin in range(0, len(order), 256):
            index = order[begin:begin + 256]
            q = network(tensors[0][index].float(), tensors[1][index])
            loss = (set_margin_loss(q, tensors[2][index], 0.2) if args.loss == 'margin'
                    else rank_loss(q, tensors[2][index]))
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        network.eval()
        score_ties(network, planes[test], features[test], scores[test], first[test],
                   f'epoch {epoch + 1}, held-out games')


# --- the ties from a full-resolution view -----------------------------------------------------

class TieViewNet(torch.nn.Module):
    """A small CNN that scores the four moves from the known map at full resolution.

    Besides the view around the robot it is told the tied moves and warnsdorff-bt's own choice.
    """

    def __init__(self, extra: int) -> None:
        super().__init__()
        nn = torch.nn
        self.conv = nn.Sequential(
            nn.Conv2d(4, 32, 3, padding=1), nn.ReLU(), nn.Conv2d(32, 32, 3, padding=1), nn.ReLU(),
            nn.MaxPool2d(2), nn.Conv2d(32, 64, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(64, 64, 3, padding=1), nn.ReLU(), nn.AdaptiveAvgPool2d(4), nn.Flatten())
        self.head = nn.Sequential(nn.Linear(64 * 16 + 8 + extra, 256), nn.ReLU(),
                                  nn.Linear(256, 4))

    def forward(self, view: torch.Tensor, extra: torch.Tensor) -> torch.Tensor:
        return self.head(torch.cat([self.conv(view), extra], 1))


def views(known: np.ndarray, robot: np.ndarray, radius: int) -> np.ndarray:
    """Egocentric full-resolution crops: obstacle or outside, free, visited, unknown."""
    side = 2 * radius + 1
    padded = np.pad(known, ((0, 0), (radius, radius), (radius, radius)), constant_values=OUTSIDE)
    crops = np.stack([padded[i, r:r + side, c:c + side] for i, (r, c) in enumerate(robot)])
    return np.stack([(crops == OUTSIDE) | (crops == OBSTACLE), crops == FREE, crops == VISITED,
                     crops == UNKNOWN], 1).astype(np.float32)


def symmetry(turns: int, mirror: bool) -> np.ndarray:
    """Return where each move goes when the view is mirrored and turned.

    The view is mirrored left-right first, then turned `turns` quarter turns as np.rot90 turns
    it; entry m is the index of move m (up, down, left, right) afterwards.
    """
    moved = []
    for step in ACTION_STEPS:
        row, col = int(step[0]), int(-step[1] if mirror else step[1])
        for _ in range(turns):
            row, col = -col, row
        moved.append(next(a for a, s in enumerate(ACTION_STEPS.tolist()) if s == [row, col]))
    return np.array(moved)


def transformed(view: np.ndarray, turns: int, mirror: bool) -> np.ndarray:
    return np.ascontiguousarray(np.rot90(view[..., ::-1] if mirror else view, turns, (-2, -1)))


def ray_lengths(known: np.ndarray, robot, moves) -> dict:
    """Return, for each move, the not-yet-visited cells (free or unknown) straight ahead.

    The ray stops at a visited cell, an obstacle or the map's edge: the simple rules' feature.
    """
    rays = {}
    for move in moves:
        (row, col), length = robot, 0
        while True:
            row, col = row + ACTION_STEPS[move][0], col + ACTION_STEPS[move][1]
            inside = 0 <= row < known.shape[0] and 0 <= col < known.shape[1]
            if not inside or known[row, col] not in (UNKNOWN, FREE):
                break
            length += 1
        rays[move] = length
    return rays


def probe_view(args) -> None:
    torch.set_num_threads(args.jobs)
    names = ('known', 'robot', 'scores', 'first', 'features')
    parts = [np.load(path) for path in [args.ties] + args.train_extra]
    known, robot, scores, first, features = (np.concatenate([p[k] for p in parts]) for k in names)
    # Held out: the games numbered from --held-out-from of the first file; the extra files train.
    game = np.concatenate([np.array([int(spec.split(':')[2]) % 100 for spec in parts[0]['game']])]
                          + [np.zeros(len(p['first']), dtype=int) for p in parts[1:]])
    tied = ~np.isnan(scores)
    chosen = tied.sum(1) >= 2  # the few ties of one move left are not choices
    known, robot, scores, first, tied, features, game = (
        a[chosen] for a in (known, robot, scores, first, tied, features, game))
    is_best, regret = tie_outcomes(scores)
    test = game >= args.held_out_from
    rows = np.where(test)[0]
    disputed = ~is_best[rows, first[rows]]

    def report(pick: np.ndarray, tag: str) -> None:
        right = is_best[rows, pick]
        print(f'{tag}: a best move {right.mean():.4f}; of {disputed.sum()} disputed '
              f'{right[disputed].mean():.3f}; leaves the first '
              f'{(pick != first[rows]).mean():.3f}; regret {regret[rows, pick].mean():.3f} '
              'moves a tie', flush=True)

    report(first[rows], 'always the first in order')
    for rule, sign in (('the longest ray', 1), ('the shortest ray', -1)):
        picks = []
        for i in rows:
            rays = ray_lengths(known[i], robot[i], np.where(tied[i])[0])
            picks.append(max(rays, key=lambda m: (sign * rays[m], m == first[i])))
        report(np.array(picks), f'rule: {rule} of not-yet-visited cells')

    view = views(known, robot, args.radius)
    hint = np.concatenate([np.eye(4, dtype=np.float32)[first], tied.astype(np.float32)], 1)
    network = TieViewNet(0 if args.symmetries else features.shape[1])
    optimizer = torch.optim.Adam(network.parameters(), lr=args.lr, weight_decay=1e-4)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)

    def batch(index, turns=0, mirror=False):
        v, h, b, t = view[index], hint[index], is_best[index], tied[index]
        if turns or mirror:
            back = np.argsort(symmetry(turns, mirror))  # new move m was move back[m]
            v = transformed(v, turns, mirror)
            h = np.concatenate([h[:, :4][:, back], h[:, 4:][:, back]], 1)
            b, t = b[:, back], t[:, back]
        if not args.symmetries:
            h = np.concatenate([h, features[index]], 1)
        return torch.from_numpy(v), torch.from_numpy(h), torch.from_numpy(b), torch.from_numpy(t)

    train = np.where(~test)[0]
    print(f'{len(train)} training ties, {len(rows)} held-out; view {2 * args.radius + 1} cells '
          f'a side, {"the 8 symmetries" if args.symmetries else "with v3 features"}')
    for epoch in range(args.epochs):
        network.train()
        rng.shuffle(train)
        for begin in range(0, len(train), 128):
            turns, mirror = ((int(rng.integers(4)), bool(rng.integers(2))) if args.symmetries
                             else (0, False))
            v, h, b, t = batch(train[begin:begin + 128], turns, mirror)
            q = network(v, h).masked_fill(~t, -1e9)
            target = b.float() / b.float().sum(1, keepdim=True)
            loss = -(target * torch.log_softmax(q, 1)).sum(1).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        network.eval()
        with torch.no_grad():
            v, h, _, t = batch(rows)
            pick = network(v, h).masked_fill(~t, -1e9).argmax(1).numpy()
        report(pick, f'epoch {epoch + 1}, held-out games')


# --- where the extra moves go ---------------------------------------------------------------

def trips(covered_after_move: List[int]) -> List[int]:
    """Return the lengths of the runs of moves that cover no new cell (the walks back)."""
    lengths, run = [], 0
    for before, after in zip(covered_after_move, covered_after_move[1:]):
        if after > before:
            if run:
                lengths.append(run)
            run = 0
        else:
            run += 1
    return lengths + ([run] if run else [])


def escape_game(job) -> List[int]:
    name, episode = job
    policy = make_bench_policy(name, 0, {'offline_seconds': 5.0})  # 5 s a map, as the bench's
    return trips(play_episode(for_episode(policy, episode), episode).coverage_after_move)


def escapes(args) -> None:
    episodes = list(parse_map_spec(args.maps))
    cells = sum(int(reachable_cells(np.asarray(e.obstacles, bool), e.start).sum()) - 1
                for e in episodes)
    for name in args.policies.split(','):
        with ProcessPoolExecutor(args.jobs) as pool:
            lengths = np.array([n for part in pool.map(escape_game, [(name, e) for e in episodes])
                                for n in part])
        print(f'{args.maps} {name}: {lengths.sum() / cells:.4f} walk-back moves a reachable '
              f'cell in {len(lengths)} walks back (median {np.median(lengths):.0f} moves); walks '
              f'of 10 or more moves hold {lengths[lengths >= 10].sum() / lengths.sum():.3f} of '
              f'them, of 30 or more {lengths[lengths >= 30].sum() / lengths.sum():.3f}',
              flush=True)


# --- the offline tour as a teacher ----------------------------------------------------------

class TourLabeller(Policy):
    """Drives with dqn+safety; every `every` moves labels the state with the tour's first move."""

    def __init__(self, episode, every: int, seconds: float) -> None:
        self.driver = make_policy('dqn+safety')
        self.every, self.seconds = every, seconds
        self.cells = np.argwhere(reachable_cells(np.asarray(episode.obstacles, bool),
                                                 episode.start))
        self.index = {(int(r), int(c)): i for i, (r, c) in enumerate(self.cells)}
        self.distances, self.predecessors = grid_distances(self.cells)
        self.labels: List[tuple] = []
        self.moves = 0

    def reset(self, known, robot, budget_left):
        self.driver.reset(known, robot, budget_left)
        self.moves = 0

    def tour_move(self, known, robot, seed: int):
        unvisited = [i for i, (r, c) in enumerate(self.cells.tolist())
                     if known[r, c] != VISITED and (r, c) != tuple(robot)]
        if not unvisited:
            return None
        cities = [self.index[tuple(robot)]] + unvisited
        order = solve_open_path(self.distances[np.ix_(cities, cities)], 0, self.seconds, seed)
        step = route(self.predecessors, cities[0], cities[order[1]])[0]
        return action_towards(robot, (int(self.cells[step, 0]), int(self.cells[step, 1])))

    def act(self, known, robot, budget_left):
        q = self.driver.q_values(known, robot, budget_left)
        move = self.driver.decide(q, known, robot)
        if self.moves % self.every == 0:
            start = time.time()
            first, second = self.tour_move(known, robot, 1), self.tour_move(known, robot, 2)
            if first is not None:
                self.labels.append((first, second, int(np.argmax(q)),
                                    (time.time() - start) / 2))
        self.moves += 1
        return move


def tour_game(job) -> List[tuple]:
    spec, every, seconds = job
    labels: List[tuple] = []
    for episode in parse_map_spec(spec):
        labeller = TourLabeller(episode, every, seconds)
        play_episode(labeller, episode)
        labels += labeller.labels
    return labels


def tour_teacher(args) -> None:
    kind, games, seed, side = args.spec.split(':')
    jobs = [(f'{kind}:1:{int(seed) * 1000 + game}:{side}', args.every, args.seconds)
            for game in range(int(games))]
    with ProcessPoolExecutor(args.jobs) as pool:
        labels = np.array([label for part in pool.map(tour_game, jobs) for label in part])
    print(json.dumps({'spec': args.spec, 'states': len(labels),
                      'teacher_agrees_with_itself': round(float(np.mean(
                          labels[:, 0] == labels[:, 1])), 3),
                      'v3_agrees_with_teacher': round(float(np.mean(
                          labels[:, 2] == labels[:, 0])), 3),
                      'seconds_a_label': round(float(np.mean(labels[:, 3])), 2)}))


# --- what the student's departures from its teacher cost (ccpp_learning.regret) -----------

def departures_game(job) -> dict:
    """Play one game with the driver; the regret of each move where the teacher would differ."""
    driver_file, teacher_name, episode = job
    torch.set_num_threads(1)
    moves, found = play_departures(driver_file, lambda: make_policy(teacher_name), episode)
    alone = play_episode(make_policy(teacher_name), episode)
    return {'moves': moves, 'teacher_moves': alone.moves, 'cells': alone.reachable - 1,
            'regrets': [int(after[0] - after[1]) for *_, after in found]}


def regret_share(job) -> tuple:
    """Label the departures of the driver from the teacher in `episodes` (regret_labels)."""
    driver_file, teacher_name, episodes = job
    return departure_labels(driver_file, teacher_name, episodes) or ()


def regret_labels(args) -> None:
    episodes = round_episodes(ScaleConfig(games=args.games, families=args.families), args.round)
    shares = shares_of(episodes)
    start, parts = time.time(), []
    with ProcessPoolExecutor(args.jobs) as pool:
        for part in pool.map(regret_share, [(args.driver, args.teacher, s) for s in shares]):
            if part:
                parts.append(part)
    planes, features, regret, imitate, regrets = (np.concatenate([p[i] for p in parts])
                                                  for i in range(5))
    save_labels(Path(args.out + '-regret.npz'), (planes, features, regret))
    save_labels(Path(args.out + '-teacher.npz'), (planes, features, imitate))
    print(json.dumps({'families': args.families, 'games': len(episodes), 'round': args.round,
                      'departures': len(regrets), 'seconds': round(time.time() - start),
                      'regret_below_zero': round(float(np.mean(regrets < 0)), 3),
                      'regret_zero': round(float(np.mean(regrets == 0)), 3),
                      'regret_above_zero': round(float(np.mean(regrets > 0)), 3)}))


def departures(args) -> None:
    episodes = list(parse_map_spec(args.maps))
    with ProcessPoolExecutor(args.jobs) as pool:
        games = list(pool.map(departures_game,
                              [(args.driver, args.teacher, e) for e in episodes]))
    regret = np.array([r for g in games for r in g['regrets']])
    moves = np.array([g['moves'] for g in games])
    teacher = np.array([g['teacher_moves'] for g in games])
    gap = moves - teacher
    summed = np.array([sum(g['regrets']) for g in games])
    cells = np.array([g['cells'] for g in games])
    print(json.dumps({
        'maps': args.maps, 'teacher': args.teacher,
        'student_moves_per_cell': round(float(np.mean(moves / cells)), 4),
        'teacher_moves_per_cell': round(float(np.mean(teacher / cells)), 4),
        'departures_per_game': round(len(regret) / len(games), 1),
        'share_of_moves': round(len(regret) / int(moves.sum()), 4),
        'regret_below_zero': round(float(np.mean(regret < 0)), 3),
        'regret_zero': round(float(np.mean(regret == 0)), 3),
        'regret_above_zero': round(float(np.mean(regret > 0)), 3),
        'regret_quantiles_5_25_50_75_95': np.percentile(regret, [5, 25, 50, 75, 95]).tolist(),
        'moves_lost_per_game': round(float(regret[regret > 0].sum()) / len(games), 1),
        'moves_saved_per_game': round(float(-regret[regret < 0].sum()) / len(games), 1),
        'student_less_teacher_moves_per_game': round(float(gap.mean()), 2),
        'summed_regret_per_game': round(float(summed.mean()), 2)}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--jobs', type=int, default=2)
    commands = parser.add_subparsers(dest='command', required=True)
    c = commands.add_parser('dagger-round')
    c.add_argument('families')
    c.add_argument('games', type=int)
    c.add_argument('round', type=int)
    c.add_argument('out')
    c.add_argument('--driver', default=str(V3))
    c.add_argument('--teacher', default='warnsdorff-ties', help='a registered planner')
    c.set_defaults(run=dagger_round)
    c = commands.add_parser('fine-tune')
    c.add_argument('labels')
    c.add_argument('name')
    c.add_argument('--maps', default='garden:12:21:32,rooms:6:21:40,field:6:21:48')
    c.add_argument('--lr', type=float, default=3e-4)
    c.add_argument('--epochs', type=int, default=4)
    c.add_argument('--out-dir', default='runs/tie-study')
    c.add_argument('--references', default='warnsdorff-bt,warnsdorff-ties')
    c.add_argument('--sample', type=int, default=0, help='fine-tune on this many of LABELS')
    c.add_argument('--extra', default='', help='more labels (.npz,...), not sampled')
    c.add_argument('--repeat', type=int, default=1, help='times the extra labels are repeated')
    c.set_defaults(run=fine_tune_and_score)
    c = commands.add_parser('record')
    c.add_argument('families')
    c.add_argument('games', type=int)
    c.add_argument('seed', type=int)
    c.add_argument('out')
    c.set_defaults(run=record)
    c = commands.add_parser('probe')
    c.add_argument('ties')
    c.add_argument('--lr', type=float, default=3e-4)
    c.add_argument('--epochs', type=int, default=6)
    c.add_argument('--held-out-from', type=int, default=16)
    c.add_argument('--loss', choices=('margin', 'rank'), default='margin')
    c.add_argument('--train-games', type=int, help='train on the games numbered below this')
    c.add_argument('--train-extra', nargs='*', default=[], help='more training ties (.npz)')
    c.set_defaults(run=probe)
    c = commands.add_parser('probe-view')
    c.add_argument('ties', help='ties recorded by `record`, with their known maps')
    c.add_argument('--radius', type=int, default=16)
    c.add_argument('--symmetries', action='store_true', help='train on the 8 mirrored turns')
    c.add_argument('--lr', type=float, default=1e-3)
    c.add_argument('--epochs', type=int, default=12)
    c.add_argument('--held-out-from', type=int, default=16)
    c.add_argument('--train-extra', nargs='*', default=[], help='more training ties (.npz)')
    c.set_defaults(run=probe_view)
    c = commands.add_parser('escapes')
    c.add_argument('maps', help="a --maps spec, as ccpp-bench's")
    c.add_argument('--policies', default='warnsdorff-bt,warnsdorff-ties,dqn+safety,offline')
    c.set_defaults(run=escapes)
    c = commands.add_parser('tour-teacher')
    c.add_argument('spec', help='kind:games:seed:side: the first map of seeds seed × 1000 + '
                   '0 .. games − 1')
    c.add_argument('--every', type=int, default=40)
    c.add_argument('--seconds', type=float, default=1.0)
    c.set_defaults(run=tour_teacher)
    c = commands.add_parser('regret-labels')
    c.add_argument('families')
    c.add_argument('games', type=int)
    c.add_argument('round', type=int)
    c.add_argument('out', help='prefix of the two label files')
    c.add_argument('--driver', default='', help='a policy file (default: the shipped set)')
    c.add_argument('--teacher', default='warnsdorff-learned', help='a registered planner')
    c.set_defaults(run=regret_labels)
    c = commands.add_parser('departures')
    c.add_argument('maps', help="a --maps spec, as ccpp-bench's")
    c.add_argument('--driver', default='', help='a policy file (default: the shipped set)')
    c.add_argument('--teacher', default='warnsdorff-learned', help='a registered planner')
    c.set_defaults(run=departures)
    args = parser.parse_args()
    args.run(args)


if __name__ == '__main__':
    main()
