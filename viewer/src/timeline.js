// The timeline of the concatenated motions with the target and source ranges on it: layout, hit
// testing and dragging as pure functions of numbers, plus drawing onto any Canvas-2D-like context
// (a recording fake in the tests, the page's <canvas> in the browser).

export const EDGE_GRAB_PX = 6;

/**
 * Layout of `motions` ([{name, frames, offset}]) across `width` pixels with `margin` on each side.
 * Returns {x(column), column(x), segments: [{index, name, x0, x1}], pxPerColumn, columns}.
 */
export function layoutTimeline(motions, width, margin = 8) {
  const columns = motions.reduce((n, m) => Math.max(n, m.offset + m.frames), 0);
  const span = Math.max(1, width - 2 * margin);
  const pxPerColumn = columns > 0 ? span / columns : 0;
  const x = (column) => margin + column * pxPerColumn;
  const column = (px) => (pxPerColumn > 0 ? (px - margin) / pxPerColumn : 0);
  const segments = motions.map((m, index) => ({
    index,
    name: m.name,
    x0: x(m.offset),
    x1: x(m.offset + m.frames),
  }));
  return {x, column, segments, pxPerColumn, columns};
}

/**
 * The ranges drawn on the timeline, in concatenated columns: [{key, source?, motion, begin, end,
 * x0, x1}]: the edit's target range (params.target_frames on roles.target) and one box per source
 * (params.sources_frames[k] on roles.sources[k]; a document without them gives source_frames on
 * roles.source). Ranges are [begin, end) frames of their motion.
 */
export function rangeBoxes(layout, motions, params, roles) {
  const boxes = [];
  const push = (key, motion, range, extra = {}) => {
    if (!range || motion === undefined || !motions[motion]) return;
    const offset = motions[motion].offset;
    boxes.push({
      key,
      ...extra,
      motion,
      begin: range[0],
      end: range[1],
      x0: layout.x(offset + range[0]),
      x1: layout.x(offset + range[1]),
    });
  };
  push('target', roles.target, params.target_frames);
  const ranges = Array.isArray(params.sources_frames) ? params.sources_frames :
      [params.source_frames];
  const sources = Array.isArray(roles.sources) ? roles.sources : [roles.source];
  ranges.forEach((range, k) => push('source', sources[k], range, {source: k, of: ranges.length}));
  return boxes;
}

/** What a press at pixel `px` grabs: {key, source?, part: 'start' | 'end' | 'body'} or null. */
export function hitTest(boxes, px, grab = EDGE_GRAB_PX) {
  // Edges first (a narrow range is still resizable), then bodies; sources above the target.
  const ordered = [...boxes].reverse();
  const hit = (b, part) => (b.key === 'source' ? {key: b.key, source: b.source, part} :
                                                 {key: b.key, part});
  for (const b of ordered) {
    if (Math.abs(px - b.x0) <= grab) return hit(b, 'start');
    if (Math.abs(px - b.x1) <= grab) return hit(b, 'end');
  }
  for (const b of ordered) {
    if (px > b.x0 && px < b.x1) return hit(b, 'body');
  }
  return null;
}

/** The name a box is drawn with: "target", "source", or "source K" (1-based) of several. */
export function boxLabel(box) {
  return box.key === 'source' && box.of > 1 ? `source ${box.source + 1}` : box.key;
}

/**
 * The range [begin, end) after dragging `part` by `deltaFrames` inside a motion of `frameCount`
 * frames: a body keeps its length, an edge never comes closer than one frame to the other.
 */
export function dragRange(range, part, deltaFrames, frameCount) {
  const [begin, end] = range;
  const d = Math.round(deltaFrames);
  if (part === 'body') {
    const length = end - begin;
    const start = Math.min(Math.max(0, begin + d), frameCount - length);
    return [start, start + length];
  }
  if (part === 'start') return [Math.min(Math.max(0, begin + d), end - 1), end];
  if (part === 'end') return [begin, Math.max(Math.min(frameCount, end + d), begin + 1)];
  throw new Error(`unknown part '${part}'`);
}

/** Colours of the timeline, shared with the legend in the page. */
export const TIMELINE_COLOURS = {
  background: '#1d2127',
  motion: ['#39424e', '#4a5563'],
  target: 'rgba(80, 170, 255, 0.55)',
  source: 'rgba(255, 160, 60, 0.55)',
  sources: ['rgba(255, 160, 60, 0.55)', 'rgba(110, 220, 120, 0.55)', 'rgba(220, 110, 220, 0.55)'],
  playhead: '#ffffff',
  text: '#d8dee9',
};

/**
 * Draws the timeline onto `ctx` (CanvasRenderingContext2D-like) of size width × height.
 * `playColumn` is the concatenated column of the playhead (or null).
 */
export function drawTimeline(ctx, {width, height, layout, boxes, playColumn}) {
  const c = TIMELINE_COLOURS;
  ctx.fillStyle = c.background;
  ctx.fillRect(0, 0, width, height);
  const barTop = 18;
  const barHeight = height - barTop - 6;
  for (const s of layout.segments) {
    ctx.fillStyle = c.motion[s.index % 2];
    ctx.fillRect(s.x0, barTop, s.x1 - s.x0, barHeight);
    ctx.fillStyle = c.text;
    ctx.font = '11px sans-serif';
    ctx.fillText(s.name, s.x0 + 3, 12);
  }
  for (const b of boxes) {
    ctx.fillStyle = b.key === 'source' ? c.sources[b.source % c.sources.length] : c[b.key];
    ctx.fillRect(b.x0, barTop + 2, b.x1 - b.x0, barHeight - 4);
    ctx.fillStyle = c.text;
    ctx.fillText(`${boxLabel(b)} ${b.begin}–${b.end}`, b.x0 + 3, barTop + 14);
  }
  if (playColumn !== null && playColumn !== undefined) {
    const px = layout.x(playColumn);
    ctx.fillStyle = c.playhead;
    ctx.fillRect(px - 1, barTop - 4, 2, barHeight + 8);
  }
}
