"""DAgger rounds after DQN training: the network drives, a rollout planner names the best moves.

Ross, Gordon & Bagnell, "A Reduction of Imitation Learning and Structured Prediction to No-Regret
Online Learning" (AISTATS 2011). Imitating a planner from its own games teaches the network
the states that planner visits; the network then drifts into states it was never shown. Here the
network plays with its safety layer (`dqn+safety`, what the robot runs), a little noise widens the
states it reaches, and in every state the labeller, a rollout planner that sees only the known
map (`warnsdorff-rollout`), scores each move by simulating the rest of the game after it.
The labels of all rounds so far are kept, and the network is fine-tuned on them with DQfD's
large-margin loss, against a *set* of best moves: a best move's Q-value must beat every worse
move's by the margin. A tie between two best moves is no error, so the network does not spend
itself copying the labeller's tie-break.

Labelling (four simulated games a state) is split over processes; the fine-tuning is a few
epochs over the labels. Times: docs/training.md.
"""

from pathlib import Path
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from ccpp_learning.fanout import FanOut
from ccpp_planner.game.coverage_game import CoverageGames
from ccpp_planner.game.maps import Episode, thesis_episodes
from ccpp_planner.game.search import blocked_moves
from ccpp_planner.policies.dqn import DqnPolicy
from ccpp_planner.policies.play import play_games
from ccpp_planner.policies.registry import make_policy

Labels = Tuple[np.ndarray, np.ndarray, np.ndarray]
'(planes uint8 (N, C, h, w), features float32 (N, F), move scores float32 (N, 4), NaN: blocked).'


def label_games(model: Path, labeller: str, episodes: Sequence[Episode], explore: float,
                seeds: Sequence[int], radius: int = 2) -> Labels:
    """Play `episodes` with dqn+safety of `model`; label every state with `labeller`'s scores.

    With probability `explore` the robot makes a random move that is not blocked instead of the
    network's (the state is labelled all the same); `seeds[i]` seeds the noise of episode i.
    """
    torch.set_num_threads(1)
    student = DqnPolicy(Path(model), safety=True)
    scorer = make_policy(labeller)
    if not hasattr(scorer, 'move_scores'):
        raise ValueError(f'labeller {labeller!r} does not score moves (a rollout planner does)')
    planes_out: List[np.ndarray] = []
    features_out: List[np.ndarray] = []
    scores_out: List[np.ndarray] = []
    for episode, seed in zip(episodes, seeds):
        rng = np.random.default_rng(seed)
        rows, cols = episode.obstacles.shape
        game = CoverageGames(1, rows, cols, radius)
        game.reset_game(0, episode.obstacles, episode.start, episode.budget)
        student.reset(game.known[0], (int(game.robot[0, 0]), int(game.robot[0, 1])),
                      episode.budget)

        def decide(live: np.ndarray) -> np.ndarray:
            known, left = game.known[0], int(game.budget_left[0])
            robot = (int(game.robot[0, 0]), int(game.robot[0, 1]))
            planes, features, q = student.observe(known, robot, left)
            action = student.decide(q, known, robot)
            planes_out.append(planes)
            features_out.append(features)
            scores_out.append(scorer.move_scores(known, robot, left).astype(np.float32))
            return np.array([noisy(action, student, known, robot, rng, explore)])
        play_games(game, decide)
    return np.stack(planes_out), np.stack(features_out), np.stack(scores_out)


def noisy(action: int, driver, known: np.ndarray, robot, rng: np.random.Generator,
          explore: float) -> int:
    """Return `action`, or with probability `explore` a random move that is not blocked.

    The driver is told of a move it did not choose, so that its plans follow the robot.
    """
    if rng.random() < explore:
        allowed = np.flatnonzero(~blocked_moves(known, robot))
        if len(allowed):
            action = int(rng.choice(allowed))
            driver.moved(action)
    return action


