// Colour ramps of the page (display only: the values come from the server).

/** Strain 0 → blue-grey, `max` and above → red, through yellow; returns [r, g, b] in 0..1. */
export function strainColour(strain, max = 0.05) {
  const t = Math.min(1, Math.max(0, max > 0 ? strain / max : 0));
  const stops = [[0.35, 0.5, 0.75], [0.95, 0.85, 0.25], [0.85, 0.15, 0.1]];
  const x = t * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(x));
  const u = x - i;
  return stops[i].map((c, k) => c + (stops[i + 1][k] - c) * u);
}

/** Base colours of the three motions shown. */
export const MOTION_COLOURS = {
  result: 0xe8a45a,
  target: 0x5aa0e8,
  source: 0x7cc77a,
};

/** Further sources of an edit (`source/K`, K ≥ 1): greens of their own, cycling. */
const MORE_SOURCE_COLOURS = [0x3f9e6e, 0xb5d65a, 0x2e8f9a, 0x8fbf9f];

/** Base colour of a shown motion: result, target, source or source/K. */
export function motionColour(which) {
  if (MOTION_COLOURS[which] !== undefined) return MOTION_COLOURS[which];
  const k = Number(String(which).split('/')[1]);
  return Number.isInteger(k) && k >= 1 ?
    MORE_SOURCE_COLOURS[(k - 1) % MORE_SOURCE_COLOURS.length] : MOTION_COLOURS.source;
}
