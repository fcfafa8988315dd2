// What the browser tests share: Debian's Chromium through playwright-core (never a
// downloaded browser), loopback only, login, a line protocol with the Rust test driving the
// simulator, and the phone/landscape/desktop profiles of the UI brief.

import { chromium } from 'playwright-core';
import { createInterface } from 'node:readline';

export const ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];
export const WAIT = { timeout: 60000 };

/** The phone portrait, phone landscape and desktop profiles. */
export const PROFILES = {
  phone: { viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true, deviceScaleFactor: 2 },
  landscape: { viewport: { width: 844, height: 390 }, hasTouch: true, isMobile: true, deviceScaleFactor: 2 },
  desktop: { viewport: { width: 1280, height: 800 } },
};

/** STATION_URL / STATION_TOKEN from the Rust test, loopback only. */
export function station() {
  const url = process.env.STATION_URL;
  const token = process.env.STATION_TOKEN;
  if (!url || !token) throw new Error('STATION_URL and STATION_TOKEN are required');
  if (!/^http:\/\/127\.0\.0\.\d+:\d+\/$/.test(url)) throw new Error(`loopback only: ${url}`);
  return { url, token };
}

export const launch = () => chromium.launch({ executablePath: '/usr/bin/chromium', args: ARGS });

/** Opens the UI and logs in; resolves once the telemetry socket is live. */
export async function login(page, { url, token }) {
  page.on('pageerror', (e) => console.error('page error:', e.message));
  await page.goto(url);
  await page.waitForSelector('#login:not([hidden])', WAIT);
  await page.fill('#token', token);
  await page.click('#login-button');
  await page.waitForSelector('#station:not([hidden])', WAIT);
  await page.waitForFunction(() => document.getElementById('conn').textContent === 'live', null, WAIT);
}

const lines = createInterface({ input: process.stdin });
const queue = [];
const waiters = [];
lines.on('line', (l) => { const w = waiters.shift(); if (w) w(l); else queue.push(l); });

/** Tells the Rust side a step is reached and waits for its `go` (it checks the simulator). */
export async function step(name, data = {}) {
  console.log(JSON.stringify({ step: name, ...data }));
  const reply = queue.length ? queue.shift() : await new Promise((r) => waiters.push(r));
  if (reply.trim() !== 'go') throw new Error(`step ${name}: the test answered ${reply}`);
}

/** Ends the stdin protocol so node can exit. */
export const done = () => lines.close();

/** The waitForFunction of a text in an element. */
export const textIs = (page, id, text) => page.waitForFunction(([i, t]) => document.getElementById(i).textContent === t, [id, text], WAIT);
