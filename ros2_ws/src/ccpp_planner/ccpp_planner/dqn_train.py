"""ccpp-train: Double DQN on the batched coverage game, read top to bottom (cleanrl dqn.py style).

The ccpp preset learns from demonstrations as DQfD does (Hester et al., "Deep Q-learning from
Demonstrations", AAAI 2018): a classical planner plays `demo_transitions` moves into a separate
replay memory, the network is pre-trained on them, and every later minibatch mixes demonstrations
in, with a large-margin loss that keeps the demonstrated move's Q-value above the others unless
the TD targets say otherwise. The agent then improves on the demonstrator by its own experience.

    ccpp-train --preset ccpp --total-steps 2000000 --run-name ccpp
    ccpp-train --preset thesis --total-steps 2000000 --run-name thesis
    ccpp-train --preset ccpp --run-name ccpp --resume      # continue after an interruption

Logs go to runs/<run-name>/ (TensorBoard events, progress.csv, learning_curve.png, checkpoint.pt,
replay.npz) and the exported policy to runs/<run-name>/policy.pt + policy.json.
"""

import argparse
import csv
from dataclasses import asdict, dataclass, fields
import json
from pathlib import Path
import random
import subprocess
import sys
import time
from typing import Optional, Sequence

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from ccpp_planner.coverage_game import CoverageGames
from ccpp_planner.dqn_model import (EgocentricObservation, export_policy, make_network,
                                    make_observation, ObservationSpec, ThesisObservation)
from ccpp_planner.maps import random_free_start, thesis_episodes, thesis_map
from ccpp_planner.planning import blocked_moves


@dataclass
class TrainConfig:
    """Hyper-parameters of a training run (defaults: the ccpp preset; see PRESETS)."""

    preset: str = 'ccpp'
    '`ccpp` (egocentric, any map size) or `thesis` (the thesis Table 4.1 recipe).'
    run_name: str = 'ccpp'
    'Folder under runs/ for logs, checkpoints and the exported policy.'
    seed: int = 1
    'Seed of random, numpy and torch.'
    total_steps: int = 2_000_000
    'Environment steps (moves, summed over all games) to train for.'
    num_games: int = 16
    'Games stepped together.'
    map_size: int = 10
    'Side of the square training maps (thesis distribution).'
    budget_low: int = 80
    'Smallest movement budget of a training game.'
    budget_high: int = 150
    'Largest movement budget of a training game.'
    radius: int = 2
    'Sensing radius in cells (5 x 5 window).'
    window_radius: int = 5
    "Half side of the ccpp preset's egocentric map window (5: 11 x 11 cells around the robot)."
    buffer_size: int = 100_000
    'Replay memory size, in transitions.'
    batch_size: int = 128
    'Minibatch size.'
    learning_rate: float = 5e-4
    'Adam learning rate.'
    gamma: float = 0.95
    'Discount factor.'
    n_step: int = 1
    'Steps summed into each TD target (n-step returns; 1: the plain one-step target).'
    tau: float = 0.003
    'Soft update rate of the target network.'
    epsilon_start: float = 1.0
    'Exploration rate at the start.'
    epsilon_end: float = 0.1
    'Exploration rate at the end of the decay.'
    epsilon_fraction: float = 0.5
    'Fraction of total_steps over which epsilon decays linearly.'
    learning_starts: int = 10_000
    'Environment steps before the first update.'
    updates_per_batch_step: int = 2
    'Gradient steps per batched environment step.'
    mask_known_obstacles: bool = False
    'Never explore or bootstrap into a known obstacle. Off: the network alone must learn bumps.'
    eval_every: int = 100_000
    'Evaluate on held-out maps every this many environment steps.'
    eval_maps: int = 100
    'Held-out thesis maps (seed 1_000_000) of each evaluation.'
    checkpoint_every: int = 200_000
    'Save a checkpoint every this many environment steps.'
    demonstrator: str = ''
    ('Policy whose moves seed a demonstration memory (DQfD): a classical planner, or `rollout`, '
     'the privileged teacher of ccpp_planner.teachers; empty: none.')
    demo_transitions: int = 0
    'Demonstrated moves generated before training (regenerated the same on --resume).'
    pretrain_updates: int = 0
    'Gradient steps on demonstrations alone before the agent plays.'
    demo_fraction: float = 0.25
    'Share of every minibatch drawn from the demonstrations.'
    margin: float = 0.5
    'Large-margin loss: the demonstrated move must beat the others by this much.'
    margin_weight: float = 1.0
    'Weight of the large-margin loss against the TD loss.'
    init_weights: str = ''
    ('Network weights to start from (fine-tuning): the best_network.pt of a run of this preset. '
     'Empty: fresh weights.')
    dagger_rounds: int = 0
    ('DAgger rounds after the DQN training (ccpp_planner.dagger): the network plays, '
     '`dagger_labeller` scores every move it could make, the network is fine-tuned on all labels '
     'so far. 0: none.')
    dagger_labeller: str = 'warnsdorff-rollout'
    'Rollout planner (known map only) that scores the moves in the states the network meets.'
    dagger_games: int = 1600
    'Thesis games the network plays in each DAgger round (about 90 labelled states each).'
    dagger_explore: float = 0.05
    "Chance of a random unblocked move instead of the network's while a DAgger round plays."
    dagger_epochs: int = 10
    'Passes over all labels so far in each DAgger round.'
    dagger_learning_rate: float = 1e-4
    'Adam learning rate of the DAgger fine-tuning.'
    dagger_margin: float = 0.2
    'Large-margin loss of DAgger: a best move must beat every worse move by this much.'
    dagger_jobs: int = 1
    'Processes that label (the labels are the same for any number).'


