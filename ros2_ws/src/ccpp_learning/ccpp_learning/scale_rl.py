"""ccpp-finetune-scale: RL fine-tuning of the v3 network on robot-sized areas, finishing early.

    ccpp-finetune-scale --run-name rl-a --init runs/scale-v3-big/network-3.pt \
        --anchor runs/scale-v3-big/labels-3.npz --total-steps 1000000
    ccpp-finetune-scale --run-name rl-b          # from the shipped v3, without an anchor

DAgger (ccpp_learning.scale_dagger) brings the network level with its teacher, warnsdorff-bt; only
the network's own experience can take it past. This is Double DQN with n-step returns from the
DAgger network, on batched games of the map families in `--families` at the sides in `--sides`:
−1 for every move onto a cell already visited (−2 for a bump, −5 when the budget runs out first)
and 0 for a new cell; the game ends when every reachable cell is visited, so the return is
largest for the walk that covers everything in the fewest moves (the "finish early" reward).
The thesis' +1 a cell and −0.1 a move rank walks the same, but its values run to tens, while the
DAgger network's Q-values are margins of a few tenths: fitting them first tore the learned
policy apart (the network alone fell from 98 to 73 % coverage in 100 k moves, run rl-a). Known
obstacles are masked in play and in the bootstrap, as the planner node's safety layer masks them.

So that the TD targets do not wash out what DAgger taught before they are learned, every update
also applies the large-margin loss against the teacher's set of best moves on a minibatch of the
DAgger labels (`--anchor`, weight `--anchor-weight`; DQfD keeps its demonstrations the same way).

Every `--eval-every` steps dqn+safety plays held-out games (seed 21 by default: neither the
training seeds, from 3000 up, nor the benchmark's 7 and 11); the network whose moves per cell are
lowest against warnsdorff-bt's, family by family, is kept (best_network.pt, policy.pt), and
progress.csv has every evaluation.
"""

import copy
import csv
from dataclasses import asdict, dataclass
from pathlib import Path
import sys
import tempfile
import time
from typing import Optional, Sequence

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from ccpp_learning.collector import Collector, Observed
from ccpp_learning.dagger import load_labels, set_margin_loss
from ccpp_learning.evaluation import summarise
from ccpp_learning.replay import ReplayMemory
from ccpp_learning.run_files import parse_config
from ccpp_learning.train import apply_update
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import EgocentricFeatures, MultiScaleObservation
from ccpp_planner.dqn.policy_file import (export_policy, policy_members, policy_weights,
                                          sidecar_path)
from ccpp_planner.game.coverage_game import CoverageGames, RewardConfig
from ccpp_planner.game.maps import Episode, parse_map_spec
from ccpp_planner.policies.dqn import model_set
from ccpp_planner.policies.play import play_episode
from ccpp_planner.policies.registry import make_policy


@dataclass
class FinetuneConfig:
    """One run of ccpp-finetune-scale."""

    run_name: str = 'scale-rl'
    init: str = 'ccpp_v3_scale.pt'
    ('v3 network to start from: a policy file (a bare name: a shipped model) or a state dict '
     '(network-K.pt of ccpp-train-scale).')
    anchor: str = ''
    ('DAgger labels whose large-margin loss keeps the teacher in every update (labels-K.npz of '
     'ccpp-train-scale); empty: none.')
    anchor_weight: float = 1.0
    anchor_margin: float = 0.2
    families: str = 'garden,field,rooms'
    sides: str = '32'
    'Sides of the training areas; each side is a batch of `games` stepped in turn.'
    games: int = 16
    total_steps: int = 1_000_000
    gamma: float = 0.98
    n_step: int = 10
    learning_rate: float = 5e-5
    batch_size: int = 128
    buffer_size: int = 200_000
    learning_starts: int = 20_000
    updates_per_step: int = 1
    'Gradient steps per batched move.'
    tau: float = 0.005
    epsilon: float = 0.02
    value_warmup: int = 3000
    ('Updates of the value head alone, once `learning_starts` moves are stored: the dueling '
     "network's state value learns the returns' level before the moves' advantages change.")
    eval_every: int = 50_000
    eval_maps: str = 'garden:12:21:32,field:6:21:48,rooms:6:21:40,garden:3:21:64'
    'Held-out families, scored against warnsdorff-bt on the same games (`HeldOut`).'
    seed: int = 1


FINISH_EARLY = RewardConfig(r_coverage=1.0, r_obstacle=-1.0, r_movement=-1.0, r_end=-5.0)
'A new cell 0, a revisit −1, a bump −2: the return counts the moves beyond one a cell.'


