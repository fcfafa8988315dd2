// Keyboard shortcuts (drone.md §4.5), sent to POST /api/key as they happen: a press
// and every browser auto-repeat while held go out as down, the release as up. The
// station's dead-man counts a key not refreshed within 500 ms as released, so a lost
// keyup cannot leave the drone moving.

/** event.key → station key name and help label. */
export const KEYMAP = {
  w: ['W', 'forward'], s: ['S', 'back'], a: ['A', 'left'], d: ['D', 'right'],
  z: ['Z', 'up'], c: ['C', 'down'], q: ['Q', 'rotate anti-clockwise'], e: ['E', 'rotate clockwise'],
  x: ['X', 'switch front / bottom camera'], v: ['V', 'record video on / off'],
  b: ['B', 'record trajectory on / off'], f: ['F', 'arm the autopilot'],
  g: ['G', 'cycle autopilot mode'], ' ': ['Space', 'take off / land'], Escape: ['Esc', 'land now, disarm everything'],
};

const entry = (ev) => KEYMAP[ev.key.length === 1 ? ev.key.toLowerCase() : ev.key];

/** Fills the help table. */
export function fillHelp(table) {
  const row = (k, label) => {
    const tr = document.createElement('tr');
    tr.append(Object.assign(document.createElement('td'), { textContent: k }),
      Object.assign(document.createElement('td'), { textContent: label }));
    return tr;
  };
  table.replaceChildren(...Object.values(KEYMAP).map(([k, label]) => row(k, label)), row('?', 'this help'));
}

/** Listens for shortcuts; `send(key, down)` posts one key event, `help()` opens the help. */
export function listen({ send, help }) {
  const ignored = (ev) => ev.target instanceof HTMLInputElement || ev.target instanceof HTMLSelectElement
    || document.querySelector('dialog[open]') || ev.ctrlKey || ev.metaKey || ev.altKey;
  document.addEventListener('keydown', (ev) => {
    if (ignored(ev)) return;
    if (ev.key === '?') { help(); ev.preventDefault(); return; }
    const k = entry(ev);
    if (!k) return;
    ev.preventDefault();
    send(k[0], true);
  });
  document.addEventListener('keyup', (ev) => {
    const k = entry(ev);
    if (k && !ignored(ev)) send(k[0], false);
  });
}
