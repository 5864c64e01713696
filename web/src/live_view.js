// One camera's panel: the live frame with its overlay, the histogram with
// the black and white references, and the tracking plot.
//
// Its frames come from frame_feed.js, one request for every view's frame.
import { postJson } from './api.js';
import { drawOverlay, drawPaths } from './overlay.js';
import { HistogramChart } from './histogram_chart.js';
import { TrackPlot } from './track_plot.js';

const el = (tag, attrs = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  e.append(...children);
  return e;
};

export class LiveView {
  constructor(parent, view, config, callbacks) {
    this.view = view;
    this.fields = (config.fields || []).filter((f) => f.in_view === view.index);
    this.callbacks = callbacks;
    this.frames = 0;
    this.seq = 0;
    // Capture-to-drawn delays (ms) since the last takeStats(): what a soak or load run reads.
    this.latencies_ms = [];
    const i = view.index;
    this.canvas = el('canvas', { class: 'frame', 'data-testid': `view-${i}`, width: view.size_px[0], height: view.size_px[1] });
    this.black = el('input', { type: 'range', min: 0, max: 254, value: 0, 'data-testid': `black-${i}` });
    this.white = el('input', { type: 'range', min: 1, max: 255, value: 255, 'data-testid': `white-${i}` });
    this.blackValue = el('output', {}, '0');
    this.whiteValue = el('output', {}, '255');
    this.fps = el('span', { class: 'small', 'data-testid': `fps-${i}` });
    this.sharpness = el('span', { class: 'small', 'data-testid': `sharpness-${i}`, title: 'focus (auto measure): the selected part where it is in this view, else the whole frame' });
    const histogram = el('div', { class: 'histogram', 'data-testid': `histogram-${i}` });
    const plot = el('div', { class: 'track-plot', 'data-testid': `track-${i}` });
    parent.append(el('div', { class: 'view' },
      el('h2', {}, el('span', {}, `${view.name} ×${view.zoom}`), this.sharpness, this.fps),
      this.canvas,
      el('div', { class: 'levels' },
        el('label', {}, 'black'), this.black, this.blackValue,
        el('label', {}, 'white'), this.white, this.whiteValue),
      histogram, plot));
    this.ctx = this.canvas.getContext('2d');
    this.histogram = new HistogramChart(histogram, i);
    this.plot = new TrackPlot(plot, view);
    for (const input of [this.black, this.white]) {
      input.addEventListener('input', () => this.showLevels());
      input.addEventListener('change', () => this.sendLevels());
    }
    this.canvas.addEventListener('click', (e) => {
      const r = this.canvas.getBoundingClientRect();
      const x = ((e.clientX - r.left) * this.canvas.width) / r.width;
      const y = ((e.clientY - r.top) * this.canvas.height) / r.height;
      this.callbacks.onClick?.(this.view.index, x, y);
    });
  }

  // The selected part's sharpness where it is found in this view, else the frame's.
  showSharpness(meta) {
    const part = this.callbacks.selectedPart?.();
    const t = (meta.targets || []).find((x) => x.part === part && x.found && x.sharpness > 0);
    const value = t ? t.sharpness : meta.sharpness;
    if (value === undefined) return;
    this.sharpness.dataset.value = value;
    this.sharpness.dataset.of = t ? part : 'frame';
    const text = `sharpness ${(+value).toPrecision(3)}${t ? ` (${part})` : ''}`;
    if (this.sharpness.textContent !== text) this.sharpness.textContent = text;  // a layout only on a change
  }

  setLevels(levels) {
    if (!levels || this.editing) return;
    // Every frame carries the levels: the inputs and the chart change only when they do.
    if (+this.black.value === levels.black && +this.white.value === levels.white) return;
    this.black.value = levels.black;
    this.white.value = levels.white;
    this.showLevels();
  }

  showLevels() {
    this.blackValue.value = this.black.value;
    this.whiteValue.value = this.white.value;
    this.histogram.setLevels(+this.black.value, +this.white.value);
  }

  async sendLevels() {
    let black = +this.black.value, white = +this.white.value;
    if (white <= black) white = Math.min(255, black + 1), (this.white.value = white);
    this.editing = true;
    try {
      const r = await postJson(`/api/views/${this.view.index}/levels`, { black, white });
      this.callbacks.onStatus?.(`${this.view.name}: ${r.pipeline}`);
    } catch (e) {
      this.callbacks.onStatus?.(e.message, true);
    } finally {
      this.editing = false;
    }
  }

  // One frame of this view with its overlay data (frame_feed.js decodes
  // it); a view whose camera is down has no picture and says why. Only the
  // picture and its overlay: the rest waits for afterSet().
  show(bitmap, meta) {
    if (meta.down || !bitmap) {
      this.callbacks.onStatus?.(`${this.view.name}: ${meta.error || 'no frame'}`, true);
      return;
    }
    this.ctx.drawImage(bitmap, 0, 0, this.canvas.width, this.canvas.height);
    bitmap.close();
    drawOverlay(this.ctx, this.view, meta, this.fields);
    this.canvas.dataset.pathPoints = drawPaths(this.ctx, this.view, meta.stage_um, this.paths);
    if (meta.captured_unix_ms) this.recordLatency(Date.now() - meta.captured_unix_ms);
    this.shown = meta;
  }

  // What the last frame changes beside the picture (its numbers, the
  // tracking plot, a histogram that came), done while the next frame is on
  // its way: a chart's redraw would otherwise delay the pictures.
  afterSet() {
    if (this.pendingHistogram) this.histogram.setBins(this.pendingHistogram.bins, this.pendingHistogram.seq);
    this.pendingHistogram = null;
    const meta = this.shown;
    if (!meta) return;
    this.shown = null;
    this.seq = meta.seq;
    this.frames += 1;
    this.canvas.dataset.seq = meta.seq;
    this.canvas.dataset.frames = this.frames;
    this.canvas.dataset.targets = JSON.stringify(meta.targets || []);
    this.setLevels(meta.levels);
    this.showSharpness(meta);
    this.plot.add(meta);
    this.countFrame();
  }

  // The frame rate and the last delay beside the title, once a second.
  countFrame() {
    const now = performance.now();
    this.windowStart ??= now;
    this.windowFrames = (this.windowFrames ?? 0) + 1;
    if (now - this.windowStart < 1000) return;
    const delay = this.canvas.dataset.latencyMs;
    this.fps.textContent = `${((1000 * this.windowFrames) / (now - this.windowStart)).toFixed(1)} fps` +
      (delay === undefined ? '' : ` · ${Math.round(delay)} ms`);
    this.windowStart = now;
    this.windowFrames = 0;
  }

  // An assembly's planned and executed paths ({planned, executed}: plate µm), drawn over every frame from now.
  setPaths(paths) {
    this.paths = paths;
  }

  recordLatency(ms) {
    this.canvas.dataset.latencyMs = ms;
    if (this.latencies_ms.length < 100000) this.latencies_ms.push(ms);  // bounded if nobody reads
  }

  // Frames drawn so far and the delays since the last call.
  takeStats() {
    const stats = { view: this.view.index, frames: this.frames, latencies_ms: this.latencies_ms };
    this.latencies_ms = [];
    return stats;
  }

  // A histogram of this view (frame_feed.js): drawn by afterSet() when it is of a new frame.
  showHistogram(h) {
    if (!h.seq || h.seq === this.histogramSeq) return;
    this.histogramSeq = h.seq;
    this.pendingHistogram = h;
  }
}
