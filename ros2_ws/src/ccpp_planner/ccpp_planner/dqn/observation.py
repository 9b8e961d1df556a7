"""Observations of the DQN planner: what the network sees of a game, for both presets.

* ``thesis`` — faithful to the source thesis: the whole known n x n map as three planes
  (obstacles, coverage, robot position), the last 4 frames stacked. Fixed map size.
* ``ccpp`` v3 (current) — egocentric at several scales (`MultiScaleObservation`): 11 x 11 blocks
  of 1, 3, 9 and 27 cells a side around the robot, so that the coarsest sees a 297-cell square,
  the whole of a 64 x 64 area from any cell; each block holds the fraction of its cells that are
  obstacle or outside, free unvisited, visited, unknown and frontier. Plus `EgocentricFeatures`.
* ``ccpp`` v4 (opt-in, `TourObservation`) — v3 plus four features: the first move towards the
  target of a `known-tour` plan of the known map (`ccpp_planner.policies.tour`), so a network can
  follow a tour of what the robot knows where that pays (cluttered floors) and its own judgement
  where it does not (open lawns). Each build plans with LKH-3 when the held target is reached:
  tens of milliseconds, not the fraction of a millisecond of v3.
* ``ccpp`` v2 — a single (2k+1)^2 window of the known map centred on the robot (obstacle or
  outside, free unvisited, visited, unknown), plus the named features of `EgocentricFeatures`.
  The models trained on 10 x 10 games (`ccpp_dqn.pt`) use it; they still load.
"""

from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

import numpy as np

from ccpp_planner.dqn.planes import block_planes, warm_up
from ccpp_planner.game.grid import ACTION_STEPS, FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.game.search import blocked_moves, onward_degree, path_to_nearest_unvisited

# Bumped whenever a preset's observation changes: the version this code builds for new networks,
# and the versions it still reads (a policy file of any other version is refused).
OBSERVATION_VERSIONS = {'ccpp': 3, 'thesis': 1}
SUPPORTED_VERSIONS = {'ccpp': (2, 3, 4), 'thesis': (1,)}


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


class EgocentricFeatures:
    """Where each feature of the ccpp preset lies in its feature vector (named slices)."""

    PATH_FIRST_MOVE = slice(0, 4)
    'One-hot first move of the shortest known path to the nearest unvisited cell.'
    PATH_LENGTH = 4
    'Length of that path / 50 (capped at 1; 1 when there is none).'
    BUDGET_LEFT = 5
    'Budget left / budget_scale (capped at 4).'
    BLOCKED = slice(6, 10)
    'Per move, whether it leads into a known obstacle or off the map.'
    UNVISITED_BY_SIDE = slice(10, 14)
    'Unvisited free cells above, below, left and right of the robot / 20 (capped at 1).'
    UNKNOWN_BY_SIDE = slice(14, 18)
    'Unknown cells above, below, left and right of the robot / 50 (capped at 1).'
    HEADING = slice(18, 22)
    'One-hot direction of the last move (all zero at the start).'
    LANDS_UNVISITED = slice(22, 26)
    'Per move, whether it lands on an unvisited free cell.'
    ONWARD_DEGREE = slice(26, 30)
    "Per move onto an unvisited cell, that cell's Warnsdorff degree / 3."
    COUNT = 30
    'Features of v2 and v3.'
    TOUR_FIRST_MOVE = slice(30, 34)
    "v4 only: one-hot first move towards known-tour's held target (all zero when none is left)."
    TOUR_COUNT = 34
    'Features of v4.'


