"""Observations and Q-networks of the DQN planner, shared by training, the benchmark and the node.

Two presets:

* ``thesis`` — faithful to the source thesis: the whole known n x n map as three planes
  (obstacles, coverage, robot position), the last 4 frames stacked, two padded convolutions,
  three fully connected layers of 128, 4 Q-values. Fixed map size.
* ``ccpp`` — egocentric: a (2k+1)^2 window of the known map centred on the robot (obstacle or
  outside, free unvisited, visited, unknown), plus features: the first move and length of the
  shortest known path to the nearest unvisited cell, the budget left, which moves are blocked,
  how many unvisited and unknown cells lie above, below, left and right, the heading (the last
  move), and per move whether it lands on an unvisited cell and how many onward cells that cell
  still has (Warnsdorff's degree). A multilayer perceptron with a dueling head. One network runs
  on maps of any size.

`export_policy` writes a frozen TorchScript file with a JSON sidecar; `load_policy` checks the
sidecar against this code and names the file in every error.
"""

from dataclasses import dataclass
import json
from pathlib import Path
from typing import Dict, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from ccpp_planner.coverage_game import ACTION_STEPS, ACTIONS, FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.planning import blocked_moves, onward_degree, path_to_nearest_unvisited

# Bumped whenever a preset's observation changes: a policy file of another version is refused.
OBSERVATION_VERSIONS = {'ccpp': 2, 'thesis': 1}


@dataclass
class ObservationSpec:
    """What a network expects: the preset, plane count and size, feature count."""

    preset: str
    planes: int
    height: int
    width: int
    features: int
    version: int = 0
    'Observation version of the preset; 0 means the current one of this code.'

    def __post_init__(self) -> None:
        if self.version == 0:
            self.version = OBSERVATION_VERSIONS.get(self.preset, 0)

    def to_json(self) -> Dict:
        """Return the spec as a JSON-ready dict."""
        return dict(self.__dict__)


