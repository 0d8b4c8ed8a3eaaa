// The page: builds the controller with the three.js renderer and the DOM panel, and wires every
// control. All mixing happens in the server; this file only reads controls and shows answers.
import 'uplot/dist/uPlot.min.css';
import './style.css';

import uPlot from 'uplot';

import {Api} from './api.js';
import {Controller} from './controller.js';
import {ThreeRenderer} from './scene3d.js';
import {editLabels} from './state.js';
import {dragRange, drawTimeline, hitTest, layoutTimeline, rangeBoxes} from './timeline.js';

const $ = (id) => document.getElementById(id);

function formatNumber(x, digits = 2) {
  return x === null || x === undefined || Number.isNaN(x) ? '—' : Number(x).toFixed(digits);
}

/** The DOM side of the panel interface of controller.js. */
class DomPanel {
  constructor() {
    this.controller = null;
    this.plots = [];
    this.rowsKey = '';
    this.drag = null;
  }

  update(state) {
    const loading = $('loading');
    if (state.status === 'loading') {
      loading.hidden = false;
      const p = state.progress || {fraction: 0, stage: 'loading'};
      $('load-progress').value = p.fraction || 0;
      $('load-label').textContent =
          `${p.stage || 'loading'} ${Math.round(100 * (p.fraction || 0))} % ${p.detail || ''}`;
      return;
    }
    loading.hidden = true;
    if (state.status !== 'ready') return;
    const server = state.server;
    const params = state.params;
    $('recipe-name').textContent = server.recipe || '';
    const labels = editLabels(server);
    const editSelect = $('edit');
    if (editSelect.options.length !== labels.length ||
        labels.some((l, k) => editSelect.options[k].textContent !== l)) {
      editSelect.replaceChildren(...labels.map((l, k) => new Option(l, String(k))));
    }
    editSelect.value = String(state.edit);
    editSelect.disabled = labels.length < 2;
    $('mode').value = params.mode;
    const weights = server.weights || {};
    const alpha = params.alpha ?? weights.alpha;
    const beta = params.constraint ? weights.beta : (params.beta ?? weights.beta);
    $('alpha').value = alpha;
    $('alpha-out').textContent = formatNumber(alpha);
    $('beta').value = beta;
    $('beta-out').textContent = formatNumber(beta);
    $('beta').disabled = Boolean(params.constraint);
    $('constraint').checked = Boolean(params.constraint);
    $('p').value = params.p;
    $('p-out').textContent = formatNumber(params.p);
    $('selection').value = params.selection;
    $('measure').value = params.measure;
    $('measure').disabled = params.selection !== 'per_interval';
    const view = state.view;
    $('frame').max = Math.max(0, view.frameCount - 1);
    $('frame').value = view.frame;
    $('frame-out').textContent = `${view.frame} / ${Math.max(0, view.frameCount - 1)}`;
    $('fps-out').textContent = `${formatNumber(view.fps, 0)} fps`;
    $('play').textContent = view.playing ? 'Pause' : 'Play';
    const r = server.result;
    $('measures').textContent =
        `max strain ${formatNumber(100 * r.max_strain, 1)} %, ` +
        `mean ${formatNumber(100 * r.mean_strain, 2)} %, ` +
        `RMS to target ${formatNumber(r.rms_to_target_mm, 1)} mm`;
    this.drawTimeline(state);
  }

  setMessage(text, kind) {
    const status = $('status');
    status.textContent = text;
    status.className = kind;
    // Long work (re-synthesis, saving) shows as an indeterminate bar beside the message.
    $('busy').hidden = kind !== 'busy';
    $('controls').setAttribute('aria-busy', String(kind === 'busy'));
  }

  setComponents(rows, signals) {
    const box = $('components');
    const key = `${rows.length}:${signals ? signals.columnCount : 0}`;
    if (key !== this.rowsKey) {
      this.rowsKey = key;
      box.replaceChildren();
      this.plots.forEach((p) => p.destroy());
      this.plots = [];
      for (const row of rows) box.append(this.componentRow(row, signals));
    }
    for (const row of rows) {
      const el = box.querySelector(`[data-component="${row.index}"]`);
      if (!el) continue;
      el.querySelector('.share').textContent = `${formatNumber(100 * row.share, 1)} %`;
      const sel = el.querySelector('.selected');
      sel.textContent = row.selected >= 1 ? 'selected' :
          row.selected > 0 ? `selected ${Math.round(100 * row.selected)} %` : 'not selected';
      el.classList.toggle('is-selected', row.selected > 0);
      el.querySelector('.solo').checked = row.solo;
      el.querySelector('.mute').checked = row.mute;
    }
  }

  componentRow(row, signals) {
    const el = document.createElement('div');
    el.className = 'component';
    el.dataset.component = row.index;
    const name = `IC ${row.index + 1}`;
    el.innerHTML = `<span class="name">${name}</span><span class="share"></span>` +
        `<span class="selected"></span><span class="toggles">` +
        `<input type="checkbox" class="solo" id="solo-${row.index}">` +
        `<label for="solo-${row.index}">solo ${row.index + 1}</label>` +
        `<input type="checkbox" class="mute" id="mute-${row.index}">` +
        `<label for="mute-${row.index}">mute ${row.index + 1}</label></span>` +
        `<span class="plot"></span>`;
    el.querySelector('.solo').addEventListener('change', () =>
      this.controller.toggle(row.index, 'solo'));
    el.querySelector('.mute').addEventListener('change', () =>
      this.controller.toggle(row.index, 'mute'));
    if (signals) {
      const n = signals.columnCount;
      const xs = Float64Array.from({length: n}, (_, i) => i);
      const ys = signals.signals.subarray(row.index * n, (row.index + 1) * n);
      const plot = new uPlot({
        width: 330, height: 40, legend: {show: false}, cursor: {show: false},
        scales: {x: {time: false}},
        axes: [{show: false}, {show: false}],
        series: [{}, {stroke: '#e8a45a', width: 1}],
      }, [xs, Array.from(ys)], el.querySelector('.plot'));
      this.plots.push(plot);
    }
    return el;
  }

