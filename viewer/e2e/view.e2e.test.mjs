// End-to-end: a real `clothmix view` on a small recipe, driven in Debian's headless Chromium by
// playwright-core. Checks that the page loads without console errors, that the 3D canvas is not
// blank, that changing α changes the vertex data the page receives, that every control has its
// visible label as accessible name, that the edit selector, mute under a threshold selection and
// dragging a second source's range act on the chosen edit, and that "Save" writes the whole state
// as a recipe that `clothmix blend` turns into exactly the positions the page was shown.
//
// Environment: CLOTHMIX (the executable, required), CLOTHMIX_E2E_RECIPE (default small.toml
// beside this file), CLOTHMIX_VIEWER_DIR (the built page, passed as --viewer-dir when set),
// CHROMIUM (default /usr/bin/chromium), CLOTHMIX_E2E_SCREENSHOT (write a PNG of the page there).
import assert from 'node:assert/strict';
import {spawn, spawnSync} from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {after, before, describe, test} from 'node:test';
import {fileURLToPath} from 'node:url';

import {chromium} from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const clothmix = process.env.CLOTHMIX;
const recipe = process.env.CLOTHMIX_E2E_RECIPE || path.join(here, 'small.toml');
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
const READY_MS = 240_000;

/** Parses a PC2 cache: {points, samples, positions: Float32Array}. */
function readPc2(file) {
  const b = fs.readFileSync(file);
  assert.equal(b.toString('latin1', 0, 11), 'POINTCACHE2', `${file}: not a PC2 cache`);
  const points = b.readInt32LE(16);
  const samples = b.readInt32LE(28);
  const positions = new Float32Array(points * samples * 3);
  for (let i = 0; i < positions.length; i++) positions[i] = b.readFloatLE(32 + 4 * i);
  return {points, samples, positions};
}

/** The float32 payload of a CMXF frames buffer (after the 16-byte header). */
function framesPayload(buffer) {
  assert.equal(buffer.toString('latin1', 0, 4), 'CMXF');
  const rows = buffer.readUInt32LE(8);
  const columns = buffer.readUInt32LE(12);
  const data = new Float32Array(rows * columns);
  for (let i = 0; i < data.length; i++) data[i] = buffer.readFloatLE(16 + 4 * i);
  return {rows, columns, data};
}

function startView(work) {
  const args = ['view', recipe, '--port', '0', '--save-dir', work];
  if (process.env.CLOTHMIX_VIEWER_DIR) args.push('--viewer-dir', process.env.CLOTHMIX_VIEWER_DIR);
  const child = spawn(clothmix, args, {stdio: ['ignore', 'pipe', 'pipe']});
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  const url = new Promise((resolve, reject) => {
    let out = '';
    const timer = setTimeout(() => reject(new Error(`no URL from clothmix view: ${stderr}`)), 60_000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/^(http:\/\/127\.0\.0\.1:\d+\/)$/m);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    child.on('exit', (code) => reject(new Error(`clothmix view exited ${code}: ${stderr}`)));
  });
  return {child, url, stderr: () => stderr};
}

