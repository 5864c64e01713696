// The gamepad as the operator's master, through the page: the test feeds
// navigator.getGamepads() a pad of its own, the page relays its samples
// through the web node to the operator node (--master page), and the stage
// and the gripper's arm move under the operator node's dead-man rule.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { launchBrowser, artifactDir, closeAll } from './browser.mjs';
import { startRig } from './nodes.mjs';

let browser, rig, page;
before(async () => {
  browser = await launchBrowser();
  rig = await startRig({ vision: false, operator: true });
  page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
  // A standard-layout pad the test moves: window.testPad.
  await page.addInitScript(() => {
    const pad = {
      id: 'test pad (STANDARD GAMEPAD)', index: 0, connected: true, mapping: 'standard', timestamp: 0,
      axes: [0, 0, 0, 0], buttons: Array.from({ length: 17 }, () => ({ pressed: false, touched: false, value: 0 })),
    };
    window.testPad = pad;
    navigator.getGamepads = () => [pad.connected ? pad : null, null, null, null];
  });
  await page.goto(rig.url);
  await page.locator('body[data-ready=true]').waitFor();
});
after(() => closeAll({ page, browser, rig }));

const stageX = async () => (await (await page.request.get(`${rig.url}api/stage`)).json()).x_um;
const stage = async () => (await page.request.get(`${rig.url}api/stage`)).json();
const pad = (f) => page.evaluate(f);
const press = async (button) => {
  await page.evaluate((b) => { window.testPad.buttons[b].pressed = true; }, button);
  await page.waitForTimeout(150);
  await page.evaluate((b) => { window.testPad.buttons[b].pressed = false; }, button);
};
const gamepad = (attr) => page.getByTestId('gamepad').getAttribute(`data-${attr}`);
async function waitStill() {
  for (let i = 0; i < 100; ++i) {
    const s = await stage();
    if (!s.moving && !(s.arm && s.arm.moving)) return s;
    await page.waitForTimeout(50);
  }
  throw new Error('the stage did not come to rest');
}

test('the gamepad takes over, drives the stage and the arm while the enabling button is held, and hands back', async () => {
  await page.getByTestId('gamepad-enable').check();
  await page.getByTestId('master-scale').fill('200');
  // Not in control yet: the stick moves nothing.
  await pad(() => { window.testPad.axes[0] = 1; window.testPad.buttons[5].pressed = true; });
  await page.waitForTimeout(400);
  assert.equal(await gamepad('in-control'), 'false');
  assert.equal(await stageX(), 0);

  await pad(() => { window.testPad.axes[0] = 0; window.testPad.buttons[5].pressed = false; });
  await press(0);  // A: take over
  await page.locator('[data-testid=gamepad][data-in-control=true]').waitFor({ timeout: 5000 });

  // RB held, full stick right: 200 µm/s of the stage in x.
  await pad(() => { window.testPad.axes[0] = 1; window.testPad.buttons[5].pressed = true; });
  await page.locator('[data-testid=gamepad][data-moving=true]').waitFor({ timeout: 5000 });
  await page.waitForTimeout(1000);
  await page.screenshot({ path: join(artifactDir(), 'gamepad-moving.png'), fullPage: true });
  // RB released: the operator node stops the stage.
  await pad(() => { window.testPad.buttons[5].pressed = false; });
  await page.locator('[data-testid=gamepad][data-moving=false]').waitFor({ timeout: 5000 });
  const a = await waitStill();
  assert.match(await gamepad('last-stop'), /enabling button was released/);
  assert.ok(a.x_um > 100, `x ${a.x_um}`);
  await page.waitForTimeout(400);
  assert.equal((await stage()).x_um, a.x_um);

  // The pad unplugged mid-motion: the page goes silent and the input timeout stops the stage.
  await pad(() => { window.testPad.axes[0] = 0; window.testPad.axes[1] = 1; window.testPad.buttons[4].pressed = true; });
  await page.locator('[data-testid=gamepad][data-moving=true]').waitFor({ timeout: 5000 });
  await page.waitForTimeout(500);
  await pad(() => { window.testPad.connected = false; });
  const b = await waitStill();
  assert.ok(b.y_um > 40, `y ${b.y_um}`);
  await page.waitForTimeout(400);
  assert.equal((await stage()).y_um, b.y_um);
  const status = await (await page.request.get(`${rig.url}api/operator`)).json();
  assert.match(status.last_stop_reason, /no input from the master/);
  assert.equal(status.in_control, true);

  // Plugged back, Y switches to the arm: the right stick down lowers it, the stage stays.
  await pad(() => { window.testPad.axes[1] = 0; window.testPad.buttons[4].pressed = false; window.testPad.connected = true; });
  await press(3);
  await page.locator('[data-testid=gamepad][data-device=arm]').waitFor({ timeout: 5000 });
  const z0 = b.arm.z_um;
  await pad(() => { window.testPad.axes[3] = 1; window.testPad.buttons[5].pressed = true; });
  await page.locator('[data-testid=gamepad][data-moving=true]').waitFor({ timeout: 5000 });
  await page.waitForTimeout(800);
  await pad(() => { window.testPad.axes[3] = 0; window.testPad.buttons[5].pressed = false; });
  const c = await waitStill();
  assert.ok(c.arm.z_um < z0 - 60, `arm z ${c.arm.z_um} from ${z0}`);
  assert.equal(c.x_um, b.x_um);
  assert.equal(c.y_um, b.y_um);
  assert.match(await page.getByTestId('arm').textContent(), /^arm \(/);

  await press(1);  // B: hand back
  await page.locator('[data-testid=gamepad][data-in-control=false]').waitFor({ timeout: 5000 });
});

test('bad gamepad samples get a 400 naming the field, and nothing moves', async () => {
  await page.getByTestId('gamepad-enable').uncheck();
  const before = await waitStill();
  const post = (body) => page.request.post(`${rig.url}api/master`, { data: body });
  const cases = [
    [{ scale_um_s: 200 }, /seq, a whole non-negative number, is required/],  // the web node's own check
    [{ seq: 1, scale_um_s: 200, dead_man: 'yes' }, /dead_man: not true or false/],
    [{ seq: Date.now() * 2000, vx: 2, scale_um_s: 200, dead_man: true }, /vx 2 is not a deflection in \[-1, 1\]/],
    [{ seq: Date.now() * 2000, vx: 1, scale_um_s: 1e6, dead_man: true }, /scale_um_s 1e\+06 is not in \(0, 1000\]/],
    [{ seq: Date.now() * 2000, vx: 1, scale_um_s: 200, device: 'wrist', dead_man: true }, /device 'wrist'/],
  ];
  for (const [body, why] of cases) {
    const r = await post(body);
    assert.equal(r.status(), 400, JSON.stringify(body));
    assert.match((await r.json()).error, why);
  }
  await page.waitForTimeout(400);
  const after = await stage();
  assert.equal(after.x_um, before.x_um);
  assert.equal(after.y_um, before.y_um);
  assert.equal(after.arm.z_um, before.arm.z_um);
});
