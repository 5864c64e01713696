// What a process costs, read from /proc: resident memory and CPU time, and
// the percentiles of a list of delays. Used by the soak and load runs.
import { readFileSync } from 'node:fs';

// Linux's clock ticks per second for /proc/PID/stat (USER_HZ, 100 on every
// architecture Debian builds for).
const kTicksPerSecond = 100;

// Resident set in MB, or null once the process is gone.
export function rssMb(pid) {
  try {
    const m = /VmRSS:\s+(\d+)\s+kB/.exec(readFileSync(`/proc/${pid}/status`, 'utf8'));
    return m ? +m[1] / 1024 : null;
  } catch {
    return null;
  }
}

// User plus system CPU seconds so far, or null once the process is gone.
export function cpuSeconds(pid) {
  try {
    const stat = readFileSync(`/proc/${pid}/stat`, 'utf8');
    // The command name (field 2) may hold spaces: fields after its ')' only.
    const fields = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
    return (+fields[11] + +fields[12]) / kTicksPerSecond;  // utime, stime: fields 14 and 15
  } catch {
    return null;
  }
}

// The processes whose parent is `pid`, and theirs (Chromium's renderers).
export function descendants(pid) {
  const children = [];
  try {
    for (const task of readFileSync(`/proc/${pid}/task/${pid}/children`, 'utf8').trim().split(/\s+/)) {
      if (!task) continue;
      children.push(+task, ...descendants(+task));
    }
  } catch {
    // gone
  }
  return children;
}

// The q-th percentile (0..100) of `values`, nearest rank; null when empty.
export function percentile(values, q) {
  if (!values.length) return null;
  const sorted = [...values].sort((a, b) => a - b);
  const rank = Math.min(sorted.length - 1, Math.max(0, Math.ceil((q / 100) * sorted.length) - 1));
  return sorted[rank];
}

export const mean = (values) => (values.length ? values.reduce((a, b) => a + b, 0) / values.length : null);
