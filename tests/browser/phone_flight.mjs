// Touch flight on the phone profile (UI brief), checked by the Rust test against the
// simulator's truth at each step: the camera button and the X key switch
// `video:video_channel`; holding the right stick forward flies forward and letting go
// hovers; waypoints tapped on the map are sent, drawn and flown by search mode.

import { launch, login, PROFILES, station, WAIT, step, done, textIs } from './lib.mjs';

const st = station();
const browser = await launch();
try {
  const ctx = await browser.newContext({ ...PROFILES.phone });
  const page = await ctx.newPage();
  await login(page, st);
  await textIs(page, 't-state', 'landed');

  // Camera: the button asks for the bottom camera, then X alternates.
  await page.tap('#cam-switch');
  await step('camera', { channel: 1 });
  await page.keyboard.press('x');
  await step('camera', { channel: 0 });
  await page.keyboard.press('x');
  await step('camera', { channel: 1 });

  await page.tap('#btn-takeoff');
  await textIs(page, 't-state', 'hovering');

  // Right stick held forward with the pointer (Chromium's own input pipeline), then released.
  await page.locator('#stick-right').scrollIntoViewIfNeeded();
  const pad = await (await page.$('#stick-right')).boundingBox();
  const cx = pad.x + pad.width / 2;
  const cy = pad.y + pad.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx, cy - pad.height * 0.25, { steps: 3 });
  await page.mouse.move(cx, cy - pad.height * 0.45, { steps: 3 });
  await page.waitForTimeout(300);
  const probe = await page.evaluate(([x, y]) => ({
    hit: document.elementFromPoint(x, y)?.outerHTML.slice(0, 80),
    active: document.getElementById('stick-right').classList.contains('active'),
  }), [cx, cy - pad.height * 0.45]);
  const state = await page.evaluate(() => fetch('/api/state').then((r) => r.json()).then((s) => ({ order: s.loop.order, mode: s.mode, state: s.state, vx: s.navdata.vx })));
  await step('holding', { probe, state });
  await page.mouse.up();
  await step('released');

  // Route editor: three waypoints tapped on the map, sent, drawn.
  const route = [[1.5, 1.5], [-1.0, 1.5], [-1.0, -1.0]];
  await page.tap('#map-mode');
  await page.selectOption('#wp-radius', '0.5');
  await page.locator('#map').scrollIntoViewIfNeeded();
  const magenta = () => page.evaluate(() => {
    const c = document.getElementById('map');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 200 && d[i + 1] < 120 && d[i + 2] > 200) n += 1;
    return n;
  });
  const before = await magenta();
  for (const [x, y] of route) {
    const [sx, sy] = await page.evaluate(([a, b]) => window.pursuitMap.project(a, b), [x, y]);
    await page.touchscreen.tap(sx, sy);
  }
  const drafted = await page.textContent('#map-hint');
  const sent = page.waitForResponse((r) => r.url().endsWith('/api/waypoints'), WAIT);
  await page.tap('#wp-send');
  const sendStatus = (await sent).status();
  await page.waitForFunction(() => document.getElementById('map-mode').getAttribute('aria-pressed') === 'false', null, WAIT);
  // The route reaches the loop on its next tick: wait until the telemetry carries it.
  await page.waitForFunction(() => window.pursuitLast?.waypoints?.length === 3, null, WAIT);
  const waypoints = await page.evaluate(() => window.pursuitLast.waypoints);
  await page.waitForTimeout(300);
  const after = await magenta();

  await page.selectOption('#ap-mode', 'search');
  await page.tap('#ap-arm');
  await textIs(page, 't-mode', 'search (armed)');
  await step('search', { waypoints, sendStatus, drafted, magentaBefore: before, magentaAfter: after });

  await page.tap('#btn-land-now');
  await page.waitForFunction(() => ['landing', 'landed'].includes(document.getElementById('t-state').textContent), null, WAIT);
  await ctx.close();
  console.log(JSON.stringify({ done: true }));
} finally {
  await browser.close();
  done();
}
