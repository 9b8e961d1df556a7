r"""What the unseen cells beside the known map are worth to known-tour-ties, and a guess of them.

known-tour-ties plans its tour over the cells the robot knows. This study gives its planner
more than that, on the games of `ccpp-bench --maps SPEC`, and prints moves per reachable cell
game by game against known-tour-ties itself:

- `every`: the tour planned on the true map (visited cells as the robot visited them). Not a
  robot planner: what knowing the whole map is worth to the same tour.
- `band`: the true free cells among the unknown cells within `--band` cells (4-connected) of
  the known traversable cells, added to the map the tour is planned on. Not a robot planner
  either: what a perfect guess of the near unseen cells is worth.
- `ties`: known-tour-ties' tied first moves onto unvisited cells settled by an open path over
  the 160 nearest unvisited cells of the true map (LKH-3): what a perfect tie rule is worth.
- `guess`: the `band` cells that a small convolutional network, trained here on known maps of
  training floors, calls free with probability above `--threshold`. A robot could run this one.

    python scripts/band_study.py play --maps indoor:10:21:48 --mode every --out every.json
    python scripts/band_study.py snapshots --games 250 --seed 5000 --out train.npz
    python scripts/band_study.py snapshots --games 20 --seed 7000 --out validation.npz
    python scripts/band_study.py train --data train.npz --validation validation.npz \
        --epochs 4 --out guess.pt
    python scripts/band_study.py play --maps indoor:10:21:48 --mode guess --model guess.pt \
        --threshold 0.9 --out guess.json
    python scripts/band_study.py compare base.json guess.json

`play --mode plan` is known-tour-ties itself. `snapshots` plays warnsdorff-bt (fast, and its
known maps look like any planner's: a band of the 5 x 5 view around the path) on one rooms
floor and one indoor floor per seed from `--seed` on (training seeds, never a benchmark seed;
the rooms' side cycles through 32, 40 and 48, the indoor floors' through 40 and 48) and keeps
every 17th decision's known map with the true map.
A study script, not a command of the suite (docs/benchmark.md, "Tried: what the unseen cells
beside the known map are worth").
"""

import argparse
from collections import deque
from concurrent.futures import ProcessPoolExecutor
import json
from pathlib import Path
import time
from typing import Dict, List, Optional, Tuple

import numpy as np
from scipy import ndimage

from ccpp_planner.game.grid import Cell, FREE, neighbour, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.game.maps import Episode, generated_episodes, parse_map_spec
from ccpp_planner.game.tsp import solve_open_path
from ccpp_planner.policies.base import Policy
from ccpp_planner.policies.classical import is_unvisited_free
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy
from ccpp_planner.policies.tour import known_distances, KnownTourPlanner, TourPlan

SIDE = 48
'The guess network reads maps padded to 48 x 48 (the largest floor here).'
OUTSIDE = 255


def encode(known: np.ndarray):
    """Return the network's input for padded known maps (N, SIDE, SIDE): four planes."""
    import torch
    outside = known == OUTSIDE
    planes = np.stack([(known == OBSTACLE) | outside, (known == FREE) | (known == VISITED),
                       known == UNKNOWN, outside], 1)
    return torch.from_numpy(planes.astype(np.float32))


def near_unknown(known: np.ndarray, band: int) -> np.ndarray:
    """Return the unknown cells within `band` 4-connected steps of a known traversable cell."""
    traversable = (known == FREE) | (known == VISITED)
    return ndimage.binary_dilation(traversable, iterations=band) & (known == UNKNOWN)


def guess_network():
    """Return the guess network: dilated 3 x 3 convolutions, one free-or-not logit a cell."""
    from torch import nn

    class Guess(nn.Module):
        def __init__(self, channels: int = 32) -> None:
            super().__init__()
            layers: List[nn.Module] = []
            width = 4
            for dilation in (1, 1, 2, 4, 8, 2, 1):  # a receptive field of 39 cells
                layers += [nn.Conv2d(width, channels, 3, padding=dilation, dilation=dilation),
                           nn.ReLU()]
                width = channels
            layers.append(nn.Conv2d(channels, 1, 1))
            self.net = nn.Sequential(*layers)

        def forward(self, x):
            return self.net(x)[:, 0]
    return Guess()


