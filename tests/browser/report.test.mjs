// What the ship owner receives, in a real Chromium: the inspector's notes and statuses (in the
// tables, the findings CSV, a bundle and back), measuring in the view, the standalone report with
// its pictures opened where WebGL cannot start, and the report printed to A4 PDF, read back with
// pdftotext (poppler), a reader that is not ours.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import {
  appSession, browser, tableRows, deformationRows, deformationRow, tempDir, settle, snapshotCanvas,
} from './harness.mjs';

const dir = tempDir();
let session;
let page;
let context;
let server;
before(async () => {
  session = await appSession();
  ({ server, context } = session);
  ({ page } = session.app);
});
after(() => session?.close());

const ARTIFACTS = join(process.cwd(), 'target', 'browser-artifacts');

/// The findings CSV the page downloads, as rows of cells.
async function findingsCsv(p) {
  const download = p.waitForEvent('download');
  await p.click('#save-findings', { force: true });
  return readFileSync(await (await download).path(), 'utf8').trim().split('\n').map((line) => JSON.parse(`[${line}]`));
}

/// Clicks a findings row and writes a status and a note on it in the editor that opens.
async function noteOn(selector, status, text) {
  await page.click(selector, { force: true });
  await page.waitForSelector('#note-editor:not([hidden])');
  await page.selectOption('#note-status', status);
  await page.fill('#note-text', text);
}

test('a status and a note on a deformation, a hole and a member show in the tables, the CSV, and after a reload', async () => {
  const report = await page.evaluate(() => window.tankseg.result.report);
  assert.ok(report.deformations.length >= 2, 'the demo tank has dents');
  await noteOn(deformationRow(0), 'confirmed', 'dent by the manhole, 2 × 1 m');
  const about = await page.textContent('#note-about');
  assert.ok(about.includes(report.deformations[0].location), about);
  const status = async (sel) => page.$eval(`${sel} td:last-child`, (td) => td.textContent);
  assert.equal(await status(deformationRow(0)), 'confirmed ✎');
  assert.equal(await status(deformationRow(1)), '', 'a finding nobody spoke of has no status');
  await noteOn('#hole-table tbody tr', 'needs_close_up', '');
  assert.equal(await status('#hole-table tbody tr'), 'needs close-up');
  await noteOn('#member-table tbody tr:has(td:first-child:text-is("webframe 2"))', 'confirmed', 'bracket toe cracked');
  const notes = await page.evaluate(() => window.tankseg.notes);
  assert.deepEqual(notes.map((n) => [n.on, n.status, n.text]), [
    ['deformation', 'confirmed', 'dent by the manhole, 2 × 1 m'],
    ['hole', 'needs_close_up', ''],
    ['member', 'confirmed', 'bracket toe cracked'],
  ]);
  // Raising a limit regrades and reorders the findings: the note stays on its finding.
  await page.click('.limits summary');
  await page.fill('#limit-inner_side_m', '100');
  const rows = await deformationRows(page);
  const noted = rows.filter((r) => r.at(-1) !== '');
  assert.equal(noted.length, 1);
  const shown = await page.evaluate(() => window.tankseg.result.report.deformations);
  const same = shown.findIndex((d) => d.centre.every((v, k) => v === report.deformations[0].centre[k]));
  assert.equal(noted[0][0], String(same + 1));
  await page.fill('#limit-inner_side_m', '8');

  const csv = await findingsCsv(page);
  const head = csv[0];
  const col = (name) => head.indexOf(name);
  assert.deepEqual(head.slice(-2), ['status', 'note']);
  const first = csv.filter((r) => r[0] === 'deformation').find((r) => r[col('location')] === report.deformations[0].location);
  assert.deepEqual([first[col('status')], first[col('note')]], ['confirmed', 'dent by the manhole, 2 × 1 m']);
  assert.equal(csv.filter((r) => r[0] === 'hole' && r[col('status')] === 'needs_close_up').length, 1);
  const member = csv.find((r) => r[0] === 'note_member');
  assert.deepEqual([member[col('member')], member[col('status')], member[col('note')]], ['webframe:2', 'confirmed', 'bracket toe cracked']);
  assert.ok(csv.every((r) => r.length === head.length), 'every row has every column');

  // A note left open with no words is no note.
  await noteOn(deformationRow(1), 'confirmed', '');
  await page.selectOption('#note-status', 'open');
  assert.equal((await page.evaluate(() => window.tankseg.notes)).length, 3);

  // The demo tank again, after a reload: its notes are remembered with it.
  await page.reload();
  await page.waitForFunction(() => document.body.dataset.state === 'done', null, { timeout: 180_000, polling: 100 });
  assert.equal((await page.evaluate(() => window.tankseg.notes)).length, 3);
  assert.equal(await status(deformationRow(0)), 'confirmed ✎');
});

