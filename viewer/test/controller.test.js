import assert from 'node:assert/strict';
import {test} from 'node:test';

import {Api} from '../src/api.js';
import {Controller} from '../src/controller.js';
import {frameSlice} from '../src/protocol.js';

import {FakeServer, RecordingPanel, RecordingRenderer} from './fakes.js';

function setup(options) {
  const server = new FakeServer(options);
  const renderer = new RecordingRenderer();
  const panel = new RecordingPanel();
  const controller = new Controller({
    api: new Api(server.fetch()), renderer, panel, sleep: async () => {},
  });
  return {server, renderer, panel, controller};
}

test('start polls while loading, then loads the mesh, signals and the result', async () => {
  const {server, renderer, panel, controller} = setup();
  server.loadingPolls = 2;
  assert.equal(await controller.start(), true);
  assert.equal(server.requests.filter((r) => r === 'GET /api/state').length, 3);
  assert.deepEqual(renderer.calls[0], ['setMesh', 3, 3]);
  assert.equal(renderer.frames.result.frameCount, 4);
  assert.equal(panel.rows.length, 2);
  assert.equal(controller.state.status, 'ready');
});

test('changing α posts it and the renderer receives the new vertex data', async () => {
  const {renderer, controller} = setup();
  await controller.start();
  const before = Array.from(frameSlice(renderer.frames.result, 0));
  await controller.change('alpha', '0.9');
  await controller.idle();
  const after = Array.from(frameSlice(renderer.frames.result, 0));
  assert.notDeepEqual(after, before);
  assert.equal(after[0], Math.fround(0.9));
  assert.equal(controller.state.params.alpha, 0.9);
});

test('a change of the value in force sends nothing', async () => {
  const {server, controller} = setup();
  await controller.start();
  const n = server.requests.length;
  await controller.change('alpha', 0.5);
  assert.equal(server.requests.length, n);
});

test('a wrong value is refused in the page with a message and no request', async () => {
  const {server, panel, controller} = setup();
  await controller.start();
  const n = server.requests.length;
  await controller.change('p', 7);
  assert.equal(server.requests.length, n);
  assert.deepEqual(panel.messages.at(-1), ['error', 'p must be in (0, 1]']);
});

test('a 400 from the server shows its message and restores the server parameters', async () => {
  const {panel, controller} = setup();
  await controller.start();
  await controller.change('alpha', 5);
  await controller.idle();
  await new Promise((r) => setTimeout(r, 0));
  assert.ok(panel.messages.some(([k, t]) => k === 'error' && t === 'alpha: too large'));
  assert.equal(controller.state.params.alpha, 0.5);
});

test('rapid changes send at most the first and the last', async () => {
  const {server, controller} = setup();
  await controller.start();
  const posts = () => server.requests.filter((r) => r === 'POST /api/params').length;
  controller.change('alpha', 0.1);
  controller.change('alpha', 0.2);
  controller.change('alpha', 0.3);
  await controller.idle();
  assert.equal(posts(), 2);
  assert.equal(server.params.alpha, 0.3);
});

test('showing the target loads it once; the source reloads with each result', async () => {
  const {server, controller} = setup();
  await controller.start();
  await controller.setView('show.target', true);
  await controller.setView('show.source', true);
  await controller.change('alpha', 0.7);
  await controller.idle();
  const gets = (w) => server.requests.filter((r) => r === `GET /api/frames/${w}`).length;
  assert.equal(gets('target'), 1);
  assert.equal(gets('source'), 2);
  assert.equal(gets('result'), 2);
});

test('strain colours are fetched when switched on and dropped when off', async () => {
  const {renderer, controller} = setup();
  await controller.start();
  await controller.setView('strain', true);
  assert.deepEqual(renderer.calls.filter((c) => c[0] === 'setStrain').at(-1),
                   ['setStrain', 'result', 4]);
  await controller.setView('strain', false);
  assert.deepEqual(renderer.calls.filter((c) => c[0] === 'setStrain').at(-1),
                   ['setStrain', 'result', null]);
});

