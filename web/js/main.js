// Pursuit GCS browser UI entry point (gcs.md §2): login screen, then the station screen with
// live MJPEG video under an instrument strip, tap-to-track, touch sticks and gamepad, the
// canvas map with go-to and the route editor, the target panel, controls and keys. What the
// server knows (key table, map size, tier colours) comes from `GET /api/ui-config`.

import * as api from './api.js';
import { connect } from './telemetry.js';
import { fillHelp, listen } from './keys.js';
import { renderDetails, renderStrip } from './strip.js';
import { clearPeople, renderPeople } from './people.js';
import { renderMail, restoreTarget, wireTarget } from './target.js';
import { wireSticks } from './sticks.js';
import { createMap } from './map.js';
import { alertList, human, toast } from './toast.js';
import { wireCommandBox } from './command.js';

const $ = (id) => document.getElementById(id);
const ACTIONS = { takeoff: 'Take-off', land: 'Landing', hover: 'Hover', land_now: 'Land now', emergency: 'Motor cut' };
let session = null; // { socket, map } while the station screen is up
let cfg = null;
let last = null;
let camera = 'front';
let shownMode = null;
/** Load-time marks (first video frame, first telemetry, ms since navigation) that the browser
 * tests print; `window.pursuitLast` (the latest telemetry) and `window.pursuitMap` (its
 * `project(x, y)`) let them aim at map points. */
const marks = { video: null, telemetry: null };
window.pursuitMarks = marks;

function showLogin(message = '') {
  session?.socket.stop();
  session?.map.stop();
  session = null;
  clearPeople();
  $('video').removeAttribute('src');
  $('station').hidden = true;
  $('login').hidden = false;
  $('login-error').textContent = message;
  $('token').focus();
}

/** Runs one API call with a toast for its outcome; a 401 returns to the login screen. */
async function run(what, call, ok = `${what} sent.`) {
  try {
    await call();
    toast(ok, 'ok');
    return true;
  } catch (e) {
    if (e.status === 401) showLogin('Session ended, log in again.');
    else toast(`${what} failed: ${human(e)}`, 'error');
    return false;
  }
}

function onTelemetry(msg) {
  if (marks.telemetry === null) marks.telemetry = performance.now();
  last = msg;
  window.pursuitLast = msg;
  renderStrip(msg, cfg.tiers);
  renderDetails(msg);
  renderPeople(msg, cfg.frame);
  renderMail(msg.mail);
  session.alerts(msg.alerts || []);
  session.map.telemetry(msg);
  const arm = $('ap-arm');
  arm.setAttribute('aria-pressed', String(msg.armed));
  arm.textContent = msg.armed ? 'Disarm' : 'Arm';
  // Follow the station's mode only when it changes there (G key, email), so a choice the
  // user is about to arm with is not overwritten by the next message.
  if (msg.autopilot_mode !== shownMode) { shownMode = msg.autopilot_mode; $('ap-mode').value = shownMode; }
  const rec = msg.recording || {};
  $('rec-video').setAttribute('aria-pressed', String(!!rec.video));
  $('rec-traj').setAttribute('aria-pressed', String(!!rec.trajectory));
  const flying = ['taking_off', 'hovering', 'flying'].includes(msg.state);
  $('btn-takeoff').disabled = flying;
}

async function showStation() {
  $('login').hidden = true;
  $('station').hidden = false;
  if (!cfg) {
    cfg = await api.uiConfig();
    fillHelp($('help-keys'), cfg.keys);
    listen(cfg.keys, { send: sendKey, help: () => $('help').showModal() });
  }
  startVideo();
  const map = createMap($('map'), cfg);
  const socket = connect({
    onTelemetry: (msg) => onTelemetry(msg),
    onTrajectory: (points, fresh) => map.trajectory(points, fresh),
    onStatus: (up) => {
      $('conn').textContent = up ? 'live' : 'reconnecting…';
      $('conn').className = `conn ${up ? 'up' : 'down'}`;
    },
    onClosed: () => api.state().catch((e) => { if (e.status === 401) showLogin('Session ended, log in again.'); }),
    onError: (msg) => toast(human({ message: msg.detail }), 'error'),
  });
  session = { socket, map, alerts: alertList($('alerts')) };
  window.pursuitMap = map;
  restoreTarget();
}

