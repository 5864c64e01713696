// The page against the real stage node through the web node: the readout
// follows a jog, stop halts a move mid-way, and the token shuts out a
// browser without it.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { launchBrowser, artifactDir } from './browser.mjs';
import { startRig } from './nodes.mjs';

let browser;
before(async () => { browser = await launchBrowser(); });
after(async () => { await browser?.close(); });

const readStage = async (page) => ({
  x: +(await page.getByTestId('stage-x').getAttribute('data-um')),
  y: +(await page.getByTestId('stage-y').getAttribute('data-um')),
});

test('the page loads with the stage readout, jogs and stops a move', async () => {
  const rig = await startRig({ vision: false });
  const page = await browser.newPage();
  try {
    await page.goto(rig.url);
    await page.locator('body[data-ready=true]').waitFor();
    for (const id of ['stage-x', 'stage-y', 'stop', 'parts']) assert.equal(await page.getByTestId(id).count(), 1, id);
    await page.waitForFunction(() => document.querySelector('[data-testid=stage-x]').dataset.um !== undefined);
    const start = await readStage(page);
    // No operator node linked: the gamepad's routes say so, and the page's gamepad is off.
    const master = await page.request.post(`${rig.url}api/master`, { data: { seq: 1, scale_um_s: 100 } });
    assert.equal(master.status(), 503);
    assert.match((await master.json()).error, /no operator node/);
    assert.equal((await page.request.get(`${rig.url}api/operator`)).status(), 503);
    assert.equal(await page.getByTestId('gamepad-enable').isDisabled(), true);

    // A 100 µm jog in +x: the readout converges on start + 100.
    await page.getByTestId('jog-step').selectOption('100');
    await page.getByTitle('Jog +x').click();
    await page.waitForFunction((x0) => Math.abs(+document.querySelector('[data-testid=stage-x]').dataset.um - (x0 + 100)) < 0.5, start.x);
    const jogged = await readStage(page);
    assert.ok(Math.abs(jogged.y - start.y) < 0.5, 'a jog in x leaves y');
    await page.screenshot({ path: join(artifactDir(), 'stage-after-jog.png') });

    // A 1000 µm jog (a second at 1 mm/s), stopped once it has started moving.
    await page.getByTestId('jog-step').selectOption('1000');
    await page.getByTitle('Jog +y').click();
    await page.waitForFunction((y0) => +document.querySelector('[data-testid=stage-y]').dataset.um > y0 + 5, jogged.y);
    await page.getByTestId('stop').click();
    await page.waitForFunction(() => document.querySelector('[data-testid=stage-moving]').textContent === '');
    const stopped = await readStage(page);
    // Then it stays where it stopped, short of the target.
    await page.waitForTimeout(500);
    const later = await readStage(page);
    assert.ok(stopped.y < jogged.y + 1000 - 5, `stopped short of the target: y ${stopped.y}`);
    assert.ok(Math.abs(later.y - stopped.y) < 0.01, `no motion after stop: ${stopped.y} then ${later.y}`);
    await page.getByTestId('stage-last').filter({ hasText: 'stopped' }).waitFor();
    await page.screenshot({ path: join(artifactDir(), 'stage-after-stop.png') });
  } finally {
    await page.close();
    await rig.stop();
  }
});

test('with a token, a browser without it is refused and one with it is let in', async () => {
  const token = 'test-token-0123456789abcdef';
  const rig = await startRig({ token, vision: false });
  const page = await browser.newPage();
  try {
    const refused = await page.goto(rig.url);
    assert.equal(refused.status(), 401);
    const api = await page.goto(`${rig.url}api/stage`);
    assert.equal(api.status(), 401);
    const ok = await page.goto(`${rig.url}?token=${token}`);
    assert.equal(ok.status(), 200);
    // The page's own requests carry the cookie set by the first one.
    await page.locator('body[data-ready=true]').waitFor();
    await page.waitForFunction(() => document.querySelector('[data-testid=stage-x]').dataset.um !== undefined);
  } finally {
    await page.close();
    await rig.stop();
  }
});
