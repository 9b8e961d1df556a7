"""The planner's decisions without ROS: coverage map, policy, budget, counters, state, persistence.

planner_node feeds it perception grids and odometry and asks it for the next cell; this class owns
everything that must survive a restart and everything the tests check without a robot.
"""

from dataclasses import dataclass, field
import os
from pathlib import Path
from typing import List, Optional

import numpy as np

from ccpp_planner.baselines import neighbour, Policy
from ccpp_planner.coverage_game import ACTION_STEPS, OBSTACLE, VISITED
from ccpp_planner.coverage_map import Cell, CoverageMap
from ccpp_planner.planning import path_to_nearest_unvisited

IDLE, COVERING, PAUSED, DONE, STOPPED = range(5)  # ccpp_msgs/CoverageStatus states
STATE_FILE_VERSION = 1


@dataclass
class RunCounters:
    """Counters of a coverage run."""

    budget: int = 0
    moves_made: int = 0
    revisits: int = 0
    path: List[Cell] = field(default_factory=list)

    @property
    def budget_left(self) -> int:
        """Return the moves left."""
        return max(self.budget - self.moves_made, 0)


class CoveragePlanner:
    """Pick cell moves with a policy behind a safety layer; count them; save and restore."""

    def __init__(self, coverage_map: CoverageMap, policy: Policy, budget: int) -> None:
        self.map = coverage_map
        self.policy = policy
        self.counters = RunCounters(budget=budget)
        self.state = IDLE
        self.reason = 'waiting for start'
        self.robot: Optional[Cell] = None
        self.policy_started = False

    def place_robot(self, cell: Cell) -> None:
        """Set the robot's cell (from odometry) and mark it visited."""
        self.robot = cell
        self.map.mark_visited(cell)
        if not self.counters.path or self.counters.path[-1] != cell:
            self.counters.path.append(cell)

    def start(self, budget: int = 0) -> None:
        """Begin (or continue) covering; a budget > 0 replaces the current one."""
        if budget > 0:
            self.counters.budget = self.counters.moves_made + budget
        self.state, self.reason = COVERING, ''

    def reset(self, keep_obstacles: bool, budget: int) -> None:
        """Forget coverage, path and counters; optionally keep the obstacles already known."""
        obstacles = self.map.states == OBSTACLE
        self.map.states[:] = 0
        self.map.free_streak[:] = 0
        if keep_obstacles:
            self.map.states[obstacles] = OBSTACLE
        self.map.states[self.map.outside] = OBSTACLE
        self.counters = RunCounters(budget=budget)
        self.state, self.reason = IDLE, 'reset'
        self.policy_started = False
        if self.robot is not None:
            self.place_robot(self.robot)

    def is_blocked(self, cell: Cell) -> bool:
        """Return whether a cell is outside the area or a known obstacle."""
        rows, cols = self.map.states.shape
        return not (0 <= cell[0] < rows and 0 <= cell[1] < cols) or (
            self.map.states[cell] == OBSTACLE)

    def next_move(self) -> Optional[Cell]:
        """Return the next target cell, or None when the run is over (state says why)."""
        if self.robot is None:
            return None
        if self.map.is_complete(self.robot):
            self.state, self.reason = DONE, 'complete'
            return None
        if self.counters.budget_left <= 0:
            self.state, self.reason = DONE, 'budget spent'
            return None
        states = self.map.states
        if not self.policy_started:
            self.policy.reset(states, self.robot, self.counters.budget_left)
            self.policy_started = True
        action = self.policy.act(states, self.robot, self.counters.budget_left)
        target = neighbour(self.robot, action)
        if self.is_blocked(target):
            # The safety layer: never a move into a known obstacle or out of the area.
            path = path_to_nearest_unvisited(states, self.robot)
            target = path[0] if path else None
            if target is None:
                free = [neighbour(self.robot, a) for a in range(len(ACTION_STEPS))]
                free = [c for c in free if not self.is_blocked(c)]
                if not free:
                    self.state, self.reason = DONE, 'boxed in: no free neighbour'
                    return None
                target = free[0]
        self.counters.moves_made += 1
        return target

    def arrive(self, cell: Cell) -> None:
        """Record that the robot reached `cell` at the end of a move."""
        if self.map.states[cell] == VISITED:
            self.counters.revisits += 1
        self.place_robot(cell)

    def save(self, path: Path) -> None:
        """Write the map, path and counters to `path` atomically (temporary file, then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(path.name + '.tmp')
        c = self.counters
        with open(temporary, 'wb') as handle:
            np.savez(handle, version=STATE_FILE_VERSION,
                     counters=np.array([c.budget, c.moves_made, c.revisits, self.state]),
                     path=np.array(c.path, dtype=np.int64).reshape(-1, 2),
                     **self.map.to_state())
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)

    def load(self, path: Path) -> None:
        """Restore a saved run; raise ValueError naming the file when it is unusable."""
        try:
            with np.load(Path(path)) as saved:
                if int(saved['version']) != STATE_FILE_VERSION:
                    raise ValueError(f'version {int(saved["version"])}')
                self.map.load_state(saved)
                budget, moves, revisits, state = (int(v) for v in saved['counters'])
                cells = [tuple(int(v) for v in cell) for cell in saved['path']]
        except (OSError, KeyError, ValueError, EOFError) as error:
            raise ValueError(f'cannot resume from {path}: {error}') from error
        self.counters = RunCounters(budget, moves, revisits, cells)
        self.state = state if state in (IDLE, DONE) else PAUSED
        self.reason = 'resumed' if self.state == PAUSED else self.reason
        self.robot = cells[-1] if cells else None
