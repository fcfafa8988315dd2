// Your photo in the world, through the page (docs/simulator.md): on the phone profile, the
// operator uploads a photo of a person (the station places them into the simulated world),
// takes off, arms standby, and the strip shows the lock. At the lock the Rust test checks the
// simulator's truth (step `locked`): the locked box is on the placed person.

import { PROFILES, WAIT, launch, login, station, step, done, setTarget, takeOff } from './lib.mjs';

const st = station();
const photo = process.env.STATION_PHOTO;
if (!photo) throw new Error('STATION_PHOTO is required');
const LOCK = { timeout: 150000 };

const browser = await launch();
try {
  const ctx = await browser.newContext({ ...PROFILES.phone });
  const page = await ctx.newPage();
  await login(page, st);
  await setTarget(page, photo);
  const source = await page.textContent('#target-source');
  await takeOff(page);
  await page.selectOption('#ap-mode', 'standby');
  await page.tap('#ap-arm');
  await page.waitForFunction(() => document.getElementById('ap-arm').getAttribute('aria-pressed') === 'true', null, WAIT);
  await page.waitForFunction(() => /^LOCKED/.test(document.getElementById('s-lock').textContent)
    && !document.getElementById('s-lock').hidden, null, LOCK).catch(async (e) => {
    const s = await page.evaluate(() => fetch('/api/state').then((r) => r.json()));
    console.error('no lock shown; station state:', JSON.stringify({ candidates: s.candidates, target: s.target, autopilot: s.autopilot }));
    throw e;
  });
  const lockText = await page.textContent('#s-lock');
  await step('locked', { lockText, source });
  console.log(JSON.stringify({ lockText, source }));
} finally {
  done();
  await browser.close();
}
