import assert from 'node:assert/strict';
import {test} from 'node:test';

import {
  applyServerState,
  componentRows,
  editLabels,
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
} from '../src/state.js';

export function readyServer(overrides = {}) {
  return {
    status: 'ready',
    motions: [{name: 'flag', frames: 20, offset: 0}, {name: 'wave', frames: 20, offset: 20}],
    roles: {target: 0, source: 1},
    params: {
      mode: 'weighted', alpha: 0.5, beta: 0.5, constraint: false, p: 0.9, selection: 'all',
      measure: 'abs', target_frames: [0, 20], source_frames: [0, 20], solo: [], mute: [2],
    },
    components: [{index: 0, share: 0.6, selected: 1}, {index: 1, share: 0.3, selected: 0},
                 {index: 2, share: 0.1, selected: 0}],
    result: {version: 3, frames: 20, fps: 30},
    ...overrides,
  };
}

test('applyServerState takes the params, solo/mute and frame count of a ready document', () => {
  const s = applyServerState(initialState(), readyServer());
  assert.equal(s.status, 'ready');
  assert.equal(s.params.alpha, 0.5);
  assert.deepEqual(s.components.mute, [2]);
  assert.equal('mute' in s.params, false);
  assert.equal(s.view.frameCount, 20);
  assert.equal(s.view.fps, 30);
});

test('applyServerState keeps the playhead inside a shorter result', () => {
  let s = applyServerState(initialState(), readyServer());
  s = seek(s, 15);
  s = applyServerState(s, readyServer({result: {version: 4, frames: 10, fps: 30}}));
  assert.equal(s.view.frame, 9);
});

test('applyServerState of a loading document keeps progress and no params', () => {
  const s = applyServerState(initialState(),
                             {status: 'loading', progress: {stage: 'fastica', fraction: 0.4}});
  assert.equal(s.status, 'loading');
  assert.equal(s.progress.fraction, 0.4);
  assert.deepEqual(s.params, {});
});

test('setParam converts numbers from text and marks the state dirty', () => {
  const s0 = applyServerState(initialState(), readyServer());
  const {state, error} = setParam(s0, 'alpha', '0.25');
  assert.equal(error, null);
  assert.equal(state.params.alpha, 0.25);
  assert.equal(state.dirty, true);
  assert.equal(s0.params.alpha, 0.5, 'the old state is not mutated');
});

test('setParam rejects values of the wrong kind with a message and keeps the state', () => {
  const s0 = applyServerState(initialState(), readyServer());
  for (const [key, value, message] of [
    ['alpha', 'abc', /α must be a number/],
    ['alpha', '', /α must be a number/],
    ['p', 0, /p must be in \(0, 1\]/],
    ['p', 1.5, /p must be in/],
    ['mode', 'blend', /mode must be one of swap, add, weighted/],
    ['target_frames', [5, 5], /begin < end/],
    ['constraint', 'yes', /on or off/],
    ['colour', 1, /unknown parameter 'colour'/],
  ]) {
    const {state, error} = setParam(s0, key, value);
    assert.match(error, message, `${key} = ${value}`);
    assert.equal(state, s0);
  }
});

test('setParam of the value in force returns the same state (no request)', () => {
  const s0 = applyServerState(initialState(), readyServer());
  assert.equal(setParam(s0, 'alpha', 0.5).state, s0);
  assert.equal(setParam(s0, 'target_frames', [0, 20]).state, s0);
});

test('toggleComponent: solo and mute exclude each other and toggle off', () => {
  let s = applyServerState(initialState(), readyServer());
  s = toggleComponent(s, 2, 'solo');
  assert.deepEqual(s.components, {solo: [2], mute: []});
  s = toggleComponent(s, 0, 'solo');
  assert.deepEqual(s.components.solo, [0, 2]);
  s = toggleComponent(s, 2, 'solo');
  assert.deepEqual(s.components.solo, [0]);
  assert.throws(() => toggleComponent(s, 0, 'hide'), /unknown toggle/);
});

test('paramsRequest carries every param with solo and mute', () => {
  const s = toggleComponent(applyServerState(initialState(), readyServer()), 1, 'solo');
  const body = paramsRequest(s);
  assert.equal(body.mode, 'weighted');
  assert.deepEqual(body.solo, [1]);
  assert.deepEqual(body.mute, [2]);
});

test('setView toggles motions and checks layout names', () => {
  let s = initialState();
  s = setView(s, 'show.target', true);
  assert.deepEqual(shownMotions(s.view), ['target', 'result']);
  s = setView(s, 'layout', 'overlay');
  assert.equal(s.view.layout, 'overlay');
  assert.throws(() => setView(s, 'layout', 'grid'), /layout must be one of/);
  assert.throws(() => setView(s, 'show.other', true), /unknown motion/);
});

