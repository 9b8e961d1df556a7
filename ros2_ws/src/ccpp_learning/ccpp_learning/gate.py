"""ccpp-train-gate: one policy file that holds v3 for open lawns and a v4 network for floors.

    ccpp-train-gate --out runs/gate --games 4 --check-games 2 --jobs 2

Neither network wins every family: the shipped v3 is the best planner on gardens and fields,
the v4 network (`ccpp_v4_tour.pt`, which reads the tour of the known map) is level with
known-tour on rooms and indoor floors, where v3 needs 7-12 % more moves (docs/benchmark.md
section 1b). Retraining one network on both lost the lawns each time (the refits and the
lawn-weighted rounds there). So this keeps both networks frozen and trains only a small gate
that tells, from the known map, which of the two kinds of area the robot is in: a mixture of
two experts (Jacobs et al., 1991) with the experts frozen (`GatedQNetwork`, observation v5).

The gate reads three statistics of the whole known map (`map_statistics`: how much of it is
walls one cell thick) and is trained with a logistic loss on the states of fresh games labelled
by family: gardens and fields (driven by v3 with its safety layer) are lawn, rooms and indoor
floors (driven by the v4 network) are floor, each class weighted to the same total. The
policy lets one expert play, picked by the sum of the gate's logits over the game so far
(`DqnPolicy`); `--prior` is where that sum begins. A first gate over the multi-scale planes
was right on only 90-93 % of the check states and switched experts within games; both are in
docs/benchmark.md ("A gated pair of networks").

The games are of seeds from 3000 up (one a family), the check games of seeds from 3100 up:
never the benchmark's held-out 7 and 11 or the tuning seeds 21-23. The output is a v5 policy
file, so every planner that reads a model reads it, and it plans ahead like v4.
"""

import argparse
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from ccpp_learning.dagger import train_epochs
from ccpp_learning.fanout import FanOut
from ccpp_planner.dqn.networks import GatedQNetwork, make_network
from ccpp_planner.dqn.observation import EgocentricFeatures, GatedObservation, map_statistics
from ccpp_planner.dqn.policy_file import export_policy, load_policy, policy_weights
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import Episode, parse_map_spec
from ccpp_planner.policies.dqn import model_set
from ccpp_planner.policies.play import play_games
from ccpp_planner.policies.registry import make_policy

LAWNS = 'garden:32,garden:48,garden:64,field:32,field:48'
FLOORS = 'rooms:32,rooms:40,rooms:48,indoor:40,indoor:48'
TRAIN_SEED = 3000
CHECK_SEED = 3100

States = Tuple[np.ndarray, np.ndarray]
'(map statistics float32 (N, 3), lawn 1 / floor 0 float32 (N,)).'


def frozen(model: str) -> Tuple[nn.Module, Path]:
    """Return the network of policy file `model` (a path or a shipped name), frozen."""
    path = model_set(model)[-1][1]
    _, spec, sidecar = load_policy(path)
    network = make_network(spec, int(sidecar.get('members', 1)))
    network.load_state_dict(policy_weights(path, network))
    network.eval()
    for parameter in network.parameters():
        parameter.requires_grad_(False)
    return network, path


def family_games(families: str, games: int, seed: int) -> List[Tuple[int, Episode]]:
    """Return (1 for lawn families, else 0, game) for `games` games of each family."""
    out = []
    for number, family in enumerate(f for f in families.split(',') if f.strip()):
        kind, size = family.split(':')
        lawn = 1 if kind in ('garden', 'field') else 0
        out.extend((lawn, e) for e in parse_map_spec(f'{kind}:{games}:{seed + number}:{size}'))
    return out


def game_statistics(model: str, episode: Episode) -> np.ndarray:
    """Play `episode` with `model`'s dqn+safety; return the map statistics of every decision."""
    torch.set_num_threads(1)
    driver = make_policy('dqn+safety', model=Path(model))
    rows, cols = episode.obstacles.shape
    game = CoverageGames(1, rows, cols)
    game.reset_game(0, episode.obstacles, episode.start, episode.budget)
    driver.reset(game.known[0], (int(game.robot[0, 0]), int(game.robot[0, 1])), episode.budget)
    seen: List[np.ndarray] = []

    def decide(live: np.ndarray) -> np.ndarray:
        known = game.known[0]
        seen.append(map_statistics(known))
        robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
        return np.array([driver.act(known, robot, int(game.budget_left[0]))])
    play_games(game, decide)
    return np.stack(seen)


def collect(lawn_model: Path, floor_model: Path, games: Sequence[Tuple[int, Episode]],
            jobs: int) -> States:
    """Play `games`, lawns with `lawn_model`'s dqn+safety and floors with `floor_model`'s."""
    tasks = [(str(lawn_model if lawn else floor_model), episode) for lawn, episode in games]
    # Each game is one task, largest first, so the processes finish together.
    order = sorted(range(len(tasks)), key=lambda i: -games[i][1].obstacles.size)
    fanout = FanOut(jobs)
    try:
        parts = fanout.run(game_statistics, [tasks[i] for i in order])
    finally:
        fanout.close()
    lawn = np.concatenate([np.full(len(p), games[i][0], np.float32) for p, i in zip(parts, order)])
    return np.concatenate(parts).astype(np.float32), lawn


