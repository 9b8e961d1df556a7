"""Drive ccpp-game's page in headless Debian Chromium with Playwright: a test and docs helper.

`serve(book)` runs the game's Flask app on a free 127.0.0.1 port in a thread; `browser()` starts
the system Chromium (no browser download: Playwright is pointed at /usr/bin/chromium);
`ScriptedPlayer` plays through the page as a person would: it reads the board from the DOM (what
a person sees, never the true map) and presses arrow keys, choosing with a classical planner and,
like a person, sometimes going another way.
"""

import contextlib
import threading
from typing import Iterator, List, Optional

import numpy as np

from ccpp_planner.game.grid import ACTIONS, FREE, OBSTACLE, UNKNOWN, VISITED

CHROMIUM = '/usr/bin/chromium'
# The flags this machine needs: no sandbox as root, and no background connections to hosts
# this closed network refuses (shared/docs/ENVIRONMENT.md).
CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
                 '--disable-background-networking', '--disable-component-update', '--disable-sync']
STATES = {'unknown': UNKNOWN, 'free': FREE, 'visited': VISITED, 'blocked': OBSTACLE}
ARROWS = {'up': 'ArrowUp', 'down': 'ArrowDown', 'left': 'ArrowLeft', 'right': 'ArrowRight'}


@contextlib.contextmanager
def serve(book, replay=None) -> Iterator[str]:
    """Serve `book` on a free port in a thread; yield the page's URL."""
    from werkzeug.serving import make_server
    from ccpp_learning.game_web.server import create_app
    server = make_server('127.0.0.1', 0, create_app(book, replay), threaded=True)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f'http://127.0.0.1:{server.server_port}/'
    finally:
        server.shutdown()
        thread.join(timeout=5)


@contextlib.contextmanager
def browser():
    """Yield a Playwright browser on Debian's Chromium."""
    from playwright.sync_api import sync_playwright
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()


def board_states(page, board: str = 'board'):
    """Return (known map as cell states, robot cell) read from the page's DOM."""
    cells = page.eval_on_selector_all(
        f'#{board} .cell', 'cells => cells.map(c => [+c.dataset.r, +c.dataset.c, '
        'c.dataset.state || "unknown", c.classList.contains("robot")])')
    rows = max(r for r, _, _, _ in cells) + 1
    cols = max(c for _, c, _, _ in cells) + 1
    known = np.zeros((rows, cols), dtype=np.uint8)
    robot = None
    for r, c, state, is_robot in cells:
        known[r, c] = STATES[state]
        if is_robot:
            robot = (r, c)
    return known, robot


def counter(page, name: str) -> int:
    return int(page.inner_text(f'#{name}'))


class ScriptedPlayer:
    """A human-like scripted player: a classical planner's move, now and then another free one.

    It is labelled as scripted wherever its games are reported: no human played them.
    """

    def __init__(self, planner: str = 'greedy', wander: float = 0.1, seed: int = 0,
                 pause_ms: int = 0) -> None:
        from ccpp_planner.policies.registry import make_policy
        self.policy = make_policy(planner)
        self.wander, self.pause_ms = wander, pause_ms
        self.rng = np.random.default_rng(seed)

    def play(self, page, max_moves: Optional[int] = None) -> List[str]:
        """Start a new game on the page and press keys until it is over; return the keys."""
        before = page.get_attribute('#board', 'data-token') or ''
        page.click('#new-game')
        # The board shows the new game once its token is there (not the last game's).
        page.wait_for_function(
            f"(document.getElementById('board').dataset.token || '') !== '{before}'")
        keys: List[str] = []
        known, robot = board_states(page)
        self.policy.reset(known, robot, counter(page, 'budget-left'))
        while not page.inner_text('#message').startswith('Game over'):
            if max_moves is not None and len(keys) >= max_moves:
                break
            known, robot = board_states(page)
            action = self.policy.act(known, robot, counter(page, 'budget-left'))
            if self.rng.random() < self.wander:
                free = [a for a, (dr, dc) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1)))
                        if 0 <= robot[0] + dr < known.shape[0]
                        and 0 <= robot[1] + dc < known.shape[1]
                        and known[robot[0] + dr, robot[1] + dc] in (FREE, VISITED)]
                if free:
                    action = int(self.rng.choice(free))
                    self.policy.moved(action)
            key = ACTIONS[action]
            moves_before = counter(page, 'moves')
            page.keyboard.press(ARROWS[key])
            keys.append(key)
            page.wait_for_function(
                f"+document.getElementById('moves').textContent > {moves_before}")
            if self.pause_ms:
                page.wait_for_timeout(self.pause_ms)
        return keys
