// The page's side of the HTTP API (docs/viewer.md). `fetch` is injected so node tests drive it
// with a fake server; nothing here touches the DOM.
import {parseFrames, parseSignals, parseStrain, validateState} from './protocol.js';

/** An error answer of the server: `status` is the HTTP status, `message` the server's text. */
export class ApiError extends Error {
  constructor(status, message) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
  }
}

/** The URL path of a shown motion: each `/`-separated segment encoded (`source/1` stays two). */
function motionPath(which) {
  return String(which).split('/').map(encodeURIComponent).join('/');
}

async function errorOf(response) {
  let message = `${response.status} ${response.statusText || ''}`.trim();
  try {
    const body = await response.json();
    if (body && typeof body.error === 'string') message = body.error;
  } catch {
    // not JSON: keep the status line
  }
  return new ApiError(response.status, message);
}

export class Api {
  /** `fetchFn` defaults to the global fetch; `base` is prefixed to every path ('' = same origin). */
  constructor(fetchFn = globalThis.fetch.bind(globalThis), base = '') {
    this.fetch = fetchFn;
    this.base = base;
  }

  async json(path, init) {
    const response = await this.fetch(this.base + path, init);
    if (!response.ok) throw await errorOf(response);
    return response.json();
  }

  async binary(path) {
    const response = await this.fetch(this.base + path);
    if (!response.ok) throw await errorOf(response);
    return response.arrayBuffer();
  }

  postJson(path, body) {
    return this.json(path, {
      method: 'POST',
      headers: {'Content-Type': 'application/json'},
      body: JSON.stringify(body),
    });
  }

  /** GET /api/state → the validated state document. */
  async state() {
    return validateState(await this.json('/api/state'));
  }

  /** POST /api/params → the state document after re-synthesis (400 → ApiError). */
  async setParams(params) {
    return validateState(await this.postJson('/api/params', params));
  }

  /** GET /api/mesh → {vertices, triangles: Uint32Array}. */
  async mesh() {
    const m = await this.json('/api/mesh');
    return {vertices: m.vertices, triangles: Uint32Array.from(m.triangles)};
  }

  /** GET /api/frames/{which} (result, target, source, source/K) → parsed frames. */
  async frames(which) {
    return parseFrames(await this.binary(`/api/frames/${motionPath(which)}`));
  }

  /** GET /api/strain/{which} → parsed per-vertex strain. */
  async strain(which) {
    return parseStrain(await this.binary(`/api/strain/${motionPath(which)}`));
  }

  /** GET /api/signals → every component's signal over the concatenated motions. */
  async signals() {
    return parseSignals(await this.binary('/api/signals'));
  }

  /** POST /api/save {name, overwrite} → {recipe, cache} paths written by the server. */
  save(name, overwrite = false) {
    return this.postJson('/api/save', {name, overwrite});
  }
}

/**
 * Sends parameter changes one request at a time, always the newest: a change made while a request
 * is in flight waits, and only the last of several such changes is sent. `send(params)` returns a
 * promise; `onResult(value)` and `onError(error)` are called for each completed request.
 */
export class LatestSender {
  constructor(send, onResult, onError) {
    this.sendFn = send;
    this.onResult = onResult;
    this.onError = onError;
    this.inFlight = null;
    this.queued = undefined;
    this.sent = 0;
  }

  /** Asks for `params` to be sent; returns a promise settled when the sender goes idle. */
  submit(params) {
    if (this.inFlight) {
      this.queued = params;
      return this.inFlight;
    }
    this.inFlight = this.run(params);
    return this.inFlight;
  }

  async run(params) {
    let next = params;
    while (next !== undefined) {
      this.sent += 1;
      try {
        this.onResult(await this.sendFn(next));
      } catch (error) {
        this.onError(error);
      }
      next = this.queued;
      this.queued = undefined;
    }
    this.inFlight = null;
  }

  /** Resolves once nothing is in flight or queued. */
  async idle() {
    while (this.inFlight) await this.inFlight;
  }
}
