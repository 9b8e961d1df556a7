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
import shutil
import subprocess
import sys
import time
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from ccpp_learning import dagger
from ccpp_learning.collector import Collector, Observed
from ccpp_learning.evaluation import summarise
from ccpp_learning.replay import Batch, ReplayMemory, Transitions
from ccpp_learning.teachers import RolloutTeacher
from ccpp_planner.dqn.networks import make_network
from ccpp_planner.dqn.observation import (EgocentricObservation, make_observation, ObservationSpec,
                                          ThesisObservation)
from ccpp_planner.dqn.policy_file import export_policy
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import Episode, random_free_start, thesis_episodes, thesis_map
from ccpp_planner.policies.dqn import DqnPolicy
from ccpp_planner.policies.play import Move, play_episode, policies_decide
from ccpp_planner.policies.registry import make_policy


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
     'the privileged teacher of ccpp_learning.teachers; empty: none.')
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
    ('DAgger rounds after the DQN training (ccpp_learning.dagger): the network plays, '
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
    dagger_ray: str = ''
    ('Label over Ray instead of processes: auto, local or a cluster address '
     '(ccpp_learning.fanout); empty: the local pool.')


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


def random_thesis_episode(rng: np.random.Generator, config: TrainConfig) -> Episode:
    """Draw a training game: a thesis map, a random free start, a budget in the config's range."""
    obstacles = thesis_map(rng, config.map_size)
    return Episode('training', obstacles, random_free_start(obstacles, rng),
                   int(rng.integers(config.budget_low, config.budget_high + 1)))


def start_episode(games: CoverageGames, game: int, episode: Episode) -> None:
    """Reset game `game` of `games` to `episode`."""
    games.reset_game(game, episode.obstacles, episode.start, episode.budget)


def demonstrations(config: TrainConfig, observation, spec: ObservationSpec) -> ReplayMemory:
    """Play `config.demonstrator` on fresh thesis games until `demo_transitions` moves are stored.

    Seeded from `config.seed` alone, so a resumed run regenerates the same memory.
    """
    memory = ReplayMemory(config.demo_transitions, spec)
    rng = np.random.default_rng([config.seed, 7])
    count = config.num_games
    games = CoverageGames(count, config.map_size, config.map_size, config.radius)
    privileged = config.demonstrator == 'rollout'
    # The privileged teacher knows each game's true map: one is made per episode.
    policies: List[Any] = ([None] * count if privileged else
                           [make_policy(config.demonstrator, seed=g) for g in range(count)])

    def new_episode(game: int) -> None:
        episode = random_thesis_episode(rng, config)
        start_episode(games, game, episode)
        if privileged:
            policies[game] = RolloutTeacher(episode.obstacles)
        policies[game].reset(games.known[game], tuple(games.robot[game]),
                             int(games.budget_left[game]))

    for game in range(count):
        new_episode(game)
    collector = Collector(games, observation, new_episode, config.n_step, config.gamma)
    decide = policies_decide(games, policies)
    with tqdm(total=config.demo_transitions, unit='move', desc='demonstrations') as bar:
        def store(transitions: Transitions) -> None:
            memory.add(transitions.head(config.demo_transitions - memory.count))
            bar.n = memory.count
            bar.refresh()
        collector.play(lambda observed: decide(np.arange(count)), on_transitions=store,
                       until=lambda: memory.count >= config.demo_transitions)
    return memory


def greedy_actions(network: nn.Module, observed: Observed) -> np.ndarray:
    """Return the argmax of the network's Q-values for every game."""
    with torch.no_grad():
        q = network(torch.from_numpy(observed.planes).float(),
                    torch.from_numpy(observed.features))
    return q.argmax(dim=1).numpy()


def evaluate(network: nn.Module, spec: ObservationSpec, config: TrainConfig) -> float:
    """Return the mean coverage of the greedy network on the held-out thesis maps."""
    episodes = thesis_episodes(config.eval_maps, 1_000_000, config.map_size)
    games = CoverageGames(len(episodes), config.map_size, config.map_size, config.radius)
    for game, episode in enumerate(episodes):
        start_episode(games, game, episode)
    network.eval()
    Collector(games, make_observation(spec, len(episodes))).play(
        lambda observed: greedy_actions(network, observed))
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
           batch: Batch, demo_rows: int) -> float:
    """One Double DQN gradient step; the first `demo_rows` rows also get the margin loss."""
    b = batch
    with torch.no_grad():
        online_next = network(b.next_planes, b.next_features)
        if config.mask_known_obstacles:
            online_next = online_next.masked_fill(b.next_blocked, -1e9)
        best_next = online_next.argmax(dim=1, keepdim=True)  # Double DQN
        next_value = target(b.next_planes, b.next_features).gather(1, best_next)
        td_target = b.rewards + b.discounts * next_value.squeeze(1) * (1 - b.dones)
    q = network(b.planes, b.features)
    value = q.gather(1, b.actions[:, None]).squeeze(1)
    loss = nn.functional.smooth_l1_loss(value, td_target)  # Huber
    if demo_rows:
        demo_q = q[:demo_rows]
        margins = torch.full_like(demo_q, config.margin)
        margins.scatter_(1, b.actions[:demo_rows, None], 0.0)
        margin_loss = ((demo_q + margins).max(dim=1).values - value[:demo_rows]).mean()
        loss = loss + config.margin_weight * margin_loss
    return apply_update(network, target, optimizer, loss, config.tau)


