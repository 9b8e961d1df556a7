"""warnsdorff-learned: warnsdorff-bt whose ties are settled by a learned linear rule.

warnsdorff-bt steps onto the unvisited neighbour with the fewest onward cells; where two or more
neighbours tie (15 to 20 % of its local moves) it takes the first in the order left, straight,
right, back. warnsdorff-ties settles those ties by rollouts, one simulated game a tied move,
and that lookahead is what makes it the strongest planner that needs only what the robot
knows (docs/benchmark.md section 1b). Imitating its choices did not carry to new maps: a
rollout's verdict is not a function a network learns from the map around the robot.

This planner asks a different question: which rule of the robot's own surroundings, scored on
the games it leads to, settles the ties best? Each tied move gets a handful of features of the
known map (`TIE_FEATURES`: its turn, the free ray ahead, the onward degrees one step further,
the cells a move would cut off, ...); the move with the highest weighted sum is played, the
first in warnsdorff-bt's order on equal sums. The weights are learned by the cross-entropy
method on whole games (ccpp_learning.tie_cem, `ccpp-train-ties`): no lookahead at run time, a
tie costs one connected-component labelling of the known map per tied move.

A rule may also settle every move (`"settles": "every-move"` in its file): then every unvisited
neighbour is scored, and the move's own onward cells (Warnsdorff's degree, feature `onward`) is
one weighted feature among the others instead of the rule that comes first. Such rules, learned
the same way, saved moves on generated rooms and cost moves on gardens and on the basement
(docs/benchmark.md section 1b); the shipped rule settles ties only.

The weights live in a small JSON file (`models/warnsdorff_tie_rule.json`, feature name to
weight); all-zero weights but for the turn order give warnsdorff-bt's own moves exactly.
"""

import json
from pathlib import Path
from typing import Dict, List, NamedTuple, Optional, Sequence

import numpy as np

from ccpp_planner.game.grid import (Cell, DOWN, FREE, LEFT, neighbour, OBSTACLE, RIGHT, UNKNOWN,
                                    UP, VISITED)
from ccpp_planner.game.search import onward_degree
from ccpp_planner.policies.base import Policy, shipped_file
from ccpp_planner.policies.classical import is_unvisited_free, turn_order, WarnsdorffPlanner

TIE_FEATURES = (
    'turn_straight', 'turn_right', 'turn_back',  # the move's turn; left is the reference
    'map_down', 'map_left', 'map_right',          # its direction on the map; up is the reference
    'ray',             # open (free or unknown) cells straight ahead, ÷ 10
    'onward_min',      # the fewest onward cells of the cells one step further
    'cut_off',         # log(1 + open cells no longer joined to the move's cell by open cells)
    'unknown_near',    # share of unknown cells in the 5 × 5 around the move's cell
    'visited_near',    # visited cells in the 3 × 3 around it, ÷ 9
    'border',          # the move's cell's distance to the map's edge, ÷ 10
    'obstacles_next',  # obstacles and map edges beside the move's cell (0 to 4)
    'cut_off_parts',   # how many parts the move cuts off
    'small_parts',     # how many of them are small pockets (fewer than SMALL_PART cells)
    'unknown_ray',     # unknown cells straight ahead up to the first obstacle, ÷ 10
    'passage',         # the move's cell is open along one axis only: a one-cell passage
    'onward',          # the move's cell's onward cells (Warnsdorff's degree; equal among ties)
    'left_behind',     # share of the unvisited cells near the robot that the move steps away from
    'tour_first',      # the move begins the tour's own plan (known-tour's ties only; else 0)
)
# Weights that rank left, straight, right, back: warnsdorff-bt's own order.
TURN_ORDER = {'turn_straight': -1.0, 'turn_right': -2.0, 'turn_back': -3.0}

SHIPPED_RULE = 'warnsdorff_tie_rule.json'  # in the package's models
SMALL_PART = 20  # a cut-off part of fewer cells than this is a small pocket left behind
NEAR = 8  # moves: the unvisited cells this near the robot are its neighbourhood
SETTLES = ('ties', 'every-move')
"What a rule decides: the ties of Warnsdorff's rule, or every move onto an unvisited cell."


class TieRuleError(ValueError):
    """A tie rule file that cannot be used, with the reason."""


class TieRule(NamedTuple):
    """A rule file's contents."""

    weights: np.ndarray
    'One weight per feature, in the order of TIE_FEATURES.'
    settles: str = 'ties'
    'One of SETTLES.'