  drawTimeline(state) {
    const canvas = $('timeline');
    const server = state.server;
    if (!server || server.status !== 'ready') return;
    const width = canvas.clientWidth || 600;
    if (canvas.width !== width) canvas.width = width;
    const layout = layoutTimeline(server.motions, width);
    let params = state.params;
    if (this.drag) params = {...params, ...this.dragParams(params, this.drag)};
    const boxes = rangeBoxes(layout, server.motions, params, server.roles);
    const target = server.motions[server.roles.target];
    const playColumn = target ? target.offset + state.view.frame : null;
    drawTimeline(canvas.getContext('2d'),
                 {width, height: canvas.height, layout, boxes, playColumn});
    this.timeline = {layout, boxes};
  }

  /** The parameter changes of a drag: {target_frames} or {sources_frames} with one range moved. */
  dragParams(params, drag) {
    if (drag.key === 'target') return {target_frames: drag.range};
    const ranges = Array.isArray(params.sources_frames) ? [...params.sources_frames] :
        [params.source_frames];
    ranges[drag.source] = drag.range;
    return {sources_frames: ranges, source_frames: ranges[0]};
  }

  wireTimeline(controller) {
    const canvas = $('timeline');
    const px = (e) => e.clientX - canvas.getBoundingClientRect().left;
    canvas.addEventListener('pointerdown', (e) => {
      if (!this.timeline) return;
      const hit = hitTest(this.timeline.boxes, px(e));
      if (!hit) return;
      const box = this.timeline.boxes.find((b) => b.key === hit.key && b.source === hit.source);
      const motion = controller.state.server.motions[box.motion];
      const range = [box.begin, box.end];
      this.drag = {...hit, startX: px(e), frames: motion.frames, original: range, range};
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!this.drag) return;
      const delta = (px(e) - this.drag.startX) / this.timeline.layout.pxPerColumn;
      this.drag.range = dragRange(this.drag.original, this.drag.part, delta, this.drag.frames);
      this.drawTimeline(controller.state);
    });
    const finish = () => {
      if (!this.drag) return;
      const drag = this.drag;
      this.drag = null;
      const change = this.dragParams(controller.state.params, drag);
      const key = drag.key === 'target' ? 'target_frames' : 'sources_frames';
      controller.change(key, change[key]);
    };
    canvas.addEventListener('pointerup', finish);
    canvas.addEventListener('pointercancel', finish);
  }
}

function wire(controller, panel) {
  const now = () => performance.now() / 1000;
  $('edit').addEventListener('change', (e) => controller.selectEdit(Number(e.target.value)));
  $('mode').addEventListener('change', (e) => controller.change('mode', e.target.value));
  $('alpha').addEventListener('input', (e) => {
    $('alpha-out').textContent = formatNumber(e.target.value);
    controller.change('alpha', e.target.value);
  });
  $('beta').addEventListener('input', (e) => {
    $('beta-out').textContent = formatNumber(e.target.value);
    controller.change('beta', e.target.value);
  });
  $('constraint').addEventListener('change', (e) => controller.change('constraint',
                                                                        e.target.checked));
  $('p').addEventListener('input', (e) => {
    $('p-out').textContent = formatNumber(e.target.value);
    controller.change('p', e.target.value);
  });
  $('selection').addEventListener('change', (e) => controller.change('selection', e.target.value));
  $('measure').addEventListener('change', (e) => controller.change('measure', e.target.value));
  $('play').addEventListener('click', () =>
    controller.setView('playing', !controller.state.view.playing, now()));
  $('frame').addEventListener('input', (e) => {
    controller.setView('playing', false);
    controller.seek(e.target.value, now());
  });
  for (const which of ['result', 'target', 'source']) {
    $(`show-${which}`).addEventListener('change', (e) =>
      controller.setView(`show.${which}`, e.target.checked));
  }
  $('layout').addEventListener('change', (e) => controller.setView('layout', e.target.value));
  $('strain').addEventListener('change', (e) => controller.setView('strain', e.target.checked));
  $('save').addEventListener('click', () =>
    controller.save($('save-name').value.trim(), $('overwrite').checked));
  panel.wireTimeline(controller);
  window.addEventListener('resize', () => panel.drawTimeline(controller.state));
  const loop = () => {
    controller.tick(now());
    requestAnimationFrame(loop);
  };
  requestAnimationFrame(loop);
}

async function main() {
  const panel = new DomPanel();
  const renderer = new ThreeRenderer($('view3d'));
  const controller = new Controller({api: new Api(), renderer, panel});
  panel.controller = controller;
  wire(controller, panel);
  // For tests and the curious: the controller of this page.
  window.clothmix = controller;
  try {
    await controller.start();
  } catch (error) {
    panel.setMessage(error.message, 'error');
  }
}

main();