test('solo posts the component list', async () => {
  const {server, controller} = setup();
  await controller.start();
  await controller.toggle(1, 'solo');
  await controller.idle();
  assert.deepEqual(server.params.solo, [1]);
});

test('playback advances frames at the result frame rate and loops', async () => {
  const {renderer, controller} = setup();
  await controller.start();
  controller.tick(10);
  controller.tick(10 + 2 / 24 + 1e-6);
  assert.equal(controller.state.view.frame, 2);
  controller.tick(10 + 5 / 24 + 1e-6);
  assert.equal(controller.state.view.frame, 1);
  assert.deepEqual(renderer.calls.at(-1), ['showFrame', 1]);
  controller.setView('playing', false);
  controller.tick(20);
  assert.equal(controller.state.view.frame, 1);
});

test('save waits for pending changes and reports the files', async () => {
  const {panel, controller} = setup();
  await controller.start();
  controller.change('alpha', 0.3);
  const saved = await controller.save('mine');
  assert.equal(saved.recipe, '/tmp/x.toml');
  assert.match(panel.messages.at(-1)[1], /saved \/tmp\/x.toml and \/tmp\/x.pc2/);
});

test('the source view draws every source of the chosen edit', async () => {
  const {server, renderer, controller} = setup({sources: 2});
  await controller.start();
  controller.setView('show.source', true);
  await controller.pendingLoads;
  assert.ok(server.requests.includes('GET /api/frames/source/1'), server.requests.join(' '));
  const layout = renderer.calls.filter((c) => c[0] === 'setLayout').at(-1);
  assert.equal(layout[1], 'source,source/1,result');
  const loaded = renderer.calls.filter((c) => c[0] === 'setFrames').map((c) => c[1]);
  assert.ok(loaded.includes('source/1'), loaded.join(' '));
});

test('save names every cache the server wrote', async () => {
  const {server, panel, controller} = setup();
  server.saveCaches = [
    {motion: 'flag', cache: '/tmp/x.pc2'},
    {motion: 'wave', cache: '/tmp/x.wave.pc2'},
  ];
  await controller.start();
  await controller.save('mine');
  assert.match(panel.messages.at(-1)[1],
      /saved \/tmp\/x.toml and \/tmp\/x.pc2, \/tmp\/x.wave.pc2$/);
});

test('the edit selector moves every control to the chosen edit and posts to it', async () => {
  const {server, renderer, panel, controller} = setup({edits: 2});
  await controller.start();
  assert.equal(controller.state.params.alpha, 0.5);
  await controller.selectEdit(1);
  await controller.idle();
  assert.equal(controller.state.edit, 1);
  assert.equal(controller.state.params.alpha, 0.6);
  assert.equal(server.chosen, 1);
  assert.equal(frameSlice(renderer.frames.result, 0)[0], Math.fround(0.6));
  await controller.change('alpha', '0.9');
  await controller.idle();
  assert.equal(server.edits[1].alpha, 0.9);
  assert.equal(server.edits[0].alpha, 0.5, 'the other edit keeps its α');
  assert.ok(server.posts.every((p) => p.edit === 1));
  // Mute on the chosen edit with a threshold selection: posted as is (the core decides).
  await controller.change('selection', 'per_frame');
  await controller.toggle(1, 'mute');
  await controller.idle();
  assert.deepEqual(server.edits[1].mute, [1]);
  assert.equal(server.edits[1].selection, 'per_frame');
  assert.deepEqual(server.edits[0].mute, []);
  const kinds = panel.messages.map(([k, t]) => `${k}:${t}`);
  assert.ok(kinds.includes('busy:re-synthesising…'), 'long work shows that it is under way');
  await controller.selectEdit(5);
  assert.match(panel.messages.at(-1)[1], /not one of the recipe's 2 edits/);
});