PRESETS = {
    'ccpp': {'gamma': 0.97, 'epsilon_start': 0.2, 'epsilon_end': 0.01, 'epsilon_fraction': 0.3,
             'n_step': 5, 'demonstrator': 'warnsdorff-rollout', 'demo_transitions': 200_000,
             'pretrain_updates': 20_000, 'learning_starts': 2_000},
    'thesis': {'preset': 'thesis', 'run_name': 'thesis', 'buffer_size': 50_000,
               'batch_size': 128, 'gamma': 0.95, 'tau': 0.003, 'updates_per_batch_step': 1},
}


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def git_revision() -> str:
    try:
        return subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                              cwd=Path(__file__).parent, timeout=5).stdout.strip() or 'unknown'
    except (OSError, subprocess.SubprocessError):
        return 'unknown'


class ReplayMemory:
    """A ring buffer of transitions as numpy arrays (planes as uint8)."""

    def __init__(self, size: int, spec: ObservationSpec) -> None:
        shape = (size, spec.planes, spec.height, spec.width)
        self.planes = np.zeros(shape, dtype=np.uint8)
        self.next_planes = np.zeros(shape, dtype=np.uint8)
        self.features = np.zeros((size, spec.features), dtype=np.float32)
        self.next_features = np.zeros((size, spec.features), dtype=np.float32)
        self.next_blocked = np.zeros((size, 4), dtype=bool)
        self.actions = np.zeros(size, dtype=np.int64)
        self.rewards = np.zeros(size, dtype=np.float32)
        self.dones = np.zeros(size, dtype=np.float32)
        self.discounts = np.zeros(size, dtype=np.float32)
        self.size, self.cursor, self.count = size, 0, 0

    def add(self, planes, features, actions, rewards, next_planes, next_features, next_blocked,
            dones, discounts) -> None:
        """Store transitions; `rewards` are n-step sums, `discounts` gamma^n of each."""
        index = (self.cursor + np.arange(len(actions))) % self.size
        self.planes[index], self.features[index] = planes, features
        self.actions[index], self.rewards[index], self.dones[index] = actions, rewards, dones
        self.discounts[index] = discounts
        self.next_planes[index], self.next_features[index] = next_planes, next_features
        self.next_blocked[index] = next_blocked
        self.cursor = int((self.cursor + len(actions)) % self.size)
        self.count = min(self.count + len(actions), self.size)

    def sample(self, batch: int, rng: np.random.Generator):
        return self.sample_index(rng.integers(0, self.count, size=batch))

    def sample_index(self, index: np.ndarray):
        return (torch.from_numpy(self.planes[index]).float(),
                torch.from_numpy(self.features[index]),
                torch.from_numpy(self.actions[index]), torch.from_numpy(self.rewards[index]),
                torch.from_numpy(self.next_planes[index]).float(),
                torch.from_numpy(self.next_features[index]),
                torch.from_numpy(self.next_blocked[index]), torch.from_numpy(self.dones[index]),
                torch.from_numpy(self.discounts[index]))

    def state(self) -> dict:
        return {name: getattr(self, name) for name in (
            'planes', 'next_planes', 'features', 'next_features', 'next_blocked', 'actions',
            'rewards', 'dones', 'discounts')} | {
                'meta': np.array([self.size, self.cursor, self.count])}

    def load(self, state) -> None:
        for name in ('planes', 'next_planes', 'features', 'next_features', 'next_blocked',
                     'actions', 'rewards', 'dones', 'discounts'):
            setattr(self, name, state[name])
        self.size, self.cursor, self.count = (int(v) for v in state['meta'])


