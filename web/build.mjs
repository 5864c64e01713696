// Bundles the operator page with esbuild: src/main.js and its npm imports
// into one app.js, plus index.html and style.css, into --outdir. The npm
// packages live in the build folder (--node-modules), so several build
// folders never share one node_modules.
//   node build.mjs --outdir DIR --node-modules DIR
import { createRequire } from 'node:module';
import { copyFileSync, mkdirSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';

const here = dirname(fileURLToPath(import.meta.url));
const { values } = parseArgs({
  options: { outdir: { type: 'string' }, 'node-modules': { type: 'string' } },
});
if (!values.outdir || !values['node-modules']) {
  console.error('build.mjs: --outdir DIR and --node-modules DIR are required');
  process.exit(2);
}
const nodeModules = resolve(values['node-modules']);
const outdir = resolve(values.outdir);
const esbuild = createRequire(join(nodeModules, 'noop.js'))('esbuild');

mkdirSync(outdir, { recursive: true });
await esbuild.build({
  entryPoints: [join(here, 'src', 'main.js')],
  bundle: true,
  minify: true,
  sourcemap: true,
  format: 'esm',
  target: ['chrome110', 'firefox110', 'safari16'],
  outfile: join(outdir, 'app.js'),
  nodePaths: [nodeModules],
  logLevel: 'warning',
});
for (const f of ['index.html', 'style.css']) copyFileSync(join(here, 'src', f), join(outdir, f));
copyFileSync(join(nodeModules, 'uplot', 'dist', 'uPlot.min.css'), join(outdir, 'uplot.css'));
