"""DQN policies for the benchmark and the planner node: dqn, dqn-thesis, dqn+safety.

* ``dqn`` — greedy argmax of the network alone: no masking, no fallback.
* ``dqn-thesis`` — the same with the thesis-preset model.
* ``dqn+safety`` — what the planner node runs: known obstacles and the border are masked out, and
  when the policy loops (no new cell for `patience` moves) it takes the shortest known path to the
  nearest unvisited cell. A network marked '+warnsdorff' in its model set (the shipped v3) also
  has every move but Warnsdorff's masked out where an unvisited neighbour is left: it settles the
  ties of that rule (the unvisited neighbours with the fewest onward cells).

``dqn-rollout``, one step of rollout over dqn+safety, lives with the rollout planners.

The ccpp preset is a set of networks (MODEL_SET). By the area's longer side: the ccpp v2 network
(an 11 x 11 window, trained on 10 x 10 games) up to 17 cells a side, the ccpp v3 multi-scale
network (trained on 10 x 10 to 64 x 64 areas by DAgger from warnsdorff-learned, then regret
rounds) above. The crossing was measured with dqn+safety on gardens of the tuning seeds 21, 22
and 23 (40 maps a size, `ccpp-bench --maps garden:40:SEED:SIDE --model ...`), moves per reachable
cell, v2 against the shipped v3: at 16 cells (seed 21) 1.0548 / 1.0566, at 17 cells (seeds 22,
23) 1.0458 / 1.0393 and 1.0441 / 1.0455, at 18 cells (seeds 21, 22, 23) 1.046 / 1.0375, 1.0395 /
1.0359 and 1.0443 / 1.0397, at 19 cells (seeds 22, 23) 1.0419 / 1.0371 and 1.0398 / 1.0336
(docs/benchmark.md section 1b). Above 17 cells, the classical planner `known-tour-ties` (a tour
of the known map, its ties settled by Warnsdorff's rule) takes a game over once the known map
looks like a building floor, or the game pays like one on cells already visited
(`ccpp_planner.dqn.floor`), and plays it to the end: on the floors
v3 needs 7-12 % more moves than such a tour and no network trained here beat it there, on the
lawns v3 is the best planner here (docs/benchmark.md, "The floor rule", "Building floors
handed to known-tour" and "known-tour-ties"; known-tour played the floors until 2026-12-24).
The v4 network `ccpp_v4_late.pt`, which played the floors before, stays opt-in
('...,ccpp_v4_late.pt@floor').
A `model` of the form 'a.pt@19,b.pt' gives any set by size; a bare file name is looked up among
the shipped models. A part 'c.pt@floor' adds a floor network, which plays where the set's last
network would once the known map looks like a floor. A floor part that names a classical planner
instead ('known-tour@floor') hands the floors to that planner: from the decision the rule holds,
its moves are the planner's own, behind the safety layer's escape route when one is under way.
A part 'b.pt+warnsdorff' marks its network to choose among Warnsdorff's moves behind the safety
layer (`not_fewest_onward`). The shipped v3 is marked: it departs from that rule's moves in
about 0.2 % of its decisions on lawns (31 of 14 322 on 15 tuning games), and those departures
cost more than they saved (docs/benchmark.md, "v3 settles Warnsdorff's ties"). The v2 network
is not: on 300 tuning thesis games the mark lost (32 better, 46 worse).
"""

import copy
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np
from threadpoolctl import threadpool_limits
import torch

from ccpp_planner.dqn import floor as floor_rule
from ccpp_planner.dqn.observation import make_observation, plans_a_tour
from ccpp_planner.dqn.policy_file import decision_forward, load_policy
from ccpp_planner.game.grid import ACTION_STEPS, Cell, VISITED
from ccpp_planner.game.search import (action_towards, blocked_moves, path_to_nearest_unvisited,
                                      route_still_valid)
from ccpp_planner.policies.base import Policy, shipped_file
from ccpp_planner.policies.classical import fewest_onward_moves

MODEL_FILES = {'ccpp': 'ccpp_dqn.pt', 'thesis': 'thesis_dqn.pt'}
FEWEST_FIRST = '+warnsdorff'
"The mark of a set part whose network chooses among the moves of Warnsdorff's rule."
MODEL_SET = {'ccpp': 'ccpp_dqn.pt@17,ccpp_v3_scale.pt+warnsdorff,known-tour-ties@floor',
             'thesis': 'thesis_dqn.pt'}


def default_model(preset: str = 'ccpp') -> Path:
    """Return the shipped model of `preset`: the installed share directory, else the source."""
    return shipped_file(MODEL_FILES[preset])


