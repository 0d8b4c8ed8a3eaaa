// The page's state, as plain data with pure update functions (no DOM, no fetch, no three.js).
// The server owns the mixing parameters and computes everything; the page keeps
//   server: the last state document the server sent (GET /api/state, POST /api/params),
//   params: the parameters the user asked for (sent to the server, replaced by its answer),
//   view:   what is shown and how (playback, which motions, layout, strain colours).

/** Mixing modes, selections and measures the server accepts (docs/viewer.md). */
export const MODES = ['swap', 'add', 'weighted'];
export const SELECTIONS = ['all', 'per_frame', 'per_interval'];
export const MEASURES = ['abs', 'squared'];
export const LAYOUTS = ['side', 'overlay'];

/** Param key → how a UI value is turned into the value sent, or an Error message. */
const PARAM_TYPES = {
  mode: (v) => (MODES.includes(v) ? v : new Error(`mode must be one of ${MODES.join(', ')}`)),
  selection: (v) =>
    SELECTIONS.includes(v) ? v : new Error(`selection must be one of ${SELECTIONS.join(', ')}`),
  measure: (v) =>
    MEASURES.includes(v) ? v : new Error(`measure must be one of ${MEASURES.join(', ')}`),
  alpha: finiteNumber('α'),
  beta: finiteNumber('β'),
  p: (v) => {
    const x = Number(v);
    return Number.isFinite(x) && x > 0 && x <= 1 ? x : new Error('p must be in (0, 1]');
  },
  constraint: (v) => (typeof v === 'boolean' ? v : new Error('α + pβ = 1 must be on or off')),
  target_frames: frameRange('target frames'),
  source_frames: frameRange('source frames'),
  sources_frames: (v) => {
    if (!Array.isArray(v) || v.length === 0) return new Error('source frames: one range per source');
    const ranges = v.map((r, k) => frameRange(`source ${k + 1} frames`)(r));
    return ranges.find((r) => r instanceof Error) || ranges;
  },
};

function finiteNumber(label) {
  return (v) => {
    const x = typeof v === 'string' && v.trim() === '' ? NaN : Number(v);
    return Number.isFinite(x) ? x : new Error(`${label} must be a number`);
  };
}

// Frame ranges are half-open [begin, end) of 0-based frames, as in the core.
function frameRange(label) {
  return (v) => {
    if (!Array.isArray(v) || v.length !== 2 || !v.every(Number.isInteger) || v[0] >= v[1] ||
        v[0] < 0) {
      return new Error(`${label} must be [begin, end) frames with 0 ≤ begin < end`);
    }
    return [v[0], v[1]];
  };
}

/** The state before the server has answered. */
export function initialState() {
  return {
    server: null,
    edit: 0,  // the edit the controls act on (index into server.edits)
    params: {},
    components: {solo: [], mute: []},
    view: {
      playing: true,
      frame: 0,
      frameCount: 0,
      fps: 24,
      show: {result: true, target: false, source: false},
      layout: 'side',
      strain: false,
    },
    status: 'loading',
    progress: null,
    error: null,
    dirty: false,
  };
}

/** Takes the server's state document: its params replace the page's, playback stays in range. */
export function applyServerState(state, server) {
  const next = {...state, server, status: server.status, error: server.error ?? null};
  next.progress = server.progress ?? null;
  if (server.status !== 'ready') return next;
  Object.assign(next, editParams(server, server.edit ?? 0));
  next.dirty = false;
  const frameCount = server.result.frames;
  const fps = server.result.fps > 0 ? server.result.fps : state.view.fps;
  next.view = {
    ...state.view,
    frameCount,
    fps,
    frame: Math.min(state.view.frame, Math.max(0, frameCount - 1)),
  };
  return next;
}

/** {edit, params, components} of edit `index` of a ready state document. */
function editParams(server, index) {
  const edits = Array.isArray(server.edits) ? server.edits : [];
  const source = index === (server.edit ?? 0) || !edits[index] ? server.params : edits[index].params;
  const {solo = [], mute = [], ...params} = source;
  return {edit: index, params, components: {solo: [...solo], mute: [...mute]}};
}

/**
 * Chooses the edit the controls act on: its parameters (from the last state document) become the
 * page's. Returns {state, error}; an index the server did not list is an error.
 */
export function selectEdit(state, index) {
  const server = state.server;
  const count = server && server.status === 'ready' ? (server.edit_count ?? 1) : 0;
  if (!Number.isInteger(index) || index < 0 || index >= count) {
    return {state, error: `edit ${index} is not one of the recipe's ${count} edits`};
  }
  if (index === state.edit) return {state, error: null};
  return {state: {...state, ...editParams(server, index), dirty: true}, error: null};
}

/** Labels of the recipe's edits for the edit selector: "edit 1: flag ← wave". */
export function editLabels(server) {
  if (!server || server.status !== 'ready') return [];
  const name = (m) => (server.motions[m] ? server.motions[m].name : `motion ${m}`);
  const edits = Array.isArray(server.edits) && server.edits.length ? server.edits :
      [{target: server.roles.target, sources: server.roles.sources ?? [server.roles.source]}];
  return edits.map((e, k) =>
    `edit ${k + 1}: ${name(e.target)} ← ${(e.sources || []).map(name).join(' + ')}`);
}

