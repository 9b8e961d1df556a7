"""The one owner of what the robot does next: a coverage run, without ROS.

`CoverageRun` holds the coverage map, the policy behind its safety layer, the budget and counters,
the run's state, the move in progress and the motion controller. planner_node converts messages,
hands them in with the time they arrived, calls `control(now)` at its control rate and publishes
the `Velocity` it returns; it never edits the run's state. Every rule lives here:

* which move, or none: the policy's move, unless it leads into a known obstacle or off the map,
  when the shortest known path to the nearest unvisited cell (or any free neighbour) is taken;
* a planner that fails does not end the run: when the policy raises (a bug, a solver error, a
  model that gives no move), that move is the same fallback, the failure is an error event (with
  its traceback the first time) and counted (`policy_failures`), and the policy is reset on the
  known map before the next decision;
* never drive blind: the robot faces an unknown target and waits for perception to see it; a
  target still unknown after `look_timeout`, or a move not finished after `move_timeout`, is
  given up and its cell taken as blocked;
* stale-data stop: odometry measured longer ago than `odom_timeout` (by its stamp, not by when
  it arrived) or perception older than `perception_timeout` stops the robot (state STOPPED)
  until both are fresh again;
* no steering on an old pose: a move whose latest pose was measured longer ago than
  `odom_hold_age` holds still (zero velocity, the move kept) until a fresher pose arrives. A
  planner that falls behind its odometry queue, or an odometry source that lags, would
  otherwise drive on where the robot was, past its target cell;
* pause and resume, on request;
* dynamic-obstacle stop: an obstacle seen in the target cell stops the move, and the next move is
  decided on the new map;
* stall stop: while a move is commanded and odometry shows no progress for `stall_timeout`
  (something the camera cannot see, inside its minimum range, holds the robot), the robot stops
  and the target cell is taken as blocked on that evidence; perception can clear it again, after
  `blocked_clear_views` free views of it.

A target cell is not looked at again before it is entered, however long ago it was seen: the robot
turns to face its target before driving, so the camera sees the target cell on the way in, and a
change there stops the move (dynamic-obstacle stop). What the camera cannot see at the end of the
approach, nearer than its minimum range, the stall stop catches.

With a plan worker (`plan_worker`, ccpp_planner.runtime.plan_worker), a policy that plans ahead
is told the cell of each move as it is chosen (`Policy.heading_for`) and makes its next plan
there while the robot drives; its moves are the same as without the worker. If the worker
dies, the policy plans in the decision itself until the worker is back (PlanWorker restarts it),
and the run reports each death as a warning event and each return as an info event.

The run ends DONE when no reachable known cell is unvisited and no frontier is left
("complete"), when the budget is spent, or when the robot is boxed in.
"""

from concurrent.futures import Executor
from dataclasses import dataclass, field
from enum import IntEnum
import math
import os
from pathlib import Path
import traceback
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from ccpp_planner.game.grid import ACTION_STEPS, Cell, neighbour, OBSTACLE, VISITED
from ccpp_planner.game.search import path_to_nearest_unvisited
from ccpp_planner.policies.base import Policy
from ccpp_planner.runtime.coverage_map import CoverageMap, crop_grid, Pose2D
from ccpp_planner.runtime.motion import MotionLimits, MoveController, wrap_angle

STATE_FILE_VERSION = 2  # 2: rows follow ccpp_planner.game.grid's axes (row 0 at the +y edge)


class RunState(IntEnum):
    """States of a coverage run, numbered as ccpp_msgs/CoverageStatus's STATE_* constants."""

    IDLE = 0
    COVERING = 1
    PAUSED = 2
    DONE = 3
    STOPPED = 4


@dataclass
class RunLimits:
    """Time limits of a run's safety rules (seconds)."""

    odom_timeout: float = 0.5
    odom_hold_age: float = 0.25
    'A pose measured longer ago than this (s) is not steered on: the move holds still.'
    perception_timeout: float = 1.0
    look_timeout: float = 2.0
    move_timeout: float = 20.0
    stall_timeout: float = 1.5
    stall_distance: float = 0.03
    'Odometry must move this far (m) or turn stall_angle within stall_timeout while commanded.'
    stall_angle: float = 0.1
    blocked_clear_views: int = 10
    'Free views in a row that clear a cell blocked by a stall or a timeout.'
    grid_crop_radius: float = 6.0
    'Perception grid cells farther than this (m) from the robot are not fused.'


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


