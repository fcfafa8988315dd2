// Command outcomes as toasts (gcs.md §2): a short human sentence, errors in red. Toasts near
// the bottom bar where most commands are given; they fade after a few seconds (errors stay
// longer and can be tapped away).

const OK_MS = 2500;
const ERROR_MS = 8000;

/** Shows `text`; `kind` is 'ok', 'info' or 'error'. */
export function toast(text, kind = 'info') {
  const box = document.getElementById('toasts');
  const el = document.createElement('p');
  el.className = `toast ${kind}`;
  el.setAttribute('role', kind === 'error' ? 'alert' : 'status');
  el.textContent = text;
  el.addEventListener('click', () => el.remove());
  box.append(el);
  while (box.children.length > 3) box.firstElementChild.remove();
  setTimeout(() => el.remove(), kind === 'error' ? ERROR_MS : OK_MS);
}

/** A short sentence for a failed API call: the station's detail, first clause only. */
export function human(e) {
  if (e?.status === 0) return 'The station cannot be reached.';
  if (e?.status === 429) return 'Too many commands at once: wait a moment.';
  if (e?.status === 503) return 'The drone loop is busy: try again.';
  const detail = String(e?.message || 'failed');
  const short = detail.split(/[;\n]| \(expected/)[0].trim();
  return short.charAt(0).toUpperCase() + short.slice(1);
}

/**
 * Alerts from telemetry: one red item per alert over the video, kept until the station stops
 * raising it or the user dismisses it (a dismissed alert returns when raised anew).
 */
export function alertList(list) {
  const shown = new Map();
  const dismissed = new Set();
  return (alerts) => {
    const now = new Set(alerts);
    for (const a of dismissed) if (!now.has(a)) dismissed.delete(a);
    for (const [a, li] of shown) {
      if (!now.has(a) || dismissed.has(a)) { li.remove(); shown.delete(a); }
    }
    for (const a of alerts) {
      if (shown.has(a) || dismissed.has(a)) continue;
      const li = document.createElement('li');
      const text = Object.assign(document.createElement('span'), { textContent: a });
      const close = Object.assign(document.createElement('button'), { textContent: '✕' });
      close.setAttribute('aria-label', `dismiss: ${a}`);
      close.addEventListener('click', () => { dismissed.add(a); li.remove(); shown.delete(a); });
      li.append(text, close);
      list.append(li);
      shown.set(a, li);
    }
  };
}
