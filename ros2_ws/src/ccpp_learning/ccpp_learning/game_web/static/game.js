// ccpp-game's page. It holds no map: it sends moves and draws the known map the server answers
// ('?' unknown, '.' free, 'o' visited, '#' blocked). The game's rules live in Python only.
'use strict';

const CLASSES = { '?': 'unknown', '.': 'free', 'o': 'visited', '#': 'blocked' };
const KEYS = {
  ArrowUp: 'up', ArrowDown: 'down', ArrowLeft: 'left', ArrowRight: 'right',
  w: 'up', s: 'down', a: 'left', d: 'right', W: 'up', S: 'down', A: 'left', D: 'right',
};
const RADIUS = 2;
const $ = (id) => document.getElementById(id);

async function api(path, body) {
  const options = body === undefined ? {} : {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body),
  };
  const response = await fetch(path, options);
  const data = await response.json();
  if (!response.ok) { const e = new Error(data.error || response.statusText); e.status = response.status; throw e; }
  return data;
}

function buildBoard(board, rows, cols) {
  const cell = Math.max(6, Math.min(28, Math.floor(640 / Math.max(rows, cols))));
  board.style.gridTemplateColumns = `repeat(${cols}, ${cell}px)`;
  board.style.setProperty('--cell', `${cell}px`);
  board.replaceChildren();
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) {
      const div = document.createElement('div');
      div.className = 'cell unknown';
      div.dataset.r = r; div.dataset.c = c;
      board.appendChild(div);
    }
  }
}

function paint(board, cols, r, c, symbol, robot) {
  const div = board.children[r * cols + c];
  const inView = robot && Math.abs(r - robot[0]) <= RADIUS && Math.abs(c - robot[1]) <= RADIUS;
  const isRobot = robot && r === robot[0] && c === robot[1];
  div.className = 'cell ' + CLASSES[symbol] + (inView ? ' in-view' : '') + (isRobot ? ' robot' : '');
  div.dataset.state = CLASSES[symbol];
}

function paintKnown(board, known, robot) {
  const cols = known[0].length;
  for (let r = 0; r < known.length; r++) for (let c = 0; c < cols; c++) paint(board, cols, r, c, known[r][c], robot);
}

// ---- play ----
const play = { view: null, queue: Promise.resolve(), timerStart: null, ticker: null };

function showView(view) {
  if (!play.view || play.view.token !== view.token) buildBoard($('board'), view.rows, view.cols);
  play.view = view;
  $('board').dataset.token = view.token;  // which game the board shows (for scripted players)
  paintKnown($('board'), view.known, view.robot);
  $('map-id').textContent = view.map_id;
  $('budget-left').textContent = view.budget_left;
  $('moves').textContent = view.moves;
  $('revisits').textContent = view.revisits;
  $('bumps').textContent = view.bumps;
  $('covered').textContent = view.covered;
  if (view.ended) {
    stopTimer(view.time_s);
    const message = $('message');
    message.className = 'ok';
    message.textContent = `Game over (${view.ended}): ${view.covered} of ${view.reachable} cells, ` +
      `${(100 * view.coverage).toFixed(1)} %, in ${view.moves} moves, ${view.revisits} revisits, ` +
      `${view.bumps} bumps, ${view.time_s.toFixed(1)} s. Saved.`;
  }
}

function stopTimer(seconds) {
  clearInterval(play.ticker); play.ticker = null;
  $('timer').textContent = seconds.toFixed(1);
}

function showError(element, error) { element.className = ''; element.textContent = error.message; }

async function newGame(takeover) {
  const index = $('game-select').value === '' ? undefined : Number($('game-select').value);
  try {
    const view = await api('/api/new', { index, takeover });
    $('take-over').hidden = true;
    $('message').textContent = '';
    play.timerStart = null; stopTimer(0);
    showView(view);
    $('game-select').value = String((view.index + 1) % $('game-select').options.length);
  } catch (error) {
    showError($('message'), error);
    if (error.status === 409) $('take-over').hidden = false;
  }
}

function sendMove(move) {
  if (!play.view) return;
  if (play.timerStart === null && !play.view.ended) {
    play.timerStart = performance.now();
    play.ticker = setInterval(() => {
      $('timer').textContent = ((performance.now() - play.timerStart) / 1000).toFixed(1);
    }, 100);
  }
  play.queue = play.queue.then(async () => {
    try { showView(await api('/api/move', { token: play.view.token, move })); }
    catch (error) { showError($('message'), error); }
  });
}

