// Soak and load runs of the whole station (docs/reliability.md): serve with
// the web node, N operator pages in Debian's Chromium, the streams at the
// camera rate and a selective-FOV task every few seconds. Samples each
// node's memory and CPU and each page's capture-to-drawn delays, prints
// progress on stderr and a JSON report, and checks the soak's bounds:
// RSS growth after the warm-up, p99 delay, every task succeeded, no error.
//   node soak.mjs [--minutes M] [--clients N] [--task-every S] [--report-only] [--json] [--out FILE]
// Exit: 0 within bounds (or --report-only), 1 a bound missed or the station failed, 2 bad arguments.
import { parseArgs } from 'node:util';
import { mkdtempSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { tmpdir } from 'node:os';
import { launchBrowser, openPage } from './browser.mjs';
import { startStation, centreTask, getConfig } from './station.mjs';
import { rssMb, cpuSeconds, descendants, percentile, mean } from './proc_stats.mjs';
import { summarise, printSummary } from './soak_report.mjs';

const kNodes = ['stage', 'vision', 'operator', 'web'];

function options() {
  const { values } = parseArgs({
    options: {
      minutes: { type: 'string', default: '10' }, clients: { type: 'string', default: '2' },
      'task-every': { type: 'string', default: '30' }, 'warm-up': { type: 'string', default: '30' },
      'sample-every': { type: 'string', default: '5' }, fps: { type: 'string', default: '30' },
      rig: { type: 'string', default: 'paper' }, out: { type: 'string' },
      'report-only': { type: 'boolean', default: false }, json: { type: 'boolean', default: false },
    },
  });
  const number = (name, min, max) => {
    const v = Number(values[name]);
    if (!Number.isFinite(v) || v < min || v > max) throw new RangeError(`--${name} ${values[name]}: a number in [${min}, ${max}]`);
    return v;
  };
  return {
    minutes: number('minutes', 0.25, 24 * 60), clients: number('clients', 1, 32), taskEvery_s: number('task-every', 0, 3600),
    warmUp_s: number('warm-up', 0, 3600), sampleEvery_s: number('sample-every', 0.5, 600), fps: number('fps', 0.5, 120),
    rig: values.rig, out: values.out, reportOnly: values['report-only'], json: values.json,
  };
}

// Each page's errors: script errors, console errors, failed and refused requests.
function watchErrors(page, client, errors, live) {
  const add = (what) => live.on && errors.push({ client, what });
  page.on('pageerror', (e) => add(`page error: ${e.message}`));
  page.on('console', (m) => m.type() === 'error' && add(`console: ${m.text()}`));
  page.on('requestfailed', (r) => add(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  page.on('response', (r) => r.status() >= 400 && add(`HTTP ${r.status()}: ${r.url()}`));
}

// The browser's processes: this script's descendants that are not the station's.
function browserProcesses(servePid) {
  const station = new Set([servePid, ...descendants(servePid)]);
  return descendants(process.pid).filter((p) => !station.has(p));
}

function sampleProcesses(pids, t_s, samples) {
  const row = { t_s, rss_mb: {}, cpu_s: {} };
  for (const [name, pid] of Object.entries(pids)) row.rss_mb[name] = rssMb(pid), row.cpu_s[name] = cpuSeconds(pid);
  const tree = browserProcesses(pids.serve);
  row.rss_mb.browser = tree.reduce((s, p) => s + (rssMb(p) ?? 0), 0);
  row.cpu_s.browser = tree.reduce((s, p) => s + (cpuSeconds(p) ?? 0), 0);
  samples.push(row);
  return row;
}

async function sampleClients(pages, t_s, warmUp_s, clients) {
  for (const [i, page] of pages.entries()) {
    const views = await page.evaluate(() => window.multiscopeFrameStats());
    const c = clients[i];
    c.frames.push({ t_s, per_view: views.map((v) => v.frames) });
    if (t_s >= warmUp_s) for (const v of views) c.latencies_ms.push(...v.latencies_ms);
  }
}

function progress(o, t_s, row, clients, tasks) {
  const last = (c) => c.frames.slice(-2);
  const fps = clients.map((c) => {
    const [a, b] = last(c);
    return a && b ? mean(b.per_view.map((f, v) => (f - a.per_view[v]) / (b.t_s - a.t_s))).toFixed(1) : '-';
  });
  const p99 = clients.map((c) => percentile(c.latencies_ms.slice(-2000), 99)?.toFixed(0) ?? '-');
  const ok = tasks.filter((t) => t.state === 'succeeded').length;
  process.stderr.write(`soak ${(t_s / 60).toFixed(1)}/${o.minutes} min · fps ${fps.join(' ')} · p99 ${p99.join(' ')} ms` +
    ` · vision ${row.rss_mb.vision?.toFixed(1)} MB web ${row.rss_mb.web?.toFixed(1)} MB · tasks ${ok}/${tasks.length}\n`);
}

// The operator's tasks from a random start about the origin, until `live.on`
// falls: the first within the warm-up (tracking a part is the steady state
// measured), then one every taskEvery_s.
async function runTasks(o, url, config, tasks, errors, live, t0) {
  if (!o.taskEvery_s) return;
  for (let next = Math.min(o.taskEvery_s, o.warmUp_s / 3); ; next += o.taskEvery_s) {
    while (live.on && Date.now() - t0 < next * 1000) await new Promise((r) => setTimeout(r, 100));
    if (!live.on) return;
    const start_um = [Math.round(Math.random() * 200 - 100), Math.round(Math.random() * 200 - 100)];
    try {
      tasks.push({ at_s: (Date.now() - t0) / 1000, start_um, ...(await centreTask(url, config, start_um)) });
    } catch (e) {
      tasks.push({ at_s: (Date.now() - t0) / 1000, start_um, state: 'error', reason: e.message });
      errors.push({ what: `task: ${e.message}` });
    }
  }
}

async function soak(o) {
  const dir = mkdtempSync(join(tmpdir(), 'multiscope-soak-'));
  const station = await startStation(dir, { rig: o.rig, fps: o.fps });
  const errors = [], tasks = [], samples = [], live = { on: true };
  const clients = Array.from({ length: o.clients }, () => ({ frames: [], latencies_ms: [] }));
  let browser, exitCode;
  try {
    browser = await launchBrowser();
    const pages = [];
    for (let i = 0; i < o.clients; ++i) {
      pages.push(await openPage(browser, station.url));
      watchErrors(pages[i], i, errors, live);
    }
    const config = await getConfig(station.url);
    const t0 = Date.now(), end_s = o.minutes * 60;
    const taskRun = runTasks(o, station.url, config, tasks, errors, live, t0);
    for (let t_s = 0; t_s <= end_s; ) {
      const row = sampleProcesses(station.pids, t_s, samples);
      await sampleClients(pages, t_s, o.warmUp_s, clients);
      progress(o, t_s, row, clients, tasks);
      t_s = (Date.now() - t0) / 1000;
      const next = Math.min(end_s, (Math.floor(t_s / o.sampleEvery_s) + 1) * o.sampleEvery_s);
      if (t_s >= end_s) break;
      await new Promise((r) => setTimeout(r, (next - t_s) * 1000));
      t_s = next;
    }
    live.on = false;
    await taskRun;
  } finally {
    live.on = false;
    await browser?.close();
    exitCode = await station.stop();
  }
  if (exitCode !== 0) errors.push({ what: `multiscope serve exited with ${exitCode} when stopped` });
  for (const line of station.troubles) errors.push({ what: `node: ${line}` });
  return summarise(o, { samples, clients, tasks, errors, nodes: kNodes, log: station.log });
}

async function main() {
  let o;
  try {
    o = options();
  } catch (e) {
    process.stderr.write(`soak: ${e.message}\n`);
    process.exit(2);
  }
  const report = await soak(o);
  if (o.out) writeFileSync(o.out, JSON.stringify(report, null, 2));
  if (o.json) process.stdout.write(JSON.stringify(report) + '\n');
  else printSummary(report);
  process.exit(report.passed || o.reportOnly ? 0 : 1);
}

main().catch((e) => {
  process.stderr.write(`soak: ${e.stack || e.message}\n`);
  process.exit(1);
});
