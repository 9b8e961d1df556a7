"""Q-networks of the DQN planner, one per observation preset.

* ``thesis`` — two padded convolutions, three fully connected layers of 128, 4 Q-values.
* ``ccpp`` — a multilayer perceptron over the planes (v2: one window; v3: four scales) and the
  features with a dueling head; one network runs on maps of any size.

Either can be a `QEnsemble`: the mean Q-values of several networks of one preset.

`NumpyQNetwork` is the ccpp perceptron's forward pass in numpy: what the planner decides with.
"""

from typing import Dict

import numpy as np
import torch
from torch import nn

from ccpp_planner.dqn.observation import ObservationSpec
from ccpp_planner.game.grid import ACTIONS


class ThesisQNetwork(nn.Module):
    """Two padded 3x3 convolutions, flatten, three hidden layers of 128, 4 Q-values (thesis)."""

    def __init__(self, spec: ObservationSpec) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(spec.planes, 16, 3, padding=1), nn.ReLU(),
            nn.Conv2d(16, 32, 3, padding=1), nn.ReLU(), nn.Flatten(),
            nn.Linear(32 * spec.height * spec.width, 128), nn.ReLU(),
            nn.Linear(128, 128), nn.ReLU(),
            nn.Linear(128, 128), nn.ReLU(),
            nn.Linear(128, len(ACTIONS)))

    def forward(self, planes: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        return self.body(planes)


class EgocentricQNetwork(nn.Module):
    """A multilayer perceptron over the window and the features, with a dueling head (ccpp).

    Not convolutional on purpose: on one CPU core a small convolutional trunk made each training
    update several times slower (docs/benchmark.md, "Why the per-frame path is hand-written").
    """

    def __init__(self, spec: ObservationSpec, hidden: int = 256) -> None:
        super().__init__()
        # v3 planes are fractions in 0..255 (MultiScaleObservation.PLANE_SCALE); v2 planes 0/1.
        # A perceptron, not Jonnarth et al.'s grouped convolutions per scale: 20 planes of
        # 11 x 11 are 2,420 inputs, and one 256-wide layer over them decides in well under a
        # millisecond on one core (docs/benchmark.md).
        self.input_scale = 1.0 / 255.0 if spec.version >= 3 else 1.0
        inputs = spec.planes * spec.height * spec.width + spec.features
        self.trunk = nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(),
                                   nn.Linear(hidden, hidden), nn.ReLU())
        self.value = nn.Linear(hidden, 1)
        self.advantage = nn.Linear(hidden, len(ACTIONS))

    def forward(self, planes: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        hidden = self.trunk(torch.cat([planes.flatten(1) * self.input_scale, features], dim=1))
        advantage = self.advantage(hidden)
        return self.value(hidden) + advantage - advantage.mean(dim=1, keepdim=True)


class NumpyQNetwork:
    """The forward pass of a trained `EgocentricQNetwork` in numpy, for the planner's decisions.

    Deliberately not torch on the decision path: a robot decides once a move, after its core has
    slept for about a second, and on that cold core TorchScript's dispatch of eight small
    operators cost more than the arithmetic. Measured on v3's observations of 64 x 64 gardens,
    one core, 1 000 forwards each after a 30 ms wait: TorchScript 1.056 ms median, 1.587 ms p99;
    this class 0.676 and 0.969 ms (docs/benchmark.md, "The decision's forward in numpy").
    Its Q-values are the network's to float rounding (largest difference 1e-6 there).
    Training, and every file format, stay torch.
    """

    def __init__(self, weights: Dict[str, np.ndarray], input_scale: float, planes: int) -> None:
        first = np.asarray(weights['trunk.0.weight'], dtype=np.float32).T.copy()
        # The planes' scale (1/255 for v3 fractions) folded into their rows of the first layer.
        first[:planes] *= np.float32(input_scale)
        self.first, self.first_bias = first, np.asarray(weights['trunk.0.bias'], np.float32)
        self.second = np.ascontiguousarray(np.asarray(weights['trunk.2.weight'], np.float32).T)
        self.second_bias = np.asarray(weights['trunk.2.bias'], np.float32)
        # Value and advantage as one (hidden, 1 + actions) layer: the value is column 0.
        self.head = np.ascontiguousarray(np.concatenate(
            [weights['value.weight'], weights['advantage.weight']]).astype(np.float32).T)
        self.head_bias = np.concatenate(
            [weights['value.bias'], weights['advantage.bias']]).astype(np.float32)
        self.planes = planes

    @classmethod
    def from_network(cls, network: EgocentricQNetwork, spec: ObservationSpec) -> 'NumpyQNetwork':
        """Return the numpy forward of `network` of observation `spec` (its weights copied)."""
        weights = {name: value.detach().cpu().numpy()
                   for name, value in network.state_dict().items()}
        return cls(weights, network.input_scale, spec.planes * spec.height * spec.width)

    def __call__(self, planes: np.ndarray, features: np.ndarray) -> np.ndarray:
        """Return the Q-values (n, 4) of n observations: planes (n, C, h, w), features (n, F)."""
        count = planes.shape[0]
        inputs = np.empty((count, self.first.shape[0]), dtype=np.float32)
        inputs[:, :self.planes] = planes.reshape(count, -1)
        inputs[:, self.planes:] = features
        hidden = np.maximum(inputs @ self.first + self.first_bias, 0)
        hidden = np.maximum(hidden @ self.second + self.second_bias, 0)
        out = hidden @ self.head + self.head_bias
        advantage = out[:, 1:]
        return out[:, :1] + advantage - advantage.mean(axis=1, keepdims=True)


class QEnsemble(nn.Module):
    """The mean Q-values of several networks of one observation (an ensemble of students).

    Networks trained on the same labels err in different states, so their mean may err less.
    Tried on the shipped run's DAgger rounds, it was level with one network on the held-out
    maps and is not shipped (docs/benchmark.md section 1b, "Tried after it"). Each member
    costs one forward pass: 0.07 to 0.09 ms for a v3 network on one core.
    """

    def __init__(self, members) -> None:
        super().__init__()
        self.members = nn.ModuleList(members)
        self.actions = len(ACTIONS)

    def forward(self, planes: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        total = torch.zeros(planes.shape[0], self.actions)
        for member in self.members:
            total = total + member(planes, features)
        return total / len(self.members)


def make_network(spec: ObservationSpec, members: int = 1) -> nn.Module:
    """Return a fresh Q-network for `spec`; a `QEnsemble` of that many where `members` > 1."""
    def one() -> nn.Module:
        return EgocentricQNetwork(spec) if spec.preset == 'ccpp' else ThesisQNetwork(spec)
    return one() if members == 1 else QEnsemble([one() for _ in range(members)])