def load_rule(path: Path) -> TieRule:
    """Return the rule in the file `path`."""
    try:
        document = json.loads(Path(path).read_text())
        weights: Dict[str, float] = document['weights']
        settles = document.get('settles', 'ties')
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
        raise TieRuleError(f'tie rule {path}: cannot read its weights ({error})') from error
    if settles not in SETTLES:
        raise TieRuleError(f'tie rule {path}: settles {settles!r}; known: {SETTLES}')
    unknown = sorted(set(weights) - set(TIE_FEATURES))
    if unknown:
        raise TieRuleError(f'tie rule {path}: unknown features {unknown}; known: {TIE_FEATURES}')
    vector = np.array([float(weights.get(name, 0.0)) for name in TIE_FEATURES])
    if not np.all(np.isfinite(vector)):
        raise TieRuleError(f'tie rule {path}: weights must be finite numbers')
    return TieRule(vector, settles)


def save_rule(path: Path, weights: Sequence[float], about: Optional[Dict] = None,
              settles: str = 'ties') -> None:
    """Write `weights` (in the order of TIE_FEATURES) as a rule file, with `about` beside them."""
    document = {'weights': {name: round(float(w), 4) for name, w in zip(TIE_FEATURES, weights)},
                'settles': settles, **(about or {})}
    Path(path).write_text(json.dumps(document, indent=1) + '\n')


def warnsdorff_order() -> np.ndarray:
    """Return the rule that is warnsdorff-bt: the turn order alone."""
    return np.array([TURN_ORDER.get(name, 0.0) for name in TIE_FEATURES])


def tie_features(known: np.ndarray, robot: Cell, move: int, heading: int,
                 left_behind_too: bool = True) -> np.ndarray:
    """Return the TIE_FEATURES of stepping from `robot` by `move` with the robot facing `heading`.

    `left_behind_too=False` leaves `left_behind`, the dearest (two searches), at 0: for a rule
    that does not weigh it.

    Written with plain loops over a few cells: it runs once a tied move, where array
    allocations cost more than the arithmetic. The one full-map step, the parts a move would
    cut off, is scipy's connected-component labelling.
    """
    from scipy import ndimage

    rows, cols = known.shape
    inside = lambda cell: 0 <= cell[0] < rows and 0 <= cell[1] < cols  # noqa: E731
    value: Dict[str, float] = {}
    turn = turn_order(heading).index(move)
    if turn:
        value[('turn_straight', 'turn_right', 'turn_back')[turn - 1]] = 1.0
    if move != UP:
        value[{DOWN: 'map_down', LEFT: 'map_left', RIGHT: 'map_right'}[move]] = 1.0
    target = neighbour(robot, move)
    cell, ray, unknown = target, 0, 0
    while inside(cell) and known[cell] in (FREE, UNKNOWN):
        ray, cell = ray + 1, neighbour(cell, move)
    value['ray'] = ray / 10
    cell = target
    while inside(cell) and known[cell] != OBSTACLE:
        unknown, cell = unknown + (known[cell] == UNKNOWN), neighbour(cell, move)
    value['unknown_ray'] = unknown / 10
    after = known.copy()
    after[target] = VISITED
    beside = [neighbour(target, action) for action in range(4)]
    onward = [cell for cell in beside if inside(cell) and after[cell] in (FREE, UNKNOWN)]
    value['onward'] = onward_degree(known, target, robot)
    value['onward_min'] = min((onward_degree(after, cell, target) for cell in onward), default=0)
    parts, count = ndimage.label((after == FREE) | (after == UNKNOWN))
    if count:
        sizes = np.bincount(parts.ravel())
        next_to = {parts[cell] for cell in onward}
        behind = [int(sizes[p]) for p in range(1, count + 1) if p not in next_to]
        value['cut_off'] = float(np.log1p(sum(behind)))
        value['cut_off_parts'] = len(behind)
        value['small_parts'] = sum(1 for size in behind if size < SMALL_PART)
    row, col = target
    near = known[max(row - 2, 0):row + 3, max(col - 2, 0):col + 3]
    value['unknown_near'] = float((near == UNKNOWN).mean())
    around = known[max(row - 1, 0):row + 2, max(col - 1, 0):col + 2]
    value['visited_near'] = float((around == VISITED).sum()) / 9
    value['border'] = min(row, col, rows - 1 - row, cols - 1 - col) / 10
    value['obstacles_next'] = sum(1 for cell in beside
                                  if not inside(cell) or known[cell] == OBSTACLE)
    passable = [inside(cell) and known[cell] != OBSTACLE for cell in beside]  # in ACTIONS order
    along_rows, along_cols = passable[UP] or passable[DOWN], passable[LEFT] or passable[RIGHT]
    value['passage'] = float(along_rows != along_cols)
    if left_behind_too:
        value['left_behind'] = left_behind(known, robot, target)
    return np.array([value.get(name, 0.0) for name in TIE_FEATURES])


