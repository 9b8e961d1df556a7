"""Play ccpp-game's page with the scripted human-like player, then compare with the planners.

    python scripts/scripted_games.py --maps thesis:10:7 --out out/game-scripted

Serves the page, plays each map once in headless Chromium by key presses (tests/helpers/
browser_player.py: a greedy planner reading the board from the DOM, 10 % of its moves another
free way), writes the plays JSONL, screenshots of the page (play and replay), then runs
`ccpp-game report` on the plays. The player is labelled as scripted: no person played these.
"""

import argparse
from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests' / 'helpers'))
from browser_player import browser, ScriptedPlayer, serve  # noqa: E402

from ccpp_learning.bench import main as bench_main  # noqa: E402
from ccpp_learning.game_web.cli import load_episodes, main as game_main  # noqa: E402
from ccpp_learning.game_web.session import PlayBook  # noqa: E402

PLAYER = 'scripted player (greedy, 10 % other moves; not a person)'


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--maps', default='thesis:10:7')
    parser.add_argument('--out', type=Path, default=Path('out/game-scripted'))
    parser.add_argument('--pause-ms', type=int, default=150, help='pause after each key')
    parser.add_argument('--policies', default='dqn+safety,warnsdorff-bt,greedy')
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    plays = args.out / 'plays.jsonl'
    plays.unlink(missing_ok=True)
    episodes = load_episodes([args.maps], [], 0.5)
    book = PlayBook(episodes, plays, player=PLAYER)
    with serve(book) as url, browser() as chromium:
        page = chromium.new_page(viewport={'width': 1100, 'height': 720})
        page.goto(url)
        for seed in range(len(episodes)):
            keys = ScriptedPlayer(seed=seed, pause_ms=args.pause_ms).play(page)
            print(f'game {seed}: {len(keys)} keys')
            if seed == 0:
                page.screenshot(path=str(args.out / 'game_play.png'))
        bench = args.out / 'bench'
        bench_main(['--maps', args.maps, '--policies', 'warnsdorff-bt,dqn+safety',
                    '--curve-budgets', '', '--out', str(bench)])
        page.click('#tab-replay')
        page.set_input_files('#results-file', str(bench / 'results.json'))
        page.wait_for_function("document.getElementById('replay-policy').options.length === 2")
        page.select_option('#replay-policy-2', 'dqn+safety')
        page.click('#replay-load')
        page.wait_for_function("document.querySelectorAll('#replay-board-2 .cell').length > 0")
        for _ in range(30):
            page.click('#step-forward')
        page.screenshot(path=str(args.out / 'game_replay.png'))
    return game_main(['report', str(plays), '--policies', args.policies,
                      '--out', str(args.out / 'report')])


if __name__ == '__main__':
    sys.exit(main())
