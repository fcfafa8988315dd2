// REST calls of the station (gcs.md §1). The session cookie rides along by itself. Every
// state-changing request is JSON (a bodiless action sends `{}`), as the station requires
// (gcs.md §5: command bodies must be `application/json`).

/** Thrown for a non-2xx answer; carries the JSON error of the station. */
export class ApiError extends Error {
  constructor(status, body) {
    super(body?.detail || body?.error || `HTTP ${status}`);
    this.status = status;
    this.body = body;
  }
}

async function call(method, path, body) {
  const init = { method, headers: {}, credentials: 'same-origin' };
  if (body instanceof FormData) {
    init.body = body;
  } else if (method !== 'GET') {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body ?? {});
  }
  let resp;
  try {
    resp = await fetch(path, init);
  } catch {
    throw new ApiError(0, { error: 'offline', detail: 'the station cannot be reached' });
  }
  const json = await resp.json().catch(() => null);
  if (!resp.ok) throw new ApiError(resp.status, json);
  return json;
}

export const login = (token) => call('POST', '/api/login', { token });
export const logout = () => call('POST', '/api/logout');
export const state = () => call('GET', '/api/state');
export const uiConfig = () => call('GET', '/api/ui-config');
export const flight = (action) => call('POST', `/api/flight/${action}`);
export const key = (k, down) => call('POST', '/api/key', { key: k, down });
export const command = (text) => call('POST', '/api/command', { text });
export const autopilot = (armed, mode) => call('POST', '/api/autopilot', mode ? { armed, mode } : { armed });
export const goto = (x, y) => call('POST', '/api/goto', { x, y });
export const waypoints = (list) => call('PUT', '/api/waypoints', list);
export const select = (candidate) => call('POST', '/api/target/select', { candidate });
export const target = () => call('GET', '/api/target');
export const clearTarget = () => call('DELETE', '/api/target');
export function uploadTarget(file) {
  const form = new FormData();
  form.append('photo', file, file.name || 'photo.jpg');
  return call('POST', '/api/target', form);
}
