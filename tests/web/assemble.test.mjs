// Pick and place from the page, against the real nodes with the simulated
// gripper: select the IC, Assemble, click the IC in the low zoom and then the
// goal; the legs are listed as they run, the planned and executed paths are
// drawn over every view, and the part lands on the goal. STOP halts the
// gripper and cancels the assembly.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { launchBrowser, artifactDir, openPage, closeAll } from './browser.mjs';
import { startRig } from './nodes.mjs';

const kIcPlateUm = [700, 450];  // the IC, both nodes' --place

let browser, rig, page, config;
before(async () => {
  browser = await launchBrowser();
  rig = await startRig({ gripper: true, place: `${kIcPlateUm[0]},${kIcPlateUm[1]},15` });
  page = await openPage(browser, rig.url);
  config = await (await page.request.get(`${rig.url}api/config`)).json();
});
after(() => closeAll({ page, browser, rig }));

const stage = async () => ({
  x: +(await page.getByTestId('stage-x').getAttribute('data-um')),
  y: +(await page.getByTestId('stage-y').getAttribute('data-um')),
});

// Clicks world point (x, y) µm in the low-zoom view.
async function clickWorld(x, y) {
  const low = config.views[config.low_zoom_view];
  const [a, b] = low.px_from_um;
  const px = [a[0] * x + a[1] * y + a[2], b[0] * x + b[1] * y + b[2]];
  const canvas = page.getByTestId(`view-${config.low_zoom_view}`);
  const box = await canvas.boundingBox();
  await canvas.click({ position: { x: (px[0] * box.width) / low.size_px[0], y: (px[1] * box.height) / low.size_px[1] } });
}

const taskState = () => page.getByTestId('task').getAttribute('data-state');

test('the IC is picked and placed at the goal clicked in the low zoom, leg by leg, its paths over the views', async () => {
  await page.locator('[data-testid=parts] li[data-part=IC]').click();
  await page.waitForFunction(() => document.querySelector('[data-testid=stage-x]').dataset.um !== undefined);
  const s0 = await stage();
  await page.getByTestId('assemble-angle').fill('30');
  await page.getByTestId('assemble').click();
  await clickWorld(kIcPlateUm[0] + s0.x, kIcPlateUm[1] + s0.y);
  assert.equal(await page.getByTestId('assemble-hint').getAttribute('data-step'), 'goal');
  // The goal: plate (-500, 700) µm, at the stage's position now.
  const goal = [-500, 700];
  await clickWorld(goal[0] + s0.x, goal[1] + s0.y);

  // Legs are listed as they run, and the paths are drawn over every view.
  await page.locator('[data-testid=legs] li[data-leg=travel]').waitFor({ timeout: 120000 });
  await page.waitForFunction((n) => [...Array(n).keys()].every(
    (i) => +document.querySelector(`[data-testid=view-${i}]`).dataset.pathPoints > 0), config.views.length);
  await page.screenshot({ path: join(artifactDir(), 'assemble-travel.png'), fullPage: true });

  await page.locator('[data-testid=task][data-state]:not([data-state=running])').waitFor({ timeout: 180000 });
  const text = await page.getByTestId('task').textContent();
  assert.equal(await taskState(), 'succeeded', text);
  const t = await (await page.request.get(`${rig.url}api/task`)).json();
  assert.equal(t.kind, 'assemble');
  // The click's position, in whole screen pixels, quantises the goal: within two of them of plate (-500, 700).
  const low = config.views[config.low_zoom_view];
  const box = await page.getByTestId(`view-${config.low_zoom_view}`).boundingBox();
  const screenPxUm = (low.um_per_px * low.size_px[0]) / box.width;
  assert.ok(Math.hypot(t.goal.x_um - goal[0], t.goal.y_um - goal[1]) <= 2 * Math.SQRT2 * screenPxUm,
    `${JSON.stringify(t.goal)}, a screen pixel ${screenPxUm} um`);
  assert.equal(t.goal.angle_deg, 30);
  assert.ok(t.result.truth_error_um <= 5, text);
  assert.ok(t.result.truth_angle_error_deg <= 0.5, text);
  for (const leg of ['centre', 'approach', 'descend', 'close', 'lift', 'travel', 'lower', 'release', 'retract'])
    assert.equal(await page.locator(`[data-testid=legs] li[data-leg=${leg}][data-ok=true]`).count() >= 1, true, leg);
  assert.ok(t.planned_path.length >= 8 && t.executed_path.length > 50, `${t.planned_path.length} ${t.executed_path.length}`);
  await page.screenshot({ path: join(artifactDir(), 'assemble-placed.png'), fullPage: true });
});

test('STOP during an assembly cancels it and the gripper stops where it is', async () => {
  const s0 = await stage();
  await page.getByTestId('assemble-site').selectOption('socket-B');
  await page.getByTestId('assemble').click();
  await clickWorld(-500 + s0.x, 700 + s0.y);  // where the first test placed the IC
  // Once the part is centred, the gripper is on its way.
  await page.locator('[data-testid=legs] li[data-leg=centre][data-ok=true]').waitFor({ timeout: 120000 });
  await page.getByTestId('stop').click();
  // The devices stop first; the task ends cancelled, or failed on the stopped move if it saw that first.
  await page.locator('[data-testid=task][data-state]:not([data-state=running])').waitFor({ timeout: 30000 });
  assert.match(await taskState(), /^(cancelled|failed)$/);
  assert.match(await page.getByTestId('status').textContent(), /stopped/);
  const t = await (await page.request.get(`${rig.url}api/task`)).json();
  assert.match(t.reason, /operator pressed stop/, t.reason);
});
