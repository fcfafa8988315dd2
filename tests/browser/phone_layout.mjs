// The phone-first UI (UI brief): at phone portrait, phone landscape and desktop sizes no
// horizontal overflow, touch targets ≥ 44 px at the phone sizes, axe-core without serious
// or critical violations, a screenshot each; then on the phone: a target photo, a tap on a
// person's box in the video locks them on the first try, a reload restores the target
// panel, a refused text command keeps its text and shows a red error. Prints one JSON line.

import { createRequire } from 'node:module';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { launch, login, PROFILES, station, WAIT, done, setTarget, takeOff } from './lib.mjs';

const require = createRequire(import.meta.url);
const AXE = require.resolve('axe-core/axe.min.js');
const st = station();
const photo = process.env.STATION_PHOTO;
const shots = process.env.SCREENSHOT_DIR;
if (!photo || !shots) throw new Error('STATION_PHOTO and SCREENSHOT_DIR are required');
mkdirSync(shots, { recursive: true });

/** Every visible interactive element's size; the smallest and the ones under 44 px. */
const auditTargets = () => {
  const sel = 'button, a[href], input:not(.visually-hidden), select, summary, label.button, [role=application]';
  const out = [];
  for (const el of document.querySelectorAll(sel)) {
    const r = el.getBoundingClientRect();
    if (r.width === 0 || r.height === 0 || el.closest('[hidden], dialog:not([open]), details:not([open]) > :not(summary)')) continue;
    out.push({ id: el.id || el.className || el.tagName, w: Math.round(r.width), h: Math.round(r.height) });
  }
  const small = out.filter((e) => e.w < 44 || e.h < 44);
  const min = out.reduce((m, e) => Math.min(m, e.w, e.h), Infinity);
  return { count: out.length, min, small };
};

async function profile(browser, name) {
  const ctx = await browser.newContext({ ...PROFILES[name], bypassCSP: true });
  const page = await ctx.newPage();
  await login(page, st);
  await page.waitForFunction(() => window.pursuitMarks.video !== null && window.pursuitMarks.telemetry !== null, null, WAIT);
  const marks = await page.evaluate(() => ({ ...window.pursuitMarks }));
  await page.waitForTimeout(500); // one more telemetry round so the strip is filled
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  const targets = await page.evaluate(auditTargets);
  await page.addScriptTag({ path: AXE });
  const axe = await page.evaluate(async () => {
    const r = await window.axe.run(document, { resultTypes: ['violations'] });
    return r.violations.map((v) => ({ id: v.id, impact: v.impact, nodes: v.nodes.length, help: v.help }));
  });
  const shot = join(shots, `ui-${name}.png`);
  await page.screenshot({ path: shot, fullPage: false });
  await ctx.close();
  return { overflow, targets, axe, shot, marks };
}

const browser = await launch();
const seen = {};
try {
  for (const name of ['phone', 'landscape', 'desktop']) seen[name] = await profile(browser, name);

  // Phone: set the target, take off, tap a person on the video.
  const ctx = await browser.newContext({ ...PROFILES.phone });
  const page = await ctx.newPage();
  await login(page, st);
  await setTarget(page, photo);
  await takeOff(page);
  // Into GHD's range on live frames (about 2.5–4 m at 640×360; the default scene's target walks
  // 6–6.5 m ahead): 3 m north by a text command, then wait until the map position shows it.
  await page.fill('#command-text', 'ACTD MOVXP3YP0');
  await page.tap('#command-send');
  await page.waitForFunction(() => parseFloat(document.getElementById('t-pos').textContent) > 2.5, null, WAIT).catch(async (e) => {
    console.error('not moved:', await page.evaluate(() => [document.getElementById('t-pos').textContent, document.getElementById('command-error').textContent]));
    throw e;
  });
  console.error(JSON.stringify({ layout: seen }));
  // What the station sees while the test waits (a failure's log shows whether people came and went).
  const watch = setInterval(async () => {
    const s = await page.evaluate(() => fetch('/api/state').then((r) => r.json())).catch(() => null);
    if (s) console.error('while waiting:', JSON.stringify({ candidates: (s.candidates || []).length, pos: s.pos, loop: s.loop, state: s.state }));
  }, 3000);
  const box = await page.waitForSelector('#boxes .person:not(.stale)', { timeout: 90000 }).catch(async (e) => {
    const s = await page.evaluate(() => fetch('/api/state').then((r) => r.json()));
    console.error('no person box; station state:', JSON.stringify({ candidates: s.candidates, target: s.target, loop: s.loop, state: s.state }));
    throw e;
  }).finally(() => clearInterval(watch));
  const id = await box.getAttribute('data-candidate');
  await box.scrollIntoViewIfNeeded(); // the command box left the page scrolled below the video
  const b = await box.boundingBox();
  const selected = page.waitForResponse((r) => r.url().endsWith('/api/target/select'), WAIT);
  await page.touchscreen.tap(b.x + b.width / 2, b.y + b.height / 2);
  const selectStatus = (await selected).status();
  console.error('tapped', id, 'select status', selectStatus);
  await page.waitForFunction(() => /^LOCKED/.test(document.getElementById('s-lock').textContent)
    && !document.getElementById('s-lock').hidden, null, WAIT).catch(async (e) => {
    const s = await page.evaluate(() => fetch('/api/state').then((r) => r.json()));
    console.error('no lock shown; station state:', JSON.stringify({ candidates: s.candidates, target: s.target, loop: s.loop }),
      await page.evaluate(() => [document.getElementById('s-lock').hidden, document.getElementById('s-lock').textContent]));
    throw e;
  });
  const lockText = await page.textContent('#s-lock');

  // A reload restores the target panel from the station.
  await page.reload();
  await page.waitForSelector('#target-info:not([hidden])', WAIT);
  await page.waitForFunction(() => document.getElementById('template').naturalWidth > 0, null, WAIT);
  const sourceAfterReload = await page.textContent('#target-source');

  // A refused text command keeps its text and shows a red error.
  await page.fill('#command-text', 'ACTD FLYAWAY');
  await page.tap('#command-send');
  await page.waitForFunction(() => document.getElementById('command-error').textContent !== '', null, WAIT);
  const refused = await page.evaluate(() => ({
    text: document.getElementById('command-text').value,
    error: document.getElementById('command-error').textContent,
    colour: getComputedStyle(document.getElementById('command-error')).color,
    danger: getComputedStyle(document.documentElement).getPropertyValue('--danger').trim(),
  }));
  await page.keyboard.press('Escape');
  await ctx.close();
  Object.assign(seen, { tapped: Number(id), selectStatus, lockText, sourceAfterReload, refused });
  console.log(JSON.stringify(seen));
} finally {
  await browser.close();
  done();
}