class SeenAheadTour(KnownTourPlanner):
    """known-tour-ties with more than the known map: see the module docstring's modes."""

    def __init__(self, mode: str, true_obstacles: np.ndarray, band: int = 3,
                 model: Optional[str] = None, threshold: float = 0.9) -> None:
        super().__init__(ties='warnsdorff')
        self.mode, self.true, self.band, self.threshold = mode, true_obstacles, band, threshold
        self.network = None
        if mode == 'guess':
            import torch
            torch.set_num_threads(1)
            self.network = guess_network()
            self.network.load_state_dict(torch.load(model))
            self.network.eval()

    def plan(self, known: np.ndarray, robot: Cell) -> TourPlan:
        if self.mode == 'every':
            seen = np.where(self.true, OBSTACLE, FREE).astype(known.dtype)
            seen[known == VISITED] = VISITED
            return super().plan(seen, robot)
        if self.mode in ('band', 'guess'):
            ring = near_unknown(known, self.band)
            if self.mode == 'band':
                ring &= ~self.true
            else:
                ring &= self.free_chance(known) > self.threshold
            seen = known.copy()
            seen[ring] = FREE
            return super().plan(seen, robot)
        return super().plan(known, robot)

    def free_chance(self, known: np.ndarray) -> np.ndarray:
        """Return the network's chance that each cell is free."""
        import torch
        rows, cols = known.shape
        padded = np.full((1, SIDE, SIDE), OUTSIDE, np.uint8)
        padded[0, :rows, :cols] = known
        assert self.network is not None
        with torch.no_grad():
            return torch.sigmoid(self.network(encode(padded)))[0, :rows, :cols].numpy()

    def settle(self, known: np.ndarray, robot: Cell, move: int, tied: List[int]) -> int:
        settled = super().settle(known, robot, move, tied)
        if self.mode != 'ties':
            return settled
        moves = sorted(a for a in set(tied) | {settled}
                       if is_unvisited_free(known, neighbour(robot, a)))
        if len(moves) < 2:
            return settled
        cities = self.true_unvisited_near(known, robot)
        cells = [robot] + cities
        distances = known_distances(~self.true, cells)[1:, 1:]
        cost: Dict[int, float] = {}
        for action in moves:
            first = neighbour(robot, action)
            start = cells.index(first) - 1 if first in cells else -1
            if start < 0:
                cost[action] = np.inf
                continue
            order = solve_open_path(distances, start, 1.0, 1, 5)
            cost[action] = float(sum(distances[a, b] for a, b in zip(order, order[1:])))
        return min(moves, key=lambda action: (cost[action], action != settled))

    def true_unvisited_near(self, known: np.ndarray, robot: Cell) -> List[Cell]:
        """Return the `horizon` nearest unvisited free cells of the true map, breadth-first."""
        free = ~self.true
        rows, cols = free.shape
        parent = {robot}
        frontier = deque([robot])
        cities: List[Cell] = []
        while frontier and len(cities) < self.horizon:
            cell = frontier.popleft()
            for d_row, d_col in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                onward = (cell[0] + d_row, cell[1] + d_col)
                if (0 <= onward[0] < rows and 0 <= onward[1] < cols and onward not in parent
                        and free[onward]):
                    parent.add(onward)
                    frontier.append(onward)
                    if known[onward] != VISITED:
                        cities.append(onward)
        return cities


def play_one(job: Tuple[str, int, dict]) -> dict:
    spec, index, options = job
    episode = list(parse_map_spec(spec))[index]
    policy = SeenAheadTour(true_obstacles=episode.obstacles.astype(bool), **options)
    began = time.time()
    result = play_episode(policy, episode)
    return {'map_id': episode.map_id, 'moves': result.moves, 'covered': result.covered,
            'reachable': result.reachable, 'seconds': round(time.time() - began, 1)}


def play(args: argparse.Namespace) -> None:
    options = {'mode': args.mode, 'band': args.band, 'model': args.model,
               'threshold': args.threshold}
    jobs = [(spec, index, options) for spec in args.maps
            for index in range(len(list(parse_map_spec(spec))))]
    games = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for game in pool.map(play_one, jobs):
            games.append(game)
            print(game, flush=True)
    Path(args.out).write_text(json.dumps({'options': options, 'maps': args.maps,
                                          'games': games}, indent=1))


def snapshot_one(job: Tuple[str, int, int, int]) -> List[Tuple[np.ndarray, np.ndarray]]:
    kind, size, seed, every = job
    episode: Episode = generated_episodes(kind, 1, seed, size)[0]
    inner = make_policy('warnsdorff-bt')
    shots: List[np.ndarray] = []

    class Snapshots(Policy):
        decisions = 0

        def reset(self, known, robot, budget_left):
            inner.reset(known, robot, budget_left)

        def act(self, known, robot, budget_left):
            self.decisions += 1
            if self.decisions % every == 0:
                shots.append(known.copy())
            return inner.act(known, robot, budget_left)
    play_episode(Snapshots(), episode)
    return [(known, episode.obstacles.astype(bool)) for known in shots]


def snapshots(args: argparse.Namespace) -> None:
    jobs = [(kind, sizes[index % len(sizes)], args.seed + index, 17)
            for kind, sizes in (('rooms', (32, 40, 48)), ('indoor', (40, 48)))
            for index in range(args.games)]
    pairs = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for shots in pool.map(snapshot_one, jobs):
            pairs += shots
    known = np.full((len(pairs), SIDE, SIDE), OUTSIDE, np.uint8)
    true = np.ones((len(pairs), SIDE, SIDE), bool)
    for index, (seen, obstacles) in enumerate(pairs):
        known[index, :seen.shape[0], :seen.shape[1]] = seen
        true[index, :obstacles.shape[0], :obstacles.shape[1]] = obstacles
    np.savez_compressed(args.out, known=known, true=true)
    print(f'{len(pairs)} known maps from {len(jobs)} games -> {args.out}')


