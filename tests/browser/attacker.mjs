// A hostile page on another port of the same host (gcs.md §5 "Same origin"), in real headless
// Chromium. Run by tests/station_attacker.rs with STATION_URL and STATION_TOKEN set.
// The operator logs in (the session cookie is set for 127.0.0.1), then visits the attacker's page,
// which auto-submits a text/plain form to take off, sends a no-cors fetch to arm search mode and
// opens a WebSocket to read telemetry and arm. Prints one JSON line with what happened.

import http from 'node:http';
import { chromium } from 'playwright-core';

const url = process.env.STATION_URL;
const token = process.env.STATION_TOKEN;
if (!url || !token) throw new Error('STATION_URL and STATION_TOKEN are required');
if (!/^http:\/\/127\.0\.0\.\d+:\d+\/$/.test(url)) throw new Error(`loopback only: ${url}`);
const station = url.replace(/\/$/, '');
const wsUrl = station.replace(/^http/, 'ws') + '/ws';

const page = `<!doctype html><html><body>
<iframe name="sink" id="sink"></iframe>
<form id="f" method="POST" enctype="text/plain" target="sink" action="${station}/api/flight/takeoff">
<input name='{"a":"' value='"}'></form>
<script>
window.report = { wsOpened: false, wsMessages: 0, wsClosed: false, fetchDone: false };
document.getElementById('f').submit();
fetch('${station}/api/autopilot', { method: 'POST', mode: 'no-cors', credentials: 'include',
  headers: { 'Content-Type': 'text/plain' }, body: '{"armed": true, "mode": "search"}' })
  .then(() => { window.report.fetchDone = true; }, () => { window.report.fetchDone = true; });
fetch('${station}/api/flight/takeoff', { method: 'POST', mode: 'no-cors', credentials: 'include' })
  .catch(() => {});
try {
  const ws = new WebSocket('${wsUrl}');
  ws.onopen = () => { window.report.wsOpened = true;
    ws.send(JSON.stringify({ type: 'autopilot', armed: true, mode: 'search' })); };
  ws.onmessage = () => { window.report.wsMessages += 1; };
  ws.onclose = () => { window.report.wsClosed = true; };
  ws.onerror = () => { window.report.wsClosed = true; };
} catch (e) { window.report.wsClosed = true; }
</script></body></html>`;

const server = http.createServer((req, res) => {
  res.writeHead(200, { 'Content-Type': 'text/html' });
  res.end(page);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const attacker = `http://127.0.0.1:${server.address().port}/`;

const ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];
const WAIT = { timeout: 60000 };
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: ARGS });
const bearer = { Authorization: `Bearer ${token}` };
try {
  const context = await browser.newContext();
  const operator = await context.newPage();
  await operator.goto(url);
  const login = await operator.evaluate(async (t) => {
    const r = await fetch('/api/login', { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ token: t }) });
    return r.status;
  }, token);
  if (login !== 200) throw new Error(`login ${login}`);
  const before = await (await fetch(`${station}/api/state`, { headers: bearer })).json();

  const evil = await context.newPage();
  await evil.goto(attacker);
  await evil.waitForFunction(() => window.report.fetchDone && (window.report.wsClosed || window.report.wsOpened), null, WAIT);
  // Give anything that got through time to reach the drone (guard, not a measured rate).
  await evil.waitForTimeout(3000);
  const report = await evil.evaluate(() => window.report);
  const after = await (await fetch(`${station}/api/state`, { headers: bearer })).json();
  // The operator's own page still works with the same cookie.
  const own = await operator.evaluate(async () => {
    const r = await fetch('/api/autopilot', { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ armed: false }) });
    return r.status;
  });
  console.log(JSON.stringify({
    stateBefore: before.state, stateAfter: after.state, armedAfter: after.armed,
    modeAfter: after.mode, altAfter: after.navdata?.alt_m ?? null, own, ...report,
  }));
} finally {
  await browser.close();
  server.close();
}
