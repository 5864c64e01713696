// The three live views from the real vision node: frames change, the
// histograms render, a black reference moves that camera's histogram (and
// view), and the frame rate in the page and the web node's CPU are measured
// (written to figures.json, not asserted: they depend on the machine).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { launchBrowser, artifactDir, openPage, closeAll } from './browser.mjs';
import { startRig } from './nodes.mjs';

let browser, rig, page;
before(async () => {
  browser = await launchBrowser();
  rig = await startRig();
  page = await openPage(browser, rig.url);
});
after(() => closeAll({ page, browser, rig }));

const frames = (i) => page.getByTestId(`view-${i}`).evaluate((c) => +(c.dataset.frames || 0));
// A digest of a view's pixels: its mean grey level and a hash of every 97th pixel.
const pixels = (i) => page.getByTestId(`view-${i}`).evaluate((c) => {
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let sum = 0, hash = 0;
  for (let k = 0; k < d.length; k += 4) sum += d[k];
  for (let k = 0; k < d.length; k += 4 * 97) hash = (hash * 31 + d[k]) | 0;
  return { mean: sum / (d.length / 4), hash };
});

test('three views whose frames change over time', async () => {
  for (const i of [0, 1, 2]) await page.waitForFunction((i) => +document.querySelector(`[data-testid=view-${i}]`).dataset.frames >= 3, i);
  const first = await Promise.all([0, 1, 2].map(pixels));
  // One request brings every view's frame: the three show the same frame.
  const seqs = await page.evaluate(() => [0, 1, 2].map((i) => +document.querySelector(`[data-testid=view-${i}]`).dataset.seq));
  assert.ok(seqs[0] > 0 && seqs.every((s) => s === seqs[0]), `one frame in all views: ${seqs}`);
  // The simulator's frames of a still plate may repeat; move the plate under the cameras.
  await page.waitForFunction(() => document.querySelector('[data-testid=stage-x]').dataset.um !== undefined);
  const x0 = +(await page.getByTestId('stage-x').getAttribute('data-um'));
  await page.getByTestId('jog-step').selectOption('100');
  await page.getByTitle('Jog +x').click();
  // Frames are compared once the stage has arrived (a still, noiseless plate
  // renders the same bytes), and a few frames after that.
  await page.waitForFunction((x0) => Math.abs(+document.querySelector('[data-testid=stage-x]').dataset.um - x0 - 100) < 1, x0);
  const seq2 = await Promise.all([0, 1, 2].map((i) => page.getByTestId(`view-${i}`).evaluate((c) => +c.dataset.seq)));
  for (const i of [0, 1, 2]) {
    await page.waitForFunction(([i, s]) => +document.querySelector(`[data-testid=view-${i}]`).dataset.seq > s + 3, [i, seq2[i]]);
  }
  const later = await Promise.all([0, 1, 2].map(pixels));
  for (const i of [0, 1, 2]) {
    assert.ok(first[i].mean > 1, `view ${i} is not black`);
    assert.notEqual(later[i].hash, first[i].hash, `view ${i}'s pixels changed (sensor noise at least)`);
  }
  await page.screenshot({ path: join(artifactDir(), 'views.png'), fullPage: true });
});

test('the histograms render', async () => {
  for (const i of [0, 1, 2]) {
    await page.locator(`[data-testid=histogram-${i}][data-rendered=true]`).waitFor();
    const inked = await page.locator(`[data-testid=histogram-${i}] canvas`).evaluate((c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let k = 3; k < d.length; k += 4) n += d[k] > 0;
      return n;
    });
    assert.ok(inked > 100, `histogram ${i} drew bars (${inked} pixels)`);
  }
});

test('moving a black reference changes that histogram and view', async () => {
  const h0 = page.getByTestId('histogram-0');
  const before = { dark: +(await h0.getAttribute('data-dark-fraction')), seq: +(await h0.getAttribute('data-seq')) };
  const view1 = await pixels(1);
  const mean1 = +(await page.getByTestId('histogram-1').getAttribute('data-mean'));
  const viewBefore = await pixels(0);
  await page.getByTestId('black-0').fill('140');  // fires input and change: the page sends the new pipeline
  await page.waitForFunction((z) => +document.querySelector('[data-testid=histogram-0]').dataset.darkFraction > z + 0.15, before.dark);
  const viewAfter = await pixels(0);
  assert.ok(viewAfter.mean < viewBefore.mean - 10, `view 0 got darker: mean ${viewBefore.mean} -> ${viewAfter.mean}`);
  // The other cameras keep their pipelines.
  const mean1After = +(await page.getByTestId('histogram-1').getAttribute('data-mean'));
  assert.ok(Math.abs(mean1After - mean1) < 10, `histogram 1 unchanged: ${mean1} -> ${mean1After}`);
  assert.ok(Math.abs((await pixels(1)).mean - view1.mean) < 10, 'view 1 unchanged');
  await page.screenshot({ path: join(artifactDir(), 'black-reference-140.png'), fullPage: true });
  await page.getByTestId('black-0').fill('30');
  await page.waitForFunction((z) => +document.querySelector('[data-testid=histogram-0]').dataset.darkFraction < z + 0.1, before.dark);
});

// utime + stime of a process, in seconds (/proc/PID/stat fields 14 and 15).
function cpuSeconds(pid) {
  const stat = readFileSync(`/proc/${pid}/stat`, 'utf8');
  const fields = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
  return (+fields[11] + +fields[12]) / 100;  // USER_HZ is 100 on Linux
}

test('figures: frame rate in the page and the web node CPU while streaming', async () => {
  const start = await page.evaluate(() => ({
    t: performance.now(),
    frames: [0, 1, 2].map((i) => +document.querySelector(`[data-testid=view-${i}]`).dataset.frames),
  }));
  const cpu0 = cpuSeconds(rig.webPid);
  await page.waitForTimeout(10000);
  const end = await page.evaluate(() => ({
    t: performance.now(),
    frames: [0, 1, 2].map((i) => +document.querySelector(`[data-testid=view-${i}]`).dataset.frames),
  }));
  const cpu1 = cpuSeconds(rig.webPid);
  const seconds = (end.t - start.t) / 1000;
  const figures = {
    seconds,
    fps: end.frames.map((f, i) => (f - start.frames[i]) / seconds),
    web_node_cpu_cores: (cpu1 - cpu0) / seconds,
  };
  writeFileSync(join(artifactDir(), 'figures.json'), JSON.stringify(figures, null, 2));
  console.log(`figures: ${JSON.stringify(figures)}`);
  for (const f of figures.fps) assert.ok(f > 0, 'every view kept updating');
});

test('a bad query or view is a 400 that names it, not a 500', async () => {
  for (const [path, names] of [
    ['/api/views/0/frame?after=abc', 'after'],
    ['/api/views/0/frame?after=-1', 'after'],
    ['/api/frames?after=-1', 'after'],
    ['/api/frames?max_age_ms=soon', 'max_age_ms'],
    ['/api/frames?max_age_ms=60001', 'max_age_ms'],
    ['/api/views/99999999999999999999/histogram', 'view'],
    ['/api/views/7/histogram', 'view 7'],
  ]) {
    const res = await fetch(new URL(path, rig.url));
    assert.equal(res.status, 400, `${path} answers 400`);
    const body = await res.json();
    assert.ok(body.error.includes(names), `${path}: "${body.error}" names ${names}`);
  }
});