def label_round(model: Path, labeller: str, games: int, map_seed: int, explore: float,
                jobs: int = 1, map_size: int = 10, ray: Optional[str] = None) -> Labels:
    """Label `games` fresh thesis games (seed `map_seed`), split over `jobs` processes.

    The labels are the same, in the same order, for any number of jobs: each game has its own
    noise seed, and the shares are contiguous runs of games.
    """
    episodes = thesis_episodes(games, map_seed, map_size)
    seeds = [map_seed * 100_003 + index for index in range(games)]
    bounds = np.linspace(0, games, jobs + 1).astype(int)
    shares = [(model, labeller, episodes[low:high], explore, seeds[low:high])
              for low, high in zip(bounds[:-1], bounds[1:]) if high > low]
    fanout = FanOut(len(shares), ray)
    try:
        parts = fanout.run(label_games, shares)
    finally:
        fanout.close()
    return tuple(np.concatenate([part[i] for part in parts]) for i in range(3))


def best_moves(scores: torch.Tensor) -> torch.Tensor:
    """Return a (N, 4) mask of the moves whose score is the best of their state."""
    legal = ~torch.isnan(scores)
    filled = torch.nan_to_num(scores, nan=-torch.inf)
    return legal & (filled >= filled.max(dim=1, keepdim=True).values - 1e-6)


def set_margin_loss(q: torch.Tensor, scores: torch.Tensor, margin: float) -> torch.Tensor:
    """Return DQfD's large-margin loss against a set of best moves (blocked moves are never best).

    max(0, max over worse moves of Q + margin − max over best moves of Q), averaged; a state
    whose every move is best adds nothing.
    """
    best = best_moves(scores)
    worse = ~best
    q_best = q.masked_fill(worse, -torch.inf).max(dim=1).values
    q_worse = q.masked_fill(best, -torch.inf).max(dim=1).values
    hinge = torch.relu(q_worse + margin - q_best)
    return torch.where(worse.any(dim=1), hinge, torch.zeros_like(hinge)).mean()


def agreement(network: nn.Module, labels: Labels) -> float:
    """Return the share of labelled states where the network's argmax is a best move."""
    planes, features, scores = (torch.from_numpy(array) for array in labels)
    with torch.no_grad():
        q = network(planes.float(), features)
    chosen = q.argmax(dim=1, keepdim=True)
    return float(best_moves(scores).gather(1, chosen).float().mean())


def fine_tune(network: nn.Module, labels: Labels, epochs: int, learning_rate: float,
              margin: float, batch_size: int = 256, seed: int = 0) -> List[float]:
    """Fine-tune `network` in place on `labels`; return the mean loss of each epoch."""
    planes = torch.from_numpy(labels[0])
    features = torch.from_numpy(labels[1])
    scores = torch.from_numpy(labels[2])

    def batch_loss(index: torch.Tensor) -> torch.Tensor:
        q = network(planes[index].float(), features[index])
        return set_margin_loss(q, scores[index], margin)
    return train_epochs(network, len(scores), batch_loss, epochs, learning_rate, batch_size, seed)


def train_epochs(module: nn.Module, count: int,
                 batch_loss: Callable[[torch.Tensor], torch.Tensor], epochs: int,
                 learning_rate: float, batch_size: int = 256, seed: int = 0) -> List[float]:
    """Train `module` in place with Adam on shuffled minibatches of `count` samples.

    `batch_loss(index)` returns the mean loss of the samples `index`; each epoch's mean loss is
    returned. The module is left in eval mode.
    """
    optimizer = torch.optim.Adam(module.parameters(), lr=learning_rate)
    generator = torch.Generator().manual_seed(seed)
    module.train()
    losses = []
    for _ in range(epochs):
        order = torch.randperm(count, generator=generator)
        total = 0.0
        for start in range(0, len(order), batch_size):
            index = order[start:start + batch_size]
            loss = batch_loss(index)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * len(index)
        losses.append(total / len(order))
    module.eval()
    return losses


def save_labels(path: Path, labels: Labels) -> None:
    """Write labels to `path` (.npz) atomically: a crash leaves no half-written round."""
    partial = path.with_name(path.name + '.tmp')
    with open(partial, 'wb') as handle:
        np.savez(handle, planes=labels[0], features=labels[1], scores=labels[2])
    partial.replace(path)


def load_labels(path: Path) -> Labels:
    """Read labels written by `save_labels`."""
    with np.load(path) as data:
        return data['planes'], data['features'], data['scores']