class EgocentricObservation:
    """The ccpp preset's observation: a window around the robot plus path and budget features."""

    PLANES = 4
    FEATURES = 4 + 1 + 1 + 4 + 8 + 4 + 4 + 4

    def __init__(self, window_radius: int = 5, budget_scale: float = 150.0) -> None:
        self.window_radius = window_radius
        self.budget_scale = budget_scale
        side = 2 * window_radius + 1
        self.spec = ObservationSpec('ccpp', self.PLANES, side, side, self.FEATURES)
        # The heading is the one piece of history: the direction of each game's last move.
        self.last_robot = np.full((0, 2), -2, dtype=np.int64)
        self.heading = np.full(0, -1, dtype=np.int64)

    def reset(self, games: Sequence[int]) -> None:
        """Start new episodes: forget the heading of `games`."""
        games = [g for g in games if g < len(self.heading)]
        self.last_robot[games] = -2
        self.heading[games] = -1

    def set_heading(self, game: int, action: int) -> None:
        """Take `action` as the last move of `game`, whatever the next build sees."""
        if len(self.heading) <= game:
            grow = game + 1 - len(self.heading)
            self.last_robot = np.concatenate([self.last_robot, np.full((grow, 2), -2)])
            self.heading = np.concatenate([self.heading, np.full(grow, -1)])
        self.heading[game] = action
        self.last_robot[game] = -2  # no step is seen from here: the heading stands

    def _track_heading(self, robot: np.ndarray) -> None:
        """Update each game's heading from how its robot moved since the last build."""
        if len(self.heading) != len(robot):
            self.last_robot = np.full((len(robot), 2), -2, dtype=np.int64)
            self.heading = np.full(len(robot), -1, dtype=np.int64)
        step = (np.asarray(robot, dtype=np.int64) - self.last_robot).tolist()
        steps = ACTION_STEPS.tolist()
        for game, move in enumerate(step):
            if move in steps:
                self.heading[game] = steps.index(move)
        self.last_robot = np.array(robot, dtype=np.int64).reshape(-1, 2)

    def build_one(self, known: np.ndarray, robot: Sequence[int], budget_left: int,
                  planes: np.ndarray, features: np.ndarray, heading: int = -1) -> None:
        """Write one game's observation into `planes` (C, h, w) and `features` (F,)."""
        k = self.window_radius
        rows, cols = known.shape
        r0, c0 = robot[0] - k, robot[1] - k
        window = np.full((2 * k + 1, 2 * k + 1), OBSTACLE, dtype=np.uint8)  # outside = wall
        top, left = max(r0, 0), max(c0, 0)
        bottom, right = min(r0 + 2 * k + 1, rows), min(c0 + 2 * k + 1, cols)
        window[top - r0:bottom - r0, left - c0:right - c0] = known[top:bottom, left:right]
        planes[0] = window == OBSTACLE
        planes[1] = window == FREE
        planes[2] = window == VISITED
        planes[3] = window == UNKNOWN
        features[:] = 0.0
        robot = (int(robot[0]), int(robot[1]))
        path = path_to_nearest_unvisited(known, robot)
        if path is not None:
            step = (path[0][0] - robot[0], path[0][1] - robot[1])
            features[ACTION_STEPS.tolist().index(list(step))] = 1.0
            features[4] = min(len(path), 50) / 50.0
        else:
            features[4] = 1.0
        features[5] = min(budget_left, 4 * self.budget_scale) / self.budget_scale
        features[6:10] = blocked_moves(known, robot)
        # Where the rest of the work lies, beyond the window: unvisited and unknown cells above,
        # below, left and right of the robot.
        row, col = robot
        for offset, state, scale in ((10, FREE, 20.0), (14, UNKNOWN, 50.0)):
            cells = known == state
            counts = (cells[:row].sum(), cells[row + 1:].sum(), cells[:, :col].sum(),
                      cells[:, col + 1:].sum())
            features[offset:offset + 4] = np.minimum(np.array(counts) / scale, 1.0)
        if heading >= 0:
            features[18 + heading] = 1.0
        for action, (d_row, d_col) in enumerate(ACTION_STEPS.tolist()):
            cell = (row + d_row, col + d_col)
            if 0 <= cell[0] < rows and 0 <= cell[1] < cols and known[cell] == FREE:
                features[22 + action] = 1.0
                features[26 + action] = onward_degree(known, cell, robot) / 3.0

    def build(self, known: np.ndarray, robot: np.ndarray,
              budget_left: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return (planes uint8 (B, C, h, w), features float32 (B, F)) for a batch of games."""
        batch = len(robot)
        spec = self.spec
        self._track_heading(robot)
        planes = np.zeros((batch, spec.planes, spec.height, spec.width), dtype=np.uint8)
        features = np.zeros((batch, spec.features), dtype=np.float32)
        for game in range(batch):
            self.build_one(known[game], robot[game], int(budget_left[game]), planes[game],
                           features[game], int(self.heading[game]))
        return planes, features


class ThesisObservation:
    """The thesis preset's observation: obstacle, coverage and robot planes, 4 frames stacked."""

    FRAMES = 4

    def __init__(self, size: int = 10, batch: int = 1) -> None:
        self.size = size
        self.spec = ObservationSpec('thesis', 3 * self.FRAMES, size, size, 0)
        self.history = np.zeros((batch, self.FRAMES, 3, size, size), dtype=np.uint8)
        self.fresh = np.ones(batch, dtype=bool)

    def reset(self, games: Sequence[int]) -> None:
        """Forget the stacked frames of `games` (new episodes)."""
        self.fresh[list(games)] = True

    def build(self, known: np.ndarray, robot: np.ndarray,
              budget_left: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return (planes uint8 (B, 12, n, n), features (B, 0)), pushing the newest frame."""
        batch = len(robot)
        if known.shape[1:] != (self.size, self.size):
            raise ValueError(f'thesis preset needs {self.size}x{self.size} maps, '
                             f'got {known.shape[1]}x{known.shape[2]}')
        if len(self.history) != batch:
            self.history = np.zeros((batch,) + self.history.shape[1:], dtype=np.uint8)
            self.fresh = np.ones(batch, dtype=bool)
        frame = np.zeros((batch, 3, self.size, self.size), dtype=np.uint8)
        frame[:, 0] = known == OBSTACLE
        frame[:, 1] = known == VISITED
        frame[np.arange(batch), 2, robot[:, 0], robot[:, 1]] = 1
        self.history[:, :-1] = self.history[:, 1:]
        self.history[:, -1] = frame
        fresh = self.fresh
        self.history[fresh] = frame[fresh][:, None]
        self.fresh[:] = False
        planes = self.history.reshape(batch, 3 * self.FRAMES, self.size, self.size).copy()
        return planes, np.zeros((batch, 0), dtype=np.float32)


def make_observation(spec: ObservationSpec, batch: int = 1):
    """Return the observation builder that produces `spec`."""
    if spec.preset == 'ccpp':
        return EgocentricObservation(window_radius=(spec.height - 1) // 2)
    if spec.preset == 'thesis':
        return ThesisObservation(size=spec.height, batch=batch)
    raise ValueError(f'unknown preset {spec.preset!r}')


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
    update about 15 ms, this one makes it a few ms, and it decides in well under 1 ms.
    """

    def __init__(self, spec: ObservationSpec, hidden: int = 256) -> None:
        super().__init__()
        inputs = spec.planes * spec.height * spec.width + spec.features
        self.trunk = nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(),
                                   nn.Linear(hidden, hidden), nn.ReLU())
        self.value = nn.Linear(hidden, 1)
        self.advantage = nn.Linear(hidden, len(ACTIONS))

    def forward(self, planes: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        hidden = self.trunk(torch.cat([planes.flatten(1), features], dim=1))
        advantage = self.advantage(hidden)
        return self.value(hidden) + advantage - advantage.mean(dim=1, keepdim=True)


def make_network(spec: ObservationSpec) -> nn.Module:
    """Return a fresh Q-network for `spec`."""
    return EgocentricQNetwork(spec) if spec.preset == 'ccpp' else ThesisQNetwork(spec)


class PolicyFileError(RuntimeError):
    """A policy file is missing, corrupt or does not match this code."""


def sidecar_path(model_path: Path) -> Path:
    """Return the JSON sidecar path of a TorchScript policy file."""
    return Path(model_path).with_suffix('.json')


def export_policy(network: nn.Module, spec: ObservationSpec, path: Path,
                  metadata: Optional[Dict] = None) -> Path:
    """Write `network` as frozen TorchScript to `path` and its JSON sidecar beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    network = network.eval()
    scripted = torch.jit.freeze(torch.jit.script(network))
    scripted.save(str(path))
    sidecar = {'format': 'ccpp-dqn-policy', 'observation': spec.to_json(),
               'actions': list(ACTIONS), **(metadata or {})}
    sidecar_path(path).write_text(json.dumps(sidecar, indent=2, default=str))
    return path


def load_policy(path: Path) -> Tuple[torch.jit.ScriptModule, ObservationSpec, Dict]:
    """Load a TorchScript policy and check its sidecar; raise PolicyFileError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise PolicyFileError(f'policy file {path} does not exist')
    sidecar_file = sidecar_path(path)
    try:
        sidecar = json.loads(sidecar_file.read_text())
    except (OSError, ValueError) as error:
        raise PolicyFileError(f'policy sidecar {sidecar_file} is missing or not JSON: {error}')
    if sidecar.get('format') != 'ccpp-dqn-policy':
        raise PolicyFileError(f'{sidecar_file} is not a ccpp DQN policy sidecar')
    if sidecar.get('actions') != list(ACTIONS):
        raise PolicyFileError(f'{sidecar_file}: action order {sidecar.get("actions")} != '
                              f'{list(ACTIONS)} of this code')
    try:
        spec = ObservationSpec(**sidecar['observation'])
    except (KeyError, TypeError) as error:
        raise PolicyFileError(f'{sidecar_file}: bad observation spec ({error})')
    current = OBSERVATION_VERSIONS.get(spec.preset)
    if current is None or spec.version != current:
        raise PolicyFileError(f'{sidecar_file}: observation {spec.preset} v{spec.version} is not '
                              f'what this code builds (v{current})')
    try:
        module = torch.jit.load(str(path), map_location='cpu').eval()
    except Exception as error:  # torch raises RuntimeError or its own internal errors
        raise PolicyFileError(f'policy file {path} is not a readable TorchScript file: {error}')
    planes = torch.zeros(1, spec.planes, spec.height, spec.width)
    features = torch.zeros(1, spec.features)
    try:
        with torch.no_grad():
            q = module(planes, features)
    except Exception as error:
        raise PolicyFileError(f'policy file {path} does not accept its observation: {error}')
    if tuple(q.shape) != (1, len(ACTIONS)):
        raise PolicyFileError(f'policy file {path} returns shape {tuple(q.shape)}, not (1, 4)')
    return module, spec, sidecar
