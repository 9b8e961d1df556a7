"""The web server of ccpp-game: a Flask app over `PlayBook` and `Replay`, on 127.0.0.1 only.

Every answer is JSON; a refused request answers {'error': message} with a 4xx status, and the
page shows the message. Routes:

* GET  /                     the page
* POST /api/new              {index?, takeover?}        -> the first view of a new game
* POST /api/move             {token, move}              -> the view after the move
* GET  /api/games                                       -> the maps that can be played
* POST /api/replay/open      a ccpp-bench results.json  -> its policies and episodes
* GET  /api/replay/frames    ?policy=&index=            -> the episode, step by step
"""

from pathlib import Path
from typing import Optional

from flask import Flask, jsonify, request, send_from_directory

from ccpp_learning.game_web.session import GameError, PlayBook, Replay

STATIC = Path(__file__).parent / 'static'


def create_app(book: PlayBook, replay: Optional[Replay] = None) -> Flask:
    """Return the app that serves `book`'s games and, optionally, an opened `replay`."""
    app = Flask(__name__, static_folder=None)
    app.config['MAX_CONTENT_LENGTH'] = 200 * 1024 * 1024  # a results.json of many large maps
    state = {'replay': replay}

    @app.errorhandler(GameError)
    def refused(error: GameError):
        return jsonify(error=str(error)), error.status

    @app.errorhandler(400)
    def malformed(error):
        return jsonify(error=f'malformed request: {getattr(error, "description", error)}'), 400

    @app.errorhandler(404)
    def missing(error):
        return jsonify(error=f'no such page: {request.path}'), 404

    def body() -> dict:
        data = request.get_json(silent=True)
        if not isinstance(data, dict):
            raise GameError('malformed request: the body must be a JSON object', 400)
        return data

    @app.get('/')
    def page():
        return send_from_directory(STATIC, 'index.html')

    @app.get('/static/<path:name>')
    def static_file(name: str):
        return send_from_directory(STATIC, name)

    @app.get('/api/games')
    def games():
        return jsonify(games=[{'index': i, 'map_id': e.map_id, 'rows': e.obstacles.shape[0],
                               'cols': e.obstacles.shape[1], 'budget': e.budget}
                              for i, e in enumerate(book.episodes)],
                       next=book.next_index, plays=str(book.plays),
                       replay=state['replay'].index() if state['replay'] else None)

    @app.post('/api/new')
    def new():
        data = request.get_json(silent=True) or {}
        if not isinstance(data, dict):
            raise GameError('malformed request: the body must be a JSON object', 400)
        return jsonify(book.new_game(data.get('index'), bool(data.get('takeover', False))))

    @app.post('/api/move')
    def move():
        data = body()
        token, key = data.get('token'), data.get('move')
        if not isinstance(token, str) or not isinstance(key, str):
            raise GameError('malformed request: a move needs {"token": str, "move": str}', 400)
        return jsonify(book.move(token, key))

    @app.post('/api/replay/open')
    def replay_open():
        state['replay'] = Replay(body())
        return jsonify(state['replay'].index())

    @app.get('/api/replay/frames')
    def replay_frames():
        if state['replay'] is None:
            raise GameError('no results file is open: open a ccpp-bench results.json first', 400)
        try:
            index = int(request.args.get('index', ''))
        except ValueError:
            raise GameError('malformed request: index must be an integer', 400)
        return jsonify(state['replay'].frames(request.args.get('policy', ''), index))

    return app
