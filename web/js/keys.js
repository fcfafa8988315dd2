// Keyboard shortcuts (drone.md §4.5). The movement, camera, recording and
// autopilot keys go to /api/key once the pursuit loop takes keys; today the
// keys that map onto the flight actions work.

/** key → { label, action(state) → flight action name } */
export const KEYMAP = {
  ' ': { name: 'Space', label: 'take off / land', action: (s) => (s === 'landed' || !s ? 'takeoff' : 'land') },
  Escape: { name: 'Esc', label: 'land now', action: () => 'land' },
};

/** Fills the help table. */
export function fillHelp(table) {
  const rows = Object.values(KEYMAP).map(({ name, label }) => {
    const tr = document.createElement('tr');
    tr.append(Object.assign(document.createElement('td'), { textContent: name }),
      Object.assign(document.createElement('td'), { textContent: label }));
    return tr;
  });
  const help = document.createElement('tr');
  help.append(Object.assign(document.createElement('td'), { textContent: '?' }),
    Object.assign(document.createElement('td'), { textContent: 'this help' }));
  table.replaceChildren(...rows, help);
}

/**
 * Listens for shortcuts; `run(action)` performs a flight action, `help()` opens
 * the help overlay, `currentState()` is the latest flight state.
 */
export function listen({ run, help, currentState }) {
  document.addEventListener('keydown', (ev) => {
    if (ev.target instanceof HTMLInputElement || ev.repeat || document.querySelector('dialog[open]')) return;
    if (ev.key === '?') { help(); ev.preventDefault(); return; }
    const entry = KEYMAP[ev.key];
    if (!entry) return;
    ev.preventDefault();
    run(entry.action(currentState()));
  });
}