class TrainingGames:
    """Batched games of one side, restarted on fresh maps of the families in turn."""

    def __init__(self, config: FinetuneConfig, side: int, rng: np.random.Generator) -> None:
        self.kinds = [kind.strip() for kind in config.families.split(',') if kind.strip()]
        self.side, self.rng = side, rng
        self.games = CoverageGames(config.games, side, side, rewards=FINISH_EARLY)
        self.drawn = 0
        for game in range(config.games):
            self.new_episode(game)
        self.collector = Collector(self.games, MultiScaleObservation(), self.new_episode,
                                   config.n_step, config.gamma)

    def new_episode(self, game: int) -> None:
        kind = self.kinds[self.drawn % len(self.kinds)]
        seed = 3000 + int(self.rng.integers(1_000_000))
        episode: Episode = next(iter(parse_map_spec(f'{kind}:1:{seed}:{self.side}')))
        self.games.reset_game(game, episode.obstacles, episode.start, episode.budget)
        self.drawn += 1


def per_cell(results) -> float:
    """Return the mean moves per reachable cell of the complete games (NaN if none is)."""
    return summarise(results)['moves_per_cell_at_full']


class HeldOut:
    """The held-out games of every family in `eval_maps`, and warnsdorff-bt's figure on each.

    A network's score is the mean over families of dqn+safety's moves per cell divided by
    warnsdorff-bt's on the same games (below 1: it beats warnsdorff-bt; warnsdorff-ties, the
    strongest classical planner now, is 1 to 3 % below it), so that rooms, whose walks are 15 %
    longer, weigh no more than gardens.
    """

    def __init__(self, eval_maps: str) -> None:
        self.families = {spec: list(parse_map_spec(spec)) for spec in eval_maps.split(',')}
        self.reference = {spec: per_cell([play_episode(make_policy('warnsdorff-bt'), e)
                                          for e in games])
                          for spec, games in self.families.items()}

    def evaluate(self, network: nn.Module) -> dict:
        """Return the score, whether every game was covered, and each family's figures."""
        figures: dict = {}
        with tempfile.TemporaryDirectory() as folder:
            model = export_policy(network, MultiScaleObservation().spec, Path(folder) / 'p.pt')
            for spec, games in self.families.items():
                safe = [play_episode(make_policy('dqn+safety', model=model), e) for e in games]
                alone = [play_episode(make_policy('dqn', model=model), e) for e in games]
                figures[spec] = {'ratio': per_cell(safe) / self.reference[spec],
                                 'complete': all(r.complete for r in safe),
                                 'alone_coverage': float(np.mean([r.coverage for r in alone]))}
        return {'score': float(np.mean([f['ratio'] for f in figures.values()])),
                'complete': all(f['complete'] for f in figures.values()), 'families': figures}


def describe(figures: dict) -> str:
    """Return one line of an evaluation: the score, then ratio and alone coverage per family."""
    parts = [f"{spec.split(':')[0]}{spec.split(':')[-1]} {f['ratio']:.4f} "
             f"({100 * f['alone_coverage']:.0f} % alone)"
             for spec, f in figures['families'].items()]
    return f"score {figures['score']:.4f}: " + ', '.join(parts)


def blocked_loss(q: torch.Tensor, features: torch.Tensor, config: FinetuneConfig) -> torch.Tensor:
    """Return the hinge that keeps every blocked move a margin below the best open one.

    Play and the bootstrap mask blocked moves, so no TD target ever reaches their Q-values; the
    network alone (no safety layer) takes its raw argmax, and without this it drifts into bumps.
    """
    blocked = features[:, EgocentricFeatures.BLOCKED] > 0.5
    blocked &= ~blocked.all(dim=1, keepdim=True)  # a robot walled in on every side: no open move
    open_best = q.masked_fill(blocked, -torch.inf).max(dim=1, keepdim=True).values
    hinge = torch.relu(q - open_best + config.anchor_margin).masked_fill(~blocked, 0.0)
    return hinge.sum(dim=1).mean()


def update(network: nn.Module, target: nn.Module, optimizer, config: FinetuneConfig,
           memory: ReplayMemory, anchor, rng: np.random.Generator,
           with_anchor: bool = True) -> float:
    """One Double DQN step on the agent's memory plus the anchor's large-margin loss."""
    b = memory.sample(config.batch_size, rng)
    with torch.no_grad():
        online_next = network(b.next_planes, b.next_features).masked_fill(b.next_blocked, -1e9)
        best_next = online_next.argmax(dim=1, keepdim=True)
        next_value = target(b.next_planes, b.next_features).gather(1, best_next).squeeze(1)
        td_target = b.rewards + b.discounts * next_value * (1 - b.dones)
    q = network(b.planes, b.features)
    value = q.gather(1, b.actions[:, None]).squeeze(1)
    loss = nn.functional.smooth_l1_loss(value, td_target) + blocked_loss(q, b.features, config)
    if anchor is not None and with_anchor:
        index = torch.from_numpy(rng.integers(0, len(anchor[2]), size=config.batch_size))
        q = network(anchor[0][index].float(), anchor[1][index])
        loss = loss + config.anchor_weight * set_margin_loss(q, anchor[2][index],
                                                             config.anchor_margin)
    return apply_update(network, target, optimizer, loss, config.tau)


