// Starts the real multiscope nodes on loopback for the browser tests, each
// as its own process: `multiscope node stage` and `multiscope web`, on ports
// the system picks (so tests can run beside others), and stops them.
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, createWriteStream } from 'node:fs';
import { join } from 'node:path';
import { tmpdir } from 'node:os';
import { createInterface } from 'node:readline';

export const multiscope = process.env.MULTISCOPE_BIN;
if (!multiscope) throw new Error('MULTISCOPE_BIN is not set (ctest sets it)');

// Starts `multiscope ARGS --json` and resolves with its start-up JSON line.
function startNode(name, args, dir) {
  const child = spawn(multiscope, [...args, '--json'], { stdio: ['ignore', 'pipe', 'pipe'] });
  child.stderr.pipe(createWriteStream(join(dir, `${name}.log`)));
  return new Promise((resolve, reject) => {
    const lines = createInterface({ input: child.stdout });
    lines.once('line', (line) => resolve({ child, info: JSON.parse(line) }));
    child.once('exit', (code) => reject(new Error(`${name} exited with ${code}; see ${join(dir, name + '.log')}`)));
  });
}

// A rig like the preset but with every node port left to the system.
export function writeTestRig(dir, preset = 'paper') {
  const file = join(dir, 'rig.json');
  execFileSync(multiscope, ['rig', 'write', '--rig', preset, '--out', file]);
  const rig = JSON.parse(readFileSync(file, 'utf8'));
  for (const key of Object.keys(rig.network)) {
    if (typeof rig.network[key] === 'string' && rig.network[key].startsWith('tcp://')) rig.network[key] = 'tcp://127.0.0.1:*';
  }
  writeFileSync(file, JSON.stringify(rig, null, 2));
  return file;
}

// gripper: the simulated gripper on both nodes (the IC of `place`, or the vision node's default, on both).
// operator: an operator node with the page's master (the gamepad), which the web node relays to.
export async function startRig({ token, vision = true, fps, preset = 'paper', place, gripper = false, operator = false } = {}) {
  const dir = mkdtempSync(join(tmpdir(), 'multiscope-web-'));
  const rig = writeTestRig(dir, preset);
  const state = join(dir, 'stage-state');
  const running = [];
  try {
    const stageArgs = ['node', 'stage', '--rig', rig, '--state', state];
    if (gripper) stageArgs.push('--gripper', '--place', place || '700,450,15');
    const stage = await startNode('stage', stageArgs, dir);
    running.push(stage.child);
    const parts = join(dir, 'parts.sqlite');
    const webArgs = ['web', '--rig', rig, '--bind', '127.0.0.1:0', '--stage', stage.info.commands,
      '--stage-telemetry', stage.info.telemetry, '--keys-state', state, '--parts', parts];
    if (vision) {
      // The vision node makes the parts database with the demo IC when it is missing.
      const visionArgs = ['node', 'vision', '--rig', rig, '--state', join(dir, 'vision-state'), '--stage-state', state,
        '--stage', stage.info.commands, '--stage-telemetry', stage.info.telemetry, '--db', parts];
      if (fps) visionArgs.push('--fps', String(fps));
      if (place) visionArgs.push('--place', place);
      if (gripper) visionArgs.push('--gripper');
      const v = await startNode('vision', visionArgs, dir);
      running.push(v.child);
      webArgs.push('--vision', v.info.commands, '--vision-telemetry', v.info.telemetry);
    } else {
      webArgs.push('--no-vision');
    }
    if (operator) {
      const opArgs = ['node', 'operator', '--rig', rig, '--stage-state', state, '--stage', stage.info.commands,
        '--master', 'page', '--vision', vision ? webArgs[webArgs.indexOf('--vision') + 1] : 'none'];
      const op = await startNode('operator', opArgs, dir);
      running.push(op.child);
      webArgs.push('--operator', op.info.commands);
    }
    if (token) webArgs.push('--token', token);
    const web = await startNode('web', webArgs, dir);
    running.push(web.child);
    return {
      dir,
      url: web.info.url,
      web: web.child,
      webPid: web.child.pid,
      stop: () => Promise.all(running.map((c) => stopChild(c))),
    };
  } catch (e) {
    await Promise.all(running.map((c) => stopChild(c)));
    throw e;
  }
}

function stopChild(child) {
  if (child.exitCode !== null || child.signalCode !== null) return Promise.resolve();
  return new Promise((resolve) => {
    child.once('exit', resolve);
    child.kill('SIGTERM');
  });
}
