// The browser of the end-to-end tests: Debian's Chromium driven by
// playwright-core (which never downloads a browser of its own). The npm
// packages are in the build folder, named by MULTISCOPE_WEB_NODE_MODULES.
import { createRequire } from 'node:module';
import { existsSync, mkdirSync } from 'node:fs';
import { join } from 'node:path';

const nodeModules = process.env.MULTISCOPE_WEB_NODE_MODULES;
if (!nodeModules) throw new Error('MULTISCOPE_WEB_NODE_MODULES is not set (ctest sets it)');
const { chromium } = createRequire(join(nodeModules, 'noop.js'))('playwright-core');

export const chromiumPath = process.env.MULTISCOPE_CHROMIUM || '/usr/bin/chromium';

export async function launchBrowser() {
  if (!existsSync(chromiumPath)) throw new Error(`${chromiumPath} is missing: scripts/install-deps.sh installs chromium`);
  return chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    // Chromium refuses to run as root with its sandbox; CI runs as root.
    args: process.getuid?.() === 0 ? ['--no-sandbox'] : [],
  });
}

// Screenshots and figures go under the build folder.
export function artifactDir() {
  const dir = process.env.MULTISCOPE_WEB_ARTIFACTS || 'web-artifacts';
  mkdirSync(dir, { recursive: true });
  return dir;
}

// The operator page at `url` in a new tab of the test's size, once the page
// says it is ready (body[data-ready=true]).
export async function openPage(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
  await page.goto(url);
  await page.locator('body[data-ready=true]').waitFor();
  return page;
}

// What a suite opened, closed in reverse: the tab, the browser, the nodes.
export async function closeAll({ page, browser, rig }) {
  await page?.close();
  await browser?.close();
  await rig?.stop();
}