test('playbackFrame loops at the frame rate', () => {
  const view = {frameCount: 10, fps: 10};
  assert.equal(playbackFrame(view, 0, 0), 0);
  assert.equal(playbackFrame(view, 0, 0.55), 5);
  assert.equal(playbackFrame(view, 8, 0.3), 1);
  assert.equal(playbackFrame({frameCount: 1, fps: 10}, 0, 5), 0);
});

test('seek clamps and rounds', () => {
  const s = applyServerState(initialState(), readyServer());
  assert.equal(seek(s, 99).view.frame, 19);
  assert.equal(seek(s, -3).view.frame, 0);
  assert.equal(seek(s, '4.6').view.frame, 5);
});

test('componentRows joins the server components with solo/mute', () => {
  const rows = componentRows(applyServerState(initialState(), readyServer()));
  assert.equal(rows.length, 3);
  assert.deepEqual(rows[2], {index: 2, share: 0.1, selected: 0, solo: false, mute: true});
  assert.deepEqual(componentRows(initialState()), []);
});

/** A ready document of a recipe with two edits, the second of two sources, edit 0 chosen. */
export function twoEditServer(overrides = {}) {
  const base = readyServer();
  const first = {...base.params, sources_frames: [[0, 20]]};
  const second = {
    ...base.params, alpha: 0.8, selection: 'per_frame', target_frames: [2, 8],
    source_frames: [1, 7], sources_frames: [[1, 7], [4, 10]], solo: [1], mute: [],
  };
  return readyServer({
    motions: [...base.motions, {name: 'twist', frames: 20, offset: 40}],
    roles: {target: 0, source: 1, sources: [1]},
    edit: 0,
    edit_count: 2,
    params: first,
    edits: [{index: 0, target: 0, sources: [1], params: first},
            {index: 1, target: 0, sources: [1, 2], params: second}],
    ...overrides,
  });
}

test('selectEdit makes the chosen edit\'s params and solo/mute the page\'s', () => {
  const s0 = applyServerState(initialState(), twoEditServer());
  assert.equal(s0.edit, 0);
  const {state, error} = selectEdit(s0, 1);
  assert.equal(error, null);
  assert.equal(state.edit, 1);
  assert.equal(state.params.alpha, 0.8);
  assert.deepEqual(state.params.sources_frames, [[1, 7], [4, 10]]);
  assert.deepEqual(state.components, {solo: [1], mute: []});
  assert.equal(state.dirty, true);
  const body = paramsRequest(state);
  assert.equal(body.edit, 1);
  assert.equal(body.selection, 'per_frame');
  assert.equal('source_frames' in body, false, 'ranges go once, as sources_frames');
  assert.match(selectEdit(s0, 2).error, /not one of the recipe's 2 edits/);
  assert.equal(selectEdit(s0, 0).state, s0);
});

test('applyServerState follows the edit the server says is chosen', () => {
  const server = twoEditServer();
  const s = applyServerState(initialState(), {...server, edit: 1, params: server.edits[1].params});
  assert.equal(s.edit, 1);
  assert.deepEqual(s.components.solo, [1]);
});

test('setParam of one source range keeps source_frames and sources_frames in step', () => {
  const s0 = selectEdit(applyServerState(initialState(), twoEditServer()), 1).state;
  const {state} = setParam(s0, 'sources_frames', [[1, 7], [6, 12]]);
  assert.deepEqual(state.params.sources_frames, [[1, 7], [6, 12]]);
  assert.deepEqual(state.params.source_frames, [1, 7]);
  const first = setParam(s0, 'source_frames', [0, 5]).state;
  assert.deepEqual(first.params.sources_frames, [[0, 5], [4, 10]]);
  assert.match(setParam(s0, 'sources_frames', [[1, 7], [6, 6]]).error, /source 2 frames/);
});

test('editLabels names every edit by its motions', () => {
  assert.deepEqual(editLabels(twoEditServer()),
                   ['edit 1: flag ← wave', 'edit 2: flag ← wave + twist']);
  assert.deepEqual(editLabels(readyServer()), ['edit 1: flag ← wave']);
  assert.deepEqual(editLabels(null), []);
});

test('shownMotions lists every source of the chosen edit when sources are shown', () => {
  const view = {show: {target: true, source: true, result: true}};
  assert.deepEqual(shownMotions(view, 3), ['target', 'source', 'source/1', 'source/2', 'result']);
  assert.deepEqual(shownMotions(view), ['target', 'source', 'result']);
  assert.deepEqual(sourceCount({server: {roles: {sources: [1, 2]}}}), 2);
  assert.deepEqual(sourceCount({server: null}), 1);
});
