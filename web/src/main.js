// The operator page: three live views (each with its sharpness), stage
// control, parts, the selective field of view and autofocus, all through
// the web node's HTTP API.
import { getJson, postJson, sleep } from './api.js';
import { LiveView } from './live_view.js';
import { AssemblyPanel, showAssembly } from './assembly.js';
import { FramePacer, runFrameFeed, runHistogramFeed } from './frame_feed.js';
import { GamepadMaster } from './gamepad.js';

const $ = (id) => document.getElementById(id);
let selectedPart = null;
let views = [];

function status(text, isError = false) {
  $('status').textContent = text;
  $('status').classList.toggle('error', isError);
}

async function stop() {
  try {
    const r = await postJson('/api/stage/stop', { reason: 'operator pressed stop' });
    status(r.task_cancelled ? 'stopped (the task cancelled)' : 'stopped');
  } catch (e) {
    status(`stop: ${e.message}`, true);
  }
}

// A readout's text and data attributes, written only when they change: a
// write that changes nothing would still cost the page a layout.
function setText(el, text, data = {}) {
  if (el.textContent !== text) el.textContent = text;
  for (const [k, v] of Object.entries(data)) if (el.dataset[k] !== String(v)) el.dataset[k] = v;
}

function setupStage(config) {
  $('stop').addEventListener('click', stop);
  document.addEventListener('keydown', (e) => e.key === 'Escape' && stop());
  for (const b of document.querySelectorAll('[data-jog]')) {
    const [sx, sy] = b.dataset.jog.split(',').map(Number);
    b.addEventListener('click', async () => {
      const step = +$('jog-step').value;
      try {
        await postJson('/api/stage/jog', { dx_um: sx * step, dy_um: sy * step });
      } catch (e) {
        status(`jog: ${e.message}`, true);
      }
    });
  }
  (async () => {
    for (;;) {
      try {
        const s = await getJson('/api/stage');
        setText($('stage-x'), s.x_um.toFixed(2), { um: s.x_um });
        setText($('stage-y'), s.y_um.toFixed(2), { um: s.y_um });
        setText($('stage-moving'), s.moving ? 'moving' : '');
        setText($('arm'), s.arm ? `arm (${s.arm.x_um.toFixed(1)}, ${s.arm.y_um.toFixed(1)}, ${s.arm.z_um.toFixed(1)}) µm, ` +
          `jaws ${s.arm.jaw_width_um.toFixed(0)} µm${s.arm.moving ? ', moving' : ''}` : '',
        s.arm ? { x: s.arm.x_um, y: s.arm.y_um, z: s.arm.z_um } : {});
        setText($('stage-last'), s.last_move ? `last move: ${s.last_move.state} ${s.last_move.reason || ''}` : '');
      } catch (e) {
        status(`stage: ${e.message}`, true);
        await sleep(500);
      }
      await sleep(150);
    }
  })();
}

async function loadParts() {
  const list = $('parts');
  try {
    const parts = await getJson('/api/parts');
    list.replaceChildren(...parts.map((p) => {
      const li = document.createElement('li');
      li.dataset.part = p.name;
      li.textContent = `${p.name} — ${p.size_um[0]}×${p.size_um[1]} µm${p.description ? ', ' + p.description : ''}`;
      li.addEventListener('click', () => {
        selectedPart = p.name;
        for (const other of list.children) other.classList.toggle('selected', other === li);
      });
      return li;
    }));
    list.dataset.loaded = 'true';
  } catch (e) {
    status(`parts: ${e.message}`, true);
  }
}

function showTask(t) {
  const task = $('task');
  task.dataset.state = t.state;
  task.dataset.kind = t.kind || 'center';
  if (t.kind === 'assemble') {
    task.textContent = showAssembly(t, views);
    return;
  }
  const r = t.result;
  const focus = t.kind === 'focus';
  if (t.state === 'running' || !r) {
    task.textContent = `${t.part}: ${focus ? 'focusing' : 'centring'}… ${t.progress || ''}`;
    return;
  }
  const outcome = focus
    ? `z ${(+r.z_um).toFixed(1)} µm${r.error_um === null || r.error_um === undefined ? '' : ` (${(+r.error_um).toFixed(2)} µm from the truth)`}, ${r.frames} frames`
    : `residual ${(+r.residual_px).toFixed(2)} px / ${(+r.residual_um).toFixed(2)} µm`;
  task.textContent = `${t.part}: ${t.state}, ${outcome} in ${(+r.time_s).toFixed(2)} s${t.reason ? ` (${t.reason})` : ''}`;
}

// Starts a task (its first status from `path`) and follows it to its end.
async function runTask(what, path, body) {
  if (!selectedPart) {
    status('select a part first');
    return;
  }
  try {
    showTask(await postJson(path, { part: selectedPart, ...body }));
    for (;;) {
      await sleep(200);
      const t = await getJson('/api/task');
      showTask(t);
      if (t.state !== 'running') break;
    }
  } catch (e) {
    status(`${what}: ${e.message}`, true);
  }
}

const centre = (view, x, y) => runTask('centre', '/api/center', { view, x_px: x, y_px: y });

async function main() {
  const config = await getJson('/api/config');
  $('rig-name').textContent = `rig ${config.rig}`;
  setupStage(config);
  loadParts();
  $('focus').addEventListener('click', () => runTask('focus', '/api/focus', {}));
  const assembly = new AssemblyPanel(config, {
    status, selectedPart: () => selectedPart, startTask: (what, path, body) => runTask(what, path, body),
  });
  new GamepadMaster(config, { status });
  views = config.views.map((v) => new LiveView($('views'), v, config, {
    onStatus: status,
    onClick: (index, x, y) => index === config.low_zoom_view && !assembly.click(index, x, y) && centre(index, x, y),
    selectedPart: () => selectedPart,
  }));
  views.find((v) => v.view.index === config.low_zoom_view)?.canvas.classList.add('clickable');
  // For soak and load runs (docs/reliability.md): each view's frames and capture-to-drawn delays.
  window.multiscopeFrameStats = () => views.map((v) => v.takeStats());
  document.body.dataset.ready = 'true';
  if (config.vision) {
    const pacer = new FramePacer();
    window.multiscopePacer = pacer;  // soak and load runs report its gap
    runFrameFeed(views, status, pacer);
    runHistogramFeed(views, status);
  }
  else status('no vision node: views are off', true);
}

main().catch((e) => status(e.message, true));