def train(args: argparse.Namespace) -> None:
    import torch
    from torch import nn
    torch.set_num_threads(args.jobs)
    torch.manual_seed(0)

    def load(path: str):
        data = np.load(path)
        known = data['known']
        return (encode(known), torch.from_numpy(~data['true']).float(),
                torch.from_numpy(np.stack([near_unknown(k, args.band) for k in known])))
    x, y, mask = load(args.data)
    xv, yv, maskv = load(args.validation)
    print(f'{len(x)} known maps, {int(mask.sum())} cells near the known map, '
          f'{float(y[mask].mean()):.3f} of them free')
    network = guess_network()
    if args.init:
        network.load_state_dict(torch.load(args.init))
    optimiser = torch.optim.Adam(network.parameters(), args.learning_rate)
    loss_of = nn.BCEWithLogitsLoss()
    for epoch in range(args.epochs):
        began = time.time()
        network.train()
        order = torch.randperm(len(x))
        for start in range(0, len(x), 32):
            index = order[start:start + 32]
            bx, by, bm = x[index], y[index], mask[index]
            if torch.rand(1) < 0.5:  # floors have no preferred side: mirror and transpose
                bx, by, bm = bx.flip(2), by.flip(1), bm.flip(1)
            if torch.rand(1) < 0.5:
                bx, by, bm = bx.transpose(2, 3), by.transpose(1, 2), bm.transpose(1, 2)
            loss = loss_of(network(bx)[bm], by[bm])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
        network.eval()
        with torch.no_grad():
            chance = torch.cat([torch.sigmoid(network(xv[i:i + 64]))
                                for i in range(0, len(xv), 64)])[maskv]
        free = yv[maskv] > 0
        scores = []
        for threshold in (0.5, 0.8, 0.9, 0.95, 0.97, 0.99):
            called = chance > threshold
            precision = float(free[called].float().mean()) if called.any() else float('nan')
            recall = float((called & free).sum() / free.sum())
            scores.append(f'{threshold}: precision {precision:.3f} recall {recall:.3f}')
        print(f'epoch {epoch} ({time.time() - began:.0f} s): ' + '; '.join(scores), flush=True)
        torch.save(network.state_dict(), args.out)


def compare(args: argparse.Namespace) -> None:
    runs = [json.loads(Path(path).read_text()) for path in args.runs]
    base = {game['map_id']: game for game in runs[0]['games']}

    def per_cell(game: dict) -> float:
        return (game['moves'] / max(game['reachable'] - 1, 1) if game['covered'] ==
                game['reachable'] else np.inf)
    for path, run in zip(args.runs, runs):
        games = [game for game in run['games'] if game['map_id'] in base]
        better = sum(game['moves'] < base[game['map_id']]['moves'] for game in games)
        worse = sum(game['moves'] > base[game['map_id']]['moves'] for game in games)
        print(f'{path}: {run["options"]["mode"]} {len(games)} games, mean '
              f'{np.mean([per_cell(g) for g in games]):.4f} against '
              f'{np.mean([per_cell(base[g["map_id"]]) for g in games]):.4f}, '
              f'{better} better / {worse} worse')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest='command', required=True)
    p = commands.add_parser('play')
    p.add_argument('--maps', nargs='+', required=True)
    p.add_argument('--mode', choices=['plan', 'every', 'band', 'ties', 'guess'], required=True)
    p.add_argument('--band', type=int, default=3)
    p.add_argument('--model')
    p.add_argument('--threshold', type=float, default=0.9)
    p.add_argument('--out', required=True)
    p.add_argument('--jobs', type=int, default=2)
    p.set_defaults(run=play)
    s = commands.add_parser('snapshots')
    s.add_argument('--games', type=int, required=True)
    s.add_argument('--seed', type=int, required=True)
    s.add_argument('--out', required=True)
    s.add_argument('--jobs', type=int, default=2)
    s.set_defaults(run=snapshots)
    t = commands.add_parser('train')
    t.add_argument('--data', required=True)
    t.add_argument('--validation', required=True)
    t.add_argument('--out', required=True)
    t.add_argument('--init')
    t.add_argument('--epochs', type=int, default=4)
    t.add_argument('--band', type=int, default=3)
    t.add_argument('--learning-rate', type=float, default=1e-3)
    t.add_argument('--jobs', type=int, default=2)
    t.set_defaults(run=train)
    c = commands.add_parser('compare')
    c.add_argument('runs', nargs='+', help='the first is the baseline')
    c.set_defaults(run=compare)
    args = parser.parse_args()
    args.run(args)


if __name__ == '__main__':
    main()