/// A point's place from the structure (input coordinates → m from the aft bulkhead, the inner
/// side toward the outer side shell, the bottom up), from report.json's frame and hull planes
/// alone, as the contract defines it: along each tank axis from the plate, at the point's other
/// coordinates.
function fromDatum(report, p) {
  const { origin, x_axis: x, y_axis: y, z_axis: z } = report.frame;
  const dot = (u, v) => u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  const rel = p.map((v, k) => v - origin[k]);
  const t = [dot(rel, x), dot(rel, y), dot(rel, z)];
  const along = (key, axis) => {
    const [a, b, c, d] = report.hull[key].plane;
    const n = [dot([a, b, c], x), dot([a, b, c], y), dot([a, b, c], z)];
    const dt = a * origin[0] + b * origin[1] + c * origin[2] + d;
    const onPlane = -(dt + dot(n, t) - n[axis] * t[axis]) / n[axis];
    return t[axis] - onPlane;
  };
  const outward = report.input.side === 'port' ? 1 : -1;
  return [along('aft_bulkhead', 0), along('inner_side', 1) * outward, along('bottom', 2)];
}

/// Shows member `name` alone (its row in the members table) and clicks the canvas on one of its
/// points: the pixel of its colour nearest the canvas's middle. Resolves to that pick.
async function pickOn(name, colourOf) {
  await page.fill('#member-search', name);
  await page.click(`#member-table tbody tr:has(td:first-child:text-is("${name}"))`, { force: true });
  await settle(page);
  await snapshotCanvas(page);
  const at = await page.evaluate((hex) => {
    const { px, width, height } = window.canvasSnapshot;
    const c = { width, height };
    const gl = document.getElementById('canvas');
    const want = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
    let best = null;
    for (let i = 0; i < px.length; i += 4) {
      if (want.some((w, k) => Math.abs(px[i + k] - w) > 2)) continue;
      const x = (i / 4) % c.width;
      const y = Math.floor(i / 4 / c.width);
      const d = Math.hypot(x - c.width / 2, y - c.height / 2);
      if (!best || d < best.d) best = { x, y, d };
    }
    const ratio = window.devicePixelRatio || 1;
    const r = gl.getBoundingClientRect();
    return best && { x: r.left + best.x / ratio, y: r.top + best.y / ratio };
  }, colourOf);
  assert.ok(at, `${name} is drawn`);
  const before = (await page.evaluate(() => window.tankseg.picks)).length;
  await page.mouse.click(at.x, at.y);
  await page.waitForFunction((n) => window.tankseg.picks.length !== n, before, { polling: 50 });
  return (await page.evaluate(() => window.tankseg.picks)).at(-1);
}

