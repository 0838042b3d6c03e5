// Shared by the browser tests and the browser benchmark: serve dist/, drive Debian's Chromium
// (headless, software WebGL) with playwright-core, and run the native CLI for comparisons.

import { chromium } from 'playwright-core';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname, basename } from 'node:path';
import { fileURLToPath } from 'node:url';
import net from 'node:net';

export const ROOT = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
// tests/run.sh names the build it tested ($TANKSEG_CLI); by hand, the release build.
export const CLI = process.env.TANKSEG_CLI || join(ROOT, 'target', 'release', 'tankseg');

const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--no-first-run', '--disable-quic', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
    s.on('error', reject);
  });
}

/// Starts scripts/serve.py on a free port; resolves once it prints its URL.
export async function serve({ isolation = true, root = join(ROOT, 'dist') } = {}) {
  if (!existsSync(join(root, 'index.html'))) throw new Error(`${root} is not built: run scripts/build.sh`);
  const port = await freePort();
  const args = [join(ROOT, 'scripts', 'serve.py'), '--port', String(port), '--root', root];
  if (!isolation) args.push('--no-isolation');
  const proc = spawn('python3', args, { stdio: ['ignore', 'pipe', 'inherit'] });
  await new Promise((resolve, reject) => {
    proc.stdout.on('data', (d) => { if (String(d).includes('served at')) resolve(); });
    proc.on('exit', (code) => reject(new Error(`serve.py exited with ${code}`)));
  });
  return { url: `http://127.0.0.1:${port}/`, close: () => proc.kill() };
}

/// A fresh Chromium profile; `serviceWorkers: 'block'` keeps the app's service worker out; `args`
/// are Chromium's switches beside ours (`--disable-3d-apis`: no WebGL at all).
export async function browser({ serviceWorkers = 'allow', args = [] } = {}) {
  const profile = mkdtempSync(join(tmpdir(), 'tankseg-chromium-'));
  return chromium.launchPersistentContext(profile, {
    serviceWorkers,
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: [...CHROMIUM_ARGS, ...args],
    viewport: { width: 1280, height: 800 },
    acceptDownloads: true,
  });
}

/// Opens the app and waits until it has shown a result (the demo tank on first load).
export async function openApp(context, url, { timeout = 180_000 } = {}) {
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('pageerror', (e) => errors.push(e.message));
  // Every request, the workers' included (playwright reports them on the context).
  context.on('request', (r) => requests.push(r.url()));
  await page.goto(url);
  await waitForIdle(page, { timeout });
  return { page, errors, requests };
}

/// What a test file shares: the app served, a fresh browser, and a page with the demo tank segmented.
export async function appSession() {
  const server = await serve();
  const context = await browser();
  const app = await openApp(context, server.url);
  const close = async () => {
    await context.close();
    server.close();
  };
  return { server, context, app, close };
}

/// Waits for the page to finish the current run (a result or an error).
export async function waitForIdle(page, { timeout = 180_000 } = {}) {
  await page.waitForFunction(() => ['done', 'idle'].includes(document.body.dataset.state), null, { timeout, polling: 100 });
}

/// The numbers the page shows in a results table: one row per element, cells as text (a group's
/// header row is not one).
export async function tableRows(page, id) {
  return page.$$eval(`#${id} tbody tr:not(.group)`, (trs) => trs.map((tr) => [...tr.cells].map((td) => td.textContent)));
}

/// The deformations table's rows in report.json's order (the table groups them by member; its
/// first column numbers them as the report orders them).
export async function deformationRows(page) {
  return (await tableRows(page, 'deformation-table')).sort((a, b) => Number(a[0]) - Number(b[0]));
}

/// The deformations table's row of report.json's deformation `index`, as a selector.
export function deformationRow(index) {
  return `#deformation-table tbody tr:has(td:first-child:text-is("${index + 1}"))`;
}