// The MJPEG <img> stops on a network error: retry with a fresh URL.
function startVideo() {
  const img = $('video');
  img.onload = () => { if (marks.video === null) marks.video = performance.now(); };
  img.onerror = () => setTimeout(() => { if (!$('station').hidden) img.src = `/video.mjpeg?${Date.now()}`; }, 1000);
  img.src = `/video.mjpeg?${Date.now()}`;
}

/** Sends over the open WebSocket, else as a POST (keys only). */
function sendKey(k, down) {
  if (session?.socket.send({ type: 'key', key: k, down })) {
    if (k === 'X' && down) camera = camera === 'front' ? 'bottom' : 'front';
    $('cam-switch').textContent = `Camera: ${camera}`;
    return;
  }
  api.key(k, down).catch((e) => toast(`Key ${k} failed: ${human(e)}`, 'error'));
}

function wireFlight() {
  document.querySelectorAll('button[data-action]').forEach((b) => {
    const a = b.dataset.action;
    b.addEventListener('click', () => run(ACTIONS[a], () => api.flight(a)));
  });
  const dialog = $('confirm-emergency');
  $('btn-emergency').addEventListener('click', () => dialog.showModal());
  dialog.addEventListener('close', () => {
    if (dialog.returnValue === 'confirm') run(ACTIONS.emergency, () => api.flight('emergency'));
  });
}

function wireControls() {
  $('ap-arm').addEventListener('click', () => {
    const armed = last?.armed;
    run(armed ? 'Disarm' : 'Arm', () => api.autopilot(!armed, armed ? undefined : $('ap-mode').value),
      armed ? 'Autopilot disarmed.' : `Autopilot armed in ${$('ap-mode').value}.`);
  });
  $('ap-mode').addEventListener('change', () => {
    if (last?.armed) run('Mode change', () => api.autopilot(true, $('ap-mode').value), `Autopilot now ${$('ap-mode').value}.`);
  });
  $('cam-switch').addEventListener('click', () => {
    const next = camera === 'front' ? 'bottom' : 'front';
    if (!session?.socket.send({ type: 'camera', camera: next })) { toast('Not connected: camera not switched.', 'error'); return; }
    camera = next;
    $('cam-switch').textContent = `Camera: ${camera}`;
    toast(`Switching to the ${camera} camera.`, 'ok');
  });
  const rec = (what, text) => () => {
    const on = $(what).getAttribute('aria-pressed') === 'true';
    run('Recording', () => api.command(text), on ? 'Recording stopping.' : 'Recording starting.');
  };
  $('rec-video').addEventListener('click', rec('rec-video', 'ACTD RECV'));
  $('rec-traj').addEventListener('click', rec('rec-traj', 'ACTD RECB'));
  wireCommandBox((text) => api.command(text), () => showLogin('Session ended, log in again.'));
  wireTarget();
  wireSticks((msg) => session?.socket.send(msg));
  $('logout').addEventListener('click', async () => { await api.logout().catch(() => {}); $('menu').open = false; showLogin(); });
  $('help-open').addEventListener('click', () => $('help').showModal());
  $('theme-toggle').addEventListener('click', () => {
    const dark = document.documentElement.dataset.theme
      ? document.documentElement.dataset.theme === 'dark'
      : matchMedia('(prefers-color-scheme: dark)').matches;
    document.documentElement.dataset.theme = dark ? 'light' : 'dark';
    localStorage.setItem('pursuit-theme', document.documentElement.dataset.theme);
  });
  const saved = localStorage.getItem('pursuit-theme');
  if (saved === 'light' || saved === 'dark') document.documentElement.dataset.theme = saved;
}

function wireLogin() {
  $('login-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    $('login-button').disabled = true;
    try {
      await api.login($('token').value);
      $('token').value = '';
      await showStation();
    } catch (e) {
      $('login-error').textContent = e.status === 401 ? 'Wrong token.' : `Login failed: ${human(e)}`;
    } finally {
      $('login-button').disabled = false;
    }
  });
}

wireFlight();
wireControls();
wireLogin();
api.state().then(() => showStation(), () => showLogin());