class NStepReturns:
    """Turn each game's one-step transitions into n-step ones (Sutton & Barto, ch. 7).

    `push` takes one batched step and returns the transitions that are complete: n steps old, or
    cut short by the end of their episode, as the arrays ReplayMemory.add takes.
    """

    def __init__(self, games: int, n: int, gamma: float) -> None:
        self.n, self.gamma = n, gamma
        self.pending = [[] for _ in range(games)]

    def push(self, planes, features, actions, rewards, next_planes, next_features,
             next_blocked, dones):
        out = []
        for game in range(len(actions)):
            pending = self.pending[game]
            pending.append((planes[game], features[game], actions[game], rewards[game]))
            finished = bool(dones[game])
            while pending and (len(pending) == self.n or finished):
                total = sum(self.gamma ** i * step[3] for i, step in enumerate(pending))
                first = pending.pop(0)
                out.append((first[0], first[1], first[2], total, next_planes[game],
                            next_features[game], next_blocked[game], float(finished),
                            self.gamma ** (len(pending) + 1)))
        if not out:
            return None
        columns = list(zip(*out))
        return tuple(np.stack(column) for column in columns[:2]) + (
            np.array(columns[2], dtype=np.int64), np.array(columns[3], dtype=np.float32),
            np.stack(columns[4]), np.stack(columns[5]), np.stack(columns[6]),
            np.array(columns[7], dtype=np.float32), np.array(columns[8], dtype=np.float32))


def demonstrations(config: TrainConfig, observation, spec: ObservationSpec) -> ReplayMemory:
    """Play `config.demonstrator` on fresh thesis games until `demo_transitions` moves are stored.

    Seeded from `config.seed` alone, so a resumed run regenerates the same memory.
    """
    from ccpp_planner.baselines import make_policy
    from ccpp_planner.teachers import RolloutTeacher
    memory = ReplayMemory(config.demo_transitions, spec)
    rng = np.random.default_rng([config.seed, 7])
    size, count = config.map_size, config.num_games
    games = CoverageGames(count, size, size, config.radius)
    privileged = config.demonstrator == 'rollout'
    policies = [None if privileged else make_policy(config.demonstrator, seed=g)
                for g in range(count)]
    returns = NStepReturns(count, config.n_step, config.gamma)

    def start(game: int) -> None:
        obstacles = thesis_map(rng, size)
        games.reset_game(game, obstacles, random_free_start(obstacles, rng),
                         int(rng.integers(config.budget_low, config.budget_high + 1)))
        if privileged:
            policies[game] = RolloutTeacher(obstacles)
        policies[game].reset(games.known[game], tuple(games.robot[game]),
                             int(games.budget_left[game]))

    for game in range(count):
        start(game)
    observation.reset(range(count))
    planes, features = observation.build(games.known, games.robot, games.budget_left)
    with tqdm(total=config.demo_transitions, unit='move', desc='demonstrations') as bar:
        while memory.count < config.demo_transitions:
            actions = np.array([
                policies[g].act(games.known[g], (int(games.robot[g, 0]), int(games.robot[g, 1])),
                                int(games.budget_left[g])) for g in range(count)])
            rewards, dones, _, _ = games.step(actions)
            next_planes, next_features = observation.build(games.known, games.robot,
                                                           games.budget_left)
            next_blocked = np.array([blocked_moves(games.known[g], games.robot[g])
                                     for g in range(count)])
            ready = returns.push(planes, features, actions, rewards, next_planes, next_features,
                                 next_blocked, dones)
            if ready is not None:
                memory.add(*(column[:config.demo_transitions - memory.count] for column in ready))
            bar.update(count)
            finished = np.flatnonzero(dones)
            for game in finished:
                start(int(game))
            if len(finished):
                observation.reset(finished)
                planes, features = observation.build(games.known, games.robot,
                                                     games.budget_left)
            else:
                planes, features = next_planes, next_features
    return memory


