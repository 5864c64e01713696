// The whole station as a lab starts it, `multiscope serve` (stage, vision,
// operator and web nodes as processes) on loopback ports the system picks,
// and the operator's selective-FOV task driven through the web API the page
// uses. For the soak and load runs (soak.mjs).
import { spawn } from 'node:child_process';
import { createWriteStream } from 'node:fs';
import { join } from 'node:path';
import { createInterface } from 'node:readline';
import { multiscope, writeTestRig } from './nodes.mjs';

// Where serve's simulator puts the IC, plate µm and degrees.
export const kIcPlace = [700, 450, 15];

// Messages of the nodes that say something went wrong.
const kTrouble = /\b(error|errors|failed|failure|died|exception|abort|refused|lost)\b/i;

// Starts serve in `dir`; resolves with the pids and the page's address once
// every node is up. `troubles` collects the nodes' messages that say something went wrong.
export function startStation(dir, { rig = 'paper', fps = 30 } = {}) {
  const rigFile = writeTestRig(dir, rig);
  const args = ['serve', '--rig', rigFile, '--state', join(dir, 'state'), '--db', join(dir, 'parts.sqlite'),
    '--place', kIcPlace.join(','), '--fps', String(fps), '--web-bind', '127.0.0.1:0', '--json'];
  const child = spawn(multiscope, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  const log = createWriteStream(join(dir, 'serve.log'));
  const troubles = [];
  createInterface({ input: child.stderr }).on('line', (line) => {
    log.write(line + '\n');
    if (kTrouble.test(line)) troubles.push(line);
  });
  return new Promise((resolve, reject) => {
    const lines = createInterface({ input: child.stdout });
    lines.once('line', (line) => {
      const e = JSON.parse(line);
      const pids = { serve: child.pid, stage: e.stage.pid, vision: e.vision.pid, operator: e.operator.pid, web: e.web.pid };
      resolve({ child, url: e.web.url, pids, troubles, log: join(dir, 'serve.log'), stop: () => stopServe(child) });
    });
    child.once('exit', (code) => reject(new Error(`multiscope serve exited with ${code}; see ${join(dir, 'serve.log')}`)));
  });
}

// SIGTERM, as Ctrl-C would; resolves with serve's exit code (0: every node stopped cleanly).
function stopServe(child) {
  if (child.exitCode !== null) return Promise.resolve(child.exitCode);
  return new Promise((resolve) => {
    const killer = setTimeout(() => child.kill('SIGKILL'), 30000);
    child.once('exit', (code, signal) => {
      clearTimeout(killer);
      resolve(code ?? signal);
    });
    child.kill('SIGTERM');
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function api(url, path, body) {
  const r = await fetch(url + path.replace(/^\//, ''), body === undefined ? {} : {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body),
  });
  if (!r.ok) throw new Error(`${path}: ${r.status} ${await r.text()}`);
  return r.json();
}

async function until(what, timeoutMs, test) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const value = await test();
    if (value) return value;
    if (Date.now() > deadline) throw new Error(`${what}: not within ${timeoutMs / 1000} s`);
    await sleep(200);
  }
}

// One selective-FOV task as the operator runs it: the stage to a start
// `start_um` away from the origin, then a click on the IC in the low zoom
// (where the rig's geometry puts it) and the task followed to its end.
export async function centreTask(url, config, start_um) {
  const t0 = Date.now();
  await api(url, '/api/stage/move_to', { x_um: start_um[0], y_um: start_um[1] });
  const s = await until('the stage to reach the start', 30000, async () => {
    const st = await api(url, '/api/stage');
    return !st.moving && Math.hypot(st.x_um - start_um[0], st.y_um - start_um[1]) < 1 && st;
  });
  await sleep(300);  // a few frames at the start
  const low = config.views[config.low_zoom_view];
  const world = [kIcPlace[0] + s.x_um, kIcPlace[1] + s.y_um];
  const [a, b] = low.px_from_um;
  const px = [a[0] * world[0] + a[1] * world[1] + a[2], b[0] * world[0] + b[1] * world[1] + b[2]];
  const started = await api(url, '/api/center', { part: 'IC', view: config.low_zoom_view, x_px: px[0], y_px: px[1] });
  const t = await until('the task to end', 120000, async () => {
    const now = await api(url, '/api/task');
    return now.task_id === started.task_id && now.state !== 'running' && now;
  });
  return {
    state: t.state, reason: t.reason, time_s: t.result?.time_s, residual_px: t.result?.residual_px,
    wall_s: (Date.now() - t0) / 1000,
  };
}

export const getConfig = (url) => api(url, '/api/config');
