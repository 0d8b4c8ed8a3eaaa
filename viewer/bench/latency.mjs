// Update latency of `clothmix view` (docs/viewer.md, "Latency"): starts a real server on a recipe
// (default examples/demo/fig5.toml), waits until it has decomposed, then makes N parameter changes
// (α and p in turn, every one a new value) and prints, median and p95 over the changes:
//   server  the re-synthesis time the server reports (state.result.compute_ms)
//   params  POST /api/params → its state document received (re-synthesis + JSON)
//   update  POST /api/params → the new result positions received (GET /api/frames/result),
//           i.e. what the page waits for before the 3D view changes
// Not a test: it measures, it asserts nothing.
//
//   CLOTHMIX=BUILD/bin/clothmix node viewer/bench/latency.mjs [RECIPE] [--changes N]
//   (CLOTHMIX_VIEWER_DIR=BUILD/viewer/dist passes --viewer-dir)
import {spawn} from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {fileURLToPath} from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const changesAt = args.indexOf('--changes');
const changes = changesAt >= 0 ? Number(args.splice(changesAt, 2)[1]) : 50;
const recipe = args[0] || path.join(here, '..', '..', 'examples', 'demo', 'fig5.toml');
const clothmix = process.env.CLOTHMIX;
if (!clothmix) {
  console.error('set CLOTHMIX to the clothmix executable');
  process.exit(2);
}

function quantile(sorted, q) {
  const i = Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1));
  return sorted[i];
}

function summary(name, values) {
  const s = [...values].sort((a, b) => a - b);
  return `${name.padEnd(7)} median ${quantile(s, 0.5).toFixed(1).padStart(7)} ms   ` +
         `p95 ${quantile(s, 0.95).toFixed(1).padStart(7)} ms   max ${s.at(-1).toFixed(1)} ms`;
}

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'clothmix-latency-'));
const viewArgs = ['-q', 'view', recipe, '--port', '0', '--save-dir', work];
if (process.env.CLOTHMIX_VIEWER_DIR) viewArgs.push('--viewer-dir', process.env.CLOTHMIX_VIEWER_DIR);
const child = spawn(clothmix, viewArgs, {stdio: ['ignore', 'pipe', 'inherit']});
try {
  const base = await new Promise((resolve, reject) => {
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/^(http:\/\/127\.0\.0\.1:\d+)\/$/m);
      if (m) resolve(m[1]);
    });
    child.on('exit', (code) => reject(new Error(`clothmix view exited ${code}`)));
  });
  const t0 = performance.now();
  let state;
  for (;;) {
    state = await (await fetch(`${base}/api/state`)).json();
    if (state.status !== 'loading') break;
    await new Promise((r) => setTimeout(r, 200));
  }
  if (state.status !== 'ready') throw new Error(`the session failed: ${state.error}`);
  const loadS = (performance.now() - t0) / 1000;
  const frames = state.result.frames;
  const vertices = state.mesh.vertices;
  console.log(`${path.basename(recipe)}: ${vertices} vertices, ${frames} frames shown, ` +
              `${state.components.length} components, ${state.motions.length} motions; ` +
              `ready after ${loadS.toFixed(1)} s (load + decomposition)`);
  const server = [];
  const params = [];
  const update = [];
  for (let i = 0; i < changes; i++) {
    // α from 0.2 to 0.8 and p from 0.75 to 0.95, in turn: each change is a new value.
    const body = i % 2 === 0 ? {alpha: 0.2 + (0.6 * i) / changes} :
        {p: 0.75 + (0.2 * i) / changes};
    const start = performance.now();
    const r = await fetch(`${base}/api/params`, {
      method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body),
    });
    const s = await r.json();
    if (!r.ok) throw new Error(`POST /api/params ${JSON.stringify(body)}: ${s.error}`);
    const answered = performance.now();
    const f = await fetch(`${base}/api/frames/result`);
    const buffer = await f.arrayBuffer();
    const done = performance.now();
    if (buffer.byteLength !== 16 + 4 * frames * 3 * vertices) throw new Error('short frames');
    server.push(s.result.compute_ms);
    params.push(answered - start);
    update.push(done - start);
  }
  console.log(`${changes} parameter changes (α, p in turn):`);
  console.log(summary('server', server));
  console.log(summary('params', params));
  console.log(summary('update', update));
} finally {
  child.kill('SIGTERM');
  fs.rmSync(work, {recursive: true, force: true});
}
