// The /ws telemetry connection (gcs.md §1.1): reconnects by itself with backoff
// and reports its status; every message with a "t" field is telemetry.

const MIN_BACKOFF_MS = 500;
const MAX_BACKOFF_MS = 5000;

/**
 * Opens the telemetry socket. `onTelemetry(msg)` gets each message,
 * `onStatus(up)` the connection state, `onClosed()` runs before each reconnect
 * (the caller checks whether the session is still valid). Returns `stop()`.
 */
export function connect({ onTelemetry, onStatus, onClosed, onError }) {
  let socket = null;
  let backoff = MIN_BACKOFF_MS;
  let stopped = false;
  let timer = null;

  const open = () => {
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    socket = new WebSocket(`${scheme}://${location.host}/ws`);
    socket.onopen = () => { backoff = MIN_BACKOFF_MS; onStatus(true); };
    socket.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch { return; }
      if (msg && 't' in msg) onTelemetry(msg);
      else if (msg && msg.error) onError?.(msg);
    };
    socket.onclose = () => {
      onStatus(false);
      if (stopped) return;
      onClosed?.();
      timer = setTimeout(open, backoff);
      backoff = Math.min(backoff * 2, MAX_BACKOFF_MS);
    };
  };
  open();
  return () => { stopped = true; clearTimeout(timer); socket?.close(); };
}

const fmt = (v, digits, unit) => (v === null || v === undefined ? '–' : `${v.toFixed(digits)}${unit}`);

/** Fills the telemetry panel and alert list from one message. */
export function render(msg, doc = document) {
  const set = (id, text) => { doc.getElementById(id).textContent = text; };
  const nav = msg.navdata || {};
  const link = msg.link || {};
  set('t-state', msg.state ? msg.state.replace('_', ' ') : 'no navdata');
  set('t-alt', fmt(nav.alt_m, 2, ' m'));
  set('t-battery', fmt(msg.battery, 0, ' %'));
  set('t-heading', fmt(msg.heading_deg, 0, '°'));
  const speed = nav.vx === null || nav.vx === undefined ? null : Math.hypot(nav.vx, nav.vy || 0);
  set('t-speed', fmt(speed, 2, ' m/s'));
  set('t-mode', `${msg.mode}${msg.armed ? ' (armed)' : ''}`);
  const pos = msg.pos || {};
  set('t-pos', `${fmt(pos.x, 1, '')} N, ${fmt(pos.y, 1, '')} E m`);
  set('t-link', `navdata ${fmt(link.navdata_age_ms, 0, ' ms')}, video ${fmt(link.video_fps, 0, ' fps')}, loss ${fmt(link.loss_pct, 1, ' %')}`);
  set('t-time', fmt(msg.t, 1, ' s'));
  const list = doc.getElementById('alerts');
  list.replaceChildren(...(msg.alerts || []).map((a) => Object.assign(doc.createElement('li'), { textContent: a })));
}
