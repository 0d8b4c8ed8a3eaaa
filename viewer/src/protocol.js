// Parsing of the server's binary responses (docs/viewer.md, "Binary buffers"). Pure functions:
// no DOM, no fetch, so node's test runner exercises them directly.
//
// Every buffer starts with a 16-byte header of four little-endian 32-bit fields:
//   magic (4 ASCII bytes), version (u32 = 1), rows (u32), columns (u32)
// followed by rows × columns float32 little-endian values, row-major.
//   CMXF  frames:  rows = frames, columns = 3 × vertices  (x0 y0 z0 x1 … of one frame per row)
//   CMXS  strain:  rows = frames, columns = vertices      (per-vertex edge strain |l − l0| / l0)
//   CMXC  signals: rows = components, columns = frames of the concatenated motions

export const HEADER_BYTES = 16;
export const PROTOCOL_VERSION = 1;

/** Thrown when a buffer does not have the documented form; the message says what was expected. */
export class ProtocolError extends Error {
  constructor(message) {
    super(message);
    this.name = 'ProtocolError';
  }
}

function magicOf(view) {
  let s = '';
  for (let i = 0; i < 4; i++) s += String.fromCharCode(view.getUint8(i));
  return s;
}

/**
 * Parses a header + float32 matrix. Returns {magic, rows, columns, data: Float32Array}.
 * `expectedMagic` (optional) is checked. The data is a view on `buffer` when aligned.
 */
export function parseMatrix(buffer, expectedMagic) {
  if (!(buffer instanceof ArrayBuffer)) {
    throw new ProtocolError('expected an ArrayBuffer');
  }
  if (buffer.byteLength < HEADER_BYTES) {
    throw new ProtocolError(
      `buffer of ${buffer.byteLength} bytes is shorter than the ${HEADER_BYTES}-byte header`);
  }
  const view = new DataView(buffer);
  const magic = magicOf(view);
  if (expectedMagic !== undefined && magic !== expectedMagic) {
    throw new ProtocolError(`bad magic '${magic}' (expected '${expectedMagic}')`);
  }
  const version = view.getUint32(4, true);
  if (version !== PROTOCOL_VERSION) {
    throw new ProtocolError(`unsupported version ${version} (expected ${PROTOCOL_VERSION})`);
  }
  const rows = view.getUint32(8, true);
  const columns = view.getUint32(12, true);
  const count = rows * columns;
  const expectedBytes = HEADER_BYTES + 4 * count;
  if (buffer.byteLength !== expectedBytes) {
    throw new ProtocolError(
      `${magic} buffer of ${buffer.byteLength} bytes for ${rows} × ${columns} values ` +
      `(expected ${expectedBytes} bytes)`);
  }
  // Float32Array uses the platform's byte order; every browser and node platform that clothmix
  // targets is little-endian, as the protocol is. Checked once here to be safe.
  const littleEndian = new Uint8Array(new Float32Array([1]).buffer)[3] === 0x3f;
  let data;
  if (littleEndian) {
    data = new Float32Array(buffer, HEADER_BYTES, count);
  } else {
    data = new Float32Array(count);
    for (let i = 0; i < count; i++) data[i] = view.getFloat32(HEADER_BYTES + 4 * i, true);
  }
  return {magic, rows, columns, data};
}

/** Frames buffer → {frameCount, vertexCount, positions: Float32Array (frame-major xyz)}. */
export function parseFrames(buffer) {
  const m = parseMatrix(buffer, 'CMXF');
  if (m.columns % 3 !== 0) {
    throw new ProtocolError(`CMXF buffer has ${m.columns} columns (expected a multiple of 3)`);
  }
  return {frameCount: m.rows, vertexCount: m.columns / 3, positions: m.data};
}

/** Strain buffer → {frameCount, vertexCount, values: Float32Array (frame-major)}. */
export function parseStrain(buffer) {
  const m = parseMatrix(buffer, 'CMXS');
  return {frameCount: m.rows, vertexCount: m.columns, values: m.data};
}

/** Component signals → {componentCount, columnCount, signals: Float32Array (row = component)}. */
export function parseSignals(buffer) {
  const m = parseMatrix(buffer, 'CMXC');
  return {componentCount: m.rows, columnCount: m.columns, signals: m.data};
}

/** The positions of one frame (a subarray view, no copy) of a parsed frames buffer. */
export function frameSlice(frames, frame) {
  if (!Number.isInteger(frame) || frame < 0 || frame >= frames.frameCount) {
    throw new RangeError(`frame ${frame} outside 0..${frames.frameCount - 1}`);
  }
  const n = 3 * frames.vertexCount;
  return frames.positions.subarray(frame * n, (frame + 1) * n);
}

/** Builds a buffer in the protocol's layout (for tests and fakes). */
export function encodeMatrix(magic, rows, columns, values) {
  const buffer = new ArrayBuffer(HEADER_BYTES + 4 * rows * columns);
  const view = new DataView(buffer);
  for (let i = 0; i < 4; i++) view.setUint8(i, magic.charCodeAt(i));
  view.setUint32(4, PROTOCOL_VERSION, true);
  view.setUint32(8, rows, true);
  view.setUint32(12, columns, true);
  for (let i = 0; i < rows * columns; i++) view.setFloat32(HEADER_BYTES + 4 * i, values[i], true);
  return buffer;
}

/**
 * Checks the JSON state document (GET /api/state) has the fields the page relies on and returns
 * it. Throws ProtocolError naming the first missing or ill-typed field.
 */
export function validateState(state) {
  const fail = (what) => {
    throw new ProtocolError(`state: ${what}`);
  };
  if (state === null || typeof state !== 'object') fail('expected an object');
  if (!['loading', 'ready', 'error'].includes(state.status)) {
    fail(`status '${state.status}' (expected loading, ready or error)`);
  }
  if (state.status === 'loading') {
    if (state.progress && typeof state.progress.fraction !== 'number') {
      fail('progress.fraction is not a number');
    }
    return state;
  }
  if (state.status === 'error') {
    if (typeof state.error !== 'string') fail('error is not a string');
    return state;
  }
  if (!Array.isArray(state.motions)) fail('motions is not an array');
  for (const [i, m] of state.motions.entries()) {
    if (typeof m.name !== 'string') fail(`motions[${i}].name is not a string`);
    if (!Number.isInteger(m.frames) || m.frames < 1) fail(`motions[${i}].frames is not a count`);
    if (!Number.isInteger(m.offset) || m.offset < 0) fail(`motions[${i}].offset is not a count`);
  }
  if (!state.params || typeof state.params !== 'object') fail('params is not an object');
  if (!Array.isArray(state.components)) fail('components is not an array');
  if (!state.result || !Number.isInteger(state.result.version)) {
    fail('result.version is not an integer');
  }
  return state;
}
