// Click-to-centre: select the IC in the parts list, click it in the
// low-zoom view; the selective field of view runs on the vision node, the
// stage readout converges and the high-zoom view shows the IC centred.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { launchBrowser, artifactDir, openPage, closeAll } from './browser.mjs';
import { startRig } from './nodes.mjs';

// Where the vision node's simulator puts the IC (its default --place), plate µm.
const kIcPlateUm = [700, 450];

let browser, rig, page;
before(async () => {
  browser = await launchBrowser();
  rig = await startRig();
  page = await openPage(browser, rig.url);
});
after(() => closeAll({ page, browser, rig }));

const stage = async () => ({
  x: +(await page.getByTestId('stage-x').getAttribute('data-um')),
  y: +(await page.getByTestId('stage-y').getAttribute('data-um')),
});

test('clicking the IC in the low-zoom view centres it', async () => {
  const config = await (await page.request.get(`${rig.url}api/config`)).json();
  const low = config.views[config.low_zoom_view], high = config.views[config.high_zoom_view];
  await page.locator('[data-testid=parts] li[data-part=IC]').click();
  await page.waitForFunction(() => document.querySelector('[data-testid=view-0]').dataset.frames >= 2);
  await page.waitForFunction(() => document.querySelector('[data-testid=stage-x]').dataset.um !== undefined);
  const s0 = await stage();
  // The IC in world µm (plate + stage), then in the low-zoom view's pixels.
  const world = [kIcPlateUm[0] + s0.x, kIcPlateUm[1] + s0.y];
  const [a, b] = low.px_from_um;
  const px = [a[0] * world[0] + a[1] * world[1] + a[2], b[0] * world[0] + b[1] * world[1] + b[2]];
  const canvas = page.getByTestId(`view-${config.low_zoom_view}`);
  const box = await canvas.boundingBox();
  await page.screenshot({ path: join(artifactDir(), 'centre-before.png'), fullPage: true });
  await canvas.click({ position: { x: (px[0] * box.width) / low.size_px[0], y: (px[1] * box.height) / low.size_px[1] } });

  await page.locator('[data-testid=task][data-state]:not([data-state=running])').waitFor({ timeout: 120000 });
  assert.equal(await page.getByTestId('task').getAttribute('data-state'), 'succeeded', await page.getByTestId('task').textContent());

  // The stage carried the IC to the world origin, the centre of the high-zoom view.
  await page.waitForFunction(([x, y]) => {
    const sx = +document.querySelector('[data-testid=stage-x]').dataset.um, sy = +document.querySelector('[data-testid=stage-y]').dataset.um;
    return Math.hypot(sx - x, sy - y) < 5 && document.querySelector('[data-testid=stage-moving]').textContent === '';
  }, [-kIcPlateUm[0], -kIcPlateUm[1]]);
  const centre = [high.px_from_um[0][2], high.px_from_um[1][2]];
  await page.waitForFunction(([i, cx, cy]) => {
    const t = JSON.parse(document.querySelector(`[data-testid=view-${i}]`).dataset.targets || '[]').find((x) => x.part === 'IC' && x.found);
    return t && Math.hypot(t.center_px[0] - cx, t.center_px[1] - cy) < 3;
  }, [config.high_zoom_view, ...centre]);
  await page.screenshot({ path: join(artifactDir(), 'centre-after.png'), fullPage: true });
});
