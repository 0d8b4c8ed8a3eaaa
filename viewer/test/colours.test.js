import assert from 'node:assert/strict';
import {test} from 'node:test';

import {MOTION_COLOURS, motionColour, strainColour} from '../src/colours.js';

function near(actual, expected) {
  assert.equal(actual.length, expected.length);
  actual.forEach((x, i) => assert.ok(Math.abs(x - expected[i]) < 1e-12, `${actual} ≠ ${expected}`));
}

test('strainColour runs from blue-grey at 0 to red at the maximum and clamps', () => {
  near(strainColour(0), [0.35, 0.5, 0.75]);
  near(strainColour(0.05, 0.05), [0.85, 0.15, 0.1]);
  near(strainColour(1, 0.05), [0.85, 0.15, 0.1]);
  near(strainColour(-1, 0.05), [0.35, 0.5, 0.75]);
  near(strainColour(0.025, 0.05), [0.95, 0.85, 0.25]);
});

test('every source of an edit has a base colour, the first the source colour', () => {
  assert.equal(motionColour('source'), MOTION_COLOURS.source);
  assert.equal(motionColour('result'), MOTION_COLOURS.result);
  const more = [1, 2, 3].map((k) => motionColour(`source/${k}`));
  assert.equal(new Set([MOTION_COLOURS.source, ...more]).size, 4);
  for (const c of more) assert.ok(Number.isInteger(c) && c > 0);
  assert.equal(motionColour('source/x'), MOTION_COLOURS.source);
});
