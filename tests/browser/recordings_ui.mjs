// Browser test of the recordings page (gcs.md §4) in real headless Chromium.
// Run by tests/station_recordings_browser.rs with STATION_URL and STATION_TOKEN set, after a
// recording was made. Prints one JSON line with what it saw; exits non-zero on any failure.

import { chromium } from 'playwright-core';

const url = process.env.STATION_URL;
const token = process.env.STATION_TOKEN;
if (!url || !token) throw new Error('STATION_URL and STATION_TOKEN are required');
if (!/^http:\/\/127\.0\.0\.\d+:\d+\/$/.test(url)) throw new Error(`loopback only: ${url}`);

const ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];
const WAIT = { timeout: 60000 };

const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: ARGS });
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  // Log in with the station's own session route (same origin, JSON body).
  const status = await page.evaluate(async (t) => (await fetch('/api/login', {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ token: t }),
  })).status, token);
  if (status !== 200) throw new Error(`login: HTTP ${status}`);

  await page.goto(new URL('recordings.html', url).href);
  await page.waitForSelector('#rec-list tbody tr', WAIT);
  const rows = await page.$$eval('#rec-list tbody tr', (trs) => trs.map((tr) => tr.dataset.id));
  const links = await page.$$eval('#rec-list tbody tr:first-child a', (as) => as.map((a) => a.textContent));
  await page.click('#rec-list tbody tr:first-child button.play');

  // The <video> knows its duration and decodes a frame at a seek position.
  await page.waitForFunction(() => {
    const v = document.getElementById('rec-video');
    return v.readyState >= 1 && Number.isFinite(v.duration) && v.duration > 0;
  }, null, WAIT);
  const duration = await page.$eval('#rec-video', (v) => v.duration);
  const seekTo = duration / 2;
  const indexBefore = await page.evaluate(() => document.body.dataset.trackIndex);
  const frame = await page.evaluate(async (t) => {
    const v = document.getElementById('rec-video');
    await new Promise((resolve) => { v.addEventListener('seeked', resolve, { once: true }); v.currentTime = t; });
    await new Promise((resolve) => {
      if (v.readyState >= 2) resolve(); else v.addEventListener('loadeddata', resolve, { once: true });
    });
    const c = document.createElement('canvas');
    c.width = v.videoWidth; c.height = v.videoHeight;
    const ctx = c.getContext('2d');
    ctx.drawImage(v, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    let sum = 0;
    for (let i = 0; i < px.length; i += 4 * 97) sum += px[i] + px[i + 1] + px[i + 2];
    return { width: v.videoWidth, height: v.videoHeight, currentTime: v.currentTime, sum };
  }, seekTo);
  await page.waitForFunction(() => Number(document.body.dataset.trackIndex) > 0, null, WAIT);
  const indexAfter = await page.evaluate(() => document.body.dataset.trackIndex);
  if (errors.length) throw new Error(`page errors: ${errors.join('; ')}`);
  console.log(JSON.stringify({ rows, links, duration, seekTo, frame, indexBefore, indexAfter }));
} finally {
  await browser.close();
}