test('two points picked on two webframes: their places from the datum, the distance and its components; kept as a note', async () => {
  const report = await page.evaluate(() => window.tankseg.result.report);
  const webframe = await page.evaluate(() => window.tankseg.classes.find((c) => c.key === 'webframe').colour);
  await page.check('#measure');
  const a = await pickOn('webframe 2', webframe);
  const b = await pickOn('webframe 3', webframe);
  await page.fill('#member-search', '');
  assert.equal(a.member, 'webframe:2');
  assert.equal(b.member, 'webframe:3');
  // Each point's place from the datum, as computed here from report.json's frame and hull planes
  // (input coordinates): to the millimetre; and near its webframe's (its face plates and
  // brackets stand some decimetres off the web's plane).
  for (const [p, k] of [[a, 1], [b, 2]]) {
    const datum = fromDatum(report, p.input);
    assert.ok(Math.abs(p.x_from_aft_m - datum[0]) <= 0.0011, `${p.x_from_aft_m} vs ${datum[0]}`);
    assert.ok(Math.abs(p.y_from_inner_m - datum[1]) <= 0.0011, `${p.y_from_inner_m} vs ${datum[1]}`);
    assert.ok(Math.abs(p.z_from_bottom_m - datum[2]) <= 0.0011, `${p.z_from_bottom_m} vs ${datum[2]}`);
    assert.ok(Math.abs(p.x_from_aft_m - report.webframes[k].x_from_aft_m) < 0.35, `${p.x_from_aft_m} vs ${report.webframes[k].x_from_aft_m}`);
  }
  // The distance is the points' own, whatever the axes; along the tank it is the spacing.
  const lines = await page.$$eval('#pick-lines li', (lis) => lis.map((li) => li.textContent));
  assert.equal(lines.length, 3);
  const [, d, along, across, up] = lines[2].match(/^A–B ([\d.]+) m: along (-?[\d.]+) · across (-?[\d.]+) · up (-?[\d.]+) m$/).map(Number);
  const exact = Math.hypot(...a.input.map((v, k) => b.input[k] - v));
  assert.ok(Math.abs(d - exact) <= 0.0011, `${d} vs ${exact}`);
  assert.ok(Math.abs(Math.hypot(along, across, up) - d) <= 0.002);
  const datumAlong = fromDatum(report, b.input)[0] - fromDatum(report, a.input)[0];
  assert.ok(Math.abs(along - datumAlong) <= 0.003, `along ${along} vs ${datumAlong} from the datum`);
  assert.ok(Math.abs(along - report.webframe_spacings[1]) < 0.7, `along ${along} vs the spacing ${report.webframe_spacings[1]}`);
  assert.ok(lines[0].startsWith('A: webframe 2: '), lines[0]);
  await page.screenshot({ path: join(ARTIFACTS, 'measure.png') });
  // Kept: a measurement note with both points, marked in the view.
  await page.click('#pick-keep');
  const note = (await page.evaluate(() => window.tankseg.notes)).at(-1);
  assert.equal(note.on, 'measurement');
  assert.deepEqual(note.points, [a.input, b.input].map((p) => p.map((v) => Number(v.toFixed(4)))));
  assert.ok(note.about.startsWith(`measurement ${d.toFixed(3)} m`), note.about);
  await page.fill('#note-text', 'web spacing checked against the drawing');
  await page.click('#show-all');
  await settle(page);
  assert.equal(await page.$$eval('#marks .mark.pin', (ms) => ms.length), 2);
  await page.uncheck('#measure');
});

