"""Q-networks of the DQN planner, one per observation preset.

* ``thesis`` — two padded convolutions, three fully connected layers of 128, 4 Q-values.
* ``ccpp`` — a multilayer perceptron over the planes (v2: one window; v3: four scales) and the
  features with a dueling head; one network runs on maps of any size.

Either can be a `QEnsemble`: the mean Q-values of several networks of one preset.
"""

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