def model_set(spec: str) -> List[Tuple[Optional[int], Path]]:
    """Return (largest side or None for any, file) of a 'a.pt@19,b.pt' model set, in order.

    A bare file name that is not a file here is looked up among the shipped models.
    """
    choices = [(None if side is None else int(side), path)
               for side, path, _ in _set_parts(spec) if side != 'floor']
    if not choices or choices[-1][0] is not None:
        raise ValueError(f'model set {spec!r}: the last model must take any size (no @SIDE)')
    return choices


def floor_model(spec: str) -> Optional[Path]:
    """Return the floor network of a model set ('...,c.pt@floor'), or None if it has none."""
    floors = [path for side, path, _ in _set_parts(spec) if side == 'floor']
    if len(floors) > 1:
        raise ValueError(f'model set {spec!r}: more than one @floor network')
    return floors[0] if floors else None


def fewest_first_networks(spec: str) -> List[Path]:
    """Return the files of a model set's parts marked '+warnsdorff' ('b.pt+warnsdorff@SIDE').

    Behind the safety layer such a network chooses, where an unvisited neighbour is left, only
    among the unvisited neighbours with the fewest onward cells (the moves of Warnsdorff's
    rule), so that it settles that rule's ties; elsewhere it chooses as it would.
    """
    return [path for _, path, fewest in _set_parts(spec) if fewest]


def _set_parts(spec: str) -> List[Tuple[Optional[str], Path, bool]]:
    """Return (what follows '@' or None, file, marked +warnsdorff) of each part, in order."""
    shipped = default_model().parent
    parts: List[Tuple[Optional[str], Path, bool]] = []
    for part in (p.strip() for p in str(spec).split(',')):
        if not part:
            continue
        name, at, side = part.rpartition('@') if '@' in part else (part, '', '')
        fewest = name.endswith(FEWEST_FIRST)
        name = name[:-len(FEWEST_FIRST)] if fewest else name
        path = Path(name)
        if not path.is_file() and path.parent == Path('.') and (shipped / name).is_file():
            path = shipped / name
        parts.append((side if at else None, path, fewest))
    return parts


def floor_planner(part: Optional[Path]) -> Optional[Policy]:
    """Return the registered planner a floor part names ('known-tour@floor'), else None.

    A part that is a file, or ends in .pt, names a network.
    """
    if part is None or part.is_file() or part.suffix == '.pt':
        return None
    from ccpp_planner.policies.registry import make_policy, NETWORK_POLICIES  # it imports this
    if str(part) in NETWORK_POLICIES:
        raise ValueError(f'floor part {part}: a network policy cannot play the floors; name a '
                         'network file (.pt) or a classical planner')
    try:
        return make_policy(str(part))
    except KeyError as error:
        raise ValueError(f'floor part {part}: neither a network file nor a planner: {error}')