def open_distances(open_cells: np.ndarray, start: Cell, limit: int) -> np.ndarray:
    """Return the moves from `start` over `open_cells` to each cell (limit + 1 beyond `limit`).

    Breadth-first search as repeated dilation of a boolean array: on the small window it is
    given, a few array shifts cost less than a Python queue.
    """
    distance = np.full(open_cells.shape, limit + 1, dtype=np.int64)
    reached = np.zeros(open_cells.shape, dtype=bool)
    reached[start] = True
    distance[start] = 0
    for step in range(1, limit + 1):
        grown = reached.copy()
        grown[1:] |= reached[:-1]
        grown[:-1] |= reached[1:]
        grown[:, 1:] |= reached[:, :-1]
        grown[:, :-1] |= reached[:, 1:]
        grown &= open_cells
        distance[grown & ~reached] = step
        reached = grown
    return distance


def left_behind(known: np.ndarray, robot: Cell, target: Cell) -> float:
    """Return the share of the unvisited cells near `robot` that stepping onto `target` leaves.

    Near: within NEAR moves over known open cells. Left: further from `target` than from
    `robot`. A move out through a door leaves most of the room it leaves.
    """
    top, left = max(robot[0] - NEAR, 0), max(robot[1] - NEAR, 0)
    window = known[top:robot[0] + NEAR + 1, left:robot[1] + NEAR + 1]
    open_cells = (window == FREE) | (window == VISITED)
    here, there = (robot[0] - top, robot[1] - left), (target[0] - top, target[1] - left)
    from_robot = open_distances(open_cells, here, NEAR)
    near = (window == FREE) & (from_robot <= NEAR)
    near[there] = False
    if not near.any():
        return 0.0
    from_target = open_distances(open_cells, there, NEAR + 1)
    return float((from_target[near] > from_robot[near]).mean())


class LearnedTiesPlanner(WarnsdorffPlanner):
    """warnsdorff-bt whose ties go to the move with the highest learned score.

    With `settles='every-move'` every local move does, Warnsdorff's degree one feature among the
    others. The weights come from `weights` (training's candidates, with `settles`) or else from
    the rule file `rule` (by default the shipped one).
    """

    def __init__(self, seed: int = 0, rule: Optional[Path] = None,
                 weights: Optional[Sequence[float]] = None, settles: str = 'ties') -> None:
        super().__init__(seed, backtracking=True)
        if weights is not None:
            self.rule_path, self.weights = None, np.asarray(weights, dtype=float)
            self.settles = settles
        else:
            self.rule_path = Path(rule) if rule is not None else shipped_file(SHIPPED_RULE)
            self.weights, self.settles = load_rule(self.rule_path)
        self.left_behind_too = bool(self.weights[TIE_FEATURES.index('left_behind')])

    def local_move(self, known, robot):
        if self.settles == 'ties':
            return super().local_move(known, robot)
        moves = [action for action in turn_order(self.heading)
                 if is_unvisited_free(known, neighbour(robot, action))]
        if len(moves) < 2:
            return moves[0] if moves else None
        return self.best_scored(moves, known, robot)

    def settle_tie(self, tied: List[int], known: np.ndarray, robot: Cell) -> int:
        return self.best_scored(tied, known, robot)

    def best_scored(self, moves: List[int], known: np.ndarray, robot: Cell) -> int:
        """Return the move among `moves` (in warnsdorff-bt's order) with the highest score."""
        scores = [float(tie_features(known, robot, move, self.heading, self.left_behind_too)
                        @ self.weights) for move in moves]
        return moves[int(np.argmax(scores))]  # on equal scores the first in warnsdorff-bt's order


def warnsdorff_learned(seed: int = 0, rule: Optional[Path] = None) -> Policy:
    """Return warnsdorff-bt with its ties settled by the rule in `rule` (or the shipped one)."""
    return LearnedTiesPlanner(seed, rule)
