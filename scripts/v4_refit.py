"""Refit a ccpp v4 network on a finished ccpp-train-scale run's labels, without new labels.

Three ways to keep v3's lawns while learning the tour's move on floors, tried on scale-v4d
(docs/benchmark.md section 1b, "Tried after it: the escape, a lower rate, v3 under an adapter, a
blend of v3 and v4"):

    python scripts/v4_refit.py lower-rate --run runs/scale-v4d --start 3 --rounds 1,2,3,4 \
        --learning-rate 1e-4 --epochs 2 --out runs/v4-lowlr
    python scripts/v4_refit.py adapter --run runs/scale-v4d --rounds 1,2,3,4 \
        --learning-rate 3e-4 --epochs 3 --hidden 128 --out runs/v4-adapter
    python scripts/v4_refit.py blend --tour ccpp_v4_tour.pt --weight 0.5 --out runs/v4-blend

`lower-rate` fine-tunes the run's network of round `--start` once more on the labels of
`--rounds`, at a lower rate. `adapter` keeps the shipped v3 network frozen and adds a small
perceptron that reads v3's inputs and the tour's move; its last layer starts at zero, so the
sum plays as v3 until it is trained, and only it is trained (a residual adapter). `blend`
trains nothing: its Q-values are (1 - weight) x v3's + weight x those of a v4 network (the
run's network of round `--start`, or the policy file `--tour`: the kept ccpp_v4_tour.pt is
scale-v4d's round 3), so the tour's move wins only where v4 holds it by a wide margin. Each writes
network.pt and policy.pt (a v4 policy file) to `--out` and prints the run's own check:
dqn+safety's moves per cell on four gardens of seed 500, the network alone's coverage.

A study script, not a command of the suite: no refit and no blend was shipped.
"""

import argparse
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ccpp_learning.dagger import agreement, fine_tune, load_labels
from ccpp_learning.scale_dagger import evaluate, scale_spec
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.policy_file import export_policy, load_policy, policy_weights
from ccpp_planner.game.maps import parse_map_spec
from ccpp_planner.policies.dqn import model_set

CHECK = 'garden:4:500:32'


class V3WithAdapter(nn.Module):
    """Q = frozen v3 (v3's features) + adapter (the window and all v4 features)."""

    def __init__(self, base: nn.Module, base_features: int, inputs: int, hidden: int) -> None:
        super().__init__()
        self.base = base
        self.base_features = base_features
        self.adapter = nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(),
                                     nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 4))
        last = self.adapter[-1]
        assert isinstance(last, nn.Linear)
        nn.init.zeros_(last.weight)
        nn.init.zeros_(last.bias)

    def forward(self, planes: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        q = self.base(planes, features[:, :self.base_features])
        # v3 planes are fractions in 0..255 (MultiScaleObservation.PLANE_SCALE)
        return q + self.adapter(torch.cat([planes.flatten(1) / 255.0, features], dim=1))


class Blend(nn.Module):
    """Q = (1 - weight) x v3 (v3's features) + weight x a v4 network (all features)."""

    def __init__(self, base: nn.Module, base_features: int, tour: nn.Module,
                 weight: float) -> None:
        super().__init__()
        self.base, self.tour = base, tour
        self.base_features, self.weight = base_features, weight

    def forward(self, planes: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        q = self.base(planes, features[:, :self.base_features])
        return (1.0 - self.weight) * q + self.weight * self.tour(planes, features)


def shipped_v3():
    """Return the shipped v3 network, frozen, and its number of features."""
    v3_path = model_set('ccpp_v3_scale.pt')[-1][1]
    _, v3_spec, _ = load_policy(v3_path)
    base = make_network(v3_spec)
    base.load_state_dict(policy_weights(v3_path, base))
    base.eval()
    for parameter in base.parameters():
        parameter.requires_grad_(False)
    return base, v3_spec.features


def adapter_network(spec, hidden: int) -> V3WithAdapter:
    """Return the shipped v3 network, frozen, under a fresh adapter for `spec` (v4)."""
    base, base_features = shipped_v3()
    inputs = spec.planes * spec.height * spec.width + spec.features
    return V3WithAdapter(base, base_features, inputs, hidden)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('how', choices=['lower-rate', 'adapter', 'blend'])
    parser.add_argument('--run', type=Path, help='the ccpp-train-scale run (blend: optional)')
    parser.add_argument('--tour', help='blend: a v4 policy file or shipped model name, '
                                       "instead of the run's network of round --start")
    parser.add_argument('--rounds', default='1,2,3,4')
    parser.add_argument('--start', type=int, default=3,
                        help='lower-rate, blend: the round refitted or blended')
    parser.add_argument('--weight', type=float, default=0.5, help="blend: the v4 network's share")
    parser.add_argument('--learning-rate', type=float, default=1e-4)
    parser.add_argument('--epochs', type=int, default=2)
    parser.add_argument('--hidden', type=int, default=128, help='adapter: its width')
    parser.add_argument('--out', type=Path, required=True)
    args = parser.parse_args()
    torch.manual_seed(1)
    torch.set_num_threads(1)
    spec = scale_spec(4)
    if args.run is None and (args.how != 'blend' or args.tour is None):
        parser.error(f'{args.how} needs --run (blend: --run or --tour)')
    parts = [] if args.run is None else [load_labels(args.run / f'labels-{index}.npz')
                                         for index in (int(p) for p in args.rounds.split(','))]
    labels = tuple(np.concatenate([part[i] for part in parts]) for i in range(3)) if parts else ()
    if args.how in ('lower-rate', 'adapter'):
        if args.how == 'lower-rate':
            network = make_network(spec)
            network.load_state_dict(torch.load(args.run / f'network-{args.start}.pt'))
        else:
            # v3's parameters are frozen (no gradient), so only the adapter is trained.
            network = adapter_network(spec, args.hidden)
        losses = fine_tune(network, labels, args.epochs, args.learning_rate, 0.2, seed=5)
        print('losses', [round(loss, 5) for loss in losses], flush=True)
    else:
        tour = make_network(spec)
        if args.tour is not None:
            tour.load_state_dict(policy_weights(model_set(args.tour)[-1][1], tour))
        else:
            tour.load_state_dict(torch.load(args.run / f'network-{args.start}.pt'))
        tour.eval()
        base, base_features = shipped_v3()
        network = Blend(base, base_features, tour, args.weight)
    if parts:
        print(f"agreement with the last round's labels: {agreement(network, parts[-1]):.4f}")
    args.out.mkdir(parents=True, exist_ok=True)
    torch.save(network.state_dict(), args.out / 'network.pt')
    policy = export_policy(network, spec, args.out / 'policy.pt',
                           {'trained_by': f'scripts/v4_refit.py {args.how}', **{
                               key: str(value) for key, value in vars(args).items()}})
    moves, alone, safe = evaluate(policy, list(parse_map_spec(CHECK)))
    print(f'{CHECK}: dqn+safety {moves:.4f} moves per cell, the network alone covers '
          f'{alone:.1%}, dqn+safety {safe:.1%}')


if __name__ == '__main__':
    main()
