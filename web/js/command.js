// The text command box (drone.md §4.6): history with ↑/↓ (kept for the tab's session), the
// outcome inline, and on a refusal the text stays so it can be corrected.

import { human, toast } from './toast.js';

const KEY = 'pursuit-command-history';
const MAX = 30;

export function wireCommandBox(send, onUnauthorized) {
  const form = document.getElementById('text-command');
  const input = document.getElementById('command-text');
  const error = document.getElementById('command-error');
  let history = [];
  try { history = JSON.parse(sessionStorage.getItem(KEY) || '[]'); } catch { history = []; }
  let pos = history.length;
  const clearError = () => { error.textContent = ''; input.removeAttribute('aria-invalid'); };
  input.addEventListener('input', clearError);
  input.addEventListener('keydown', (ev) => {
    if (ev.key !== 'ArrowUp' && ev.key !== 'ArrowDown') return;
    ev.preventDefault();
    pos = Math.max(0, Math.min(history.length, pos + (ev.key === 'ArrowUp' ? -1 : 1)));
    input.value = history[pos] ?? '';
  });
  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const text = input.value.trim();
    if (!text) return;
    try {
      await send(text);
      clearError();
      history = history.filter((h) => h !== text).concat(text).slice(-MAX);
      sessionStorage.setItem(KEY, JSON.stringify(history));
      pos = history.length;
      input.value = '';
      toast(`Command ${text} accepted.`, 'ok');
    } catch (e) {
      if (e.status === 401) { onUnauthorized(); return; }
      error.textContent = `Refused: ${human(e)}.`;
      input.setAttribute('aria-invalid', 'true');
      toast('Command refused.', 'error');
    }
  });
}
