// Touch flight (gcs.md §2): two on-screen sticks and the Gamepad API (standard mapping), sent
// as `{"type": "stick", roll, pitch, gaz, yaw}` over the open WebSocket at SEND_HZ while
// deflected, never one POST per event. Let go and one release (all zero) is sent; should it
// be lost, the loop hovers by itself once no stick message arrived within its timeout.
// Left stick: up/down = climb/descend (gaz), left/right = rotate (yaw). Right stick:
// up/down = forward/back (pitch, forward negative), left/right = roll.

const SEND_HZ = 20;
const DEAD_ZONE = 0.12;

const shape = (v) => (Math.abs(v) < DEAD_ZONE ? 0 : Math.max(-1, Math.min(1, v)));

function pad(el, onMove) {
  const knob = el.querySelector('.knob');
  let id = null;
  const set = (x, y) => {
    knob.style.transform = `translate(-50%, -50%) translate(${x * el.clientWidth * 0.32}px, ${y * el.clientHeight * 0.32}px)`;
    onMove(shape(x), shape(y));
  };
  const at = (ev) => {
    const r = el.getBoundingClientRect();
    const radius = r.width * 0.4;
    let x = (ev.clientX - (r.left + r.width / 2)) / radius;
    let y = (ev.clientY - (r.top + r.height / 2)) / radius;
    const len = Math.hypot(x, y);
    if (len > 1) { x /= len; y /= len; }
    set(x, y);
  };
  const release = (ev) => {
    if (ev.pointerId !== id) return;
    id = null;
    el.classList.remove('active');
    set(0, 0);
  };
  el.addEventListener('pointerdown', (ev) => {
    if (id !== null) return;
    id = ev.pointerId;
    el.setPointerCapture(id);
    el.classList.add('active');
    at(ev);
    ev.preventDefault();
  });
  el.addEventListener('pointermove', (ev) => { if (ev.pointerId === id) at(ev); });
  el.addEventListener('pointerup', release);
  el.addEventListener('pointercancel', release);
  el.addEventListener('lostpointercapture', release);
}

/** The first connected gamepad's sticks (standard mapping: axes 0/1 left, 2/3 right). */
function gamepadAxes() {
  for (const gp of navigator.getGamepads?.() || []) {
    if (gp && gp.mapping === 'standard' && gp.axes.length >= 4) return gp.axes.map(shape);
  }
  return null;
}

/** Starts the sticks; `send(msg)` puts one message on the WebSocket. */
export function wireSticks(send) {
  const touch = { lx: 0, ly: 0, rx: 0, ry: 0 };
  pad(document.getElementById('stick-left'), (x, y) => { touch.lx = x; touch.ly = y; });
  pad(document.getElementById('stick-right'), (x, y) => { touch.rx = x; touch.ry = y; });
  let moving = false;
  setInterval(() => {
    const gp = gamepadAxes() || [0, 0, 0, 0];
    const pick = (a, b) => (Math.abs(a) >= Math.abs(b) ? a : b);
    const msg = {
      type: 'stick',
      yaw: pick(touch.lx, gp[0]),
      gaz: -pick(touch.ly, gp[1]),
      roll: pick(touch.rx, gp[2]),
      pitch: pick(touch.ry, gp[3]),
    };
    const active = msg.yaw !== 0 || msg.gaz !== 0 || msg.roll !== 0 || msg.pitch !== 0;
    if (active || moving) {
      for (const k of ['yaw', 'gaz', 'roll', 'pitch']) msg[k] = Math.round(msg[k] * 100) / 100 + 0;
      send(msg);
    }
    moving = active;
  }, 1000 / SEND_HZ);
}
