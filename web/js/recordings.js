// The recordings page (gcs.md §4): the list from GET /api/recordings, a <video> playing a
// recording's annotated video with its trajectory (trajectory.csv) drawn on a canvas in step
// with the video (seeking moves both), download links and delete. Self-contained: it shares
// no module with the main page. The session cookie of the station's login is used.

const $ = (id) => document.getElementById(id);
const status = (text) => { $('rec-status').textContent = text; };

async function call(method, path) {
  const init = { method, credentials: 'same-origin', headers: {} };
  if (method !== 'GET') {
    // Bodiless actions send {} as JSON (the station's CSRF rule, gcs.md §5).
    init.headers['Content-Type'] = 'application/json';
    init.body = '{}';
  }
  const resp = await fetch(path, init);
  if (resp.status === 401) throw new Error('not logged in: log in on the station page first');
  if (!resp.ok) {
    const body = await resp.json().catch(() => null);
    throw new Error(body?.detail || `HTTP ${resp.status}`);
  }
  return resp;
}

const fmtBytes = (n) => n > 1e6 ? `${(n / 1e6).toFixed(1)} MB` : `${Math.ceil(n / 1e3)} kB`;
const fmtTime = (ms) => new Date(ms).toISOString().replace('T', ' ').slice(0, 19);

/** The trajectory rows: t, x, y and the tracked box presence. */
export function parseCsv(text) {
  const [head, ...lines] = text.trim().split('\n');
  const cols = head.split(',');
  const at = (name) => cols.indexOf(name);
  const [it, ix, iy] = [at('t'), at('x'), at('y')];
  return lines
    .map((l) => l.split(','))
    .map((c) => ({ t: Number(c[it]), x: Number(c[ix]), y: Number(c[iy]) }))
    .filter((r) => Number.isFinite(r.t) && Number.isFinite(r.x) && Number.isFinite(r.y));
}

/** Index of the last row at or before time t (rows sorted by t). */
export function rowAt(rows, t) {
  let lo = 0, hi = rows.length - 1;
  if (hi < 0 || t < rows[0].t) return -1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (rows[mid].t <= t) lo = mid; else hi = mid - 1;
  }
  return lo;
}

class Track {
  constructor(canvas) {
    this.canvas = canvas;
    this.rows = [];
  }

  load(rows) {
    this.rows = rows;
    const xs = rows.map((r) => r.x), ys = rows.map((r) => r.y);
    const span = Math.max(1, ...xs.map(Math.abs), ...ys.map(Math.abs)) * 1.1;
    this.scale = (this.canvas.width / 2) / span;
    this.draw(-1);
  }

  /** Map: north up (x), east right (y), origin at the take-off point. */
  point(r) {
    const c = this.canvas.width / 2;
    return [c + r.y * this.scale, c - r.x * this.scale];
  }

  draw(index) {
    const ctx = this.canvas.getContext('2d');
    ctx.clearRect(0, 0, this.canvas.width, this.canvas.height);
    ctx.strokeStyle = '#8888';
    ctx.beginPath();
    this.rows.forEach((r, i) => { const [u, v] = this.point(r); i ? ctx.lineTo(u, v) : ctx.moveTo(u, v); });
    ctx.stroke();
    if (index < 0) return;
    ctx.strokeStyle = '#1e90ff';
    ctx.lineWidth = 2;
    ctx.beginPath();
    this.rows.slice(0, index + 1).forEach((r, i) => { const [u, v] = this.point(r); i ? ctx.lineTo(u, v) : ctx.moveTo(u, v); });
    ctx.stroke();
    ctx.lineWidth = 1;
    const [u, v] = this.point(this.rows[index]);
    ctx.fillStyle = '#e33';
    ctx.beginPath();
    ctx.arc(u, v, 5, 0, 2 * Math.PI);
    ctx.fill();
  }
}

const track = new Track($('rec-track'));

function sync() {
  const video = $('rec-video');
  const i = rowAt(track.rows, video.currentTime);
  track.draw(i);
  const row = track.rows[i];
  $('rec-time').textContent = row
    ? `t ${video.currentTime.toFixed(2)} s — x ${row.x.toFixed(2)} m, y ${row.y.toFixed(2)} m`
    : `t ${video.currentTime.toFixed(2)} s`;
  document.body.dataset.trackIndex = String(i);
}

function follow() {
  sync();
  if (!$('rec-video').paused) requestAnimationFrame(follow);
}

async function open(m) {
  const base = `/api/recordings/${encodeURIComponent(m.id)}`;
  const names = m.files.map((f) => f.name);
  $('rec-player').hidden = false;
  $('rec-title').textContent = m.id;
  const video = $('rec-video');
  const file = names.includes('video.mp4') ? 'video.mp4' : names.includes('video_raw.mp4') ? 'video_raw.mp4' : null;
  video.src = file ? `${base}/${file}` : '';
  track.load([]);
  if (names.includes('trajectory.csv')) {
    const text = await (await call('GET', `${base}/trajectory.csv`)).text();
    track.load(parseCsv(text));
  }
  sync();
}

function cell(text) {
  const td = document.createElement('td');
  td.textContent = text;
  return td;
}

function row(m, running) {
  const tr = document.createElement('tr');
  tr.dataset.id = m.id;
  const size = m.files.reduce((s, f) => s + f.bytes, 0);
  tr.append(cell(m.id), cell(fmtTime(m.started_unix_ms)), cell(`${m.duration_s.toFixed(1)} s`),
    cell(String(m.ticks)), cell(fmtBytes(size)));
  const files = document.createElement('td');
  for (const f of m.files) {
    const a = document.createElement('a');
    a.href = `/api/recordings/${encodeURIComponent(m.id)}/${encodeURIComponent(f.name)}`;
    a.download = `${m.id}-${f.name}`;
    a.textContent = f.name;
    files.append(a, ' ');
  }
  tr.append(files);
  const actions = document.createElement('td');
  const play = document.createElement('button');
  play.textContent = 'Play';
  play.className = 'play';
  play.addEventListener('click', () => open(m).catch((e) => status(e.message)));
  const del = document.createElement('button');
  del.textContent = running ? 'Recording…' : 'Delete';
  del.disabled = running;
  del.addEventListener('click', async () => {
    try {
      await call('DELETE', `/api/recordings/${encodeURIComponent(m.id)}`);
      await refresh();
    } catch (e) { status(e.message); }
  });
  actions.append(play, ' ', del);
  tr.append(actions);
  return tr;
}

async function refresh() {
  const list = await (await call('GET', '/api/recordings')).json();
  const body = $('rec-list').querySelector('tbody');
  body.replaceChildren(...list.recordings.slice().reverse().map((m) => row(m, m.id === list.running)));
  status(list.recordings.length ? `${list.recordings.length} recording(s)` : 'No recordings yet: press V or B on the station page.');
}

const video = $('rec-video');
video.addEventListener('play', follow);
video.addEventListener('seeked', sync);
video.addEventListener('timeupdate', sync);
video.addEventListener('loadedmetadata', sync);

refresh().catch((e) => status(e.message));