test('Save view as image: the canvas at its size, the legend of the classes shown in their colours', async () => {
  await settle(page);
  const download = page.waitForEvent('download');
  await page.click('#save-view');
  const file = await (await download).path();
  const png = readFileSync(file);
  assert.equal(png.subarray(1, 4).toString(), 'PNG');
  const size = [png.readUInt32BE(16), png.readUInt32BE(20)];
  assert.deepEqual(size, await page.$eval('#canvas', (c) => [c.width, c.height]));
  // The legend's first swatch is the first class shown, in its colour.
  const swatch = await page.evaluate(async (bytes) => {
    const img = await createImageBitmap(new Blob([new Uint8Array(bytes)], { type: 'image/png' }));
    const c = new OffscreenCanvas(img.width, img.height);
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const r = window.devicePixelRatio || 1;
    const px = g.getImageData(img.width - 150 * r + 5 * r, 12 * r + 7 * r, 1, 1).data;
    return `#${[px[0], px[1], px[2]].map((v) => v.toString(16).padStart(2, '0')).join('')}`;
  }, [...png]);
  const first = await page.evaluate(() => {
    const r = window.tankseg.result;
    return window.tankseg.classes.find((c) => !c.key.includes('noise') && r.counts[c.slot]).colour.toLowerCase();
  });
  assert.equal(swatch, first);
});

let bundle;
let reportHtml;

test('the notes travel in a bundle and come back read-only for the owner', async () => {
  await page.click('#share');
  await page.fill('#share-vessel', 'MT Example');
  await page.fill('#share-imo', '9876543');
  await page.fill('#share-budget', '300000');
  const download = page.waitForEvent('download');
  await page.click('#share-bundle');
  bundle = join(dir, 'noted.tankseg');
  writeFileSync(bundle, readFileSync(await (await download).path()));
  await page.click('#share-dialog button[value="cancel"]');
  const sent = await page.evaluate(() => window.tankseg.notes);
  const fresh = await context.newPage();
  await fresh.goto(server.url);
  await fresh.setInputFiles('#file-input', bundle);
  await fresh.waitForFunction(() => window.tankseg && window.tankseg.readOnly && document.body.dataset.state === 'done', null, { polling: 100 });
  assert.deepEqual(await fresh.evaluate(() => window.tankseg.notes), sent);
  const listed = await fresh.$$eval('#notes li', (lis) => lis.map((li) => li.textContent));
  assert.equal(listed.length, sent.length);
  assert.ok(listed.some((t) => t.includes('web spacing checked against the drawing')), JSON.stringify(listed));
  assert.deepEqual(await tableRows(fresh, 'deformation-table'), await tableRows(page, 'deformation-table'));
  // The owner reads them; nothing can be changed.
  await fresh.click(deformationRow(0), { force: true });
  assert.equal(await fresh.isDisabled('#note-status'), true);
  assert.equal(await fresh.isDisabled('#note-text'), true);
  assert.equal(await fresh.inputValue('#note-text'), 'dent by the manhole, 2 × 1 m');
  await fresh.close();
});