def train_gate(gate: nn.Module, states: States, epochs: int, learning_rate: float,
               seed: int = 0, batch_size: int = 256) -> List[float]:
    """Train `gate` in place with a logistic loss, both classes weighted alike; epoch losses."""
    statistics, lawn = (torch.from_numpy(a) for a in states)
    share = float(lawn.mean())
    weight = torch.where(lawn > 0.5, 0.5 / max(share, 1e-6), 0.5 / max(1.0 - share, 1e-6))

    def batch_loss(index: torch.Tensor) -> torch.Tensor:
        return nn.functional.binary_cross_entropy_with_logits(
            gate(statistics[index])[:, 0], lawn[index], weight=weight[index])
    return train_epochs(gate, len(lawn), batch_loss, epochs, learning_rate, batch_size, seed)


def accuracy(gate: nn.Module, states: States) -> Tuple[float, float]:
    """Return the share of lawn states the gate calls lawn, and of floor states called floor."""
    statistics, lawn = (torch.from_numpy(a) for a in states)
    with torch.no_grad():
        says_lawn = gate(statistics)[:, 0] > 0
    is_lawn = lawn > 0.5
    return (float(says_lawn[is_lawn].float().mean()),
            float((~says_lawn[~is_lawn]).float().mean()))


def make_gate(hidden: int) -> nn.Module:
    """Return a fresh gate over the map statistics: a perceptron with one small hidden layer."""
    inputs = EgocentricFeatures.GATED_COUNT - EgocentricFeatures.TOUR_COUNT
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, 1))


def gated_pair(lawn: nn.Module, floor: nn.Module, gate: nn.Module) -> GatedQNetwork:
    """Return the pair on the v5 observation: v3's features to `lawn`, v4's to `floor`."""
    return GatedQNetwork(lawn, EgocentricFeatures.COUNT, floor, EgocentricFeatures.TOUR_COUNT,
                         gate)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, required=True, help='run directory')
    parser.add_argument('--lawn-model', default='ccpp_v3_scale.pt')
    parser.add_argument('--floor-model', default='ccpp_v4_tour.pt')
    parser.add_argument('--lawns', default=LAWNS)
    parser.add_argument('--floors', default=FLOORS)
    parser.add_argument('--games', type=int, default=6, help='training games a family')
    parser.add_argument('--check-games', type=int, default=2, help='check games a family')
    parser.add_argument('--hidden', type=int, default=8)
    parser.add_argument('--epochs', type=int, default=10)
    parser.add_argument('--learning-rate', type=float, default=3e-3)
    parser.add_argument('--prior', type=float, default=0.0,
                        help="where the policy's sum of gate logits begins (< 0: the floor "
                             'expert first); written to the sidecar as gate_prior')
    parser.add_argument('--rule', choices=['sum', 'floor-holds'], default='sum',
                        help="the policy's rule: the expert of the sum's sign at each decision, "
                             'or that until the floor expert first plays, then it to the end; '
                             'written to the sidecar as gate_rule')
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args(argv)
    torch.manual_seed(1)
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    lawn_network, lawn_path = frozen(args.lawn_model)
    floor_network, floor_path = frozen(args.floor_model)
    spec = GatedObservation().spec
    families = f'{args.lawns},{args.floors}'
    sets = {}
    for name, seed, games in (('train', TRAIN_SEED, args.games),
                              ('check', CHECK_SEED, args.check_games)):
        cached = args.out / f'states-{name}.npz'
        if cached.is_file():
            with np.load(cached) as data:
                sets[name] = (data['statistics'], data['lawn'])
        else:
            sets[name] = collect(lawn_path, floor_path, family_games(families, games, seed),
                                 args.jobs)
            np.savez_compressed(cached, statistics=sets[name][0], lawn=sets[name][1])
        print(f'{name}: {len(sets[name][1])} states, {sets[name][1].mean():.1%} lawn',
              flush=True)
    gate = make_gate(args.hidden)
    losses = train_gate(gate, sets['train'], args.epochs, args.learning_rate)
    print('losses', [round(loss, 4) for loss in losses])
    for name in ('train', 'check'):
        lawn, floor = accuracy(gate, sets[name])
        print(f'{name}: lawn states called lawn {lawn:.1%}, floor states called floor {floor:.1%}')
    network = gated_pair(lawn_network, floor_network, gate)
    export_policy(network, spec, args.out / 'policy.pt',
                  {'trained_by': 'ccpp-train-gate', 'gate_prior': args.prior,
                   'gate_rule': args.rule,
                   'lawn_model': str(lawn_path),
                   'floor_model': str(floor_path),
                   'config': {key: str(value) for key, value in vars(args).items()}})
    print(f'wrote {args.out / "policy.pt"}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