describe('clothmix view in headless Chromium', () => {
  let work;
  let view;
  let context;
  let page;
  const consoleErrors = [];
  const resultBuffers = [];

  before(async () => {
    assert.ok(clothmix, 'set CLOTHMIX to the clothmix executable');
    work = fs.mkdtempSync(path.join(os.tmpdir(), 'clothmix-e2e-'));
    view = startView(work);
    const url = await view.url;
    context = await chromium.launchPersistentContext(path.join(work, 'chromium-profile'), {
      executablePath: chromiumPath,
      headless: true,
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
             '--disable-background-networking', '--disable-component-update', '--disable-sync',
             '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
      viewport: {width: 1400, height: 900},
    });
    page = context.pages()[0] || await context.newPage();
    page.on('console', (m) => {
      if (m.type() === 'error') consoleErrors.push(m.text());
    });
    page.on('pageerror', (e) => consoleErrors.push(String(e)));
    page.on('response', async (r) => {
      if (r.url().endsWith('/api/frames/result') && r.ok()) resultBuffers.push(await r.body());
    });
    await page.goto(url);
    await page.waitForFunction(
        () => window.clothmix && window.clothmix.state.status === 'ready' &&
              window.clothmix.loaded.result,
        null, {timeout: READY_MS, polling: 250});
  });

  after(async () => {
    if (context) await context.close();
    if (view) view.child.kill('SIGTERM');
    if (work) fs.rmSync(work, {recursive: true, force: true});
  });

  test('the page loads with no console errors', async () => {
    await page.waitForTimeout(500);
    assert.deepEqual(consoleErrors, []);
  });

  test('the 3D canvas is not blank', async () => {
    const stats = await page.evaluate(() => {
      const src = document.getElementById('view3d');
      const c = document.createElement('canvas');
      c.width = src.width;
      c.height = src.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(src, 0, 0);
      const data = ctx.getImageData(0, 0, c.width, c.height).data;
      const colours = new Set();
      let warm = 0;  // pixels of the result's orange cloth
      for (let i = 0; i < data.length; i += 4) {
        colours.add(((data[i] >> 3) << 10) | ((data[i + 1] >> 3) << 5) | (data[i + 2] >> 3));
        if (data[i] > data[i + 2] + 40 && data[i] > 90) warm += 1;
      }
      return {colours: colours.size, warm, pixels: data.length / 4};
    });
    assert.ok(stats.colours > 20, `only ${stats.colours} colours on the canvas`);
    assert.ok(stats.warm > stats.pixels / 500, `cloth covers ${stats.warm} of ${stats.pixels} px`);
    if (process.env.CLOTHMIX_E2E_SCREENSHOT) {
      await page.getByLabel('target', {exact: true}).check();
      await page.waitForFunction(() => window.clothmix.loaded.target, null, {timeout: 30_000});
      await page.getByRole('button', {name: 'Pause'}).click();
      await page.evaluate(() => window.clothmix.seek(20));
      await page.waitForTimeout(300);
      await page.screenshot({path: process.env.CLOTHMIX_E2E_SCREENSHOT});
      await page.getByLabel('target', {exact: true}).uncheck();
    }
  });

  test('every control is found by role and its visible label as accessible name', async () => {
    const controls = [
      ['combobox', 'edit'], ['combobox', 'mode'], ['slider', 'α'], ['slider', 'β'],
      ['checkbox', 'α + pβ = 1'], ['slider', 'p'], ['combobox', 'selection'],
      ['combobox', 'measure'], ['slider', 'frame'], ['checkbox', 'result'], ['checkbox', 'target'],
      ['checkbox', 'source'], ['combobox', 'layout'], ['checkbox', 'strain colours'],
      ['textbox', 'save as'], ['checkbox', 'overwrite'], ['checkbox', 'solo 1'],
      ['checkbox', 'mute 1'], ['checkbox', 'solo 6'], ['checkbox', 'mute 6'],
    ];
    for (const [role, name] of controls) {
      const control = page.getByRole(role, {name, exact: true});
      assert.equal(await control.count(), 1, `${role} "${name}"`);
      // The name comes from a <label> on the page that is visible and says exactly that.
      const label = await control.evaluate((el) => {
        const l = el.labels && el.labels[0];
        if (!l) return null;
        const box = l.getBoundingClientRect();
        const style = getComputedStyle(l);
        return {text: l.textContent.trim(), visible: box.width > 0 && box.height > 0 &&
                style.visibility !== 'hidden' && style.display !== 'none'};
      });
      assert.deepEqual(label, {text: name, visible: true}, `${role} "${name}" label`);
    }
    for (const name of ['Save', /^(Play|Pause)$/]) {
      const button = page.getByRole('button', {name});
      assert.equal(await button.count(), 1, String(name));
      assert.ok(await button.isVisible(), String(name));
    }
    // The recipe's two edits are offered by name.
    const options = await page.getByRole('combobox', {name: 'edit'}).locator('option')
        .allTextContents();
    assert.deepEqual(options, ['edit 1: flag ← wave', 'edit 2: flag ← wave + sway']);
  });

  test('changing α changes the vertex data the page receives', async () => {
    const before = resultBuffers.length;
    assert.ok(before >= 1);
    await page.getByLabel('α', {exact: true}).fill('0.2');
    await page.waitForFunction((n) => window.clothmix.state.params.alpha === 0.2, null,
                               {timeout: 30_000});
    await page.waitForFunction(
        () => window.clothmix.loaded.result.version === window.clothmix.state.server.result.version,
        null, {timeout: 30_000});
    // The response listener reads bodies asynchronously: poll for the new buffer (bounded).
    for (let waited = 0; resultBuffers.length <= before && waited < 30_000; waited += 100) {
      await page.waitForTimeout(100);
    }
    assert.ok(resultBuffers.length > before, 'no new result frames after changing α');
    const a = framesPayload(resultBuffers[before - 1]);
    const b = framesPayload(resultBuffers.at(-1));
    assert.equal(a.data.length, b.data.length);
    let maxDiff = 0;
    for (let i = 0; i < a.data.length; i++) maxDiff = Math.max(maxDiff, Math.abs(a.data[i] - b.data[i]));
    assert.ok(maxDiff > 1e-4, `α 0.6 → 0.2 moved the cloth by at most ${maxDiff}`);
  });

  test('a wrong value gets the server message, not a crash', async () => {
    const r = await page.evaluate(async () => {
      const res = await fetch('/api/params', {method: 'POST', headers: {'Content-Type': 'application/json'},
                                              body: JSON.stringify({p: 7})});
      return {status: res.status, body: await res.json()};
    });
    assert.equal(r.status, 400);
    assert.match(r.body.error, /^p: /);
  });

  /** Waits until every change has been answered and the page holds the newest result. */
  async function settle() {
    await page.evaluate(() => window.clothmix.idle());
    await page.waitForFunction(
        () => window.clothmix.loaded.result.version === window.clothmix.state.server.result.version,
        null, {timeout: 60_000});
  }

  test('the edit selector, mute with a threshold and a second source range act on edit 2',
       async () => {
    await page.getByRole('combobox', {name: 'edit', exact: true}).selectOption('1');
    await page.waitForFunction(() => window.clothmix.state.server.edit === 1, null,
                               {timeout: 30_000});
    await settle();
    const state = () => page.evaluate(() => window.clothmix.state.server);
    let server = await state();
    assert.equal(server.params.selection, 'per_frame');
    assert.deepEqual(server.roles.sources, [1, 2]);
    assert.equal(server.edits[0].params.alpha, 0.2, 'edit 1 keeps the α set before');
    // The timeline draws the chosen edit's target and both source ranges.
    const boxes = await page.evaluate(() => window.clothmix.panel.timeline.boxes
        .map((b) => [b.key, b.motion, b.begin, b.end]));
    assert.deepEqual(boxes, [['target', 0, 0, 12], ['source', 1, 0, 12], ['source', 2, 4, 16]]);
    // The 3D view draws both sources of edit 2 when sources are shown.
    await page.getByRole('checkbox', {name: 'source', exact: true}).check();
    await page.waitForFunction(() => window.clothmix.loaded['source/1'] !== undefined, null,
                               {timeout: 30_000});
    await settle();
    const sourceViews = await page.evaluate(() => {
      const first = window.clothmix.loaded.source.frames.positions;
      const second = window.clothmix.loaded['source/1'].frames.positions;
      let differs = 0;
      for (let i = 0; i < first.length; i++) differs = Math.max(differs, Math.abs(first[i] - second[i]));
      return {differs, length: second.length};
    });
    assert.ok(sourceViews.length > 0 && sourceViews.differs > 1e-4,
              `source 2 is drawn with its own frames (${JSON.stringify(sourceViews)})`);
    await page.getByRole('checkbox', {name: 'source', exact: true}).uncheck();
    const before = await page.evaluate(() => Array.from(window.clothmix.loaded.result.frames.positions));
    await page.getByRole('slider', {name: 'p', exact: true}).fill('0.7');
    await page.waitForFunction(() => window.clothmix.state.server.params.p === 0.7, null,
                               {timeout: 30_000});
    await page.getByRole('checkbox', {name: 'mute 1', exact: true}).check();
    await page.waitForFunction(() => window.clothmix.state.server.params.mute.length === 1, null,
                               {timeout: 30_000});
    await settle();
    server = await state();
    assert.equal(server.components[0].selected, 0, 'a muted component is never mixed');
    assert.equal(server.params.selection, 'per_frame', 'mute keeps the threshold selection');
    // Drag the second source's range 6 frames to the right on the timeline.
    const drag = await page.evaluate(() => {
      const canvas = document.getElementById('timeline');
      const r = canvas.getBoundingClientRect();
      const {boxes, layout} = window.clothmix.panel.timeline;
      const b = boxes[2];
      return {x: r.left + (b.x0 + b.x1) / 2, y: r.top + r.height - 14, step: layout.pxPerColumn};
    });
    await page.mouse.move(drag.x, drag.y);
    await page.mouse.down();
    await page.mouse.move(drag.x + 3 * drag.step, drag.y, {steps: 3});
    await page.mouse.move(drag.x + 6 * drag.step, drag.y, {steps: 3});
    await page.mouse.up();
    await page.waitForFunction(
        () => window.clothmix.state.server.params.sources_frames[1][0] === 10, null,
        {timeout: 30_000});
    await settle();
    server = await state();
    assert.deepEqual(server.params.sources_frames, [[0, 12], [10, 22]]);
    const after = await page.evaluate(() => Array.from(window.clothmix.loaded.result.frames.positions));
    let moved = 0;
    for (let i = 0; i < after.length; i++) moved = Math.max(moved, Math.abs(after[i] - before[i]));
    assert.ok(moved > 1e-5, `p, mute and the source range moved the cloth by ${moved}`);
  });

  test('Save writes a recipe that clothmix blend turns into the shown positions', async () => {
    await settle();
    const shown = await page.evaluate(() => Array.from(window.clothmix.loaded.result.frames.positions));
    await page.getByRole('textbox', {name: 'save as', exact: true}).fill('e2e');
    await page.getByRole('button', {name: 'Save'}).click();
    await page.waitForFunction(() => /saved/.test(document.getElementById('status').textContent),
                               null, {timeout: 60_000});
    const saved = path.join(work, 'e2e.toml');
    assert.ok(fs.existsSync(saved), 'no e2e.toml written');
    assert.ok(fs.existsSync(path.join(work, 'e2e.pc2')), 'no e2e.pc2 written');
    // The whole state: both edits, both sources of edit 2, and every changed parameter.
    const text = fs.readFileSync(saved, 'utf8');
    const edits = text.split('[[edits]]').slice(1);
    assert.equal(edits.length, 2, text);
    assert.match(edits[0], /^alpha = 0\.2$/m);
    assert.match(edits[1], /^p = 0\.7$/m);
    assert.match(edits[1], /^mute = \[0\]$/m);
    assert.match(edits[1], /^selection = "per_frame"$/m);
    assert.match(edits[1], /motion = "sway", frames = \[10, 22\]/);
    const out = path.join(work, 'blend.pc2');
    const blend = spawnSync(clothmix, ['-q', 'blend', saved, '--no-outputs', '-o', out],
                            {encoding: 'utf8', timeout: 300_000});
    assert.equal(blend.status, 0, `clothmix blend failed: ${blend.stderr}`);
    // The response listener reads bodies asynchronously: poll (bounded) for the shown buffer.
    const same = (b) => b.length === shown.length && b.every((x, i) => x === shown[i]);
    let received = framesPayload(resultBuffers.at(-1));
    for (let waited = 0; !same(received.data) && waited < 10_000; waited += 100) {
      await page.waitForTimeout(100);
      received = framesPayload(resultBuffers.at(-1));
    }
    assert.ok(same(received.data), 'the last buffer received is the one shown');
    for (const file of [out, path.join(work, 'e2e.pc2')]) {
      const cache = readPc2(file);
      assert.equal(cache.samples, received.rows, file);
      assert.equal(cache.points * 3, received.columns, file);
      let differing = 0;
      for (let i = 0; i < shown.length; i++) if (cache.positions[i] !== shown[i]) differing++;
      assert.equal(differing, 0, `${file}: ${differing} of ${shown.length} values differ`);
    }
  });
});
