// Pursuit GCS browser UI entry point: login screen, then the station screen
// with live MJPEG video, telemetry over /ws and the flight controls (gcs.md §2).

import * as api from './api.js';
import { connect, render } from './telemetry.js';
import { fillHelp, listen } from './keys.js';

const $ = (id) => document.getElementById(id);
let stopTelemetry = null;
let flightState = null;

function showLogin(message = '') {
  stopTelemetry?.();
  stopTelemetry = null;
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
  stopTelemetry = connect({
    onTelemetry: (msg) => { flightState = msg.state; render(msg); },
    onStatus: (up) => {
      $('conn').textContent = up ? 'live' : 'reconnecting…';
      $('conn').className = `conn ${up ? 'up' : 'down'}`;
    },
    onClosed: () => api.state().catch((e) => { if (e.status === 401) showLogin('Session ended, log in again.'); }),
    onError: (msg) => { $('command-status').textContent = msg.detail; },
  });
}

// The MJPEG <img> stops on a network error: retry with a fresh URL.
function startVideo() {
  const img = $('video');
  img.onerror = () => setTimeout(() => { if (!$('station').hidden) img.src = `/video.mjpeg?${Date.now()}`; }, 1000);
  img.src = `/video.mjpeg?${Date.now()}`;
}

async function runFlight(action) {
  const status = $('command-status');
  try {
    await api.flight(action);
    status.textContent = `${action} sent`;
  } catch (e) {
    if (e.status === 401) showLogin('Session ended, log in again.');
    else status.textContent = `${action} failed: ${e.message}`;
  }
}

function wireControls() {
  document.querySelectorAll('button[data-action]').forEach((b) => {
    b.addEventListener('click', () => runFlight(b.dataset.action));
  });
  const dialog = $('confirm-emergency');
  $('btn-emergency').addEventListener('click', () => dialog.showModal());
  dialog.addEventListener('close', () => { if (dialog.returnValue === 'confirm') runFlight('emergency'); });
  $('logout').addEventListener('click', async () => { await api.logout().catch(() => {}); showLogin(); });
  fillHelp($('help-keys'));
  listen({ run: runFlight, help: () => $('help').showModal(), currentState: () => flightState });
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