def initial_network(init: str, spec) -> nn.Module:
    """Return the network named by `init`: read back from a policy file, or a saved state dict.

    An ensemble (a policy file of several members, or a state dict of a `QEnsemble`) is
    fine-tuned as a whole.
    """
    path = model_set(init)[-1][1]
    if sidecar_path(path).is_file():
        network = make_network(spec, policy_members(path))
        network.load_state_dict(policy_weights(path, network))
        return network
    weights = torch.load(path)
    members = len({key.split('.')[1] for key in weights if key.startswith('members.')})
    network = make_network(spec, members or 1)
    network.load_state_dict(weights)
    return network


def finetune(config: FinetuneConfig, runs: Path = Path('runs')) -> Path:
    """Run the fine-tuning; return the exported best policy."""
    run_dir = runs / config.run_name
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(config.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(config.seed)
    spec = MultiScaleObservation().spec
    network = initial_network(config.init, spec)
    target = copy.deepcopy(network)
    optimizer = torch.optim.Adam(network.parameters(), lr=config.learning_rate)
    anchor = None
    if config.anchor:
        anchor = tuple(torch.from_numpy(a) for a in load_labels(Path(config.anchor)))
    memory = ReplayMemory(config.buffer_size, spec)
    held_out = HeldOut(config.eval_maps)
    batches = [TrainingGames(config, int(side), rng) for side in config.sides.split(',')]
    log_path = run_dir / 'progress.csv'
    with open(log_path, 'w', newline='') as stream:
        csv.writer(stream).writerow(['step', 'seconds', 'score', 'complete', 'episodes', 'loss']
                                    + [f'{spec} {column}' for spec in held_out.families
                                       for column in ('ratio', 'alone_coverage')])
    began = time.time()
    step, episodes, loss = 0, 0, float('nan')
    best = held_out.evaluate(network)
    tqdm.write(f'start: {describe(best)}')
    best_score = best['score']
    torch.save(network.state_dict(), run_dir / 'best_network.pt')
    bar = tqdm(total=config.total_steps, unit='step', desc=config.run_name)

    def choose(observed: Observed) -> np.ndarray:
        with torch.no_grad():
            q = network(torch.from_numpy(observed.planes).float(),
                        torch.from_numpy(observed.features)).numpy()
        actions = np.where(observed.blocked, -np.inf, q).argmax(axis=1)
        for game in np.flatnonzero(rng.random(len(actions)) < config.epsilon):
            allowed = np.flatnonzero(~observed.blocked[game])
            actions[game] = rng.choice(allowed) if len(allowed) else rng.integers(4)
        return actions

    next_eval = config.eval_every
    warmed = False
    while step < config.total_steps:
        for games in batches:
            moved = []

            def count(move, moved=moved) -> None:
                moved.append(len(move.live))

            def ended(game, move) -> None:
                nonlocal episodes
                episodes += 1
            # One batched move of this side's games, then the next side.
            games.collector.play(choose, on_transitions=memory.add, on_episode_end=ended,
                                 on_move=count, until=lambda moved=moved: bool(moved))
            step += sum(moved)
            bar.update(sum(moved))
            if memory.count >= config.learning_starts and not warmed:
                warmed = True
                # The state-value head of each network (of each member of an ensemble).
                values = [member.value for member in getattr(network, 'members', [network])]
                heads = torch.optim.Adam([p for v in values for p in v.parameters()], lr=1e-3)
                for _ in tqdm(range(config.value_warmup), desc='value warm-up', leave=False):
                    loss = update(network, target, heads, config, memory, None, rng, False)
                target.load_state_dict(network.state_dict())
                tqdm.write(f'value warm-up: loss {loss:.4f}')
            if warmed:
                for _ in range(config.updates_per_step):
                    loss = update(network, target, optimizer, config, memory, anchor, rng)
        if step >= next_eval:
            next_eval += config.eval_every
            figures = held_out.evaluate(network)
            with open(log_path, 'a', newline='') as stream:
                csv.writer(stream).writerow(
                    [step, round(time.time() - began, 1), round(figures['score'], 5),
                     figures['complete'], episodes, round(loss, 5)]
                    + [round(f[column], 5) for f in figures['families'].values()
                       for column in ('ratio', 'alone_coverage')])
            tqdm.write(f'step {step}: {describe(figures)}; loss {loss:.4f}')
            torch.save(network.state_dict(), run_dir / f'network-{step}.pt')
            if figures['complete'] and figures['score'] < best_score:
                best_score = figures['score']
                torch.save(network.state_dict(), run_dir / 'best_network.pt')
    bar.close()
    network.load_state_dict(torch.load(run_dir / 'best_network.pt'))
    return export_policy(network, spec, run_dir / 'policy.pt',
                         {'trained_by': 'ccpp-finetune-scale', 'config': asdict(config),
                          'held_out_ratio_to_warnsdorff_bt': best_score})


def main(argv: Optional[Sequence[str]] = None) -> int:
    config, runs = parse_config(FinetuneConfig, 'ccpp-finetune-scale', __doc__, argv)
    print(finetune(config, runs))
    return 0


if __name__ == '__main__':
    sys.exit(main())
