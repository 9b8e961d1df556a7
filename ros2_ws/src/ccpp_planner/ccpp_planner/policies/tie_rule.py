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

The weights live in a small JSON file (`models/warnsdorff_tie_rule.json`, feature name to
weight); all-zero weights but for the turn order give warnsdorff-bt's own moves exactly.
"""

import json
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from ccpp_planner.game.grid import ACTION_STEPS, Cell, FREE, OBSTACLE, UNKNOWN, VISITED
from ccpp_planner.policies.base import Policy, shipped_file
from ccpp_planner.policies.classical import REVERSE, TURN_LEFT, TURN_RIGHT, WarnsdorffPlanner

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
)
# Weights that rank left, straight, right, back: warnsdorff-bt's own order.
TURN_ORDER = {'turn_straight': -1.0, 'turn_right': -2.0, 'turn_back': -3.0}

SHIPPED_RULE = 'warnsdorff_tie_rule.json'  # in the package's models
SMALL_PART = 20  # a cut-off part of fewer cells than this is a small pocket left behind


class TieRuleError(ValueError):
    """A tie rule file that cannot be used, with the reason."""


def load_rule(path: Path) -> np.ndarray:
    """Return the weights of the rule file `path`, in the order of TIE_FEATURES."""
    try:
        document = json.loads(Path(path).read_text())
        weights: Dict[str, float] = document['weights']
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise TieRuleError(f'tie rule {path}: cannot read its weights ({error})') from error
    unknown = sorted(set(weights) - set(TIE_FEATURES))
    if unknown:
        raise TieRuleError(f'tie rule {path}: unknown features {unknown}; known: {TIE_FEATURES}')
    vector = np.array([float(weights.get(name, 0.0)) for name in TIE_FEATURES])
    if not np.all(np.isfinite(vector)):
        raise TieRuleError(f'tie rule {path}: weights must be finite numbers')
    return vector


def save_rule(path: Path, weights: Sequence[float], about: Optional[Dict] = None) -> None:
    """Write `weights` (in the order of TIE_FEATURES) as a rule file, with `about` beside them."""
    document = {'weights': {name: round(float(w), 4) for name, w in zip(TIE_FEATURES, weights)},
                **(about or {})}
    Path(path).write_text(json.dumps(document, indent=1) + '\n')


def warnsdorff_order() -> np.ndarray:
    """Return the rule that is warnsdorff-bt: the turn order alone."""
    return np.array([TURN_ORDER.get(name, 0.0) for name in TIE_FEATURES])


def _open(known: np.ndarray) -> np.ndarray:
    return (known == FREE) | (known == UNKNOWN)


def tie_features(known: np.ndarray, robot: Cell, move: int, heading: int) -> np.ndarray:
    """Return the TIE_FEATURES of stepping from `robot` by `move` with the robot facing `heading`.

    Written with plain loops over a few cells: it runs once a tied move, where array
    allocations cost more than the arithmetic. The one full-map step, the parts a move would
    cut off, is scipy's connected-component labelling.
    """
    from scipy import ndimage

    rows, cols = known.shape
    inside = lambda r, c: 0 <= r < rows and 0 <= c < cols  # noqa: E731
    f = np.zeros(len(TIE_FEATURES))
    turn = (TURN_LEFT[heading], heading, TURN_RIGHT[heading], REVERSE[heading]).index(move)
    if turn:
        f[turn - 1] = 1.0
    if move:
        f[2 + move] = 1.0  # moves 1, 2, 3 are down, left, right; up is the reference
    d_row, d_col = (int(v) for v in ACTION_STEPS[move])
    target = (robot[0] + d_row, robot[1] + d_col)
    row, col, ray = target[0], target[1], 0
    while inside(row, col) and known[row, col] in (FREE, UNKNOWN):
        ray, row, col = ray + 1, row + d_row, col + d_col
    f[6] = ray / 10
    after = known.copy()
    after[target] = VISITED
    still_open = _open(after)
    steps = [(int(a), int(b)) for a, b in ACTION_STEPS]
    onward = [(target[0] + a, target[1] + b) for a, b in steps
              if inside(target[0] + a, target[1] + b) and still_open[target[0] + a, target[1] + b]]
    degrees = [sum(1 for a, b in steps if inside(cell[0] + a, cell[1] + b)
                   and still_open[cell[0] + a, cell[1] + b]) for cell in onward]
    f[7] = min(degrees) if degrees else 0.0
    parts, count = ndimage.label(still_open)
    if count:
        sizes = np.bincount(parts.ravel())
        next_to = {parts[cell] for cell in onward}
        behind = [int(sizes[p]) for p in range(1, count + 1) if p not in next_to]
        f[8] = np.log1p(sum(behind))
        f[13] = len(behind)
        f[14] = sum(1 for size in behind if size < SMALL_PART)
    near = known[max(target[0] - 2, 0):target[0] + 3, max(target[1] - 2, 0):target[1] + 3]
    f[9] = float((near == UNKNOWN).mean())
    around = known[max(target[0] - 1, 0):target[0] + 2, max(target[1] - 1, 0):target[1] + 2]
    f[10] = float((around == VISITED).sum()) / 9
    f[11] = min(target[0], target[1], rows - 1 - target[0], cols - 1 - target[1]) / 10
    f[12] = sum(1 for a, b in steps if not inside(target[0] + a, target[1] + b)
                or known[target[0] + a, target[1] + b] == OBSTACLE)
    row, col, unknown = target[0], target[1], 0
    while inside(row, col) and known[row, col] != OBSTACLE:
        unknown, row, col = unknown + (known[row, col] == UNKNOWN), row + d_row, col + d_col
    f[15] = unknown / 10
    side = [inside(target[0] + a, target[1] + b)
            and known[target[0] + a, target[1] + b] != OBSTACLE for a, b in steps]
    f[16] = float((side[0] or side[1]) != (side[2] or side[3]))
    return f


class LearnedTiesPlanner(WarnsdorffPlanner):
    """warnsdorff-bt whose ties go to the tied move with the highest learned score."""

    def __init__(self, seed: int = 0, rule: Optional[Path] = None) -> None:
        super().__init__(seed, backtracking=True)
        self.rule_path = Path(rule) if rule is not None else shipped_file(SHIPPED_RULE)
        self.weights = load_rule(self.rule_path)

    def settle_tie(self, tied: List[int], known: np.ndarray, robot: Cell) -> int:
        scores = [float(tie_features(known, robot, move, self.heading) @ self.weights)
                  for move in tied]
        return tied[int(np.argmax(scores))]  # on equal scores the first in warnsdorff-bt's order


class RuleTiesPlanner(LearnedTiesPlanner):
    """LearnedTiesPlanner with weights given in memory (training's candidates)."""

    def __init__(self, weights: Sequence[float], seed: int = 0) -> None:
        WarnsdorffPlanner.__init__(self, seed, backtracking=True)
        self.rule_path = Path('')
        self.weights = np.asarray(weights, dtype=float)


def warnsdorff_learned(seed: int = 0, rule: Optional[Path] = None) -> Policy:
    """Return warnsdorff-bt with its ties settled by the rule in `rule` (or the shipped one)."""
    return LearnedTiesPlanner(seed, rule)
