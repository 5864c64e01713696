// Autofocus from the page, on the realistic rig (the high zoom's depth of
// field is 250 µm; the IC's top, 300 µm above the plate, is out of focus at
// the stage's home): every view shows its sharpness live; select the IC,
// press Focus, and the task's reply shows the IC's top in focus.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { launchBrowser, artifactDir, openPage, closeAll } from './browser.mjs';
import { startRig } from './nodes.mjs';

let browser, rig, page;
before(async () => {
  browser = await launchBrowser();
  // The IC under the high zoom at the stage's home: nothing to centre first.
  rig = await startRig({ preset: 'realistic', place: '0,0,15' });
  page = await openPage(browser, rig.url);
});
after(() => closeAll({ page, browser, rig }));

const sharpness = async (i) => ({
  text: await page.getByTestId(`sharpness-${i}`).textContent(),
  value: +(await page.getByTestId(`sharpness-${i}`).getAttribute('data-value')),
  of: await page.getByTestId(`sharpness-${i}`).getAttribute('data-of'),
});

test('every view shows a live sharpness', async () => {
  const config = await (await page.request.get(`${rig.url}api/config`)).json();
  for (const v of config.views) {
    await page.waitForFunction((i) => document.querySelector(`[data-testid=sharpness-${i}]`)?.dataset.value !== undefined, v.index);
    const s = await sharpness(v.index);
    assert.match(s.text, /^sharpness \d/, s.text);
    assert.ok(s.value > 0, s.text);
  }
});

test('Focus brings the selected IC into focus in the high zoom', async () => {
  const config = await (await page.request.get(`${rig.url}api/config`)).json();
  const high = config.high_zoom_view;
  assert.ok(await page.getByTestId('focus').isVisible());
  await page.locator('[data-testid=parts] li[data-part=IC]').click();
  const before = await sharpness(high);  // the whole frame's: the IC is not tracked yet
  assert.equal(before.of, 'frame');
  await page.screenshot({ path: join(artifactDir(), 'focus-before.png'), fullPage: true });
  await page.getByTestId('focus').click();
  await page.locator('[data-testid=task][data-kind=focus][data-state]:not([data-state=running])').waitFor({ timeout: 120000 });
  const text = await page.getByTestId('task').textContent();
  assert.equal(await page.getByTestId('task').getAttribute('data-state'), 'succeeded', text);
  const m = text.match(/z (-?[\d.]+) µm \((-?[\d.]+) µm from the truth\), (\d+) frames/);
  assert.ok(m, text);
  assert.ok(Math.abs(+m[2]) <= 5, text);
  assert.ok(+m[3] <= 20, text);
  // The focus task tracks the IC: the high zoom's readout is now the IC's own.
  await page.waitForFunction((i) => document.querySelector(`[data-testid=sharpness-${i}]`).dataset.of === 'IC', high,
    { timeout: 20000 });
  const after = await sharpness(high);
  assert.ok(after.value > 0, after.text);
  console.log(`[ figures  ] page focus: ${text}; high-zoom sharpness: frame ${before.value} before, IC ${after.value} after`);
  await page.screenshot({ path: join(artifactDir(), 'focus-after.png'), fullPage: true });
});
