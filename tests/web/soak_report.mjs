// The soak's report: from the samples after the warm-up, each node's memory
// growth and CPU, each client's frame rate and capture-to-drawn delays, the
// tasks and the errors; and the checks against the soak's bounds.
import { percentile, mean } from './proc_stats.mjs';

export const kBounds = { rss_growth_mb: 5, p99_latency_ms: 100 };

// Memory at either end of the measured stretch: the mean of a few samples, as
// one sample may catch an allocator mid-way.
const kEndSamples = 3;

function processReport(name, measured) {
  const rss = measured.map((s) => s.rss_mb[name]).filter((v) => v !== null && v !== undefined);
  const first = measured[0], last = measured[measured.length - 1];
  const cpu = first && last && last.t_s > first.t_s && last.cpu_s[name] !== null && first.cpu_s[name] !== null
    ? (100 * (last.cpu_s[name] - first.cpu_s[name])) / (last.t_s - first.t_s) : null;
  const n = Math.min(kEndSamples, Math.floor(rss.length / 2));
  return {
    rss_mb: measured.map((s) => [+s.t_s.toFixed(1), s.rss_mb[name] === null ? null : +s.rss_mb[name].toFixed(2)]),
    rss_growth_mb: n ? +(mean(rss.slice(-n)) - mean(rss.slice(0, n))).toFixed(2) : null,
    cpu_percent: cpu === null ? null : +cpu.toFixed(1),
  };
}

function clientReport(c, warmUp_s) {
  const frames = c.frames.filter((f) => f.t_s >= warmUp_s);
  const a = frames[0], b = frames[frames.length - 1];
  const viewsFps = a && b && b.t_s > a.t_s ? b.per_view.map((f, v) => +((f - a.per_view[v]) / (b.t_s - a.t_s)).toFixed(2)) : [];
  const round = (v) => (v === null ? null : +v.toFixed(1));
  return {
    fps: viewsFps.length ? +mean(viewsFps).toFixed(2) : null,
    views_fps: viewsFps,
    latency_ms: {
      p50: round(percentile(c.latencies_ms, 50)), p99: round(percentile(c.latencies_ms, 99)),
      max: round(percentile(c.latencies_ms, 100)), samples: c.latencies_ms.length,
    },
  };
}

function checks(report, o, nodes) {
  const out = [];
  const check = (name, value, bound, passed) => out.push({ name, value, bound, passed });
  for (const n of nodes) {
    const g = report.processes[n].rss_growth_mb;
    check(`${n} RSS growth after warm-up (MB)`, g, kBounds.rss_growth_mb, g !== null && g <= kBounds.rss_growth_mb);
  }
  report.clients.forEach((c, i) => {
    const p = c.latency_ms.p99;
    check(`client ${i} p99 capture-to-drawn (ms)`, p, kBounds.p99_latency_ms, p !== null && p <= kBounds.p99_latency_ms);
  });
  if (o.taskEvery_s) {
    const ok = report.tasks.succeeded;
    check('selective-FOV tasks succeeded', `${ok}/${report.tasks.run}`, 'all', report.tasks.run > 0 && ok === report.tasks.run);
  }
  check('errors', report.errors.length, 0, report.errors.length === 0);
  return out;
}

export function summarise(o, { samples, clients, tasks, errors, nodes, log }) {
  const measured = samples.filter((s) => s.t_s >= o.warmUp_s);
  const processes = {};
  for (const name of [...nodes, 'browser']) processes[name] = processReport(name, measured);
  const report = {
    minutes: o.minutes, report_only: o.reportOnly, clients_count: o.clients, fps: o.fps, rig: o.rig, warm_up_s: o.warmUp_s, task_every_s: o.taskEvery_s,
    processes,
    clients: clients.map((c) => clientReport(c, o.warmUp_s)),
    tasks: { run: tasks.length, succeeded: tasks.filter((t) => t.state === 'succeeded').length, list: tasks },
    errors,
    log,
  };
  report.checks = checks(report, o, nodes);
  report.passed = report.checks.every((c) => c.passed);
  return report;
}

export function printSummary(r) {
  const lines = [`soak: ${r.minutes} min, ${r.clients_count} client(s) at ${r.fps} fps, rig ${r.rig}; nodes' log ${r.log}`];
  for (const [name, p] of Object.entries(r.processes)) {
    const rss = p.rss_mb.length ? p.rss_mb[p.rss_mb.length - 1][1] : null;
    lines.push(`  ${name.padEnd(9)} RSS ${rss?.toFixed(1)} MB, growth ${p.rss_growth_mb} MB, CPU ${p.cpu_percent} % of a core`);
  }
  r.clients.forEach((c, i) => lines.push(`  client ${i}: ${c.fps} fps (${c.views_fps.join(' / ')}), ` +
    `capture to drawn p50 ${c.latency_ms.p50} ms, p99 ${c.latency_ms.p99} ms, max ${c.latency_ms.max} ms`));
  lines.push(`  tasks: ${r.tasks.succeeded}/${r.tasks.run} succeeded; errors: ${r.errors.length}`);
  for (const e of r.errors.slice(0, 10)) lines.push(`    ${e.client === undefined ? '' : `client ${e.client}: `}${e.what}`);
  for (const c of r.checks) lines.push(`  ${c.passed ? 'ok  ' : 'FAIL'} ${c.name}: ${c.value} (bound ${c.bound})`);
  const missed = r.checks.filter((c) => !c.passed).length;
  if (r.report_only) lines.push(`soak: a report, no bounds enforced (${missed} of ${r.checks.length} checks missed)`);
  else lines.push(r.passed ? 'soak: passed' : 'soak: FAILED');
  process.stdout.write(lines.join('\n') + '\n');
}
