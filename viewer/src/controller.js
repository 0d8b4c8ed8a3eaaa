// Ties the state, the API and the two display interfaces together. No DOM and no three.js here:
//   renderer: setMesh(vertexCount, triangles), setFrames(which, frames | null),
//             setStrain(which, strain | null), setLayout(shown, layout), showFrame(frame)
//   panel:    update(state), setComponents(rows, signals), setMessage(text, kind)
// The browser passes the three.js renderer and the DOM panel; the tests pass recorders.
import {LatestSender} from './api.js';
import {
  applyServerState,
  componentRows,
  initialState,
  paramsRequest,
  playbackFrame,
  seek,
  selectEdit,
  setParam,
  setView,
  shownMotions,
  sourceCount,
  toggleComponent,
} from './state.js';

/** Static motions never change; the others follow the result version. */
const STATIC_MOTIONS = new Set(['target']);

export class Controller {
  constructor({api, renderer, panel, sleep = (ms) => new Promise((r) => setTimeout(r, ms))}) {
    this.api = api;
    this.renderer = renderer;
    this.panel = panel;
    this.sleep = sleep;
    this.state = initialState();
    this.loaded = {};  // which → {version, frames}; strain:which → {version, strain}
    this.signals = null;
    this.playStart = null;  // {time, frame} of the last play/seek
    this.sender = new LatestSender(
        (params) => this.api.setParams(params), (server) => this.onServerState(server),
        (error) => this.onError(error));
    this.pendingLoads = Promise.resolve();
  }

  /** Waits for the server to finish loading (showing progress), then loads the views. */
  async start({pollMs = 200, maxPolls = Infinity} = {}) {
    for (let i = 0; i < maxPolls; i++) {
      const server = await this.api.state();
      this.state = applyServerState(this.state, server);
      this.panel.update(this.state);
      if (server.status === 'error') {
        this.panel.setMessage(server.error, 'error');
        return false;
      }
      if (server.status === 'ready') break;
      await this.sleep(pollMs);
    }
    if (this.state.status !== 'ready') return false;
    const mesh = await this.api.mesh();
    this.renderer.setMesh(mesh.vertices, mesh.triangles);
    this.signals = await this.api.signals();
    this.panel.setComponents(componentRows(this.state), this.signals);
    await this.refreshViews();
    return true;
  }

  /** Handles a state document from POST /api/params. */
  onServerState(server) {
    this.state = applyServerState(this.state, server);
    this.panel.update(this.state);
    this.panel.setComponents(componentRows(this.state), this.signals);
    const ms = server.result && server.result.compute_ms;
    this.panel.setMessage(ms !== undefined ? `re-synthesised in ${ms.toFixed(1)} ms` : '', 'info');
    this.pendingLoads = this.refreshViews();
  }

  onError(error) {
    this.panel.setMessage(error.message, 'error');
    // The server keeps its last good parameters; show them again.
    this.api.state().then((server) => {
      this.state = applyServerState(this.state, server);
      this.panel.update(this.state);
    }).catch(() => {});
  }

  /** Loads whatever the current view shows and is not loaded for the current result version. */
  async refreshViews() {
    const version = this.state.server.result.version;
    const shown = shownMotions(this.state.view, sourceCount(this.state));
    for (const which of shown) {
      const have = this.loaded[which];
      if (!have || (!STATIC_MOTIONS.has(which) && have.version !== version)) {
        const frames = await this.api.frames(which);
        this.loaded[which] = {version, frames};
        this.renderer.setFrames(which, frames);
      }
      const strainKey = `strain:${which}`;
      if (this.state.view.strain) {
        const haveStrain = this.loaded[strainKey];
        if (!haveStrain || (!STATIC_MOTIONS.has(which) && haveStrain.version !== version)) {
          const strain = await this.api.strain(which);
          this.loaded[strainKey] = {version, strain};
          this.renderer.setStrain(which, strain);
        }
      } else if (this.loaded[strainKey]) {
        delete this.loaded[strainKey];
        this.renderer.setStrain(which, null);
      }
    }
    this.renderer.setLayout(shown, this.state.view.layout);
    this.renderer.showFrame(this.state.view.frame);
  }

  /** A mixing control changed: check it and send it (the newest change wins). */
  change(key, value) {
    const {state, error} = setParam(this.state, key, value);
    if (error) {
      this.panel.setMessage(error, 'error');
      this.panel.update(this.state);  // put the control back to the value in force
      return Promise.resolve();
    }
    if (state === this.state) return Promise.resolve();
    this.state = state;
    this.panel.update(this.state);
    return this.submit();
  }

  /** The edit selector changed: the controls now act on edit `index` (and show its result). */
  selectEdit(index) {
    const {state, error} = selectEdit(this.state, Number(index));
    if (error) {
      this.panel.setMessage(error, 'error');
      this.panel.update(this.state);
      return Promise.resolve();
    }
    if (state === this.state) return Promise.resolve();
    this.state = state;
    this.panel.update(this.state);
    this.panel.setComponents(componentRows(this.state), this.signals);
    return this.submit();
  }

  /** Sends the page's parameters of the chosen edit, showing that the core is working. */
  submit() {
    this.panel.setMessage('re-synthesising…', 'busy');
    return this.sender.submit(paramsRequest(this.state));
  }

  /** Solo or mute a component. */
  toggle(index, which) {
    this.state = toggleComponent(this.state, index, which);
    this.panel.setComponents(componentRows(this.state), this.signals);
    return this.submit();
  }

  /** A view option changed (show.*, layout, strain, playing). */
  setView(key, value, now = 0) {
    this.state = setView(this.state, key, value);
    if (key === 'playing' && value) this.playStart = {time: now, frame: this.state.view.frame};
    this.panel.update(this.state);
    if (this.state.status !== 'ready') return Promise.resolve();
    this.pendingLoads = this.refreshViews();
    return this.pendingLoads;
  }

  /** The scrubber moved. */
  seek(frame, now = 0) {
    this.state = seek(this.state, frame);
    this.playStart = {time: now, frame: this.state.view.frame};
    this.renderer.showFrame(this.state.view.frame);
    this.panel.update(this.state);
  }

  /** Animation tick at time `now` (seconds): advances playback when playing. */
  tick(now) {
    const view = this.state.view;
    if (!view.playing || this.state.status !== 'ready') return;
    if (!this.playStart) this.playStart = {time: now, frame: view.frame};
    const frame = playbackFrame(view, this.playStart.frame, now - this.playStart.time);
    if (frame !== view.frame) {
      this.state = {...this.state, view: {...view, frame}};
      this.renderer.showFrame(frame);
      this.panel.update(this.state);
    }
  }

  /** Save the current settings as a recipe and the result as a cache (server side). */
  async save(name, overwrite = false) {
    await this.sender.idle();
    this.panel.setMessage(`saving ${name}…`, 'busy');
    try {
      const saved = await this.api.save(name, overwrite);
      const caches = Array.isArray(saved.caches) && saved.caches.length > 0 ?
        saved.caches.map((c) => c.cache) : [saved.cache];
      this.panel.setMessage(`saved ${saved.recipe} and ${caches.join(', ')}`, 'info');
      return saved;
    } catch (error) {
      this.panel.setMessage(error.message, 'error');
      return null;
    }
  }

  /** Resolves when every request and load started so far has finished. */
  async idle() {
    await this.sender.idle();
    await this.pendingLoads;
  }
}
