// Browser benchmark (not a test): a generated scan (default 10 M points) segmented by the native CLI
// and by the page (headless Chromium, file input), same file, same machine, same run.
//   node tests/browser/bench.mjs [--points N] [--runs R] [--format ply|laz] [--keep DIR]
//                                [--max-ratio R] [--max-memory-mib M]
// Prints per-stage medians for both, the ratio browser / native (of the medians, and run by run:
// the two alternate), and the page's peak wasm memory. With --max-ratio or --max-memory-mib it is
// a gate (`npm run test:full`): it exits 1 when the median ratio or the peak memory is above.

import { execFileSync } from 'node:child_process';
import { readFileSync, readdirSync, existsSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { serve, browser, openApp, waitForIdle, answerSide, CLI, tempDir } from './harness.mjs';

const arg = (name, d) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : d;
};
const points = Number(arg('points', 10_000_000));
const runs = Number(arg('runs', 3));
const format = arg('format', 'ply');
const dir = arg('keep', tempDir());
const ply = join(dir, `bench-${points}.ply`);
const scan = join(dir, `bench-${points}.${format}`);
const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];

if (!existsSync(ply)) {
  console.error(`generating ${points} points into ${ply}…`);
  execFileSync(CLI, ['generate', '--side', 'starboard', '--points', String(points), '--seed', '3', '--out', ply], { stdio: 'inherit' });
}
if (!existsSync(scan)) execFileSync(CLI, ['convert', ply, scan], { stdio: 'inherit' });
console.error(`scan: ${(statSync(scan).size / 1e6).toFixed(0)} MB`);

/// CPU seconds used so far by every Chromium process (Linux /proc; null elsewhere).
function chromiumCpuSeconds() {
  if (!existsSync('/proc/self/stat')) return null;
  let ticks = 0;
  for (const pid of readdirSync('/proc')) {
    if (!/^\d+$/.test(pid)) continue;
    try {
      if (!readFileSync(`/proc/${pid}/cmdline`, 'utf8').includes('chromium')) continue;
      const stat = readFileSync(`/proc/${pid}/stat`, 'utf8');
      const fields = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
      ticks += Number(fields[11]) + Number(fields[12]); // utime + stime
    } catch { /* the process has gone */ }
  }
  return ticks / 100; // USER_HZ
}

/// Waits until the browser is idle: after a result the page still draws it (for seconds where
/// WebGL runs in software), and a native run started meanwhile would share the cores with it.
async function browserQuiet() {
  const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
  if (chromiumCpuSeconds() === null) return sleep(10_000);
  let calm = 0;
  for (let waited = 0; calm < 2 && waited < 120_000; waited += 500) {
    const before = chromiumCpuSeconds();
    await sleep(500);
    calm = chromiumCpuSeconds() - before < 0.05 ? calm + 1 : 0;
  }
}

const stages = ['read', 'sample', 'preprocess', 'frame', 'hull', 'hopper', 'webframes', 'stringers', 'labels', 'findings', 'label_all'];
const server = await serve();
const context = await browser();
const native = [];
const page_ = [];
let memory = 0;
try {
  const { page } = await openApp(context, server.url);
  await browserQuiet();
  // Native and page runs alternate, so that a machine whose speed drifts (a shared virtual
  // machine's does) weighs on both alike. Each native run waits for the page to be idle.
  for (let i = 0; i < runs; i++) {
    const report = join(dir, 'native-report.json');
    const n0 = performance.now();
    execFileSync(CLI, ['segment', scan, '--side', 'starboard', '--report', report], { stdio: ['ignore', 'ignore', 'inherit'] });
    const nativeWall = performance.now() - n0;
    native.push({ wall: nativeWall, ...JSON.parse(readFileSync(report, 'utf8')).timings_ms });
    console.error(`native run ${i + 1}: ${(nativeWall / 1000).toFixed(2)} s`);
    const t0 = performance.now();
    await page.setInputFiles('#file-input', scan);
    await answerSide(page, 'starboard');
    await page.waitForFunction((name) => document.getElementById('source').textContent.startsWith(name) ||
      !document.getElementById('error').hidden, `bench-${points}.${format}:`, { timeout: 600_000, polling: 200 });
    await waitForIdle(page);
    const error = await page.$eval('#error', (e) => (e.hidden ? '' : e.textContent));
    if (error) throw new Error(`the page failed: ${error}`);
    const r = await page.evaluate(() => ({ elapsed: window.tankseg.result.elapsed, memoryBytes: window.tankseg.result.memoryBytes, timings: window.tankseg.result.report.timings_ms, threads: window.tankseg.worker.threads }));
    page_.push({ wall: r.elapsed, ...r.timings });
    memory = Math.max(memory, r.memoryBytes);
    console.error(`browser run ${i + 1}: ${(r.elapsed / 1000).toFixed(2)} s in the page (${((performance.now() - t0) / 1000).toFixed(2)} s with the hand-over), ${r.threads} threads`);
    await browserQuiet();
  }
} finally {
  await context.close();
  server.close();
}

const row = (name, key) => {
  const n = median(native.map((r) => r[key] ?? 0));
  const b = median(page_.map((r) => r[key] ?? 0));
  return `${name.padEnd(12)} ${n.toFixed(0).padStart(8)} ${b.toFixed(0).padStart(9)} ${n > 0 ? (b / n).toFixed(2).padStart(6) : '     -'}`;
};
console.log(`${points} points, median of ${runs} runs, ms (native = tankseg segment; browser = headless Chromium, file input)`);
console.log(`${'stage'.padEnd(12)} ${'native'.padStart(8)} ${'browser'.padStart(9)} ${'ratio'.padStart(6)}`);
for (const s of stages) console.log(row(s, s));
console.log(row('total', 'wall'));
const ratios = page_.map((b, i) => b.wall / native[i].wall);
console.log(`page / native, run by run: ${ratios.map((r) => r.toFixed(2)).join(', ')} (median ${median(ratios).toFixed(2)})`);
console.log(`peak wasm memory in the page: ${(memory / 2 ** 20).toFixed(0)} MiB`);
const gates = [];
const maxRatio = arg('max-ratio', null);
if (maxRatio !== null && median(ratios) > Number(maxRatio)) gates.push(`the median page / native ratio ${median(ratios).toFixed(2)} is over --max-ratio ${maxRatio}`);
const maxMemory = arg('max-memory-mib', null);
if (maxMemory !== null && memory / 2 ** 20 > Number(maxMemory)) gates.push(`the page's peak memory ${(memory / 2 ** 20).toFixed(0)} MiB is over --max-memory-mib ${maxMemory}`);
if (gates.length) {
  console.error(`benchmark gate: ${gates.join('; ')}`);
  process.exit(1);
}
