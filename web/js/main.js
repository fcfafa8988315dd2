// Pursuit GCS browser UI entry point: login screen, then the station screen with live
// MJPEG video, telemetry over /ws, flight controls, keys, autopilot, text commands, the
// target panel and the trajectory map (gcs.md §2).

import * as api from './api.js';
import { connect, render } from './telemetry.js';
import { fillHelp, listen } from './keys.js';
import { renderCandidates, wireTarget } from './target.js';

const $ = (id) => document.getElementById(id);
/** Map side in metres (drone.md §4.3 default, `pursuit.flight.map.size_m`). */
const MAP_SIZE_M = 10;
let stopTelemetry = null;
let mapTimer = null;

const status = (text) => { $('command-status').textContent = text; };

function showLogin(message = '') {
  stopTelemetry?.();
  stopTelemetry = null;
  clearInterval(mapTimer);
  $('video').removeAttribute('src');
  $('station').hidden = true;
  $('login').hidden = false;
  $('login-error').textContent = message;
  $('token').focus();
}

function showStation() {
  $('login').hidden = true;
  $('station').hidden = false;
  startVideo();
  refreshMap();
  mapTimer = setInterval(refreshMap, 1000);
  stopTelemetry = connect({
    onTelemetry: (msg) => { render(msg); renderCandidates(msg, status); },
    onStatus: (up) => {
      $('conn').textContent = up ? 'live' : 'reconnecting…';
      $('conn').className = `conn ${up ? 'up' : 'down'}`;
    },
    onClosed: () => api.state().catch((e) => { if (e.status === 401) showLogin('Session ended, log in again.'); }),
    onError: (msg) => status(msg.detail),
  });
}

// The MJPEG <img> stops on a network error: retry with a fresh URL.
function startVideo() {
  const img = $('video');
  img.onerror = () => setTimeout(() => { if (!$('station').hidden) img.src = `/video.mjpeg?${Date.now()}`; }, 1000);
  img.src = `/video.mjpeg?${Date.now()}`;
}

function refreshMap() {
  const img = $('map');
  img.src = `/api/map.png?size=${img.width || 250}&t=${Date.now()}`;
}

/** Runs one API call; a 401 returns to the login screen, other errors are shown. */
async function run(what, call) {
  try {
    await call();
    status(`${what} sent`);
  } catch (e) {
    if (e.status === 401) showLogin('Session ended, log in again.');
    else status(`${what} failed: ${e.message}`);
  }
}

// A click on the map: pixel → map metres (north up, the map centre in the image centre).
function mapClick(ev) {
  const r = ev.currentTarget.getBoundingClientRect();
  const scale = r.width / MAP_SIZE_M;
  const x = (r.height / 2 - (ev.clientY - r.top)) / scale;
  const y = (ev.clientX - r.left - r.width / 2) / scale;
  run(`go to ${x.toFixed(1)}, ${y.toFixed(1)} m`, () => api.goto(x, y));
}

function wireControls() {
  document.querySelectorAll('button[data-action]').forEach((b) => {
    b.addEventListener('click', () => run(b.dataset.action, () => api.flight(b.dataset.action)));
  });
  const dialog = $('confirm-emergency');
  $('btn-emergency').addEventListener('click', () => dialog.showModal());
  dialog.addEventListener('close', () => {
    if (dialog.returnValue === 'confirm') run('emergency', () => api.flight('emergency'));
  });
  $('ap-arm').addEventListener('click', () => run('arm', () => api.autopilot(true, $('ap-mode').value)));
  $('ap-disarm').addEventListener('click', () => run('disarm', () => api.autopilot(false)));
  $('text-command').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const text = $('command-text').value;
    run(text, () => api.command(text)).then(() => { $('command-text').value = ''; });
  });
  $('map').addEventListener('click', mapClick);
  wireTarget(status);
  $('logout').addEventListener('click', async () => { await api.logout().catch(() => {}); showLogin(); });
  fillHelp($('help-keys'));
  listen({ send: (k, down) => run(`key ${k}`, () => api.key(k, down)), help: () => $('help').showModal() });
  $('login-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    $('login-button').disabled = true;
    try {
      await api.login($('token').value);
      $('token').value = '';
      showStation();
    } catch (e) {
      $('login-error').textContent = e.status === 401 ? 'Wrong token.' : `Login failed: ${e.message}`;
    } finally {
      $('login-button').disabled = false;
    }
  });
}

wireControls();
api.state().then(showStation, () => showLogin());