class EgocentricObservation:
    """The ccpp preset's observation: a window around the robot plus path and budget features."""

    PLANES = 4
    FEATURES = EgocentricFeatures.COUNT

    def __init__(self, window_radius: int = 5, budget_scale: float = 150.0) -> None:
        self.window_radius = window_radius
        self.budget_scale = budget_scale
        side = 2 * window_radius + 1
        self.spec = ObservationSpec('ccpp', self.PLANES, side, side, self.FEATURES, version=2)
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
        self.window_planes(known, robot, planes)
        self.write_features(known, robot, budget_left, features, heading)

    def window_planes(self, known: np.ndarray, robot: Sequence[int], planes: np.ndarray) -> None:
        """Write the window around the robot into `planes` (4, h, w), one plane per state."""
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

    def write_features(self, known: np.ndarray, robot: Sequence[int], budget_left: int,
                       features: np.ndarray, heading: int = -1) -> None:
        """Write the named features of `EgocentricFeatures` into `features` (F,)."""
        rows, cols = known.shape
        features[:] = 0.0
        f = EgocentricFeatures
        robot = (int(robot[0]), int(robot[1]))
        path = path_to_nearest_unvisited(known, robot)
        if path is not None:
            step = (path[0][0] - robot[0], path[0][1] - robot[1])
            features[f.PATH_FIRST_MOVE][ACTION_STEPS.tolist().index(list(step))] = 1.0
            features[f.PATH_LENGTH] = min(len(path), 50) / 50.0
        else:
            features[f.PATH_LENGTH] = 1.0
        features[f.BUDGET_LEFT] = min(budget_left, 4 * self.budget_scale) / self.budget_scale
        features[f.BLOCKED] = blocked_moves(known, robot)
        # Where the rest of the work lies, beyond the window: unvisited and unknown cells above,
        # below, left and right of the robot.
        row, col = robot
        for side, state, scale in ((f.UNVISITED_BY_SIDE, FREE, 20.0),
                                   (f.UNKNOWN_BY_SIDE, UNKNOWN, 50.0)):
            cells = known == state
            counts = (cells[:row].sum(), cells[row + 1:].sum(), cells[:, :col].sum(),
                      cells[:, col + 1:].sum())
            features[side] = np.minimum(np.array(counts) / scale, 1.0)
        if heading >= 0:
            features[f.HEADING][heading] = 1.0
        for action, (d_row, d_col) in enumerate(ACTION_STEPS.tolist()):
            cell = (row + d_row, col + d_col)
            if 0 <= cell[0] < rows and 0 <= cell[1] < cols and known[cell] == FREE:
                features[f.LANDS_UNVISITED][action] = 1.0
                features[f.ONWARD_DEGREE][action] = onward_degree(known, cell, robot) / 3.0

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


class MultiScaleObservation(EgocentricObservation):
    """The ccpp preset v3: the known map pooled at scales 1, 3, 9 and 27 around the robot.

    Plane `5 * s + c` is channel c (obstacle or outside, free unvisited, visited, unknown,
    frontier) at scale s; block (i, j) of scale b covers the b x b cells centred
    (i - k) * b rows and (j - k) * b columns from the robot, and holds the fraction of them in that
    channel (cells outside the map count as obstacle), stored as round(255 x sqrt(fraction)) in a
    uint8: replay memories and labels stay uint8, the network divides by 255, and the square
    root keeps one unvisited cell in a 27 x 27 block visible (9, not 0). Sums over blocks come from
    integral images of the map, built in one compiled loop (`ccpp_planner.dqn.planes`).
    """

    PLANE_SCALE = 255

    SCALES = (1, 3, 9, 27)
    CHANNELS = 5
    PLANES = CHANNELS * len(SCALES)

    def __init__(self, window_radius: int = 5, budget_scale: float = 150.0) -> None:
        super().__init__(window_radius, budget_scale)
        side = 2 * window_radius + 1
        self.spec = ObservationSpec('ccpp', self.PLANES, side, side, self.FEATURES, version=3)
        self._scales = np.array(self.SCALES, dtype=np.int64)
        self._area = (np.array(self.SCALES) ** 2)[:, None, None]
        # Every plane value by scale and block sum: round(255 sqrt(sum / area)), so that a
        # decision gathers its values instead of dividing and rooting 2420 of them.
        largest = int(self._area.max())
        sums = np.arange(largest + 1, dtype=np.float64)
        self._values = np.concatenate([
            np.rint(np.sqrt(np.minimum(sums / area, 1.0)) * self.PLANE_SCALE)
            for area in self._area.ravel()]).astype(np.uint8)  # scale s from s * (largest + 1)
        self._value_rows = np.arange(len(self.SCALES), dtype=np.int64) * (largest + 1)
        warm_up()

    def window_planes(self, known: np.ndarray, robot: Sequence[int], planes: np.ndarray) -> None:
        # One compiled loop (ccpp_planner.dqn.planes): integral images of the five channels, four
        # reads a block. One dtype and layout, so numba compiles one version of it.
        block_planes(np.ascontiguousarray(known, dtype=np.uint8), int(robot[0]), int(robot[1]),
                     self.window_radius, self._scales, self._values, self._value_rows, planes)