/// The groups of a findings table, as their header rows say.
export async function groupHeaders(page, id) {
  return page.$$eval(`#${id} tbody tr.group`, (trs) => trs.map((tr) => tr.textContent));
}

/// Spacings as shown in the page's tables ("Δx1 4.850" → 4.85).
export async function shownSpacings(page, id) {
  const rows = await tableRows(page, id);
  return rows.slice(1).map((r) => Number(r[2].split(' ')[1]));
}

/// Answers the question every new scan asks: which side's tank it is.
export async function answerSide(page, side) {
  await page.waitForSelector('#side-dialog[open]');
  await page.click(`#side-${side}`);
}

/// Opens `file` through the file input as the `side` tank and waits until the page shows it.
export async function openScan(page, file, side) {
  await page.setInputFiles('#file-input', file);
  await answerSide(page, side);
  await page.waitForFunction((n) => document.getElementById('source').textContent.startsWith(n), `${basename(file)}:`, { timeout: 180_000, polling: 100 });
}

export function cli(...args) {
  return execFileSync(CLI, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
}

export function tempDir() {
  return mkdtempSync(join(tmpdir(), 'tankseg-browser-'));
}

/// The colour the page's legend shows for a class (`#rrggbb`), by its name.
export async function legendColour(page, name) {
  return page.$$eval('#legend button', (bs, name) => bs.find((b) => b.querySelector('.name').textContent === name)?.dataset.colour, name);
}

/// Copies the 3D canvas's pixels (the drawing buffer is preserved) to `window.canvasSnapshot`
/// ({ px: RGBA bytes, width, height }), for the readers below and the tests' own.
export async function snapshotCanvas(page) {
  await page.evaluate(() => {
    const gl = document.getElementById('canvas');
    const c = document.createElement('canvas');
    c.width = gl.width;
    c.height = gl.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    window.canvasSnapshot = { px: ctx.getImageData(0, 0, c.width, c.height).data, width: c.width, height: c.height };
  });
}

/// The colour (#rrggbb) of one pixel of the 3D canvas.
export async function canvasPixel(page, x, y) {
  await snapshotCanvas(page);
  return page.evaluate(([x, y]) => {
    const { px, width } = window.canvasSnapshot;
    const i = 4 * (y * width + x);
    return `#${[px[i], px[i + 1], px[i + 2]].map((v) => v.toString(16).padStart(2, '0')).join('')}`;
  }, [x, y]);
}

/// Pixels of the 3D canvas matching each colour exactly; with `centre`, only in the middle box of
/// that share of the canvas's width and height. With `unlike`, one count: the pixels matching
/// none of the colours.
export async function colourCounts(page, hexes, { centre = 1, unlike = false } = {}) {
  await snapshotCanvas(page);
  return page.evaluate(([hexes, centre, unlike]) => {
    const { px, width, height } = window.canvasSnapshot;
    const want = hexes.map((h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16)));
    const counts = new Array(hexes.length).fill(0);
    const inside = (i) => {
      const x = (i / 4) % width;
      const y = Math.floor(i / 4 / width);
      return Math.abs(x / width - 0.5) <= centre / 2 && Math.abs(y / height - 0.5) <= centre / 2;
    };
    let none = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (centre < 1 && !inside(i)) continue;
      let matched = false;
      for (let k = 0; k < want.length; k++) {
        const w = want[k];
        if (Math.abs(px[i] - w[0]) <= 2 && Math.abs(px[i + 1] - w[1]) <= 2 && Math.abs(px[i + 2] - w[2]) <= 2) {
          counts[k]++;
          matched = true;
        }
      }
      if (!matched) none++;
    }
    return unlike ? none : counts;
  }, [hexes, centre, unlike]);
}

/// Waits for the view to have drawn a whole frame at rest after a change (the page's own signal,
/// not a guess of time), and for that frame to be presented (one animation frame more).
export async function settle(page) {
  await page.evaluate(() => window.tankseg.frameAtRest().then(() => new Promise((r) => requestAnimationFrame(() => r()))));
}
