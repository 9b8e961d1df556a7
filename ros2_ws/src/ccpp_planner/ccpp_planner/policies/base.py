"""The policy interface: every planner, classical or learned, answers `act` for one game."""

from concurrent.futures import Executor
import copy
from pathlib import Path
from typing import Optional, Sequence, Tuple

import numpy as np

from ccpp_planner.game.grid import Cell


class Policy:
    """A coverage policy for one game at a time."""

    name = 'policy'

    def reset(self, known: np.ndarray, robot: Cell, budget_left: int) -> None:
        """Start a new game."""

    def act(self, known: np.ndarray, robot: Cell, budget_left: int) -> int:
        """Return the next action (index into coverage_game.ACTIONS)."""
        raise NotImplementedError

    def moved(self, action: int) -> None:
        """Take note that the robot made `action` without this policy choosing it.

        That happens on the first move of a rollout and when a rollout planner overrides its
        base: plans that assumed another move are void.
        """

    @property
    def plans_ahead(self) -> bool:
        """Return whether `heading_for` begins the next plan (it then needs a worker)."""
        return False

    def plans_ahead_on(self, shape: Tuple[int, int]) -> bool:
        """Return whether the policy plans ahead on an area of `shape` (rows, cols)."""
        return self.plans_ahead

    def heading_for(self, cell: Cell, worker: Optional[Executor] = None) -> None:
        """Take note that the robot now drives to `cell`, where it makes its next decision.

        A policy that plans ahead begins that decision's plan here, on `worker` (an executor:
        ccpp_planner.runtime.plan_worker's process), so that `act` finds it ready. Its moves are
        the same with or without this call.
        """

    def clone(self) -> 'Policy':
        """Return an independent copy for simulated games (rollouts)."""
        return copy.deepcopy(self)

    @classmethod
    def act_together(cls, policies: Sequence['Policy'], known: np.ndarray, robots: np.ndarray,
                     budget_left: np.ndarray) -> np.ndarray:
        """Return one action per game, `policies[i]` deciding game i.

        The default asks each in turn; a policy whose decisions batch well (a network) overrides
        it.
        """
        return np.array([policy.act(known[i], (int(robots[i, 0]), int(robots[i, 1])),
                                    int(budget_left[i])) for i, policy in enumerate(policies)],
                        dtype=np.int64)


def shipped_file(name: str) -> Path:
    """Return the path of `name` in the package's models: the installed share, else the source."""
    try:
        from ament_index_python.packages import get_package_share_directory
        installed = Path(get_package_share_directory('ccpp_planner')) / 'models' / name
        if installed.is_file():
            return installed
    except (ImportError, LookupError, ValueError):
        pass
    return Path(__file__).resolve().parents[2] / 'models' / name
