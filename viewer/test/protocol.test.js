import assert from 'node:assert/strict';
import {test} from 'node:test';

import {
  encodeMatrix,
  frameSlice,
  HEADER_BYTES,
  parseFrames,
  parseMatrix,
  parseSignals,
  parseStrain,
  ProtocolError,
  validateState,
} from '../src/protocol.js';

test('parseFrames reads the header and the frame-major positions', () => {
  // 2 frames of 2 vertices.
  const values = [0, 1, 2, 3, 4, 5, 10, 11, 12, 13, 14, 15];
  const frames = parseFrames(encodeMatrix('CMXF', 2, 6, values));
  assert.equal(frames.frameCount, 2);
  assert.equal(frames.vertexCount, 2);
  assert.deepEqual(Array.from(frameSlice(frames, 1)), [10, 11, 12, 13, 14, 15]);
});

test('parseMatrix reads little-endian float32 exactly as the server writes them', () => {
  const buffer = new ArrayBuffer(HEADER_BYTES + 8);
  const view = new DataView(buffer);
  [0x43, 0x4d, 0x58, 0x43].forEach((b, i) => view.setUint8(i, b));  // "CMXC"
  view.setUint32(4, 1, true);
  view.setUint32(8, 1, true);
  view.setUint32(12, 2, true);
  view.setFloat32(16, 0.1, true);
  view.setFloat32(20, -2.5, true);
  const m = parseSignals(buffer);
  assert.equal(m.componentCount, 1);
  assert.equal(m.columnCount, 2);
  assert.equal(m.signals[0], Math.fround(0.1));
  assert.equal(m.signals[1], -2.5);
});

test('parseMatrix rejects a wrong magic, naming both', () => {
  const b = encodeMatrix('CMXS', 1, 1, [1]);
  assert.throws(() => parseFrames(b), /bad magic 'CMXS' \(expected 'CMXF'\)/);
});

test('parseMatrix rejects a truncated payload', () => {
  const b = encodeMatrix('CMXF', 2, 3, [1, 2, 3, 4, 5, 6]).slice(0, HEADER_BYTES + 20);
  assert.throws(() => parseFrames(b), ProtocolError);
  assert.throws(() => parseFrames(b), /expected 40 bytes/);
});

test('parseMatrix rejects a buffer shorter than the header', () => {
  assert.throws(() => parseMatrix(new ArrayBuffer(7)), /shorter than the 16-byte header/);
});

test('parseMatrix rejects an unknown version', () => {
  const b = encodeMatrix('CMXF', 1, 3, [1, 2, 3]);
  new DataView(b).setUint32(4, 2, true);
  assert.throws(() => parseFrames(b), /unsupported version 2/);
});

test('parseFrames rejects a column count that is not 3 per vertex', () => {
  assert.throws(() => parseFrames(encodeMatrix('CMXF', 1, 4, [1, 2, 3, 4])), /multiple of 3/);
});

test('parseStrain gives one value per vertex and frame', () => {
  const s = parseStrain(encodeMatrix('CMXS', 2, 3, [0, 0.1, 0.2, 0.3, 0.4, 0.5]));
  assert.equal(s.frameCount, 2);
  assert.equal(s.vertexCount, 3);
  assert.equal(s.values.length, 6);
});

test('frameSlice rejects a frame outside the buffer', () => {
  const frames = parseFrames(encodeMatrix('CMXF', 1, 3, [1, 2, 3]));
  assert.throws(() => frameSlice(frames, 1), RangeError);
  assert.throws(() => frameSlice(frames, -1), RangeError);
});

test('validateState accepts loading and error documents without the ready fields', () => {
  assert.equal(validateState({status: 'loading', progress: {fraction: 0.5}}).status, 'loading');
  assert.equal(validateState({status: 'error', error: 'boom'}).error, 'boom');
});

test('validateState names the first bad field of a ready document', () => {
  const ready = {
    status: 'ready',
    motions: [{name: 'a', frames: 10, offset: 0}],
    params: {},
    components: [],
    result: {version: 1},
  };
  assert.equal(validateState(ready), ready);
  assert.throws(() => validateState({...ready, motions: [{name: 'a', frames: 0, offset: 0}]}),
                /motions\[0\]\.frames/);
  assert.throws(() => validateState({...ready, result: {}}), /result\.version/);
  assert.throws(() => validateState({status: 'nope'}), /status 'nope'/);
});