document.addEventListener('keydown', (event) => {
  if ($('play').hidden || !(event.key in KEYS)) return;
  event.preventDefault();
  sendMove(KEYS[event.key]);
});

// ---- replay ----
const replay = { frames: [null, null], step: 0 };

function fillSelect(select, values, keepFirst) {
  const first = keepFirst ? [select.options[0]] : [];
  select.replaceChildren(...first);
  for (const [value, label] of values) {
    const option = document.createElement('option');
    option.value = value; option.textContent = label; select.appendChild(option);
  }
}

function showIndex(index) {
  fillSelect($('replay-policy'), index.policies.map((p) => [p, p]), false);
  fillSelect($('replay-policy-2'), index.policies.map((p) => [p, p]), true);
  fillSelect($('replay-episode'), index.episodes.map((e) => [e.index, `${e.index}: ${e.map_id}`]), false);
  $('replay-message').textContent = `${index.episodes.length} episodes of ${index.policies.length} policies`;
}

async function openResults(file) {
  try {
    const text = await file.text();
    let document_;
    try { document_ = JSON.parse(text); } catch (e) { throw new Error(`${file.name} is not JSON`); }
    showIndex(await api('/api/replay/open', document_));
  } catch (error) { showError($('replay-message'), error); }
}

// Rebuild the known map of each board at `step` from the start and the per-move changes.
function drawReplay() {
  const step = replay.step;
  replay.frames.forEach((frames, i) => {
    const board = $(`replay-board-${i + 1}`);
    if (!frames) { board.replaceChildren(); $(`replay-title-${i + 1}`).textContent = ''; return; }
    const known = frames.start.known.map((row) => row.split(''));
    let robot = frames.start.robot, moves = 0, covered = 1;
    for (const change of frames.steps.slice(0, step)) {
      for (const [r, c, , now] of change.cells) known[r][c] = now;
      robot = change.robot; moves = change.moves; covered = change.covered;
    }
    paintKnown(board, known.map((row) => row.join('')), robot);
    $(`replay-title-${i + 1}`).textContent =
      `${frames.policy}: ${covered} / ${frames.reachable} cells after ${moves} moves`;
  });
  const longest = Math.max(...replay.frames.filter(Boolean).map((f) => f.steps.length));
  $('step').max = longest; $('step').value = step;
  $('step-label').textContent = `${step} / ${longest}`;
}

async function loadReplay() {
  const index = $('replay-episode').value;
  const policies = [$('replay-policy').value, $('replay-policy-2').value];
  try {
    replay.frames = await Promise.all(policies.map((p) => p ? api(
      `/api/replay/frames?policy=${encodeURIComponent(p)}&index=${index}`) : null));
    replay.frames.forEach((frames, i) => { if (frames) buildBoard($(`replay-board-${i + 1}`), frames.rows, frames.cols); });
    replay.step = 0;
    $('replay-message').textContent = '';
    drawReplay();
  } catch (error) { showError($('replay-message'), error); }
}

function stepTo(step) {
  if (!replay.frames[0]) return;
  replay.step = Math.max(0, Math.min(Number($('step').max), step));
  drawReplay();
}

// ---- wiring ----
function showTab(name) {
  $('play').hidden = name !== 'play'; $('replay').hidden = name !== 'replay';
  $('tab-play').classList.toggle('active', name === 'play');
  $('tab-replay').classList.toggle('active', name === 'replay');
}

async function start() {
  $('tab-play').onclick = () => showTab('play');
  $('tab-replay').onclick = () => showTab('replay');
  $('new-game').onclick = () => newGame(false);
  $('take-over').onclick = () => newGame(true);
  $('results-file').onchange = (event) => event.target.files[0] && openResults(event.target.files[0]);
  $('replay-load').onclick = loadReplay;
  $('step-back').onclick = () => stepTo(replay.step - 1);
  $('step-forward').onclick = () => stepTo(replay.step + 1);
  $('step').oninput = (event) => stepTo(Number(event.target.value));
  const games = await api('/api/games');
  fillSelect($('game-select'), games.games.map((g) => [g.index, `${g.index}: ${g.map_id} (${g.rows} × ${g.cols}, budget ${g.budget})`]), false);
  $('game-select').value = String(games.next);
  if (games.replay) showIndex(games.replay);
}

start();