def apply_update(network: nn.Module, target: nn.Module, optimizer, loss: torch.Tensor,
                 tau: float) -> float:
    """Step `optimizer` on `loss` (gradients clipped at norm 10), then move `target` by `tau`.

    Every gradient of `network` is cleared first, also where `optimizer` steps a part of it only.
    """
    network.zero_grad()
    loss.backward()
    nn.utils.clip_grad_norm_(network.parameters(), 10.0)
    optimizer.step()
    with torch.no_grad():
        for p_target, p_online in zip(target.parameters(), network.parameters()):
            p_target.mul_(1 - tau).add_(tau * p_online)
    return float(loss.item())


def mixed_batch(memory: ReplayMemory, demos: Optional[ReplayMemory], config: TrainConfig,
                rng: np.random.Generator) -> Tuple[Batch, int]:
    """Return (minibatch, demonstration rows first): agent and demonstration transitions."""
    if demos is None:
        return memory.sample(config.batch_size, rng), 0
    demo_rows = config.batch_size if memory.count < config.batch_size else int(
        round(config.demo_fraction * config.batch_size))
    demo = demos.sample(demo_rows, rng)
    if demo_rows == config.batch_size:
        return demo, demo_rows
    agent = memory.sample(config.batch_size - demo_rows, rng)
    return Batch.concatenate(demo, agent), demo_rows


@dataclass
class Learner:
    """What training updates and checkpoints: the networks, the optimizer, the counters."""

    network: nn.Module
    target: nn.Module
    optimizer: torch.optim.Optimizer
    memory: ReplayMemory
    rng: np.random.Generator
    step: int = 0
    episodes: int = 0
    best: float = -1.0


def make_learner(config: TrainConfig, spec: ObservationSpec, run_dir: Path,
                 resume: bool) -> Learner:
    """Build fresh networks (or --init-weights), or restore them from the run's checkpoint."""
    network = make_network(spec)
    checkpoint = run_dir / 'checkpoint.pt'
    if config.init_weights and not (resume and checkpoint.is_file()):
        network.load_state_dict(initial_weights(Path(config.init_weights), network))
    target = make_network(spec)
    target.load_state_dict(network.state_dict())
    learner = Learner(network, target, torch.optim.Adam(network.parameters(),
                                                        lr=config.learning_rate),
                      ReplayMemory(config.buffer_size, spec), np.random.default_rng(config.seed))
    if resume and checkpoint.is_file():
        state = torch.load(checkpoint, weights_only=False)
        learner.network.load_state_dict(state['network'])
        learner.target.load_state_dict(state['target'])
        learner.optimizer.load_state_dict(state['optimizer'])
        learner.step, learner.episodes, learner.best = state['step'], state['episodes'], (
            state['best'])
        learner.rng = state['rng']
        learner.memory.load(np.load(run_dir / 'replay.npz'))
        print(f'resumed {run_dir} at step {learner.step}, {learner.memory.count} transitions '
              'in memory')
    return learner