class TourObservation(MultiScaleObservation):
    """The ccpp preset v4: v3 plus the first move towards a known-tour plan's held target.

    Each game keeps its own `KnownTourPlanner` (horizon `TOUR_HORIZON`), asked in every build
    what it would do: it plans when its target is reached or its route is void, the robot having
    gone elsewhere included, so the feature always points along a tour of what the robot knows
    from where it is. The planner is the registered `known-tour` itself, so the feature is the
    move that planner would make in the same game.

    `late` (the default) plans that tour one decision late, on the previous decision's map with
    the robot's cell visited: the plan a worker makes while the robot drives (`heading_for`), so
    that a decision costs the network only. The kept v4 network was trained with the tour planned
    on the present map, and plays at least level so (docs/benchmark.md, "A tour planned one
    decision late"); `late=False` gives its training feature.
    """

    TOUR_HORIZON = 160
    FEATURES = EgocentricFeatures.TOUR_COUNT

    def __init__(self, window_radius: int = 5, budget_scale: float = 150.0,
                 late: bool = True) -> None:
        super().__init__(window_radius, budget_scale)
        side = 2 * window_radius + 1
        self.spec = ObservationSpec('ccpp', self.PLANES, side, side, self.FEATURES, version=4)
        self.late = late
        self.tours: List = []

    def tour(self, game: int):
        """Return the known-tour planner of `game` (made on first use)."""
        from ccpp_planner.policies.tour import KnownTourPlanner  # the policies import this module
        while len(self.tours) <= game:
            self.tours.append(KnownTourPlanner(horizon=self.TOUR_HORIZON, late=self.late))
        return self.tours[game]

    def heading_for(self, game: int, cell, worker=None) -> None:
        """Begin `game`'s next tour plan, from `cell`, on `worker` (KnownTourPlanner)."""
        self.tour(game).heading_for(cell, worker)

    def reset(self, games: Sequence[int]) -> None:
        super().reset(games)
        for game in games:
            if game < len(self.tours):
                self.tours[game].reset(None, None, 0)

    def build(self, known: np.ndarray, robot: np.ndarray,
              budget_left: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        planes, features = super().build(known, robot, budget_left)
        for game in range(len(robot)):
            planner = self.tour(game)
            cell = (int(robot[game][0]), int(robot[game][1]))
            action = planner.act(known[game], cell, int(budget_left[game]))
            if planner.route:  # empty: nothing unvisited is in reach
                features[game, EgocentricFeatures.TOUR_FIRST_MOVE.start + action] = 1.0
        return planes, features


def plans_a_tour(spec: ObservationSpec) -> bool:
    """Return whether the observation of `spec` plans a known-tour (v4): it plans ahead."""
    return spec.preset == 'ccpp' and spec.version == 4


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
    """Return the observation builder that produces `spec` (its preset and version)."""
    if spec.preset == 'ccpp' and spec.version == 4:
        return TourObservation(window_radius=(spec.height - 1) // 2)
    if spec.preset == 'ccpp' and spec.version == 3:
        return MultiScaleObservation(window_radius=(spec.height - 1) // 2)
    if spec.preset == 'ccpp' and spec.version == 2:
        return EgocentricObservation(window_radius=(spec.height - 1) // 2)
    if spec.preset == 'thesis':
        return ThesisObservation(size=spec.height, batch=batch)
    raise ValueError(f'unknown preset {spec.preset!r}')
