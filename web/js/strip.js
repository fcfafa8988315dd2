// The instrument strip over the video and the full flight-data list (gcs.md §2): battery,
// altitude, speed, heading, mode, link, recording and, while tracking, lock, tier, distance.

const fmt = (v, digits, unit) => (v === null || v === undefined ? '–' : `${v.toFixed(digits)}${unit}`);
const LINK_BAD_MS = 250;

function setCell(id, text, bad = false, extra = '') {
  const el = document.getElementById(id);
  if (el.textContent !== text) el.textContent = text;
  el.className = `cell${bad ? ' bad' : ''}${extra ? ` ${extra}` : ''}`;
}

/** The strip from one telemetry message; `tiers` are the server's tier colours. */
export function renderStrip(msg, tiers) {
  const nav = msg.navdata || {};
  const link = msg.link || {};
  setCell('s-battery', `BAT ${fmt(msg.battery, 0, '%')}`, msg.battery !== null && msg.battery <= 20);
  setCell('s-alt', `ALT ${fmt(nav.alt_m, 1, ' m')}`);
  const speed = nav.vx === null || nav.vx === undefined ? null : Math.hypot(nav.vx, nav.vy || 0);
  setCell('s-speed', `SPD ${fmt(speed, 1, ' m/s')}`);
  setCell('s-heading', `HDG ${fmt(msg.heading_deg, 0, '°')}`);
  const state = msg.state ? msg.state.replace('_', ' ') : 'no drone';
  setCell('s-mode', `${state} · ${msg.mode}${msg.armed ? ' armed' : ''}`, msg.state === 'emergency', msg.armed ? 'armed' : '');
  const age = link.navdata_age_ms;
  const linkBad = age === null || age === undefined || age > LINK_BAD_MS;
  setCell('s-link', `link ${linkBad ? 'poor' : 'ok'} ${fmt(link.video_fps, 0, ' fps')}`, linkBad);
  const rec = msg.recording || {};
  document.getElementById('s-rec').hidden = !(rec.video || rec.trajectory);
  const lock = document.getElementById('s-lock');
  const t = msg.target;
  lock.hidden = !t;
  if (t) {
    const tierKey = t.found && t.tier ? String(t.tier) : 'lost';
    lock.style.setProperty('--lock', tiers?.[tierKey] || '#56d364');
    const text = t.found ? `LOCKED T${t.tier ?? '–'} ${fmt(t.distance_m, 1, ' m')}` : 'TARGET LOST';
    setCell('s-lock', text, !t.found, 'lock');
  }
}

/** The full flight-data list (collapsed under the controls). */
export function renderDetails(msg) {
  const set = (id, text) => { const el = document.getElementById(id); if (el.textContent !== text) el.textContent = text; };
  const nav = msg.navdata || {};
  const link = msg.link || {};
  set('t-state', msg.state ? msg.state.replace('_', ' ') : 'no navdata');
  set('t-alt', fmt(nav.alt_m, 2, ' m'));
  set('t-battery', fmt(msg.battery, 0, ' %'));
  set('t-heading', fmt(msg.heading_deg, 0, '°'));
  const speed = nav.vx === null || nav.vx === undefined ? null : Math.hypot(nav.vx, nav.vy || 0);
  set('t-speed', fmt(speed, 2, ' m/s'));
  set('t-mode', `${msg.mode}${msg.armed ? ' (armed)' : ''}`);
  const pos = msg.pos || {};
  set('t-pos', `${fmt(pos.x, 1, '')} N, ${fmt(pos.y, 1, '')} E m`);
  set('t-link', `navdata ${fmt(link.navdata_age_ms, 0, ' ms')}, video ${fmt(link.video_fps, 0, ' fps')}, loss ${fmt(link.loss_pct, 1, ' %')}`);
  const m = msg.motion || {};
  set('t-motion', `u_z ${fmt(m.u_z, 2, '')}, u_γ ${fmt(m.u_gamma, 2, '')}, u_x ${fmt(m.u_x, 2, '')}`);
  set('t-time', fmt(msg.t, 1, ' s'));
}
