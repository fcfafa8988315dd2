// Target panel (gcs.md §2): upload / take a photo, show the extracted template and the
// GHD part boxes, list the people seen live with tap-to-select.

import * as api from './api.js';

const $ = (id) => document.getElementById(id);
const box = (b) => (b ? `${b[0]},${b[1]} ${b[2]}×${b[3]}` : '–');

function showTarget(info) {
  $('target-info').hidden = !info;
  if (!info) { $('template').removeAttribute('src'); return; }
  $('template').src = `${info.template.url}?${Date.now()}`;
  $('target-confidence').textContent = info.confidence.toFixed(2);
  const parts = ['head', 'shoulders', 'upper_body', 'lower_body', 'person']
    .map((p) => Object.assign(document.createElement('li'), { textContent: `${p.replace('_', ' ')}: ${box(info.parts[p])}` }));
  $('target-parts').replaceChildren(...parts);
}

/** Wires the upload and clear controls; `status(text)` reports the outcome. */
export function wireTarget(status) {
  $('photo').addEventListener('change', async () => {
    const file = $('photo').files[0];
    if (!file) return;
    status('extracting the person…');
    try {
      showTarget(await api.uploadTarget(file));
      status('target set');
    } catch (e) {
      status(`photo refused: ${e.message}`);
    } finally {
      $('photo').value = '';
    }
  });
  $('target-clear').addEventListener('click', async () => {
    await api.clearTarget().then(() => { showTarget(null); status('target cleared'); }, (e) => status(e.message));
  });
}

/** The candidate list from one telemetry message: a button per person seen. */
export function renderCandidates(msg, status) {
  const list = $('candidates');
  const items = (msg.candidates || []).map((c) => {
    const b = Object.assign(document.createElement('button'), {
      className: 'small', textContent: `#${c.id} score ${c.score.toFixed(2)}${c.passes ? ' ✓' : ''}`,
    });
    b.dataset.candidate = c.id;
    b.addEventListener('click', () => api.select(c.id).then(() => status(`tracking #${c.id}`), (e) => status(e.message)));
    const li = document.createElement('li');
    li.append(b);
    return li;
  });
  list.replaceChildren(...items);
}
