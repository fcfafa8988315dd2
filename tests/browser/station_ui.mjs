// Browser test of the station UI (gcs.md §2) in real headless Chromium.
// Run by tests/station_browser.rs with STATION_URL and STATION_TOKEN set.
// Prints one JSON line with what it saw; exits non-zero on any failure.

import { chromium } from 'playwright-core';

const url = process.env.STATION_URL;
const token = process.env.STATION_TOKEN;
const photo = process.env.STATION_PHOTO; // a photo the station accepts, or unset
if (!url || !token) throw new Error('STATION_URL and STATION_TOKEN are required');
if (!/^http:\/\/127\.0\.0\.\d+:\d+\/$/.test(url)) throw new Error(`loopback only: ${url}`);

const ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];
const WAIT = { timeout: 60000 };

const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: ARGS });
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.goto(url);
  await page.waitForSelector('#login:not([hidden])', WAIT);

  await page.fill('#token', 'definitely-wrong');
  await page.click('#login-button');
  await page.waitForFunction(() => document.getElementById('login-error').textContent === 'Wrong token.', null, WAIT);

  await page.fill('#token', token);
  await page.click('#login-button');
  await page.waitForSelector('#station:not([hidden])', WAIT);
  await page.waitForFunction(() => document.getElementById('conn').textContent === 'live', null, WAIT);

  // Live video: the MJPEG <img> shows 640x360 frames.
  await page.waitForFunction(() => document.getElementById('video').naturalWidth === 640, null, WAIT);
  const size = await page.$eval('#video', (img) => [img.naturalWidth, img.naturalHeight]);

  // Telemetry: landed first.
  await page.waitForFunction(() => document.getElementById('t-state').textContent === 'landed', null, WAIT);

  // Modes and keys: arm in sentry, then a W key press disarms (manual override).
  await page.selectOption('#ap-mode', 'sentry');
  await page.click('#ap-arm');
  await page.waitForFunction(() => document.getElementById('ap-arm').getAttribute('aria-pressed') === 'true', null, WAIT);
  await page.waitForFunction(() => document.getElementById('t-mode').textContent === 'sentry (armed)', null, WAIT);
  await page.keyboard.down('w');
  await page.keyboard.up('w');
  await page.waitForFunction(() => document.getElementById('t-mode').textContent === 'manual', null, WAIT);
  const modeAfterKey = await page.textContent('#t-mode');

  // Target photo: the extracted template appears.
  let templateWidth = null;
  if (photo) {
    await page.setInputFiles('#photo', photo);
    await page.waitForSelector('#target-info:not([hidden])', WAIT);
    await page.waitForFunction(() => document.getElementById('template').naturalWidth > 0, null, WAIT);
    templateWidth = await page.$eval('#template', (img) => img.naturalWidth);
  }

  // Take off with the button.
  const altBefore = await page.textContent('#t-alt');
  await page.click('#btn-takeoff');
  await page.waitForFunction(() => document.getElementById('t-state').textContent === 'hovering', null, WAIT);
  const altAfter = await page.textContent('#t-alt');


  // Emergency needs a confirmation: cancelling sends nothing.
  await page.click('#btn-emergency');
  await page.waitForSelector('#confirm-emergency[open]', WAIT);
  await page.click('#emergency-cancel');
  await page.waitForSelector('#confirm-emergency', { ...WAIT, state: 'hidden' });
  const stateAfterCancel = await page.textContent('#t-state');

  // Two clicks on the same point of the map's upper half (mark, confirm) send the drone
  // north: the position changes.
  const posBefore = await page.textContent('#t-pos');
  const map = await page.$('#map');
  await map.scrollIntoViewIfNeeded();
  const mb = await map.boundingBox();
  await page.mouse.click(mb.x + mb.width / 2, mb.y + mb.height * 0.3);
  await page.waitForFunction(() => /again/.test(document.getElementById('map-hint').textContent), null, WAIT);
  await page.mouse.click(mb.x + mb.width / 2, mb.y + mb.height * 0.3);
  await page.waitForFunction((before) => document.getElementById('t-pos').textContent !== before, posBefore, WAIT);
  const posAfter = await page.textContent('#t-pos');

  // Esc lands (drone.md §4.5).
  await page.keyboard.press('Escape');
  await page.waitForFunction(() => ['landing', 'landed'].includes(document.getElementById('t-state').textContent), null, WAIT);

  // Phone portrait: the video stacks above the map and panels.
  await page.setViewportSize({ width: 390, height: 844 });
  const stacked = await page.evaluate(() => {
    const v = document.querySelector('.video').getBoundingClientRect();
    const c = document.querySelector('.map').getBoundingClientRect();
    return c.top >= v.bottom - 1;
  });

  console.log(JSON.stringify({
    size, altBefore, altAfter, stateAfterCancel, stacked, modeAfterKey, templateWidth, posBefore, posAfter,
  }));
} finally {
  await browser.close();
}