def pretrain(learner: Learner, demos: ReplayMemory, config: TrainConfig, spec: ObservationSpec,
             run_dir: Path) -> None:
    """Pre-train on demonstrations alone; the result is the first candidate for export."""
    for _ in tqdm(range(config.pretrain_updates), unit='update', desc='pre-training'):
        update(learner.network, learner.target, learner.optimizer, config,
               demos.sample(config.batch_size, learner.rng), config.batch_size)
    if config.pretrain_updates:
        learner.best = evaluate(learner.network, spec, config)
        tqdm.write(f'pre-trained on {demos.count} demonstrated moves: held-out coverage '
                   f'{100 * learner.best:.1f} %')
        torch.save(learner.network.state_dict(), run_dir / 'best_network.pt')


def epsilon_at(step: int, config: TrainConfig) -> float:
    """Return the exploration rate at `step`: a linear decay, then flat."""
    decayed = (config.epsilon_start - config.epsilon_end) * step / (
        config.epsilon_fraction * config.total_steps)
    return max(config.epsilon_end, config.epsilon_start - decayed)


def explore(learner: Learner, config: TrainConfig, observed: Observed) -> np.ndarray:
    """Return epsilon-greedy moves for every game (known obstacles masked if configured)."""
    with torch.no_grad():
        q = learner.network(torch.from_numpy(observed.planes).float(),
                            torch.from_numpy(observed.features)).numpy()
    mask = observed.blocked if config.mask_known_obstacles else np.zeros_like(observed.blocked)
    actions = np.where(mask, -np.inf, q).argmax(axis=1)
    rng = learner.rng
    for game in np.flatnonzero(rng.random(len(actions)) < epsilon_at(learner.step, config)):
        allowed = np.flatnonzero(~mask[game])
        actions[game] = rng.choice(allowed) if len(allowed) else rng.integers(4)
    return actions


class TrainingLog:
    """progress.csv and TensorBoard events of a run."""

    def __init__(self, run_dir: Path, resume: bool) -> None:
        from torch.utils.tensorboard import SummaryWriter
        self.writer = SummaryWriter(str(run_dir / 'tensorboard'))
        self.csv_path = run_dir / 'progress.csv'
        new_csv = not (resume and self.csv_path.is_file())
        self.csv_file = self.csv_path.open('w' if new_csv else 'a', newline='')
        self.csv = csv.writer(self.csv_file)
        if new_csv:
            self.csv.writerow(['step', 'episode', 'reward', 'coverage', 'epsilon'])

    def episode(self, step: int, episode: int, reward: float, coverage: float,
                epsilon: float) -> None:
        self.csv.writerow([step, episode, f'{reward:.2f}', f'{coverage:.4f}', f'{epsilon:.3f}'])
        self.writer.add_scalar('episode/coverage', coverage, step)
        self.writer.add_scalar('episode/reward', reward, step)

    def close(self) -> None:
        self.csv_file.close()
        self.writer.close()


def learn(learner: Learner, demos: Optional[ReplayMemory], config: TrainConfig,
          spec: ObservationSpec, observation, run_dir: Path, log: TrainingLog) -> None:
    """Play epsilon-greedy, store n-step transitions, update, evaluate and checkpoint."""
    began = time.time()
    games = CoverageGames(config.num_games, config.map_size, config.map_size, config.radius)
    episode_reward = np.zeros(config.num_games)
    recent_coverage: List[float] = []

    def new_episode(game: int) -> None:
        start_episode(games, game, random_thesis_episode(learner.rng, config))
        episode_reward[game] = 0.0

    for game in range(config.num_games):
        new_episode(game)
    collector = Collector(games, observation, new_episode, config.n_step, config.gamma)
    bar = tqdm(total=config.total_steps, initial=learner.step, unit='step', desc=config.run_name)

    def episode_ended(game: int, move: Move) -> None:
        learner.episodes += 1
        coverage = float(games.coverage()[game])
        recent_coverage[:] = (recent_coverage + [coverage])[-200:]
        reward = episode_reward[game] + move.rewards[game]  # after_move has not added it yet
        log.episode(learner.step, learner.episodes, reward, coverage,
                    epsilon_at(learner.step, config))

    def after_move(move: Move) -> None:
        episode_reward[:] += move.rewards  # new_episode zeroes the games that ended, after this
        learner.step += config.num_games
        bar.update(config.num_games)
        if recent_coverage:
            bar.set_postfix(coverage=f'{100 * np.mean(recent_coverage):.1f}%')
        train_on_memory(learner, demos, config, log)
        if learner.step % config.eval_every < config.num_games:
            coverage = evaluate(learner.network, spec, config)
            log.writer.add_scalar('eval/coverage', coverage, learner.step)
            tqdm.write(f'step {learner.step}: held-out coverage {100 * coverage:.1f} % '
                       f'({time.time() - began:.0f} s)')
            if coverage > learner.best:
                learner.best = coverage
                torch.save(learner.network.state_dict(), run_dir / 'best_network.pt')
        if (learner.step % config.checkpoint_every < config.num_games
                or learner.step >= config.total_steps):
            save_checkpoint(run_dir, learner)

    collector.play(lambda observed: explore(learner, config, observed),
                   on_transitions=learner.memory.add, on_episode_end=episode_ended,
                   on_move=after_move, until=lambda: learner.step >= config.total_steps)
    bar.close()


