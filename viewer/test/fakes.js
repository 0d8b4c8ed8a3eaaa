// Test doubles: a fake server behind a fake fetch, and recorders for the two display interfaces.
import {encodeMatrix} from '../src/protocol.js';

/**
 * A server of 2 motions × 4 frames of a 3-vertex mesh; α of the chosen edit moves the result's x
 * by α. `edits` edits (all of motion 0 from motion 1; with `sources` = 2 also from motion 0 as a
 * second source, served as frames/source/1), each with its own parameters.
 */
export class FakeServer {
  constructor({edits = 1, sources = 1} = {}) {
    this.sources = sources === 2 ? [1, 0] : [1];
    this.version = 1;
    this.edits = Array.from({length: edits}, (_, k) => ({
      mode: 'weighted', alpha: 0.5 + 0.1 * k, beta: null, constraint: true, p: 0.9,
      selection: 'all', measure: 'abs', target_frames: [0, 4], source_frames: [0, 4],
      sources_frames: [[0, 4]], solo: [], mute: [],
    }));
    this.chosen = 0;
    this.loadingPolls = 0;
    this.requests = [];
  }

  state() {
    if (this.loadingPolls > 0) {
      this.loadingPolls -= 1;
      return {status: 'loading', progress: {stage: 'fastica', fraction: 0.5, detail: ''}};
    }
    return {
      status: 'ready',
      edit: this.chosen,
      edit_count: this.edits.length,
      edits: this.edits.map((params, index) => ({index, target: 0, sources: this.sources,
                                                 params: structuredClone(params)})),
      motions: [{name: 'flag', frames: 4, offset: 0, fps: 24},
                {name: 'wave', frames: 4, offset: 4, fps: 24}],
      roles: {target: 0, source: 1, sources: this.sources},
      params: structuredClone(this.params),
      components: [{index: 0, share: 0.7, selected: 1}, {index: 1, share: 0.3, selected: 1}],
      result: {version: this.version, frames: 4, fps: 24, compute_ms: 1.5},
    };
  }

  /** The parameters of the chosen edit. */
  get params() {
    return this.edits[this.chosen];
  }

  frames(which) {
    const shifts = {source: 10, 'source/1': 20};
    const shift = which === 'result' ? this.params.alpha : shifts[which] ?? 0;
    const values = [];
    for (let f = 0; f < 4; f++) {
      for (let v = 0; v < 3; v++) values.push(v + shift, f, 0);
    }
    return encodeMatrix('CMXF', 4, 9, values);
  }

  respond(url, init = {}) {
    const method = init.method || 'GET';
    this.requests.push(`${method} ${url}`);
    const json = (body, status = 200) => ({
      ok: status < 400, status, statusText: '', json: async () => body,
      arrayBuffer: async () => { throw new Error('not binary'); },
    });
    const binary = (buffer) => ({ok: true, status: 200, arrayBuffer: async () => buffer});
    if (url === '/api/state') return json(this.state());
    if (url === '/api/mesh') return json({vertices: 3, triangles: [0, 1, 2]});
    if (url === '/api/signals') return binary(encodeMatrix('CMXC', 2, 8, new Array(16).fill(0)));
    if (url.startsWith('/api/frames/')) return binary(this.frames(url.slice(12)));
    if (url.startsWith('/api/strain/')) {
      return binary(encodeMatrix('CMXS', 4, 3, new Array(12).fill(0.01)));
    }
    if (url === '/api/params' && method === 'POST') {
      const {edit = this.chosen, ...body} = JSON.parse(init.body);
      if (typeof body.alpha === 'number' && body.alpha > 2) {
        return json({error: 'alpha: too large'}, 400);
      }
      if (!this.edits[edit]) return json({error: `edit: ${edit} is not an edit`}, 400);
      this.chosen = edit;
      this.edits[edit] = {...this.edits[edit], ...body};
      this.posts = [...(this.posts || []), {edit, ...body}];
      this.version += 1;
      return json(this.state());
    }
    if (url === '/api/save' && method === 'POST') {
      const answer = {recipe: '/tmp/x.toml', cache: '/tmp/x.pc2', max_difference_to_shown: 0};
      if (this.saveCaches) answer.caches = this.saveCaches;
      return json(answer);
    }
    return json({error: 'not found'}, 404);
  }

  fetch() {
    return async (url, init) => this.respond(url, init);
  }
}

export class RecordingRenderer {
  constructor() {
    this.calls = [];
    this.frames = {};
  }
  setMesh(vertexCount, triangles) {
    this.calls.push(['setMesh', vertexCount, triangles.length]);
  }
  setFrames(which, frames) {
    this.frames[which] = frames;
    this.calls.push(['setFrames', which, frames.frameCount]);
  }
  setStrain(which, strain) {
    this.calls.push(['setStrain', which, strain ? strain.frameCount : null]);
  }
  setLayout(shown, layout) {
    this.calls.push(['setLayout', shown.join(','), layout]);
  }
  showFrame(frame) {
    this.calls.push(['showFrame', frame]);
  }
  count(name) {
    return this.calls.filter((c) => c[0] === name).length;
  }
}

export class RecordingPanel {
  constructor() {
    this.updates = 0;
    this.messages = [];
    this.rows = null;
    this.lastState = null;
  }
  update(state) {
    this.updates += 1;
    this.lastState = state;
  }
  setComponents(rows) {
    this.rows = rows;
  }
  setMessage(text, kind) {
    this.messages.push([kind, text]);
  }
}