test('the report: pictures of each deformation; without WebGL its tables and pictures show, read-only; printed to A4, every value reads back', async () => {
  await page.fill('#cad-webframe', '4,85');
  await page.click('#share');
  const download = page.waitForEvent('download', { timeout: 240_000 });
  await page.click('#share-html');
  reportHtml = join(dir, 'report.html');
  writeFileSync(reportHtml, readFileSync(await (await download).path()));
  const said = await page.textContent('#share-size');
  const size = readFileSync(reportHtml).length;
  assert.ok(said.includes(`${(size / 2 ** 20).toFixed(1)} MB (300,000 points`), said);
  // The small one, for mail: 150 000 points, every picture, under 6 MB (the README's "about 4.5").
  const small = page.waitForEvent('download', { timeout: 240_000 });
  await page.click('#share-small');
  const smallSize = readFileSync(await (await small).path()).length;
  assert.ok(smallSize < 6e6, `${smallSize} bytes`);
  assert.match(await page.textContent('#share-size'), /-small\.html: [\d.]+ MB \(150,000 points/);
  await page.click('#share-dialog button[value="cancel"]');
  const report = await page.evaluate(() => window.tankseg.result.report);
  const pictured = Math.min(report.deformations.length, 24);

  const noGl = await browser({ args: ['--disable-3d-apis'] });
  try {
    const p = await noGl.newPage();
    const errors = [];
    p.on('pageerror', (e) => errors.push(e.message));
    await noGl.route(/^https?:/, (r) => r.abort());
    await p.goto(pathToFileURL(reportHtml).href);
    await p.waitForFunction(() => window.tankseg && document.body.dataset.state === 'done', null, { timeout: 120_000, polling: 100 });
    assert.deepEqual(errors, []);
    assert.equal(await p.evaluate(() => document.body.dataset.webgl), 'none', 'no WebGL here');
    assert.match(await p.textContent('#no-view'), /needs WebGL2.*tables and pictures/);
    assert.equal(await p.isVisible('#error'), false, 'no error banner: the report works');
    // The tables as the sender's page has them.
    for (const id of ['deformation-table', 'hole-table', 'webframe-table', 'closeup-table', 'member-table']) {
      assert.deepEqual(await tableRows(p, id), await tableRows(page, id), id);
    }
    // A picture of each deformation, with its words, and the overview.
    const figures = await p.$$eval('#snapshots figure', (fs) => fs.map((f) => ({
      w: f.querySelector('img').naturalWidth, caption: f.querySelector('figcaption').textContent,
    })));
    assert.equal(figures.length, pictured);
    assert.ok(figures.every((f) => f.w === 800), JSON.stringify(figures.map((f) => f.w)));
    const first = figures.find((f) => f.caption.includes(report.deformations[0].location));
    assert.ok(first && first.caption.includes('status: confirmed — dent by the manhole'), first?.caption);
    assert.ok(await p.$eval('#overview img', (img) => img.naturalWidth > 0));
    assert.equal(await p.isVisible('#overview'), true);
    // A row clicked does what it can without a view: no error.
    await p.click(deformationRow(0), { force: true });
    await p.click('#member-table tbody tr', { force: true });
    assert.equal(await p.isVisible('#error'), false, await p.textContent('#error-text'));
    assert.deepEqual(errors, []);
    // Read-only: nothing to open, run or edit.
    const editable = await p.$$eval('input, select, textarea', (els) => els
      .filter((e) => e.offsetParent !== null && !e.readOnly && !e.disabled && e.type !== 'search')
      .map((e) => e.id));
    assert.deepEqual(editable, []);
    assert.equal(await p.isVisible('#open-label'), false);
    assert.deepEqual(await p.$$eval('#timing-table td', (tds) => tds.map((t) => t.textContent).filter((t) => t.startsWith('total'))), []);
    await p.screenshot({ path: join(ARTIFACTS, 'report-without-webgl.png') });
    await p.$eval('#snapshots', (s) => s.scrollIntoView());
    await p.screenshot({ path: join(ARTIFACTS, 'report-pictures.jpg'), type: 'jpeg', quality: 80 });

    // Printed: A4, every value there as text.
    const pdf = join(dir, 'report.pdf');
    await p.pdf({ path: pdf, format: 'A4' });
    const text = execFileSync('pdftotext', [pdf, '-'], { encoding: 'utf8' });
    writeFileSync(join(ARTIFACTS, 'report.txt'), text);
    const flat = text.replace(/\s+/g, ' ');
    for (const want of ['MT Example', '9876543', 'Webframe spacing', '4.850', 'Permissible distortion applied:',
      'Inner side (longitudinal bulkhead) 8 mm', 'dent by the manhole', 'bracket toe cracked', 'web spacing checked against the drawing',
      'Appendix: planes, inliers, timings', report.hull.bottom.plane[3].toFixed(4)]) {
      // Headings print in capitals (the style sheet's): compared without case.
      assert.ok(flat.toLowerCase().includes(want.toLowerCase()), `the PDF says "${want}"`);
    }
    for (const d of report.deformations.slice(0, pictured)) assert.ok(flat.includes(d.location), `the PDF places ${d.location}`);
    const pages = text.split('\f').filter((t) => t.trim()).length;
    assert.ok(pages >= 4, `${pages} pages: the sections start on their own`);
  } finally {
    await noGl.close();
  }
});
