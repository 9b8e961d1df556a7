"""Replay memory and n-step returns, with named transitions (stable-baselines3's buffers)."""

from typing import List, NamedTuple, Optional, Tuple

import numpy as np
import torch

from ccpp_planner.dqn.observation import ObservationSpec


class Transitions(NamedTuple):
    """A batch of transitions as numpy arrays, one row each."""

    planes: np.ndarray
    'Observation planes (N, C, h, w), uint8.'
    features: np.ndarray
    'Observation features (N, F), float32.'
    actions: np.ndarray
    'Move made (N,), int64.'
    rewards: np.ndarray
    'n-step discounted reward (N,), float32.'
    next_planes: np.ndarray
    'Planes n steps later (or at the end of the episode).'
    next_features: np.ndarray
    'Features n steps later.'
    next_blocked: np.ndarray
    'Per move, whether it is blocked n steps later (N, 4), bool.'
    dones: np.ndarray
    'Whether the episode ended within the n steps (N,), float32.'
    discounts: np.ndarray
    'gamma^n of each transition (N,), float32.'

    def head(self, count: int) -> 'Transitions':
        """Return the first `count` transitions."""
        return Transitions(*(column[:count] for column in self))


class Batch(NamedTuple):
    """A minibatch as torch tensors: the fields of `Transitions`, planes as float."""

    planes: torch.Tensor
    features: torch.Tensor
    actions: torch.Tensor
    rewards: torch.Tensor
    next_planes: torch.Tensor
    next_features: torch.Tensor
    next_blocked: torch.Tensor
    dones: torch.Tensor
    discounts: torch.Tensor

    @classmethod
    def concatenate(cls, first: 'Batch', second: 'Batch') -> 'Batch':
        """Return `first`'s rows followed by `second`'s."""
        return cls(*(torch.cat([a, b]) for a, b in zip(first, second)))


class ReplayMemory:
    """A ring buffer of transitions as numpy arrays (planes as uint8)."""

    def __init__(self, size: int, spec: ObservationSpec) -> None:
        shape = (size, spec.planes, spec.height, spec.width)
        self.columns = Transitions(
            planes=np.zeros(shape, dtype=np.uint8), features=np.zeros((size, spec.features),
                                                                      dtype=np.float32),
            actions=np.zeros(size, dtype=np.int64), rewards=np.zeros(size, dtype=np.float32),
            next_planes=np.zeros(shape, dtype=np.uint8),
            next_features=np.zeros((size, spec.features), dtype=np.float32),
            next_blocked=np.zeros((size, 4), dtype=bool), dones=np.zeros(size, dtype=np.float32),
            discounts=np.zeros(size, dtype=np.float32))
        self.size, self.cursor, self.count = size, 0, 0

    def add(self, transitions: Transitions) -> None:
        """Store transitions, overwriting the oldest when full."""
        index = (self.cursor + np.arange(len(transitions.actions))) % self.size
        for column, values in zip(self.columns, transitions):
            column[index] = values
        self.cursor = int((self.cursor + len(index)) % self.size)
        self.count = min(self.count + len(index), self.size)

    def sample(self, batch: int, rng: np.random.Generator) -> Batch:
        """Return `batch` transitions drawn uniformly with replacement."""
        return self.sample_index(rng.integers(0, self.count, size=batch))

    def sample_index(self, index: np.ndarray) -> Batch:
        """Return the transitions at `index` as a minibatch."""
        tensors = {name: torch.from_numpy(column[index])
                   for name, column in zip(Transitions._fields, self.columns)}
        tensors['planes'] = tensors['planes'].float()
        tensors['next_planes'] = tensors['next_planes'].float()
        return Batch(**tensors)

    def state(self) -> dict:
        """Return the memory as arrays, for np.savez."""
        return dict(zip(Transitions._fields, self.columns)) | {
            'meta': np.array([self.size, self.cursor, self.count])}

    def load(self, state) -> None:
        """Restore a memory saved with `state`."""
        self.columns = Transitions(*(state[name] for name in Transitions._fields))
        self.size, self.cursor, self.count = (int(v) for v in state['meta'])


class NStepReturns:
    """Turn each game's one-step transitions into n-step ones (Sutton & Barto, ch. 7).

    `push` takes one batched step and returns the transitions that are complete: n steps old, or
    cut short by the end of their episode.
    """

    def __init__(self, games: int, n: int, gamma: float) -> None:
        self.n, self.gamma = n, gamma
        self.pending: List[List[Tuple]] = [[] for _ in range(games)]

    def push(self, planes, features, actions, rewards, next_planes, next_features,
             next_blocked, dones) -> Optional[Transitions]:
        """Add one step of every game; return the transitions it completes, or None."""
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
        return Transitions(
            planes=np.stack(columns[0]), features=np.stack(columns[1]),
            actions=np.array(columns[2], dtype=np.int64),
            rewards=np.array(columns[3], dtype=np.float32), next_planes=np.stack(columns[4]),
            next_features=np.stack(columns[5]), next_blocked=np.stack(columns[6]),
            dones=np.array(columns[7], dtype=np.float32),
            discounts=np.array(columns[8], dtype=np.float32))
