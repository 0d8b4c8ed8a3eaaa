import assert from 'node:assert/strict';
import {test} from 'node:test';

import {dragRange, drawTimeline, hitTest, layoutTimeline, rangeBoxes} from '../src/timeline.js';

const motions = [{name: 'flag', frames: 100, offset: 0}, {name: 'wave', frames: 100, offset: 100}];

test('layoutTimeline maps columns to pixels inside the margins', () => {
  const l = layoutTimeline(motions, 216, 8);
  assert.equal(l.columns, 200);
  assert.equal(l.x(0), 8);
  assert.equal(l.x(200), 208);
  assert.equal(l.column(108), 100);
  assert.equal(l.segments[1].x0, 108);
});

test('rangeBoxes place the source range on the source motion', () => {
  const l = layoutTimeline(motions, 216, 8);
  const boxes = rangeBoxes(l, motions, {target_frames: [10, 20], source_frames: [0, 10]},
                           {target: 0, source: 1});
  assert.equal(boxes.length, 2);
  assert.deepEqual([boxes[0].x0, boxes[0].x1], [18, 28]);
  assert.deepEqual([boxes[1].x0, boxes[1].x1], [108, 118]);
});

test('hitTest finds edges before bodies and nothing outside', () => {
  const l = layoutTimeline(motions, 216, 8);
  const boxes = rangeBoxes(l, motions, {target_frames: [10, 50], source_frames: [0, 30]},
                           {target: 0, source: 1});
  assert.deepEqual(hitTest(boxes, 18), {key: 'target', part: 'start'});
  assert.deepEqual(hitTest(boxes, 57), {key: 'target', part: 'end'});
  assert.deepEqual(hitTest(boxes, 35), {key: 'target', part: 'body'});
  assert.deepEqual(hitTest(boxes, 123), {key: 'source', source: 0, part: 'body'});
  assert.equal(hitTest(boxes, 80), null);
});

test('dragRange moves a body keeping its length and stops at the motion ends', () => {
  assert.deepEqual(dragRange([10, 20], 'body', 5, 100), [15, 25]);
  assert.deepEqual(dragRange([10, 20], 'body', -50, 100), [0, 10]);
  assert.deepEqual(dragRange([10, 20], 'body', 500, 100), [90, 100]);
});

test('dragRange edges never cross', () => {
  assert.deepEqual(dragRange([10, 20], 'start', 30, 100), [19, 20]);
  assert.deepEqual(dragRange([10, 20], 'end', -30, 100), [10, 11]);
  assert.deepEqual(dragRange([10, 20], 'end', 200, 100), [10, 100]);
  assert.deepEqual(dragRange([10, 20], 'start', 2.4, 100), [12, 20]);
  assert.throws(() => dragRange([1, 2], 'middle', 1, 10), /unknown part/);
});

test('drawTimeline draws every motion, range and the playhead', () => {
  const calls = [];
  const ctx = new Proxy({}, {
    get: (_, name) => (...args) => calls.push([name, ...args]),
    set: (_, name, value) => {
      calls.push([`set ${name}`, value]);
      return true;
    },
  });
  const l = layoutTimeline(motions, 216, 8);
  const boxes = rangeBoxes(l, motions, {target_frames: [10, 20], source_frames: [0, 10]},
                           {target: 0, source: 1});
  drawTimeline(ctx, {width: 216, height: 48, layout: l, boxes, playColumn: 50});
  const rects = calls.filter((c) => c[0] === 'fillRect');
  assert.equal(rects.length, 1 + 2 + 2 + 1);  // background, motions, ranges, playhead
  const texts = calls.filter((c) => c[0] === 'fillText').map((c) => c[1]);
  assert.deepEqual(texts, ['flag', 'wave', 'target 10–20', 'source 0–10']);
  assert.equal(rects[5][1], l.x(50) - 1);
});

test('rangeBoxes draw one box per source of a multi-source edit, on its own motion', () => {
  const three = [...motions, {name: 'twist', frames: 100, offset: 200}];
  const l = layoutTimeline(three, 316, 8);
  const boxes = rangeBoxes(l, three,
                           {target_frames: [10, 20], sources_frames: [[0, 10], [50, 70]]},
                           {target: 0, source: 1, sources: [1, 2]});
  assert.equal(boxes.length, 3);
  assert.deepEqual([boxes[2].motion, boxes[2].x0, boxes[2].x1], [2, 258, 278]);
  assert.deepEqual(hitTest(boxes, 268), {key: 'source', source: 1, part: 'body'});
  assert.deepEqual(hitTest(boxes, 108), {key: 'source', source: 0, part: 'start'});
  const calls = [];
  const ctx = new Proxy({}, {get: (_, name) => (...args) => calls.push([name, ...args]),
                             set: () => true});
  drawTimeline(ctx, {width: 316, height: 48, layout: l, boxes, playColumn: null});
  const texts = calls.filter((c) => c[0] === 'fillText').map((c) => c[1]);
  assert.deepEqual(texts.slice(3), ['target 10–20', 'source 1 0–10', 'source 2 50–70']);
});
