import assert from 'node:assert/strict';
import {test} from 'node:test';

import {strainColour} from '../src/colours.js';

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
