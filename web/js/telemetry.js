// The /ws connection (gcs.md §1.1): telemetry and trajectory deltas in, commands out. It
// reconnects by itself with backoff and reports its status.

const MIN_BACKOFF_MS = 500;
const MAX_BACKOFF_MS = 5000;

/**
 * Opens the socket. `onTelemetry(msg)` gets each message with a "t" field, `onTrajectory(points)`
 * each `{"trajectory"}` delta (the first one after a (re)connect is the whole path, `fresh`
 * true), `onStatus(up)` the connection state, `onClosed()` runs before each reconnect (the
 * caller checks the session), `onError(msg)` gets the station's reply to a bad message.
 * Returns `{ stop(), send(obj) }`; `send` returns false while the socket is not open (the
 * message is dropped: stick and key streams are refreshed anyway).
 */
export function connect({ onTelemetry, onTrajectory, onStatus, onClosed, onError }) {
  let socket = null;
  let backoff = MIN_BACKOFF_MS;
  let stopped = false;
  let timer = null;
  let fresh = true;

  const open = () => {
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    socket = new WebSocket(`${scheme}://${location.host}/ws`);
    fresh = true;
    socket.onopen = () => { backoff = MIN_BACKOFF_MS; onStatus(true); };
    socket.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch { return; }
      if (!msg || typeof msg !== 'object') return;
      if ('t' in msg) onTelemetry(msg);
      else if (Array.isArray(msg.trajectory)) { onTrajectory?.(msg.trajectory, fresh); fresh = false; }
      else if (msg.error) onError?.(msg);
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
  return {
    stop: () => { stopped = true; clearTimeout(timer); socket?.close(); },
    send: (obj) => {
      if (socket?.readyState !== WebSocket.OPEN) return false;
      socket.send(JSON.stringify(obj));
      return true;
    },
  };
}
