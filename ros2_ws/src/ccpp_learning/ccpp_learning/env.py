"""The coverage game as a Gymnasium environment (one game; training steps CoverageGames)."""

from typing import Any, Dict, Optional, Tuple

import gymnasium as gym
from gymnasium import spaces
import numpy as np

from ccpp_planner.game.coverage_game import CoverageGames, RewardConfig
from ccpp_planner.game.maps import Episode, random_free_start, thesis_map


class CoverageEnv(gym.Env):
    """Cover an unknown n x n grid: observation = the known map, the robot's cell, budget left.

    Each reset draws a thesis map (2-3 rectangles) with a random start and a budget uniform in
    `budget_range`, from `self.np_random`; `options={'episode': Episode}` plays a given game.
    Budget spent or full coverage terminates the episode (the budget is part of the state).
    """

    metadata = {'render_modes': ['ansi']}

    def __init__(self, size: int = 10, radius: int = 2, budget_range: Tuple[int, int] = (80, 150),
                 rewards: Optional[RewardConfig] = None,
                 render_mode: Optional[str] = None) -> None:
        self.size, self.radius, self.budget_range = size, radius, budget_range
        self.render_mode = render_mode
        self.game = CoverageGames(1, size, size, radius, rewards)
        self.observation_space = spaces.Dict({
            'known_map': spaces.Box(0, 3, (size, size), dtype=np.uint8),
            'robot': spaces.Box(0, size - 1, (2,), dtype=np.int64),
            'budget_left': spaces.Box(0, 10 ** 6, (1,), dtype=np.int64),
        })
        self.action_space = spaces.Discrete(4)

    def _observation(self) -> Dict[str, np.ndarray]:
        return {'known_map': self.game.known[0].copy(), 'robot': self.game.robot[0].copy(),
                'budget_left': self.game.budget_left[:1].copy()}

    def _info(self) -> Dict[str, Any]:
        game = self.game
        return {'covered': int(game.covered[0]), 'reachable': int(game.reachable[0]),
                'coverage': float(game.coverage()[0]), 'moves': int(game.moves[0]),
                'bumps': int(game.bumps[0]), 'revisits': int(game.revisits[0])}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        episode = (options or {}).get('episode')
        if episode is None:
            obstacles = thesis_map(self.np_random, self.size)
            episode = Episode('generated', obstacles, random_free_start(obstacles, self.np_random),
                              int(self.np_random.integers(self.budget_range[0],
                                                          self.budget_range[1] + 1)))
        self.game.reset_game(0, episode.obstacles, episode.start, episode.budget)
        return self._observation(), self._info()

    def step(self, action):
        reward, done, _, _ = self.game.step(np.array([int(action)]))
        return self._observation(), float(reward[0]), bool(done[0]), False, self._info()

    def render(self):
        if self.render_mode != 'ansi':
            return None
        glyphs = np.array(list('?.#o'))[self.game.known[0]]
        glyphs[tuple(self.game.robot[0])] = 'R'
        return '\n'.join(''.join(row) for row in glyphs)