/**
 * Sets one mixing parameter from a UI value. Returns {state, error}: on a value of the wrong type
 * the state is unchanged and `error` says what was expected (the server checks again).
 */
export function setParam(state, key, value) {
  const convert = PARAM_TYPES[key];
  if (!convert) return {state, error: `unknown parameter '${key}'`};
  const converted = convert(value);
  if (converted instanceof Error) return {state, error: converted.message};
  const same = JSON.stringify(state.params[key]) === JSON.stringify(converted);
  if (same) return {state, error: null};
  const params = {...state.params, [key]: converted};
  // source_frames is the first source's range: keep the two views of it in step.
  if (key === 'source_frames' && Array.isArray(params.sources_frames)) {
    params.sources_frames = [converted, ...params.sources_frames.slice(1)];
  }
  if (key === 'sources_frames') params.source_frames = converted[0];
  return {state: {...state, params, dirty: true}, error: null};
}

/** Toggles solo or mute of component `index` (a component is never both). */
export function toggleComponent(state, index, which) {
  if (which !== 'solo' && which !== 'mute') throw new Error(`unknown toggle '${which}'`);
  const other = which === 'solo' ? 'mute' : 'solo';
  const list = new Set(state.components[which]);
  const otherList = new Set(state.components[other]);
  if (list.has(index)) {
    list.delete(index);
  } else {
    list.add(index);
    otherList.delete(index);
  }
  const sorted = (s) => [...s].sort((a, b) => a - b);
  return {
    ...state,
    components: {[which]: sorted(list), [other]: sorted(otherList)},
    dirty: true,
  };
}

/**
 * The body of POST /api/params: the chosen edit and every parameter the page holds for it, with
 * solo and mute (source ranges once, as sources_frames, when the server sent them).
 */
export function paramsRequest(state) {
  const {source_frames: first, ...params} = state.params;
  if (!Array.isArray(params.sources_frames) && first) params.source_frames = first;
  return {...params, edit: state.edit, solo: state.components.solo, mute: state.components.mute};
}

/** Sets a view option (show.result, show.target, show.source, layout, strain, playing). */
export function setView(state, key, value) {
  const view = {...state.view, show: {...state.view.show}};
  if (key.startsWith('show.')) {
    const which = key.slice(5);
    if (!(which in view.show)) throw new Error(`unknown motion '${which}'`);
    view.show[which] = Boolean(value);
  } else if (key === 'layout') {
    if (!LAYOUTS.includes(value)) throw new Error(`layout must be one of ${LAYOUTS.join(', ')}`);
    view.layout = value;
  } else if (key === 'strain' || key === 'playing') {
    view[key] = Boolean(value);
  } else {
    throw new Error(`unknown view option '${key}'`);
  }
  return {...state, view};
}

/** Moves the playhead to `frame` (clamped to the result's frames). */
export function seek(state, frame) {
  const last = Math.max(0, state.view.frameCount - 1);
  const f = Math.min(last, Math.max(0, Math.round(Number(frame) || 0)));
  return {...state, view: {...state.view, frame: f}};
}

/**
 * Playback clock: given the time `t` in seconds since playback started at frame `startFrame`,
 * the frame to show (looping). Returns startFrame when there is nothing to play.
 */
export function playbackFrame(view, startFrame, t) {
  if (view.frameCount <= 1 || !(view.fps > 0)) return 0;
  const advanced = startFrame + Math.floor(t * view.fps);
  return ((advanced % view.frameCount) + view.frameCount) % view.frameCount;
}

/**
 * Motions the 3D view should draw, in left-to-right order for the side-by-side layout. "source"
 * shows every source of the chosen edit: `source` (the first), then `source/1` … `source/K−1`.
 */
export function shownMotions(view, sourceCount = 1) {
  const shown = [];
  if (view.show.target) shown.push('target');
  if (view.show.source) {
    shown.push('source');
    for (let k = 1; k < sourceCount; ++k) shown.push(`source/${k}`);
  }
  if (view.show.result) shown.push('result');
  return shown;
}

/** The number of sources of the chosen edit, from the server's state document (at least 1). */
export function sourceCount(state) {
  const sources = state.server && state.server.roles && state.server.roles.sources;
  return Array.isArray(sources) && sources.length > 0 ? sources.length : 1;
}

/** Per-component status rows for the component list, from the server's state document. */
export function componentRows(state) {
  const server = state.server;
  if (!server || server.status !== 'ready') return [];
  const solo = new Set(state.components.solo);
  const mute = new Set(state.components.mute);
  return server.components.map((c) => ({
    index: c.index,
    share: c.share,
    selected: c.selected,
    solo: solo.has(c.index),
    mute: mute.has(c.index),
  }));
}