class Velocity(NamedTuple):
    """A velocity command of the differential drive: m/s forward, rad/s counter-clockwise."""

    linear: float
    angular: float


STOP = Velocity(0.0, 0.0)


class Event(NamedTuple):
    """Something the node should log: `level` is 'info', 'warning' or 'error'."""

    level: str
    text: str


class Decision(NamedTuple):
    """What one control tick decided."""

    velocity: Optional[Velocity]
    'The command to publish; None: publish nothing (idle, paused or done).'
    events: List[Event]
    'What happened, for the log.'
    run_ended: bool
    'The run just ended (done): the node saves it now.'


class CoverageRun:
    """A coverage run: map, policy, budget, counters, state, the move in progress; see module."""

    def __init__(self, coverage_map: CoverageMap, policy: Policy, budget: int,
                 limits: Optional[RunLimits] = None,
                 motion: Optional[MotionLimits] = None,
                 plan_worker: Optional[Executor] = None) -> None:
        self.map = coverage_map
        self.policy = policy
        self.plan_worker = plan_worker
        self.limits = limits or RunLimits()
        self.controller = MoveController(motion or MotionLimits())
        self.counters = RunCounters(budget=budget)
        self.state = RunState.IDLE
        self.reason = 'waiting for start'
        self.robot: Optional[Cell] = None
        self.pose: Optional[Pose2D] = None
        self.target: Optional[Cell] = None
        self.last_odometry: Optional[float] = None
        'When the latest pose was measured (its stamp, at most its arrival).'
        self.odometry_holds = 0
        'Control ticks a move held still on a pose older than odom_hold_age (diagnostics).'
        self.policy_failures = 0
        'Decisions in which the policy raised and the fallback chose the move (diagnostics).'
        self._holding = False
        self.last_perception: Optional[float] = None
        self._policy_started = False
        self._look_started: Optional[float] = None
        self._move_started = 0.0
        self._progress: Optional[Tuple[float, Pose2D]] = None  # (since, pose) while commanded
        self._worker_deaths_told = 0
        self._worker_pid_told: Optional[int] = getattr(plan_worker, 'pid', None)

    # Inputs --------------------------------------------------------------------------------
    def odometry(self, pose: Pose2D, now: float, stamp: Optional[float] = None) -> None:
        """Take the robot's pose in the map frame, measured at `stamp`, received at `now`.

        Its age is counted from its stamp (without one, from `now`): odometry that arrives late
        is as old as it is, not as fresh as its arrival. A stamp ahead of `now` (clock skew,
        bounded by the node's input checks) counts from `now`.
        """
        self.pose = pose
        self.last_odometry = now if stamp is None else min(stamp, now)
        cell = self.map.cell_of(pose.x, pose.y)
        if self.robot is None and cell is not None:
            self._place_robot(cell)

    def perception(self, grid: np.ndarray, resolution: float, origin: Tuple[float, float],
                   pose: Pose2D, now: float) -> None:
        """Fuse a robot-centred occupancy grid seen from `pose`, received at `now`."""
        grid, origin = crop_grid(grid, resolution, origin, self.limits.grid_crop_radius)
        self.map.fuse_grid(grid, resolution, origin, pose)
        self.last_perception = now

    def lawn(self, grid: np.ndarray, resolution: float, origin: Tuple[float, float],
             pose: Pose2D) -> None:
        """Fuse a robot-centred lawn grid seen from `pose` (lawn_only: the rest is outside)."""
        grid, origin = crop_grid(grid, resolution, origin, self.limits.grid_crop_radius)
        self.map.fuse_lawn(grid, resolution, origin, pose)

    def bound_by_prior(self, prior: np.ndarray, resolution: float,
                       origin: Tuple[float, float], yaw: float = 0.0) -> None:
        """Keep the run inside a prior map's free cells (OccupancyGrid row order, 0 = free)."""
        self.map.bound_by(self.map.allowed_by_prior(prior, resolution, origin, yaw))

    def keep_out(self, forbidden: np.ndarray) -> None:
        """Forbid the cells True in `forbidden` (keep-out zones) to every move from now on.

        A forbidden cell is an obstacle to the run: a move in progress into one is stopped by the
        next control step (the dynamic-obstacle stop), and the next decision takes the new map.
        """
        self.map.set_keepout(forbidden)

    # Requests ------------------------------------------------------------------------------
    def start(self, budget: int = 0) -> Tuple[bool, str]:
        """Begin (or continue) covering; a budget > 0 replaces the budget left."""
        if self.state == RunState.DONE and self.reason == 'complete':
            return False, 'area already covered: reset first'
        if budget > 0:
            self.counters.budget = self.counters.moves_made + budget
        self.state, self.reason = RunState.COVERING, ''
        return True, f'covering, {self.counters.budget_left} moves of budget left'

    def pause(self) -> Tuple[bool, str]:
        """Stop and wait for `resume`; only while covering or stopped."""
        if self.state not in (RunState.COVERING, RunState.STOPPED):
            return False, f'cannot pause while {self.state.name.lower()}'
        self.state, self.reason = RunState.PAUSED, 'paused by request'
        self.target = None
        return True, 'paused'

    def resume(self) -> Tuple[bool, str]:
        """Go on covering after a pause."""
        if self.state != RunState.PAUSED:
            return False, f'cannot resume while {self.state.name.lower()}'
        self.state, self.reason = RunState.COVERING, ''
        return True, 'covering'

    def reset(self, keep_obstacles: bool, budget: int) -> None:
        """Forget coverage, path and counters; optionally keep the obstacles already known."""
        self.map.clear(keep_obstacles)
        self.counters = RunCounters(budget=budget)
        self.state, self.reason = RunState.IDLE, 'reset'
        self.target = None
        self._policy_started = False
        if self.robot is not None:
            self._place_robot(self.robot)

    # Control -------------------------------------------------------------------------------
    def stale_reason(self, now: float) -> str:
        """Return why the inputs are too old to drive on, or '' when both are fresh."""
        limits = self.limits
        for name, last, timeout in (('odometry', self.last_odometry, limits.odom_timeout),
                                    ('perception', self.last_perception,
                                     limits.perception_timeout)):
            if last is None or now - last > timeout:
                age = 'none' if last is None else f'{now - last:.2f} s old'
                return f'{name} stale ({age})'
        return ''

    def control(self, now: float) -> Decision:
        """Decide what the robot does at time `now` (seconds, the clock of the inputs)."""
        decision = self._decide(now)
        if decision.velocity is None or decision.velocity == STOP:
            self._progress = None
        decision.events.extend(self._worker_events())
        return decision

    def _worker_events(self) -> List[Event]:
        """Return the events of the plan worker's deaths and returns since the last call."""
        worker, events = self.plan_worker, []
        deaths, pid = getattr(worker, 'deaths', 0), getattr(worker, 'pid', None)
        if deaths > self._worker_deaths_told:
            self._worker_deaths_told = deaths
            again = ('until it is restarted' if getattr(worker, 'restarting', False)
                     or pid is not None else 'from now on (it is not restarted again)')
            events.append(Event('warning', f'{self.worker_failure}: each plan is made in the '
                                           f'decision {again}, the moves unchanged'))
        if pid is not None and pid != self._worker_pid_told:
            events.append(Event('info', f'the plan worker is back (pid {pid}, after {deaths} '
                                        f'death{"s" if deaths > 1 else ""}): plans are made '
                                        'ahead again'))
        self._worker_pid_told = pid
        return events

    @property
    def worker_failure(self) -> Optional[str]:
        """What became of the plan worker when it last died (PlanWorker.failure); else None."""
        return getattr(self.plan_worker, 'failure', None)

    def _stalled(self, now: float) -> bool:
        """Track odometry progress while a motion is commanded; return whether it stalled."""
        assert self.pose is not None
        if self._progress is None:
            self._progress = (now, self.pose)
            return False
        since, then = self._progress
        moved = math.hypot(self.pose.x - then.x, self.pose.y - then.y)
        turned = abs(wrap_angle(self.pose.yaw - then.yaw))
        if moved >= self.limits.stall_distance or turned >= self.limits.stall_angle:
            self._progress = (now, self.pose)
            return False
        return now - since > self.limits.stall_timeout

    def _decide(self, now: float) -> Decision:
        events: List[Event] = []
        if self.state == RunState.STOPPED:
            reason = self.stale_reason(now)
            if reason:
                self.reason = reason
                return Decision(STOP, events, False)
            self.state, self.reason = RunState.COVERING, ''
        if self.state != RunState.COVERING:
            return Decision(None, events, False)
        reason = self.stale_reason(now)
        if reason:
            self.state, self.reason = RunState.STOPPED, reason
            events.append(Event('warning', f'stopped: {reason}'))
            return Decision(STOP, events, False)
        if self.target is not None and self.is_blocked(self.target):
            events.append(Event('info', f'obstacle in target cell {self.target}: stop, '
                                        'decide again'))
            self.target = None
            return Decision(STOP, events, False)
        if self.target is None:
            self.target = self._next_move(events)
            if self.target is None:
                return Decision(STOP, events, True)
            self.controller.start(self.map.centre_of(self.target))
            self._look_started = None
            self._move_started = now
        if now - self._move_started > self.limits.move_timeout:
            events.append(Event('warning', f'move to {self.target} timed out: taken as blocked'))
            self._give_up_target()
            return Decision(STOP, events, False)
        assert self.pose is not None and self.last_odometry is not None  # checked above
        if now - self.last_odometry > self.limits.odom_hold_age:
            if not self._holding:  # told once a hold, so that a clock skew is found
                events.append(Event('warning', f'holding the move: the latest pose is '
                                               f'{now - self.last_odometry:.2f} s old '
                                               f'(odom_hold_age {self.limits.odom_hold_age} s)'))
            self._holding = True
            self.odometry_holds += 1
            return Decision(STOP, events, False)  # hold the move until a fresher pose
        self._holding = False
        linear, angular, arrived = self.controller.command(self.pose)
        if not arrived and not self.controller.rotating and self.map.unseen(self.target):
            # Never drive blind: face the unknown target cell and wait for perception to see it
            # (with lawn_only, to see it is lawn).
            self._look_started = self._look_started if self._look_started is not None else now
            if now - self._look_started > self.limits.look_timeout:
                events.append(Event('info', f'target {self.target} stays unseen: taken as '
                                            'blocked'))
                self._give_up_target()
            return Decision(STOP, events, False)
        if arrived:
            self._arrive(self.target)
            self.target = None
            return Decision(STOP, events, False)
        if self._stalled(now):
            events.append(Event('warning', f'no progress towards {self.target} for '
                                           f'{self.limits.stall_timeout} s: stalled, the cell '
                                           'is taken as blocked'))
            self._give_up_target()
            return Decision(STOP, events, False)
        return Decision(Velocity(float(linear), float(angular)), events, False)

    def is_blocked(self, cell: Cell) -> bool:
        """Return whether a cell is outside the area or a known obstacle."""
        rows, cols = self.map.states.shape
        return not (0 <= cell[0] < rows and 0 <= cell[1] < cols) or (
            self.map.states[cell] == OBSTACLE)

    def _give_up_target(self) -> None:
        assert self.target is not None
        self.map.mark_blocked(self.target, self.limits.blocked_clear_views)
        self.target = None

    def _place_robot(self, cell: Cell) -> None:
        self.robot = cell
        self.map.mark_visited(cell)
        if not self.counters.path or self.counters.path[-1] != cell:
            self.counters.path.append(cell)

    def _arrive(self, cell: Cell) -> None:
        if self.map.states[cell] == VISITED:
            self.counters.revisits += 1
        self._place_robot(cell)

    def _next_move(self, events: List[Event]) -> Optional[Cell]:
        """Return the next target cell, or None when the run is over (state says why)."""
        if self.robot is None:
            return None
        if self.map.is_complete(self.robot):
            self.state, self.reason = RunState.DONE, 'complete'
            return None
        if self.counters.budget_left <= 0:
            self.state, self.reason = RunState.DONE, 'budget spent'
            return None
        states = self.map.states
        target = self._policy_move(states, events)
        if target is None or self.is_blocked(target):
            # The safety layer: never a move into a known obstacle or out of the area.
            path = path_to_nearest_unvisited(states, self.robot)
            if path:
                target = path[0]
            else:
                free = [neighbour(self.robot, a) for a in range(len(ACTION_STEPS))]
                free = [c for c in free if not self.is_blocked(c)]
                if not free:
                    self.state, self.reason = RunState.DONE, 'boxed in: no free neighbour'
                    return None
                target = free[0]
        self.counters.moves_made += 1
        if self._policy_started:  # a policy that failed is reset before it plans again
            try:
                self.policy.heading_for(target, self.plan_worker)
            except Exception as error:  # the move stands; the policy plans in its decision
                self._policy_failed(error, events, 'the move stands')
        return target

    def _policy_move(self, states: np.ndarray, events: List[Event]) -> Optional[Cell]:
        """Return the cell of the policy's move; None if the policy failed (told in `events`)."""
        assert self.robot is not None
        try:
            if not self._policy_started:
                self.policy.reset(states, self.robot, self.counters.budget_left)
                self._policy_started = True
            action = int(self.policy.act(states, self.robot, self.counters.budget_left))
            if not 0 <= action < len(ACTION_STEPS):
                raise ValueError(f'move {action} is not one of the {len(ACTION_STEPS)} moves')
            return neighbour(self.robot, action)
        except Exception as error:  # any planner failure: the run goes on, safely
            self._policy_failed(error, events, 'the move is the shortest path to the nearest '
                                'unvisited cell')
            return None

    def _policy_failed(self, error: Exception, events: List[Event], outcome: str) -> None:
        """Count a failure of the policy, tell it in `events`, reset the policy next time."""
        self.policy_failures += 1
        self._policy_started = False  # reset on the known map before the next decision
        text = (f'the planner failed ({type(error).__name__}: {error}); {outcome}, and the '
                f'planner is reset before the next decision ({self.policy_failures} failures '
                'so far)')
        if self.policy_failures == 1:
            text += '\n' + traceback.format_exc().rstrip()
        events.append(Event('error', text))

    # Status --------------------------------------------------------------------------------
    def status(self) -> dict:
        """Return the CoverageStatus fields: state, reason, counters, cell counts and ratio."""
        counts = self.map.counts(self.robot)
        to_cover = counts['reachable_known_cells'] + counts['frontier_cells']
        covered = counts.pop('covered_reachable')
        return dict(state=int(self.state), reason=self.reason,
                    moves_made=self.counters.moves_made, revisits=self.counters.revisits,
                    budget_left=self.counters.budget_left,
                    coverage_ratio=covered / to_cover if to_cover else 0.0, **counts)

    # Persistence ---------------------------------------------------------------------------
    def save(self, path: Path) -> None:
        """Write the map, path and counters to `path` atomically (temporary file, then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(path.name + '.tmp')
        c = self.counters
        with open(temporary, 'wb') as handle:
            np.savez(handle, version=STATE_FILE_VERSION,
                     counters=np.array([c.budget, c.moves_made, c.revisits, int(self.state)]),
                     path=np.array(c.path, dtype=np.int64).reshape(-1, 2),
                     **self.map.to_state())
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)

    def load(self, path: Path) -> None:
        """Restore a saved run, paused unless it was idle or done; ValueError names the file."""
        try:
            with np.load(Path(path)) as saved:
                if int(saved['version']) != STATE_FILE_VERSION:
                    raise ValueError(f'version {int(saved["version"])}, this code reads '
                                     f'{STATE_FILE_VERSION}')
                self.map.load_state(saved)
                budget, moves, revisits, state = (int(v) for v in saved['counters'])
                cells = [(int(cell[0]), int(cell[1])) for cell in saved['path']]
        except (OSError, KeyError, ValueError, EOFError) as error:
            raise ValueError(f'cannot resume from {path}: {error}') from error
        self.counters = RunCounters(budget, moves, revisits, cells)
        self.state = RunState(state) if state in (RunState.IDLE, RunState.DONE) else (
            RunState.PAUSED)
        self.reason = 'resumed' if self.state == RunState.PAUSED else self.reason
        self.robot = cells[-1] if cells else None
        self.target = None