class DqnPolicy(Policy):
    """Act with a TorchScript Q-network; optionally with the safety layer of the planner node."""

    def __init__(self, model: Optional[Path] = None, preset: str = 'ccpp', safety: bool = False,
                 patience: int = 4, seed: int = 0) -> None:
        spec = str(model) if model else MODEL_SET[preset]
        self.models = [(side, path, *load_policy(path)) for side, path in model_set(spec)]
        marked = set(fewest_first_networks(spec))
        floor_path = floor_model(spec)
        self.floor_planner = floor_planner(floor_path)
        'The registered planner that plays building floors (a floor part without .pt), or None.'
        self.floor = None if floor_path is None or self.floor_planner else (
            floor_path, *load_policy(floor_path))
        'The floor network (path, network, spec, sidecar), or None.'
        self.fewest_first = {id(network) for _, path, network, *_ in self.models
                             if path in marked} | (
            {id(self.floor[1])} if self.floor and self.floor[0] in marked else set())
        "The networks (by id) that choose among the moves of Warnsdorff's rule (+warnsdorff)."
        self.on_floor = False
        self._game_began = (0, 0)
        'The budget left and the visited cells when the game began (reset; the revisit sign).'
        # What each network decides with: numpy for the ccpp perceptrons (decision_forward).
        self.forwards = {id(network): decision_forward(path)
                         for path, network in [m[1:3] for m in self.models] + (
                             [self.floor[:2]] if self.floor else [])}
        self.model_path = ', '.join(
            f'{path}' + (" (among Warnsdorff's moves)" if path in marked else '')
            + (f' (up to {side} cells a side)' if side else '')
            for side, path, *_ in self.models) + (
            f', {floor_path} (on building floors)' if floor_path else '')
        if self.floor or self.floor_planner:
            floor_rule.warm_up()
        self.choose((1, 1))
        self.safety = safety
        self.patience = patience
        self.route: List[Cell] = []
        self.moves_without_new_cell = 0
        torch.set_num_threads(1)  # one decision is tiny: threads only add latency
        # The same for the numpy forward's BLAS. Unpinned, OpenBLAS ran it on two threads beside
        # a busy core: 3 000 forwards took 0.874 s of wall time and 1.138 s of CPU, against
        # 0.335 s and 0.340 s on one thread (a throwaway script).
        threadpool_limits(1, user_api='blas')

    def model_for(self, shape) -> tuple:
        """Return the set's (largest side, path, network, spec, sidecar) for an area of `shape`."""
        side = max(shape)
        return next(m for m in self.models if m[0] is None or side <= m[0])

    def choose(self, shape) -> None:
        """Use the set's network for an area of `shape` (rows, cols)."""
        largest, path, network, spec, sidecar = self.model_for(shape)
        if getattr(self, 'network', None) is not network:
            self.network, self.spec, self.sidecar = network, spec, sidecar
            self.forward = self.forwards[id(network)]
            self.observation = make_observation(spec)

    def watch_for_floor(self, known: np.ndarray, robot: Cell, budget_left: int) -> None:
        """Hand the game to the floor player once `known` looks like a building floor.

        Or once the game pays like one: `floor_rule.game_pays` on the moves since `reset` and
        those that found no new cell. Only where the set's last network plays (above its
        largest @SIDE); once handed over, the floor player plays to the end of the game.
        """
        if ((self.floor is None and self.floor_planner is None) or self.on_floor
                or self.network is not self.models[-1][2]):
            return
        budget_then, visited_then = self._game_began
        moves = budget_then - budget_left
        new_cells = int((known == VISITED).sum()) - visited_then
        if not (floor_rule.looks_like_a_floor(known)
                or floor_rule.game_pays(moves, moves - new_cells)):
            return
        self.on_floor = True
        if self.floor_planner is not None:  # it plans from here; the network stays loaded
            self.floor_planner.reset(known, robot, budget_left)
            return
        assert self.floor is not None
        _, self.network, self.spec, self.sidecar = self.floor
        self.forward = self.forwards[id(self.network)]
        self.observation = make_observation(self.spec)
        self.observation.reset([0])

    def reset(self, known, robot, budget_left):
        self.on_floor = False
        self._game_began = (int(budget_left), int((known == VISITED).sum()))
        if self.floor_planner is not None:
            self.floor_planner.reset(known, robot, budget_left)
        self.choose(known.shape)
        self.observation.reset([0])
        self.route = []
        self.moves_without_new_cell = 0
        self._visited = int((known == VISITED).sum())

    def clone(self) -> 'DqnPolicy':
        """Return a copy with its own game state that shares this one's network."""
        twin = copy.copy(self)
        twin.observation = make_observation(self.spec)
        twin.route = []
        if self.floor_planner is not None:
            twin.floor_planner = self.floor_planner.clone()
        return twin

    def floor_player(self) -> Optional[Policy]:
        """Return the floor planner if it (not a network) makes this game's moves now."""
        return self.floor_planner if self.on_floor else None

    def playing_floor(self) -> bool:
        """Return whether the floor planner (not a network) makes this game's moves now."""
        return self.floor_player() is not None

    @property
    def plans_ahead(self) -> bool:
        specs = [spec for *_, spec, _ in self.models] + ([self.floor[2]] if self.floor else [])
        return any(plans_a_tour(spec) for spec in specs) or bool(
            self.floor_planner and self.floor_planner.plans_ahead)

    def plans_ahead_on(self, shape) -> bool:
        """Return whether a network that plans a tour can play on an area of `shape`."""
        chosen = self.model_for(shape)
        specs = [chosen[3]] + ([self.floor[2]] if self.floor and chosen is self.models[-1] else [])
        return any(plans_a_tour(spec) for spec in specs) or bool(
            self.floor_planner and chosen is self.models[-1] and self.floor_planner.plans_ahead)

    def heading_for(self, cell, worker=None):
        player = self.floor_player()
        if player is not None:
            player.heading_for(cell, worker)
        elif hasattr(self.observation, 'heading_for'):
            self.observation.heading_for(0, cell, worker)

    def moved(self, action):
        self.route = []
        player = self.floor_player()
        if player is not None:
            player.moved(action)
        if hasattr(self.observation, 'set_heading'):
            self.observation.set_heading(0, action)

    def observe(self, known: np.ndarray, robot: Cell,
                budget_left: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return one game's observation (planes (C, h, w), features (F,)) and its Q-values."""
        self.watch_for_floor(known, robot, budget_left)
        return self._observe(known, robot, budget_left)

    def _observe(self, known, robot, budget_left) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        planes, features = self.observation.build(known[None], np.array([robot]),
                                                  np.array([budget_left]))
        return planes[0], features[0], self.forward(planes, features)[0]

    def q_values(self, known: np.ndarray, robot: Cell, budget_left: int) -> np.ndarray:
        """Return the network's four Q-values for one game."""
        return self.observe(known, robot, budget_left)[2]

    @classmethod
    def act_together(cls, policies, known, robots, budget_left):
        """Decide for several games with one forward pass where the policies share a network.

        Rollouts step four simulated games at once; one batched forward costs about as much as
        one single forward, which was a third of a rollout's time.
        """
        for i, policy in enumerate(policies):
            policy.watch_for_floor(known[i], (int(robots[i][0]), int(robots[i][1])),
                                   int(budget_left[i]))
        network = policies[0].network
        if len(policies) == 1 or any(policy.network is not network or policy.playing_floor()
                                     for policy in policies):
            return super().act_together(policies, known, robots, budget_left)
        cells = [(int(row), int(col)) for row, col in robots]
        observed = [policy.observation.build(known[[i]], robots[[i]], budget_left[[i]])
                    for i, policy in enumerate(policies)]
        q = policies[0].forward(np.concatenate([p for p, _ in observed]),
                                np.concatenate([f for _, f in observed]))
        return np.array([policy.decide(q[i], known[i], cells[i])
                         for i, policy in enumerate(policies)], dtype=np.int64)

    def act(self, known, robot, budget_left):
        self.watch_for_floor(known, robot, budget_left)
        player = self.floor_player()
        if player is not None:
            move = player.act(known, robot, budget_left)
            # known-tour's route is empty when nothing unvisited is in reach: the network decides
            if getattr(player, 'route', None) != []:
                return self.decide(None, known, robot, floor_move=move)
        return self.decide(self._observe(known, robot, budget_left)[2], known, robot)

    def decide(self, q: Optional[np.ndarray], known: np.ndarray, robot: Cell,
               floor_move: Optional[int] = None) -> int:
        """Return the move for Q-values `q`: their argmax, or the safety layer's choice.

        `floor_move`, the floor planner's move, replaces the argmax (`q` may then be None); the
        safety layer's escape route, once begun, still goes first.
        """
        if not self.safety and floor_move is not None:
            return floor_move
        if not self.safety:
            assert q is not None
            return int(np.argmax(q))
        visited = int((known == VISITED).sum())
        self.moves_without_new_cell = 0 if visited > self._visited else (
            self.moves_without_new_cell + 1)
        self._visited = visited
        if self.route and self.route[0] == robot:
            self.route.pop(0)
        if self.route and not route_still_valid(known, robot, self.route):
            # The robot left the route (the planner's own safety layer overrode a move) or the
            # map changed under it (an obstacle appeared, the target was visited): replan.
            self.route = []
        if self.route:
            return action_towards(robot, self.route[0])
        if floor_move is not None:
            return floor_move
        assert q is not None
        if self.moves_without_new_cell >= self.patience:
            path = path_to_nearest_unvisited(known, robot)
            if path is not None:
                self.route = path
                self.moves_without_new_cell = 0
                return action_towards(robot, path[0])
        q = np.where(blocked_moves(known, robot), -np.inf, q)
        if id(self.network) in self.fewest_first:
            q = np.where(not_fewest_onward(known, robot), -np.inf, q)
        return int(np.argmax(q))


def not_fewest_onward(known: np.ndarray, robot: Cell) -> np.ndarray:
    """Return, per move, whether Warnsdorff's rule would not make it (all False: no rule).

    Where an unvisited free neighbour is left, the rule steps onto one of those with the fewest
    onward cells (`fewest_onward_moves`, warnsdorff-bt's own); every other move is not the
    rule's. Where none is left, the rule has no move and nothing is excluded.
    """
    moves = range(len(ACTION_STEPS))
    rule = fewest_onward_moves(known, robot, moves)
    return np.array([bool(rule) and move not in rule for move in moves])


def dqn(seed: int = 0, model: Optional[Path] = None) -> Policy:
    """Return the ccpp-preset network alone (greedy argmax)."""
    return DqnPolicy(model, 'ccpp', safety=False, seed=seed)


def dqn_thesis(seed: int = 0, model: Optional[Path] = None) -> Policy:
    """Return the thesis-preset network alone (greedy argmax)."""
    return DqnPolicy(model, 'thesis', safety=False, seed=seed)


def dqn_safety(seed: int = 0, model: Optional[Path] = None) -> Policy:
    """Return the ccpp-preset network with masking and the deadlock escape."""
    return DqnPolicy(model, 'ccpp', safety=True, seed=seed)
