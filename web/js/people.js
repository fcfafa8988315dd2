// Pick the person (gcs.md §2, vision.md §4): every candidate of the last acquisition as a
// tappable box over the video (the server's frame-pixel boxes scaled to the displayed
// image) and as a button in the list. Both are keyed by candidate id and updated in place,
// so a tap is never lost to a rebuild; a candidate stays tappable (greyed) for KEEP_MS after
// it was last reported.

import * as api from './api.js';
import { human, toast } from './toast.js';

const KEEP_MS = 2500;
/** Smallest tap target, CSS px (WCAG 2.5.5). */
const MIN_TAP = 44;

const people = new Map(); // id → { c, seen, onVideo, inList }

/** Where the frame is drawn inside the <img> box (object-fit: contain). */
function contentRect(img, frame) {
  const w = img.clientWidth;
  const h = img.clientHeight;
  const scale = Math.min(w / frame[0], h / frame[1]);
  return { x: img.offsetLeft + (w - frame[0] * scale) / 2, y: img.offsetTop + (h - frame[1] * scale) / 2, scale };
}

async function pick(id) {
  try {
    await api.select(id);
    toast(`Tracking person #${id}.`, 'ok');
  } catch (e) {
    if (e.status === 404) toast(`Person #${id} is no longer in view: wait for them to show again.`, 'error');
    else toast(`Could not track #${id}: ${human(e)}`, 'error');
  }
}

function create(id) {
  const onVideo = document.createElement('button');
  onVideo.className = 'person';
  onVideo.dataset.candidate = id;
  onVideo.addEventListener('click', () => pick(id));
  document.getElementById('boxes').append(onVideo);
  const inList = document.createElement('button');
  inList.dataset.candidate = id;
  inList.addEventListener('click', () => pick(id));
  const li = document.createElement('li');
  li.append(inList);
  document.getElementById('candidates').append(li);
  return { onVideo, inList, li };
}

function place(el, box, r) {
  let [x, y, w, h] = box.map((v) => v * r.scale);
  if (w < MIN_TAP) { x -= (MIN_TAP - w) / 2; w = MIN_TAP; }
  if (h < MIN_TAP) { y -= (MIN_TAP - h) / 2; h = MIN_TAP; }
  Object.assign(el.style, { left: `${r.x + x}px`, top: `${r.y + y}px`, width: `${w}px`, height: `${h}px` });
}

/** Updates the boxes and the list from one telemetry message. */
export function renderPeople(msg, frame, now = performance.now()) {
  for (const c of msg.candidates || []) {
    const p = people.get(c.id) || { ...create(c.id) };
    p.c = c;
    p.seen = now;
    people.set(c.id, p);
  }
  const img = document.getElementById('video');
  const r = contentRect(img, frame);
  for (const [id, p] of people) {
    const age = now - p.seen;
    if (age > KEEP_MS) {
      p.onVideo.remove();
      p.li.remove();
      people.delete(id);
      continue;
    }
    const stale = age > 0;
    const label = `#${id} ${p.c.score.toFixed(2)}${p.c.passes ? ' ✓' : ''}`;
    for (const el of [p.onVideo, p.inList]) {
      el.classList.toggle('stale', stale);
      el.classList.toggle('passes', p.c.passes);
      if (el.textContent !== label) el.textContent = label;
    }
    p.onVideo.setAttribute('aria-label', `track person ${id}, score ${p.c.score.toFixed(2)}${stale ? ', not seen now' : ''}`);
    place(p.onVideo, p.c.box, r);
  }
}

/** Forgets every candidate (logout). */
export function clearPeople() {
  for (const p of people.values()) { p.onVideo.remove(); p.li.remove(); }
  people.clear();
}