def train_on_memory(learner: Learner, demos: Optional[ReplayMemory], config: TrainConfig,
                    log: TrainingLog) -> None:
    """Make the configured gradient steps once `learning_starts` moves are stored."""
    if learner.step < config.learning_starts:
        return
    for _ in range(config.updates_per_batch_step):
        batch, demo_rows = mixed_batch(learner.memory, demos, config, learner.rng)
        loss = update(learner.network, learner.target, learner.optimizer, config, batch,
                      demo_rows)
    if learner.step % 1024 < config.num_games:
        log.writer.add_scalar('train/loss', loss, learner.step)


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
    observation = (ThesisObservation(config.map_size, config.num_games)
                   if config.preset == 'thesis' else EgocentricObservation(config.window_radius))
    spec = observation.spec
    learner = make_learner(config, spec, run_dir, resume)
    log = TrainingLog(run_dir, resume)
    demos = None
    if config.demonstrator and config.demo_transitions > 0:
        demos = demonstrations(config, observation, spec)
        if not resume or learner.step == 0:
            pretrain(learner, demos, config, spec, run_dir)
    learn(learner, demos, config, spec, observation, run_dir, log)
    log.close()
    plot_learning_curve(log.csv_path, run_dir / 'learning_curve.png')
    network = learner.network
    if (run_dir / 'best_network.pt').is_file():
        network.load_state_dict(torch.load(run_dir / 'best_network.pt'))
    if config.dagger_rounds:
        run_dagger(network, spec, config, run_dir, resume)
    final = evaluate(network, spec, config)
    return export_policy(network, spec, run_dir / 'policy.pt', {
        'preset': config.preset, 'training': asdict(config), 'git_revision': git_revision(),
        'evaluation': {'held_out_thesis_maps': config.eval_maps, 'seed': 1_000_000,
                       'coverage_mean': final}, 'steps': learner.step,
        'training_seconds': time.time() - began})


def evaluate_with_safety(model: Path, config: TrainConfig) -> dict:
    """Return the benchmark figures of dqn+safety with `model` on the held-out selection maps."""
    policy = DqnPolicy(model, safety=True)
    episodes = thesis_episodes(config.eval_maps, 1_000_000, config.map_size)
    return summarise([play_episode(policy, episode, config.radius) for episode in episodes])


def run_dagger(network: nn.Module, spec: ObservationSpec, config: TrainConfig, run_dir: Path,
               resume: bool = False) -> None:
    """Fine-tune `network` in place by `config.dagger_rounds` rounds of DAgger.

    Each round's labels (dagger/labels-K.npz) and network (dagger/network-K.pt) are saved as it
    ends, so that --resume goes on from the last finished round; a run without --resume starts
    the rounds afresh. Each round's figures go to dagger.csv: labels so far, agreement with the
    labeller on the round's new labels before and after fine-tuning, the last epoch's loss, and
    dqn+safety on the selection maps.
    """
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
                                         config.dagger_jobs, config.map_size,
                                         config.dagger_ray or None))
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


def save_checkpoint(run_dir: Path, learner: Learner) -> None:
    """Write checkpoint.pt and replay.npz atomically (write, then rename)."""
    tmp = run_dir / 'checkpoint.pt.tmp'
    torch.save({'network': learner.network.state_dict(), 'target': learner.target.state_dict(),
                'optimizer': learner.optimizer.state_dict(), 'step': learner.step,
                'episodes': learner.episodes, 'best': learner.best, 'rng': learner.rng}, tmp)
    tmp.replace(run_dir / 'checkpoint.pt')
    with open(run_dir / 'replay.npz.tmp', 'wb') as handle:
        np.savez(handle, **learner.memory.state())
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