def evaluate(network: nn.Module, spec: ObservationSpec, config: TrainConfig) -> float:
    """Return the mean coverage of the greedy network on the held-out thesis maps."""
    episodes = thesis_episodes(config.eval_maps, 1_000_000, config.map_size)
    games = CoverageGames(len(episodes), config.map_size, config.map_size, config.radius)
    for game, episode in enumerate(episodes):
        games.reset_game(game, episode.obstacles, episode.start, episode.budget)
    observation = make_observation(spec, len(episodes))
    network.eval()
    while not games.done.all():
        planes, features = observation.build(games.known, games.robot, games.budget_left)
        with torch.no_grad():
            q = network(torch.from_numpy(planes).float(), torch.from_numpy(features))
        games.step(q.argmax(dim=1).numpy())
    network.train()
    return float(games.coverage().mean())


def plot_learning_curve(csv_path: Path, png_path: Path) -> None:
    """Draw reward and coverage per episode (thesis Fig. 4.1) from progress.csv."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    rows = list(csv.DictReader(csv_path.open()))
    episodes = np.arange(1, len(rows) + 1)
    reward = np.array([float(r['reward']) for r in rows])
    coverage = 100 * np.array([float(r['coverage']) for r in rows])
    window = max(1, len(rows) // 100)
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for axis, values in ((top, reward), (bottom, coverage)):
        axis.plot(episodes, values, alpha=0.2)
        if len(values):
            smooth = np.convolve(values, np.ones(window) / window, 'valid')
            axis.plot(episodes[window - 1:], smooth)
    top.set_ylabel('episode reward')
    bottom.set_ylabel('coverage %')
    bottom.set_xlabel('episode')
    figure.tight_layout()
    figure.savefig(png_path, dpi=100)
    plt.close(figure)


def update(network: nn.Module, target: nn.Module, optimizer, config: TrainConfig,
           batch, demo_rows: int) -> float:
    """One Double DQN gradient step; the first `demo_rows` rows also get the margin loss."""
    (b_planes, b_features, b_actions, b_rewards, b_next_planes, b_next_features,
     b_next_blocked, b_dones, b_discounts) = batch
    with torch.no_grad():
        online_next = network(b_next_planes, b_next_features)
        if config.mask_known_obstacles:
            online_next = online_next.masked_fill(b_next_blocked, -1e9)
        best_next = online_next.argmax(dim=1, keepdim=True)  # Double DQN
        next_value = target(b_next_planes, b_next_features).gather(1, best_next)
        td_target = b_rewards + b_discounts * next_value.squeeze(1) * (1 - b_dones)
    q = network(b_planes, b_features)
    value = q.gather(1, b_actions[:, None]).squeeze(1)
    loss = nn.functional.smooth_l1_loss(value, td_target)  # Huber
    if demo_rows:
        demo_q = q[:demo_rows]
        margins = torch.full_like(demo_q, config.margin)
        margins.scatter_(1, b_actions[:demo_rows, None], 0.0)
        margin_loss = ((demo_q + margins).max(dim=1).values - value[:demo_rows]).mean()
        loss = loss + config.margin_weight * margin_loss
    optimizer.zero_grad()
    loss.backward()
    nn.utils.clip_grad_norm_(network.parameters(), 10.0)
    optimizer.step()
    with torch.no_grad():
        for p_target, p_online in zip(target.parameters(), network.parameters()):
            p_target.mul_(1 - config.tau).add_(config.tau * p_online)
    return float(loss.item())


def mixed_batch(memory: ReplayMemory, demos: Optional[ReplayMemory], config: TrainConfig,
                rng: np.random.Generator):
    """Return (minibatch, demonstration rows first): agent and demonstration transitions."""
    if demos is None:
        return memory.sample(config.batch_size, rng), 0
    demo_rows = config.batch_size if memory.count < config.batch_size else int(
        round(config.demo_fraction * config.batch_size))
    demo = demos.sample(demo_rows, rng)
    if demo_rows == config.batch_size:
        return demo, demo_rows
    agent = memory.sample(config.batch_size - demo_rows, rng)
    return tuple(torch.cat([a, b]) for a, b in zip(demo, agent)), demo_rows


def train(config: TrainConfig, resume: bool = False, runs: Path = Path('runs')) -> Path:
    """Train, checkpoint, evaluate and export; return the exported policy path."""
    began = time.time()  # training_seconds: demonstrations and pre-training included
    if config.dagger_rounds and config.preset != 'ccpp':
        # Refused before training, not after hours of it: the rounds tune the ccpp preset's
        # network, the one the planner node runs.
        raise ValueError('--dagger-rounds needs the ccpp preset')
    run_dir = runs / config.run_name
    run_dir.mkdir(parents=True, exist_ok=True)
    seed_everything(config.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(config.seed)
    size = config.map_size
    observation = (ThesisObservation(size, config.num_games) if config.preset == 'thesis'
                   else EgocentricObservation(config.window_radius))
    spec = observation.spec
    network = make_network(spec)
    checkpoint = run_dir / 'checkpoint.pt'
    if config.init_weights and not (resume and checkpoint.is_file()):
        network.load_state_dict(initial_weights(Path(config.init_weights), network))
    target = make_network(spec)
    target.load_state_dict(network.state_dict())
    optimizer = torch.optim.Adam(network.parameters(), lr=config.learning_rate)
    memory = ReplayMemory(config.buffer_size, spec)
    step, episodes_done, best = 0, 0, -1.0
    if resume and checkpoint.is_file():
        state = torch.load(checkpoint, weights_only=False)
        network.load_state_dict(state['network'])
        target.load_state_dict(state['target'])
        optimizer.load_state_dict(state['optimizer'])
        step, episodes_done, best = state['step'], state['episodes'], state['best']
        rng = state['rng']
        memory.load(np.load(run_dir / 'replay.npz'))
        print(f'resumed {run_dir} at step {step}, {memory.count} transitions in memory')
    from torch.utils.tensorboard import SummaryWriter
    writer = SummaryWriter(str(run_dir / 'tensorboard'))
    progress_csv = run_dir / 'progress.csv'
    new_csv = not (resume and progress_csv.is_file())
    csv_file = progress_csv.open('w' if new_csv else 'a', newline='')
    log = csv.writer(csv_file)
    if new_csv:
        log.writerow(['step', 'episode', 'reward', 'coverage', 'epsilon'])

    demos = None
    if config.demonstrator and config.demo_transitions > 0:
        demos = demonstrations(config, observation, spec)
        if not resume or step == 0:
            for _ in tqdm(range(config.pretrain_updates), unit='update', desc='pre-training'):
                batch = demos.sample(config.batch_size, rng)
                update(network, target, optimizer, config, batch, config.batch_size)
            if config.pretrain_updates:
                coverage = evaluate(network, spec, config)
                tqdm.write(f'pre-trained on {demos.count} demonstrated moves: held-out '
                           f'coverage {100 * coverage:.1f} %')
                best = coverage  # the pre-trained network is the first candidate for export
                torch.save(network.state_dict(), run_dir / 'best_network.pt')

    games = CoverageGames(config.num_games, size, size, config.radius)
    episode_reward = np.zeros(config.num_games)
    returns = NStepReturns(config.num_games, config.n_step, config.gamma)

    def start_game(game: int) -> None:
        obstacles = thesis_map(rng, size)
        games.reset_game(game, obstacles, random_free_start(obstacles, rng),
                         int(rng.integers(config.budget_low, config.budget_high + 1)))
        episode_reward[game] = 0.0

    for game in range(config.num_games):
        start_game(game)
    observation.reset(range(config.num_games))
    planes, features = observation.build(games.known, games.robot, games.budget_left)
    blocked = np.array([blocked_moves(games.known[g], games.robot[g])
                        for g in range(config.num_games)])
    recent_coverage = []
    bar = tqdm(total=config.total_steps, initial=step, unit='step', desc=config.run_name)
    while step < config.total_steps:
        epsilon = max(config.epsilon_end, config.epsilon_start - (
            config.epsilon_start - config.epsilon_end) * step / (
                config.epsilon_fraction * config.total_steps))
        with torch.no_grad():
            q = network(torch.from_numpy(planes).float(), torch.from_numpy(features)).numpy()
        mask = blocked if config.mask_known_obstacles else np.zeros_like(blocked)
        q = np.where(mask, -np.inf, q)
        actions = q.argmax(axis=1)
        explore = rng.random(config.num_games) < epsilon
        for game in np.flatnonzero(explore):
            allowed = np.flatnonzero(~mask[game])
            actions[game] = rng.choice(allowed) if len(allowed) else rng.integers(4)
        rewards, dones, _, _ = games.step(actions)
        next_planes, next_features = observation.build(games.known, games.robot,
                                                       games.budget_left)
        next_blocked = np.array([blocked_moves(games.known[g], games.robot[g])
                                 for g in range(config.num_games)])
        ready = returns.push(planes, features, actions, rewards, next_planes, next_features,
                             next_blocked, dones)
        if ready is not None:
            memory.add(*ready)
        episode_reward += rewards
        finished = np.flatnonzero(dones)
        for game in finished:
            episodes_done += 1
            coverage = float(games.coverage()[game])
            recent_coverage = (recent_coverage + [coverage])[-200:]
            log.writerow([step, episodes_done, f'{episode_reward[game]:.2f}', f'{coverage:.4f}',
                          f'{epsilon:.3f}'])
            writer.add_scalar('episode/coverage', coverage, step)
            writer.add_scalar('episode/reward', episode_reward[game], step)
            start_game(int(game))
        if len(finished):
            observation.reset(finished)
            planes, features = observation.build(games.known, games.robot, games.budget_left)
            blocked = np.array([blocked_moves(games.known[g], games.robot[g])
                                for g in range(config.num_games)])
        else:
            planes, features, blocked = next_planes, next_features, next_blocked
        step += config.num_games
        bar.update(config.num_games)
        if recent_coverage:
            bar.set_postfix(coverage=f'{100 * np.mean(recent_coverage):.1f}%',
                            epsilon=f'{epsilon:.2f}')

        if step >= config.learning_starts:
            for _ in range(config.updates_per_batch_step):
                batch, demo_rows = mixed_batch(memory, demos, config, rng)
                loss = update(network, target, optimizer, config, batch, demo_rows)
            if step % 1024 < config.num_games:
                writer.add_scalar('train/loss', loss, step)

        if step % config.eval_every < config.num_games:
            coverage = evaluate(network, spec, config)
            writer.add_scalar('eval/coverage', coverage, step)
            tqdm.write(f'step {step}: held-out coverage {100 * coverage:.1f} % '
                       f'({time.time() - began:.0f} s)')
            if coverage > best:
                best = coverage
                torch.save(network.state_dict(), run_dir / 'best_network.pt')
        if step % config.checkpoint_every < config.num_games or step >= config.total_steps:
            save_checkpoint(run_dir, network, target, optimizer, memory, step, episodes_done,
                            best, rng)
    bar.close()
    csv_file.close()
    writer.close()
    plot_learning_curve(progress_csv, run_dir / 'learning_curve.png')
    if (run_dir / 'best_network.pt').is_file():
        network.load_state_dict(torch.load(run_dir / 'best_network.pt'))
    if config.dagger_rounds:
        run_dagger(network, spec, config, run_dir, resume)
    final = evaluate(network, spec, config)
    return export_policy(network, spec, run_dir / 'policy.pt', {
        'preset': config.preset, 'training': asdict(config), 'git_revision': git_revision(),
        'evaluation': {'held_out_thesis_maps': config.eval_maps, 'seed': 1_000_000,
                       'coverage_mean': final}, 'steps': step,
        'training_seconds': time.time() - began})


def evaluate_with_safety(model: Path, config: TrainConfig) -> dict:
    """Return the benchmark figures of dqn+safety with `model` on the held-out selection maps."""
    from ccpp_planner.dqn_policy import DqnPolicy
    from ccpp_planner.evaluation import play, summarise
    policy = DqnPolicy(model, safety=True)
    episodes = thesis_episodes(config.eval_maps, 1_000_000, config.map_size)
    return summarise([play(policy, episode, config.radius) for episode in episodes])


def run_dagger(network: nn.Module, spec: ObservationSpec, config: TrainConfig, run_dir: Path,
               resume: bool = False) -> None:
    """Fine-tune `network` in place by `config.dagger_rounds` rounds of DAgger.

    Each round's labels (dagger/labels-K.npz) and network (dagger/network-K.pt) are saved as it
    ends, so that --resume goes on from the last finished round; a run without --resume starts
    the rounds afresh. Each round's figures go to dagger.csv: labels so far, agreement with the
    labeller on the round's new labels before and after fine-tuning, the last epoch's loss, and
    dqn+safety on the selection maps.
    """
    import shutil
    from ccpp_planner import dagger
    folder = run_dir / 'dagger'
    log_path = run_dir / 'dagger.csv'
    if not resume:
        shutil.rmtree(folder, ignore_errors=True)
        log_path.unlink(missing_ok=True)
    folder.mkdir(exist_ok=True)
    if not log_path.is_file():
        log_path.write_text('round,labels,agreement_before,agreement_after,loss,'
                            'selection_coverage,selection_moves_per_cell\n')
    labels = []
    for round_index in range(config.dagger_rounds):
        labels_path = folder / f'labels-{round_index}.npz'
        network_path = folder / f'network-{round_index}.pt'
        if labels_path.is_file() and network_path.is_file():  # finished before an interruption
            labels.append(dagger.load_labels(labels_path))
            network.load_state_dict(torch.load(network_path))
            tqdm.write(f'DAgger round {round_index}: resumed from {network_path}')
            continue
        student = export_policy(network, spec, folder / f'student-{round_index}.pt',
                                {'preset': spec.preset})
        began = time.time()
        # Map seeds 2 000 000 + round: neither the training maps, nor the selection maps
        # (1 000 000), nor the benchmark's (7).
        labels.append(dagger.label_round(student, config.dagger_labeller, config.dagger_games,
                                         2_000_000 + round_index, config.dagger_explore,
                                         config.dagger_jobs, config.map_size))
        dagger.save_labels(labels_path, labels[-1])
        every = tuple(np.concatenate([part[i] for part in labels]) for i in range(3))
        before = dagger.agreement(network, labels[-1])
        losses = dagger.fine_tune(network, every, config.dagger_epochs,
                                  config.dagger_learning_rate, config.dagger_margin,
                                  seed=config.seed + round_index)
        torch.save(network.state_dict(), network_path)
        after = dagger.agreement(network, labels[-1])
        scored = export_policy(network, spec, folder / f'scored-{round_index}.pt',
                               {'preset': spec.preset})
        figures = evaluate_with_safety(scored, config)
        with log_path.open('a') as log:
            log.write(f'{round_index},{len(every[2])},{before:.4f},{after:.4f},{losses[-1]:.4f},'
                      f'{figures["coverage_mean"]:.5f},'
                      f'{figures["moves_per_cell_at_full"]:.5f}\n')
        tqdm.write(f'DAgger round {round_index}: {len(labels[-1][2])} new labels in '
                   f'{time.time() - began:.0f} s, agreement {before:.3f} -> {after:.3f}; '
                   f'dqn+safety on the selection maps {100 * figures["coverage_mean"]:.2f} %, '
                   f'{figures["moves_per_cell_at_full"]:.4f} moves per cell')


def initial_weights(path: Path, network: nn.Module) -> dict:
    """Return the weights in `path` (a saved state dict) if they fit `network`; else raise.

    Exported policies are frozen TorchScript, whose weights are folded into the graph: fine-tuning
    starts from the run's best_network.pt that the export was made from.
    """
    try:
        state = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as error:  # torch raises RuntimeError, pickle errors, OSError
        raise ValueError(f'--init-weights {path}: not a readable torch state dict ({error})')
    expected = network.state_dict()
    if not isinstance(state, dict) or {k: tuple(v.shape) for k, v in state.items()} != {
            k: tuple(v.shape) for k, v in expected.items()}:
        raise ValueError(f'--init-weights {path}: weights do not fit the network of this preset '
                         '(a best_network.pt of the same preset is needed)')
    return state


def save_checkpoint(run_dir, network, target, optimizer, memory, step, episodes, best,
                    rng) -> None:
    """Write checkpoint.pt and replay.npz atomically (write, then rename)."""
    tmp = run_dir / 'checkpoint.pt.tmp'
    torch.save({'network': network.state_dict(), 'target': target.state_dict(),
                'optimizer': optimizer.state_dict(), 'step': step, 'episodes': episodes,
                'best': best, 'rng': rng}, tmp)
    tmp.replace(run_dir / 'checkpoint.pt')
    with open(run_dir / 'replay.npz.tmp', 'wb') as handle:
        np.savez(handle, **memory.state())
    (run_dir / 'replay.npz.tmp').replace(run_dir / 'replay.npz')


def parse_config(argv: Optional[Sequence[str]]) -> tuple:
    parser = argparse.ArgumentParser(prog='ccpp-train', description=__doc__.split('\n')[0])
    parser.add_argument('--preset', choices=sorted(PRESETS), default='ccpp')
    parser.add_argument('--resume', action='store_true',
                        help='continue from runs/<run-name>/checkpoint.pt')
    parser.add_argument('--runs', type=Path, default=Path('runs'))
    for spec in fields(TrainConfig):
        if spec.name == 'preset':
            continue
        kind = spec.type if isinstance(spec.type, type) else eval(spec.type)
        if kind is bool:
            parser.add_argument('--' + spec.name.replace('_', '-'),
                                type=lambda v: v.lower() in ('1', 'true', 'yes'), default=None)
        else:
            parser.add_argument('--' + spec.name.replace('_', '-'), type=kind, default=None)
    args = parser.parse_args(argv)
    values = dict(PRESETS[args.preset])
    values['preset'] = args.preset
    for spec in fields(TrainConfig):
        given = getattr(args, spec.name, None)
        if spec.name != 'preset' and given is not None:
            values[spec.name] = given
    return TrainConfig(**values), args.resume, args.runs


def main(argv: Optional[Sequence[str]] = None) -> int:
    config, resume, runs = parse_config(argv)
    path = train(config, resume, runs)
    sidecar = json.loads(path.with_suffix('.json').read_text())
    print(f'exported {path} (held-out coverage '
          f'{100 * sidecar["evaluation"]["coverage_mean"]:.1f} %)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
