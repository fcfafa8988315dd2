// Keyboard shortcuts (drone.md §4.5). The key table comes from the station
// (`GET /api/ui-config`), never a copy here. Presses and the browser's auto-repeats go out as
// `{"type": "key", down: true}` on the WebSocket, the release as `down: false`; the station's
// dead-man counts a key not refreshed within 500 ms as released.

/** event.key → the station's key name ('w' → 'W', ' ' → 'Space', 'Escape' → 'Esc'). */
function stationName(ev) {
  if (ev.key === ' ') return 'Space';
  if (ev.key === 'Escape') return 'Esc';
  return ev.key.length === 1 ? ev.key.toUpperCase() : null;
}

/** Fills the help table from the key table. */
export function fillHelp(table, keys) {
  const row = (k, label) => {
    const tr = document.createElement('tr');
    const kbd = Object.assign(document.createElement('kbd'), { textContent: k });
    const td = document.createElement('td');
    td.append(kbd);
    tr.append(td, Object.assign(document.createElement('td'), { textContent: label }));
    return tr;
  };
  table.replaceChildren(table.querySelector('caption') || '', ...keys.map((k) => row(k.key, k.help)), row('?', 'this help'));
}

/** Listens for shortcuts; `send(key, down)` sends one key event, `help()` opens the help. */
export function listen(keys, { send, help }) {
  const known = new Set(keys.map((k) => k.key));
  const ignored = (ev) => ev.target instanceof HTMLInputElement || ev.target instanceof HTMLSelectElement
    || ev.target instanceof HTMLTextAreaElement || document.querySelector('dialog[open]')
    || ev.ctrlKey || ev.metaKey || ev.altKey;
  document.addEventListener('keydown', (ev) => {
    if (ignored(ev)) return;
    if (ev.key === '?') { help(); ev.preventDefault(); return; }
    const k = stationName(ev);
    if (!known.has(k)) return;
    ev.preventDefault();
    send(k, true);
  });
  document.addEventListener('keyup', (ev) => {
    const k = stationName(ev);
    if (known.has(k) && !ignored(ev)) send(k, false);
  });
}
