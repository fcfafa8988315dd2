// Target panel (gcs.md §2): upload or take a photo, then show the photo with GHD's part
// boxes drawn, the template, the confidence and where the target came from. Restored from
// `GET /api/target` on load, so a reload shows what the station holds.

import * as api from './api.js';
import { human, toast } from './toast.js';

const $ = (id) => document.getElementById(id);
/** Part → colour and label, drawn on the photo and in the legend. */
const PARTS = [
  ['person', '#ffffff', 'person'], ['head', '#ff4d4d', 'head'], ['shoulders', '#ffb000', 'shoulders'],
  ['upper_body', '#2fd05a', 'upper body'], ['lower_body', '#3aa0ff', 'lower body'], ['face', '#ff5cf0', 'face'],
];
const SOURCES = { upload: 'Uploaded photo', email: 'Photo by email', tap: 'Tapped in the video' };

function drawPhoto(info) {
  const canvas = $('target-photo');
  const img = new Image();
  img.onload = () => {
    canvas.hidden = false;
    canvas.width = img.naturalWidth;
    canvas.height = img.naturalHeight;
    const g = canvas.getContext('2d');
    g.drawImage(img, 0, 0);
    g.lineWidth = Math.max(2, img.naturalWidth / 150);
    for (const [part, colour] of PARTS) {
      const b = info.parts[part];
      if (!b) continue;
      g.strokeStyle = colour;
      g.strokeRect(b[0], b[1], b[2], b[3]);
    }
  };
  img.onerror = () => { canvas.hidden = true; }; // a tapped target has no photo
  img.src = `/api/target/photo.jpg?${Date.now()}`;
}

/** Shows `info` (the `GET /api/target` body) or an empty panel for `null`. */
export function showTarget(info) {
  $('target-info').hidden = !info;
  if (!info) { $('template').removeAttribute('src'); return; }
  $('template').src = `${info.template.url}?${Date.now()}`;
  $('target-confidence').textContent = info.confidence.toFixed(2);
  const source = SOURCES[info.source] || info.source;
  $('target-source').textContent = info.source_from ? `${source} from ${info.source_from}` : source;
  $('target-parts').replaceChildren(...PARTS.filter(([p]) => info.parts[p]).map(([, colour, label]) => {
    const li = Object.assign(document.createElement('li'), { textContent: label });
    li.style.setProperty('--swatch', colour);
    return li;
  }));
  drawPhoto(info);
}

/** Loads the station's current target into the panel. */
export async function restoreTarget() {
  try {
    showTarget(await api.target());
  } catch (e) {
    if (e.status === 404) showTarget(null);
  }
}

const ago = (t) => {
  const s = Math.max(0, Date.now() / 1000 - t);
  return s < 90 ? `${Math.round(s)} s ago` : `${Math.round(s / 60)} min ago`;
};
let lastMailTrigger = null;

/** The mail trigger's line in the target panel from the telemetry's `mail` object (hidden
 * when mail is off); a new mailed photo reloads the panel, since it changed the target. */
export function renderMail(mail) {
  const el = $('mail-status');
  el.hidden = !mail || !mail.enabled;
  if (el.hidden) return;
  const link = mail.connected ? `connected${mail.idle ? ' (IDLE)' : ''}` : 'not connected';
  const errors = mail.errors ? ` · ${mail.errors} error${mail.errors === 1 ? '' : 's'}` : '';
  $('mail-link').textContent = `Mail: ${link}${errors}`;
  $('mail-link').className = mail.connected ? '' : 'bad';
  const t = mail.last_trigger;
  $('mail-last').textContent = t
    ? `Last: ${t.from} “${t.subject}” → ${t.outcome} (${ago(t.t)})`
    : 'No mail trigger yet';
  const key = t ? `${t.t}|${t.from}` : null;
  if (key !== lastMailTrigger) {
    const first = lastMailTrigger === null;
    lastMailTrigger = key;
    if (!first && t && t.outcome === 'target') restoreTarget();
  }
}

/** Wires the upload and clear controls. */
export function wireTarget() {
  $('photo').addEventListener('change', async () => {
    const file = $('photo').files[0];
    if (!file) return;
    toast('Looking for the person in the photo…');
    try {
      showTarget(await api.uploadTarget(file));
      toast('Target set.', 'ok');
    } catch (e) {
      toast(e.status === 422 ? 'No person found in that photo: try one with the whole person.' : `Photo refused: ${human(e)}`, 'error');
    } finally {
      $('photo').value = '';
    }
  });
  $('target-clear').addEventListener('click', async () => {
    try {
      await api.clearTarget();
      showTarget(null);
      toast('Target cleared.', 'ok');
    } catch (e) {
      toast(human(e), 'error');
    }
  });
}
