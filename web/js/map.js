// The trajectory map on a canvas (gcs.md §2, drone.md §4.3), live from the WebSocket:
// north up, path green, drone red with its heading and the camera's field of view, target
// white filled, waypoints magenta circles of their radius, plus scale bar, north arrow and
// legend. Pinch / scroll to zoom, drag to pan. Tap twice on the same spot to send the drone
// there (the first tap only marks it). In route mode a tap adds a waypoint, a drag moves one,
// a tap on one selects it for Delete; Send puts the route (`PUT /api/waypoints`).

import * as api from './api.js';
import { human, toast } from './toast.js';

const TAP_SLOP_PX = 10;
const HIT_PX = 22;
const CONFIRM_MS = 6000;
const COLOURS = { path: '#3fdc5a', drone: '#ff4040', fov: '#ffd75e', target: '#ffffff', wp: '#ff5cf0', grid: '#39414b', fence: '#8a949e', text: '#f0f3f6', pending: '#ffffff' };

export function createMap(canvas, cfg) {
  const size = cfg.map.size_m;
  const view = { cx: 0, cy: 0, ppm: 0 };
  let path = [];
  let last = null;
  let editing = false;
  let draft = [];
  let selected = -1;
  let pending = null; // { x, y, at }
  const pointers = new Map();
  let gesture = null;

  const dpr = () => window.devicePixelRatio || 1;
  const fit = () => { view.cx = 0; view.cy = 0; view.ppm = Math.min(canvas.clientWidth, canvas.clientHeight) / (size * 1.1); };
  const toScreen = (x, y) => [canvas.clientWidth / 2 + (y - view.cy) * view.ppm, canvas.clientHeight / 2 - (x - view.cx) * view.ppm];
  const toMap = (sx, sy) => ({ x: view.cx - (sy - canvas.clientHeight / 2) / view.ppm, y: view.cy + (sx - canvas.clientWidth / 2) / view.ppm });
  const route = () => (editing ? draft : last?.waypoints || []);
  const local = (ev) => { const r = canvas.getBoundingClientRect(); return [ev.clientX - r.left, ev.clientY - r.top]; };

  function circle(g, x, y, r, colour, fill) {
    g.beginPath();
    g.arc(x, y, r, 0, 2 * Math.PI);
    if (fill) { g.fillStyle = colour; g.fill(); } else { g.strokeStyle = colour; g.stroke(); }
  }

  function niceStep(metres) {
    const p = 10 ** Math.floor(Math.log10(metres));
    return [1, 2, 5, 10].map((m) => m * p).find((s) => s >= metres) || p * 10;
  }

  function drawGrid(g, w, h) {
    const step = niceStep(40 / view.ppm);
    const a = toMap(0, h);
    const b = toMap(w, 0);
    g.strokeStyle = COLOURS.grid;
    g.lineWidth = 1;
    g.beginPath();
    for (let x = Math.ceil(a.x / step) * step; x <= b.x; x += step) { const [, sy] = toScreen(x, 0); g.moveTo(0, sy); g.lineTo(w, sy); }
    for (let y = Math.ceil(a.y / step) * step; y <= b.y; y += step) { const [sx] = toScreen(0, y); g.moveTo(sx, 0); g.lineTo(sx, h); }
    g.stroke();
    const [fx, fy] = toScreen(size / 2, -size / 2);
    g.strokeStyle = COLOURS.fence;
    g.setLineDash([6, 4]);
    g.strokeRect(fx, fy, size * view.ppm, size * view.ppm);
    g.setLineDash([]);
  }

  function drawRoute(g) {
    const wps = route();
    if (!wps.length) return;
    g.strokeStyle = COLOURS.wp;
    g.lineWidth = 2;
    g.beginPath();
    wps.forEach((w, i) => { const [sx, sy] = toScreen(w.x, w.y); if (i) g.lineTo(sx, sy); else g.moveTo(sx, sy); });
    g.closePath();
    g.setLineDash([4, 4]);
    g.stroke();
    g.setLineDash([]);
    wps.forEach((w, i) => {
      const [sx, sy] = toScreen(w.x, w.y);
      g.lineWidth = i === selected && editing ? 4 : 2;
      circle(g, sx, sy, Math.max(4, w.r * view.ppm), COLOURS.wp, false);
      g.fillStyle = COLOURS.wp;
      g.font = 'bold 13px system-ui';
      g.fillText(String(i + 1), sx + 6, sy - 6);
    });
  }

  function drawDrone(g) {
    if (!last) return;
    const { x, y } = last.pos;
    const [sx, sy] = toScreen(x, y);
    const psi = ((last.heading_deg ?? 0) * Math.PI) / 180;
    const ray = (angle, len) => { const [ex, ey] = toScreen(x + len * Math.cos(angle), y + len * Math.sin(angle)); g.beginPath(); g.moveTo(sx, sy); g.lineTo(ex, ey); g.stroke(); };
    const half = ((cfg.map.fov_deg || 90) * Math.PI) / 360;
    g.strokeStyle = COLOURS.fov;
    g.lineWidth = 1.5;
    ray(psi - half, cfg.map.fov_line_m);
    ray(psi + half, cfg.map.fov_line_m);
    g.strokeStyle = COLOURS.drone;
    g.lineWidth = 3;
    ray(psi, Math.max(0.6, 18 / view.ppm));
    circle(g, sx, sy, 7, COLOURS.drone, true);
    const t = last.target?.map;
    if (t) { g.lineWidth = 2; circle(g, ...toScreen(t[0], t[1]), 7, COLOURS.target, true); }
  }

  function drawPath(g) {
    if (path.length < 2) return;
    g.strokeStyle = COLOURS.path;
    g.lineWidth = 2;
    g.beginPath();
    path.forEach(([x, y], i) => { const [sx, sy] = toScreen(x, y); if (i) g.lineTo(sx, sy); else g.moveTo(sx, sy); });
    g.stroke();
  }

  function drawFurniture(g, w, h) {
    // Scale bar (bottom left).
    const metres = niceStep(80 / view.ppm);
    const px = metres * view.ppm;
    g.fillStyle = 'rgba(0,0,0,0.6)';
    g.fillRect(6, h - 30, px + 60, 24);
    g.strokeStyle = COLOURS.text;
    g.lineWidth = 3;
    g.beginPath(); g.moveTo(12, h - 12); g.lineTo(12 + px, h - 12); g.stroke();
    g.fillStyle = COLOURS.text;
    g.font = '13px system-ui';
    g.fillText(`${metres} m`, 18 + px, h - 12);
    // North arrow (top right).
    g.beginPath(); g.moveTo(w - 22, 10); g.lineTo(w - 30, 32); g.lineTo(w - 14, 32); g.closePath(); g.fill();
    g.font = 'bold 13px system-ui';
    g.fillText('N', w - 26, 46);
    // Legend (top left).
    const items = [['drone', COLOURS.drone], ['path', COLOURS.path], ['target', COLOURS.target], ['route', COLOURS.wp]];
    g.fillStyle = 'rgba(0,0,0,0.6)';
    g.fillRect(4, 4, 70, items.length * 16 + 6);
    items.forEach(([label, colour], i) => {
      g.fillStyle = colour; g.fillRect(10, 10 + i * 16, 10, 10);
      g.fillStyle = COLOURS.text; g.font = '12px system-ui'; g.fillText(label, 26, 19 + i * 16);
    });
  }

  function draw() {
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    if (!w || !h) return;
    if (!view.ppm) fit();
    const ratio = dpr();
    if (canvas.width !== Math.round(w * ratio) || canvas.height !== Math.round(h * ratio)) {
      canvas.width = Math.round(w * ratio);
      canvas.height = Math.round(h * ratio);
    }
    const g = canvas.getContext('2d');
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    g.fillStyle = '#1b1f24';
    g.fillRect(0, 0, w, h);
    drawGrid(g, w, h);
    drawPath(g);
    drawRoute(g);
    drawDrone(g);
    if (pending && performance.now() - pending.at < CONFIRM_MS) {
      const [sx, sy] = toScreen(pending.x, pending.y);
      g.lineWidth = 3;
      circle(g, sx, sy, 12, COLOURS.pending, false);
      g.fillStyle = COLOURS.text;
      g.font = 'bold 13px system-ui';
      g.fillText('tap again to go', Math.min(sx + 14, w - 100), sy + 4);
    } else {
      pending = null;
    }
    drawFurniture(g, w, h);
  }

  const hint = (text) => { document.getElementById('map-hint').textContent = text; };

  function hitWaypoint(sx, sy) {
    return draft.findIndex((w) => { const [px, py] = toScreen(w.x, w.y); return Math.hypot(px - sx, py - sy) < Math.max(HIT_PX, w.r * view.ppm); });
  }

  async function tap(sx, sy) {
    const p = toMap(sx, sy);
    if (editing) {
      const hit = hitWaypoint(sx, sy);
      if (hit >= 0) { selected = hit === selected ? -1 : hit; }
      else { draft.push({ x: round(p.x), y: round(p.y), r: Number(document.getElementById('wp-radius').value) || cfg.map.arrival_radius_m }); selected = draft.length - 1; }
      showEditing();
      return;
    }
    if (pending && Math.hypot(...toScreen(pending.x, pending.y).map((v, i) => v - [sx, sy][i])) < HIT_PX * 1.5) {
      const { x, y } = pending;
      pending = null;
      try {
        await api.goto(x, y);
        toast(`Flying to ${x.toFixed(1)} m N, ${y.toFixed(1)} m E.`, 'ok');
      } catch (e) {
        toast(`Go-to refused: ${human(e)}`, 'error');
      }
      return;
    }
    pending = { x: round(p.x), y: round(p.y), at: performance.now() };
    hint('Tap the marked point again to send the drone there.');
  }

  const round = (v) => Math.round(v * 100) / 100;

  function zoomAt(sx, sy, factor) {
    const before = toMap(sx, sy);
    view.ppm = Math.max(4, Math.min(400, view.ppm * factor));
    const after = toMap(sx, sy);
    view.cx += before.x - after.x;
    view.cy += before.y - after.y;
  }

  canvas.addEventListener('pointerdown', (ev) => {
    canvas.setPointerCapture(ev.pointerId);
    const [sx, sy] = local(ev);
    pointers.set(ev.pointerId, { sx, sy });
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      gesture = { kind: 'pinch', dist: Math.hypot(a.sx - b.sx, a.sy - b.sy) };
    } else if (pointers.size === 1) {
      const wp = editing ? hitWaypoint(sx, sy) : -1;
      gesture = { kind: wp >= 0 ? 'drag' : 'pan', wp, start: [sx, sy], last: [sx, sy], moved: false };
    }
  });
  canvas.addEventListener('pointermove', (ev) => {
    if (!pointers.has(ev.pointerId) || !gesture) return;
    const [sx, sy] = local(ev);
    pointers.set(ev.pointerId, { sx, sy });
    if (gesture.kind === 'pinch' && pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const dist = Math.hypot(a.sx - b.sx, a.sy - b.sy);
      if (gesture.dist > 0) zoomAt((a.sx + b.sx) / 2, (a.sy + b.sy) / 2, dist / gesture.dist);
      gesture.dist = dist;
      return;
    }
    if (Math.hypot(sx - gesture.start[0], sy - gesture.start[1]) > TAP_SLOP_PX) gesture.moved = true;
    if (!gesture.moved) return;
    if (gesture.kind === 'drag') {
      const p = toMap(sx, sy);
      draft[gesture.wp] = { ...draft[gesture.wp], x: round(p.x), y: round(p.y) };
      selected = gesture.wp;
    } else if (gesture.kind === 'pan') {
      view.cy -= (sx - gesture.last[0]) / view.ppm;
      view.cx += (sy - gesture.last[1]) / view.ppm;
    }
    gesture.last = [sx, sy];
  });
  const end = (ev) => {
    if (!pointers.has(ev.pointerId)) return;
    pointers.delete(ev.pointerId);
    if (gesture && gesture.kind !== 'pinch' && !gesture.moved && ev.type === 'pointerup') tap(...gesture.start);
    if (gesture?.kind === 'drag' && gesture.moved) showEditing();
    gesture = pointers.size ? { kind: 'none' } : null;
  };
  canvas.addEventListener('pointerup', end);
  canvas.addEventListener('pointercancel', end);
  canvas.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    const [sx, sy] = local(ev);
    zoomAt(sx, sy, ev.deltaY < 0 ? 1.15 : 1 / 1.15);
  }, { passive: false });

  const $ = (id) => document.getElementById(id);
  function showEditing() {
    $('map-mode').setAttribute('aria-pressed', String(editing));
    $('map-mode').textContent = editing ? 'Done editing' : 'Edit route';
    $('wp-send').hidden = !editing;
    $('wp-clear').hidden = !editing;
    document.querySelectorAll('.wp-edit').forEach((el) => { el.hidden = !editing; });
    $('wp-clear').textContent = selected >= 0 ? `Delete point ${selected + 1}` : 'Clear route';
    if (editing) hint(`${draft.length} waypoint(s): tap to add, drag to move, tap one to select it. Send when done.`);
    else hint('Tap twice to send the drone to a point.');
  }
  $('map-mode').addEventListener('click', () => {
    editing = !editing;
    if (editing) draft = (last?.waypoints || []).map((w) => ({ ...w }));
    selected = -1;
    pending = null;
    showEditing();
  });
  $('wp-clear').addEventListener('click', () => {
    if (selected >= 0) draft.splice(selected, 1);
    else draft = [];
    selected = -1;
    showEditing();
  });
  $('wp-send').addEventListener('click', async () => {
    try {
      await api.waypoints(draft);
      toast(`Route of ${draft.length} waypoint(s) sent.`, 'ok');
      editing = false;
      selected = -1;
      showEditing();
    } catch (e) {
      toast(`Route refused: ${human(e)}`, 'error');
    }
  });
  $('map-fit').addEventListener('click', () => { fit(); });
  document.addEventListener('keydown', (ev) => {
    if (editing && selected >= 0 && (ev.key === 'Delete' || ev.key === 'Backspace') && !(ev.target instanceof HTMLInputElement)) {
      draft.splice(selected, 1);
      selected = -1;
      showEditing();
    }
  });

  let frame = 0;
  const loop = () => { draw(); frame = requestAnimationFrame(loop); };
  frame = requestAnimationFrame(loop);

  return {
    telemetry: (msg) => { last = msg; },
    trajectory: (points, fresh) => { path = fresh ? points.slice() : path.concat(points); },
    /** Map metres → client px (tests and the docs' gestures). */
    project: (x, y) => { const r = canvas.getBoundingClientRect(); const [sx, sy] = toScreen(x, y); return [r.left + sx, r.top + sy]; },
    stop: () => cancelAnimationFrame(frame),
  };
}
