// The browser app in a real headless Chromium: what the page shows, against the generator's truth
// and the native CLI's numbers on the same file.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, mkdirSync, writeFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { join } from 'node:path';
import {
  ROOT, serve, browser, openApp, appSession, waitForIdle, tableRows, shownSpacings, cli, tempDir, colourCounts, canvasPixel, settle, legendColour,
  openScan, answerSide, deformationRows, deformationRow, groupHeaders,
} from './harness.mjs';

const ARTIFACTS = join(ROOT, 'target', 'browser-artifacts');
let server;
let context;
let app; // the page with the demo tank, shared by the tests that follow it
const dir = tempDir();

let session;
before(async () => {
  session = await appSession();
  ({ server, context, app } = session);
});
after(() => session?.close());

/// The spacings the page shows in table `id` are the CLI's `native` ones, within 2 mm.
async function assertSpacings(page, id, native, what) {
  const shown = await shownSpacings(page, id);
  assert.equal(shown.length, native.length, what);
  shown.forEach((s, i) => assert.ok(Math.abs(s - native[i]) <= 0.002, `${what} ${i + 1}: page ${s}, CLI ${native[i]}`));
}


test('the demo tank is segmented on threads in a cross-origin isolated page, spacings as the truth', async () => {
  const { page, errors } = app;
  assert.equal(await page.evaluate(() => crossOriginIsolated), true);
  const threads = Number(await page.getAttribute('#threads', 'data-threads'));
  assert.ok(threads >= 2, `the worker reports ${threads} threads`);
  assert.equal(await page.textContent('#hull-count'), '7/7');

  // The truth of the same demo tank, from the same generator run natively.
  const truthPath = join(dir, 'demo-truth.json');
  const demo = await page.evaluate(() => window.tankseg.demo);
  cli('generate', '--side', 'starboard', '--points', String(demo.points), '--seed', String(demo.seed), '--demo-dents',
    '--out', join(dir, 'demo.ply'), '--truth', truthPath);
  const truth = JSON.parse(readFileSync(truthPath, 'utf8'));
  const webframes = await shownSpacings(page, 'webframe-table');
  const stringers = await shownSpacings(page, 'stringer-table');
  assert.equal(webframes.length + 1, 5);
  assert.equal(stringers.length + 1, 4);
  webframes.forEach((s, i) => assert.ok(Math.abs(s - truth.webframe_spacings[i]) <= 0.01, `Δx${i + 1} ${s} vs ${truth.webframe_spacings[i]}`));
  stringers.forEach((s, i) => assert.ok(Math.abs(s - truth.stringer_spacings[i]) <= 0.03, `Δz${i + 1} ${s} vs ${truth.stringer_spacings[i]}`));
  // The dimension labels in the view carry the same numbers.
  const dims = await page.$$eval('#labels .dim', (ds) => ds.map((d) => d.textContent));
  assert.deepEqual(dims.filter((d) => d.startsWith('Δx')), webframes.map((s, i) => `Δx${i + 1} ${s.toFixed(3)} m`));
  assert.deepEqual(dims.filter((d) => d.startsWith('Δz')), stringers.map((s, i) => `Δz${i + 1} ${s.toFixed(3)} m`));
  assert.deepEqual(errors, []);
  const foreign = app.requests.filter((u) => !u.startsWith(server.url) && !u.startsWith('blob:') && !u.startsWith('data:'));
  assert.deepEqual(foreign, [], 'no request leaves the page’s own origin');
  assert.ok(app.requests.some((u) => u.endsWith('/pkg/threads/tankseg_wasm_bg.wasm')), 'the threaded module was loaded');

  mkdirSync(ARTIFACTS, { recursive: true });
  await settle(page);
  await page.screenshot({ path: join(ARTIFACTS, 'app-demo-tank.png') });
});

test('the demo tank\'s dents are in the findings, graded, flown to, marked, coloured by deviation and exported', async () => {
  const { page } = app;
  const { truth, report } = await page.evaluate(() => JSON.parse(JSON.stringify(window.tankseg.result)));
  assert.equal(truth.scan.dents.length, 3);
  // A tank-frame point of the truth in input coordinates (the demo's offset is zero).
  const input = ([x, y, z]) => [0, 1, 2].map((k) => truth.origin[k] + truth.x_axis[k] * x + truth.y_axis[k] * y + (k === 2 ? z : 0));
  const rows = await deformationRows(page);
  assert.equal(rows.length, report.deformations.length);
  const dist = (a, b) => Math.hypot(...a.map((v, k) => v - b[k]));
  const found = truth.scan.dents.map((dent) => {
    const at = input(dent.centre_m);
    const candidates = report.deformations.map((d, i) => ({ d, i })).filter(({ d }) => d.surface === dent.class);
    assert.ok(candidates.length, `no deformation on the ${dent.class}`);
    const best = candidates.reduce((a, b) => (dist(a.d.centre, at) <= dist(b.d.centre, at) ? a : b));
    assert.ok(dist(best.d.centre, at) <= 0.3, `${dent.class}: ${dist(best.d.centre, at).toFixed(2)} m off`);
    assert.ok(Math.abs(best.d.depth_m - dent.depth_m) <= 0.015, `${dent.class}: ${best.d.depth_m} vs ${dent.depth_m}`);
    // The row says where, how deep, and that it is beyond the 7–8 mm default limit.
    const [, where, , depth, plusMinus, , limit] = rows[best.i];
    assert.equal(where, best.d.location);
    assert.equal(depth, `${best.d.depth_m >= 0 ? '+' : '−'}${Math.abs(best.d.depth_m * 1000).toFixed(0)}`);
    // Its 95 % ± as the report states it, and the dent's true depth within it.
    assert.ok(best.d.depth_uncertainty_m > 0 && best.d.depth_uncertainty_m < Math.abs(dent.depth_m) / 2, JSON.stringify(best.d));
    assert.equal(plusMinus, (best.d.depth_uncertainty_m * 1000).toFixed(0));
    assert.ok(Math.abs(best.d.depth_m - dent.depth_m) <= best.d.depth_uncertainty_m, `${dent.class}: ${best.d.depth_m} ± ${best.d.depth_uncertainty_m} vs ${dent.depth_m}`);
    assert.match(limit, /^[78] exceeded$/);
    return { dent, ...best };
  });
  // Grouped by the member each is on, a header naming it and counting them.
  const names = Object.fromEntries(report.members.map((m) => [m.id, m.name]));
  const members = [...new Set(report.deformations.map((d) => d.member))];
  assert.deepEqual(await groupHeaders(page, 'deformation-table'), members.map((id) => {
    const on = report.deformations.filter((d) => d.member === id);
    const out = on.filter((d) => d.exceeds_limit).length;
    return `${names[id]}: ${on.length} deformation${on.length > 1 ? 's' : ''}${out ? `, ${out} beyond the limit` : ''}`;
  }));
  const inner = found.find((f) => f.dent.class === 'inner_side');
  assert.match(inner.d.location, /^inner side, bay between webframes \d and \d, between L\d+ and L\d+, between stringer decks \d and \d, \d+\.\d\d m above stringer deck \d$/);

  // A limit the inner side's dent is within: graded within it, listed after those beyond.
  await page.click('.limits summary');
  await page.fill('#limit-inner_side_m', '100');
  const regraded = await page.evaluate(() => window.tankseg.result.report.deformations.map((d) => [d.surface, d.exceeds_limit, d.limit_m]));
  assert.deepEqual(regraded.at(-1), ['inner_side', false, 0.1]);
  assert.match(await page.textContent('#deformation-count'), /\(3, 2 beyond the limit\)/);
  assert.equal((await deformationRows(page)).at(-1)[6], '100');
  // A limit within the dent's depth ± (its depth less a millimetre): neither beyond nor within
  // at 95 %, said so.
  const innerMm = Math.abs(inner.d.depth_m * 1000) - 1;
  await page.fill('#limit-inner_side_m', String(innerMm));
  assert.match(await page.textContent('#deformation-count'), /\(3, 2 beyond the limit, 1 cannot be verified\)/);
  const unverified = (await deformationRows(page)).find((r) => r[1] === inner.d.location);
  assert.equal(unverified[6], `${innerMm.toFixed(0)} cannot be verified`);
  await page.fill('#limit-inner_side_m', '100');
  // Not a number: said so, and graded against the default.
  await page.fill('#limit-inner_side_m', 'abc');
  assert.match(await page.textContent('#limit-error'), /Inner side \(longitudinal bulkhead\): not a positive number of mm, 8 mm is used/);
  assert.equal(await page.getAttribute('#limit-inner_side_m', 'class'), 'invalid');
  assert.match(await page.textContent('#deformation-count'), /\(3, 3 beyond the limit\)/);
  await page.fill('#limit-inner_side_m', '8');
  assert.equal(await page.textContent('#limit-error'), '');
  assert.match(await page.textContent('#deformation-count'), /\(3, 3 beyond the limit\)/);

  // Clicking the inner side's dent flies the camera to it, square to the plate, and rings it.
  const marker = '#ff28dc';
  await settle(page);
  assert.equal((await colourCounts(page, [marker]))[0], 0, 'no mark before a click');
  const index = (await page.evaluate(() => window.tankseg.result.report.deformations.findIndex((d) => d.surface === 'inner_side')));
  await page.click(deformationRow(index));
  const camera = await page.evaluate(() => window.tankseg.camera());
  const centre = inner.d.centre;
  assert.ok(dist(camera.slice(3, 6), centre) < 0.01, `camera target ${camera.slice(3, 6)} vs ${centre}`);
  const eye = dist(camera.slice(0, 3), centre);
  assert.ok(eye >= 2.9 && eye <= 8.1, `camera ${eye.toFixed(2)} m from the dent`);
  assert.equal(await page.getAttribute(deformationRow(index), 'aria-selected'), 'true');
  await settle(page);
  assert.ok((await colourCounts(page, [marker]))[0] > 100, 'the dent is ringed');

  // Deviation colours: the dent (60 mm away from the tank) is full blue at a 30 mm scale, white
  // near zero around it, points off the plates grey; the legend says so in mm.
  assert.equal(await page.isVisible('#deviation-legend'), false);
  await page.selectOption('#colour-by', 'deviation');
  await page.fill('#deviation-scale', '30');
  await settle(page);
  assert.equal(await page.isVisible('#deviation-legend'), true);
  assert.equal(await page.textContent('#deviation-lo'), '−30 mm');
  const [blue, red, grey, segment] = await colourCounts(page, ['#215bd9', '#d61f1f', '#6b6b6b', await legendColour(page, 'Inner side')]);
  assert.ok(blue > 200, `full blue pixels: ${blue}`);
  assert.ok(grey > 50, `grey off-plate points: ${grey}`);
  assert.equal(segment, 0, 'no segment colours in the Deviation view');
  // Inside the ring (the middle of the view) the dent: blue, hardly any red.
  const [ringBlue, ringRed] = await colourCounts(page, ['#215bd9', '#d61f1f'], { centre: 0.25 });
  assert.ok(ringBlue > 4 * ringRed + 20, `in the ring: blue ${ringBlue} vs red ${ringRed}`);
  // The README's picture of it, with points big enough to see the dent.
  const pointSize = (v) => page.evaluate((v) => {
    const s = document.getElementById('point-size');
    s.value = v;
    s.dispatchEvent(new Event('input'));
  }, v);
  await pointSize('4');
  await settle(page);
  mkdirSync(ARTIFACTS, { recursive: true });
  await page.screenshot({ path: join(ARTIFACTS, 'app-deviation.png') });
  await pointSize('2');
  await page.selectOption('#colour-by', 'segment');
  await page.click('[data-view="reset"]');

  // The findings CSV: every deformation, hole and warning, numbers as the report's.
  const download = page.waitForEvent('download');
  await page.click('#save-findings', { force: true });
  const csv = readFileSync(await (await download).path(), 'utf8').trim().split('\n').map((line) => JSON.parse(`[${line}]`));
  assert.equal(csv[0][0], 'kind');
  const deformations = csv.filter((r) => r[0] === 'deformation');
  assert.equal(deformations.length, report.deformations.length);
  const shown = await page.evaluate(() => window.tankseg.result.report.deformations);
  deformations.forEach((r, i) => {
    assert.equal(r[1], shown[i].surface);
    assert.equal(Number(r[4]), Number((shown[i].depth_m * 1000).toFixed(1)));
    assert.equal(r[8], String(shown[i].exceeds_limit));
    assert.equal(Number(r[10]), Number((shown[i].depth_uncertainty_m * 1000).toFixed(1)));
    assert.equal(r[12], String(shown[i].verifiable));
    assert.equal(r[13], shown[i].member);
    assert.equal(r[13], shown[i].instance ? `${shown[i].surface}:${shown[i].instance}` : shown[i].surface);
    // From the structure, as the report gives it, in the CSV and the table.
    const datum = [shown[i].x_from_aft_m, shown[i].y_from_inner_m, shown[i].z_from_bottom_m];
    assert.ok(datum.every((v) => typeof v === 'number'), `deformation ${i + 1}: ${datum}`);
    assert.deepEqual(r.slice(21, 24).map(Number), datum.map((v) => Number(v.toFixed(3))));
    assert.deepEqual(r.slice(24), ['', ''], 'no status nor note until the inspector gives one');
  });
  const tableDatum = (await deformationRows(page)).map((row) => row[2]);
  assert.deepEqual(tableDatum, shown.map((d) => [d.x_from_aft_m, d.y_from_inner_m, d.z_from_bottom_m].map((v) => v.toFixed(2)).join(' · ')));
  const holes = Object.values(report.coverage).reduce((n, c) => n + c.holes.length, 0);
  assert.equal(csv.filter((r) => r[0] === 'hole').length, holes);
  assert.equal(csv.filter((r) => r[0] === 'coverage').length, Object.keys(report.coverage).length);
});

test('the canvas draws the cloud in segment colours, and hiding a class removes its colour', async () => {
  const { page } = app;
  await settle(page);
  const names = ['Webframe', 'Stringer deck', 'Bottom', 'Hopper plate', 'Fore bulkhead', 'Inner side'];
  const colours = await Promise.all(names.map((n) => legendColour(page, n)));
  const before = await colourCounts(page, colours);
  const present = names.filter((_, i) => before[i] > 200);
  assert.ok(present.length >= 4, `segment colours drawn: ${JSON.stringify(Object.fromEntries(names.map((n, i) => [n, before[i]])))}`);
  assert.ok(before[0] > 200, 'webframes are drawn');

  await page.click('#legend button[data-slot="8"]', { force: true });
  await settle(page);
  const hidden = await colourCounts(page, colours);
  assert.equal(hidden[0], 0, 'no webframe colour once webframes are hidden');
  assert.ok(hidden[1] > 0.5 * before[1], 'stringer decks still drawn');
  assert.equal(await page.getAttribute('#legend button[data-slot="8"]', 'aria-pressed'), 'false');

  await page.click('#legend button[data-slot="8"]', { force: true });
  await settle(page);
  const shown = await colourCounts(page, [colours[0]]);
  assert.ok(shown[0] > 0.5 * before[0], 'webframes drawn again');
});

test('Help says what to do, the keys and the version the report gives', async () => {
  const { page } = app;
  await page.click('#help-open');
  assert.equal(await page.isVisible('#help'), true);
  const version = await page.evaluate(() => window.tankseg.result.report.tankseg_version);
  assert.equal(await page.textContent('#help-version'), version);
  const keys = await page.$$eval('#help .keys th', (ths) => ths.map((th) => th.textContent));
  assert.ok(['Drag', 'Wheel, + / −', 'Arrow keys'].every((k) => keys.includes(k)), keys.join(', '));
  assert.match(await page.textContent('#help'), /Drop a scan/);
  await page.click('#help button[value="close"]');
  assert.equal(await page.isVisible('#help'), false);
});

test('the Height colours show their scale: from the bottom to the deck, in metres above the bottom', async () => {
  const { page } = app;
  const { truth } = await page.evaluate(() => ({ truth: window.tankseg.result.truth }));
  assert.equal(await page.isVisible('#height-legend'), false);
  await page.selectOption('#colour-by', 'height');
  assert.equal(await page.isVisible('#height-legend'), true);
  const [lo, hi] = [await page.textContent('#height-lo'), await page.textContent('#height-hi')].map(parseFloat);
  // The cloud's lowest and highest points: the bottom and the deck, to their noise and strays.
  assert.ok(Math.abs(lo) < 0.5 && Math.abs(hi - truth.layout.height_m) < 0.5, `${lo} to ${hi} m, height ${truth.layout.height_m} m`);
  assert.equal(await page.textContent('#height-note'), 'height above the bottom (tank top)');
  await page.selectOption('#colour-by', 'segment');
  assert.equal(await page.isVisible('#height-legend'), false);
});

test('Copy as CSV gives the tables, every cell quoted', async () => {
  const { page } = app;
  await context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: new URL(server.url).origin });
  await page.click('#copy-csv', { force: true });
  await page.waitForFunction(() => document.getElementById('notice').textContent.includes('copied as CSV'), null, { polling: 100 });
  const text = await page.evaluate(() => navigator.clipboard.readText());
  const rows = text.trim().split('\n').map((line) => JSON.parse(`[${line}]`));
  assert.deepEqual(rows[0], ['kind', 'index', 'position_m', 'from_datum_m', 'spacing_m', 'cad_m', 'deviation_m', 'inliers', 'confidence', 'doubts']);
  const table = await tableRows(page, 'webframe-table');
  const webframes = rows.filter((r) => r[0] === 'webframe');
  assert.equal(webframes.length, table.length);
  webframes.forEach((r, i) => {
    assert.equal(Number(r[3]).toFixed(3), table[i][1], `webframe ${i + 1} from the aft bulkhead`);
    if (i) assert.equal(Number(r[4]).toFixed(3), table[i][2].split(' ')[1], `Δx${i}`);
  });
  assert.equal(rows.filter((r) => r[0] === 'stringer_deck').length, 4);
  assert.equal(rows.filter((r) => r[0] === 'hull').length, 7);
});

test('dimensions seen end-on are hidden: the Top view hides Δz, the End view Δx', async () => {
  const { page } = app;
  const shown = () => page.$$eval('#labels .dim', (ds) => ds.filter((d) => !d.hidden).map((d) => d.textContent.slice(0, 2)));
  const count = (labels, kind) => labels.filter((k) => k === kind).length;
  for (const [view, hidden, kept] of [['top', 'Δz', 'Δx'], ['end', 'Δx', 'Δz']]) {
    await page.click(`[data-view="${view}"]`, { force: true });
    await settle(page);
    const labels = await shown();
    assert.equal(count(labels, hidden), 0, `${view}: ${labels}`);
    assert.ok(count(labels, kept) >= 3, `${view}: ${labels}`);
  }
  await page.click('[data-view="reset"]', { force: true });
  await settle(page);
  const labels = await shown();
  assert.ok(count(labels, 'Δx') >= 3 && count(labels, 'Δz') >= 2, `reset: ${labels}`);
});

test('drawing values flag deviations in the tables and the view; report.json, cutaway and outlines do what they say', async () => {
  const { page } = app;
  // A drawing value 5 cm off: every Δx deviates by +0.050, red in the table and in the view.
  await page.fill('#cad-webframe', '4.80');
  const cells = await page.$$eval('#webframe-table tbody tr td:nth-child(4)', (tds) => tds.slice(1).map((td) => [td.textContent, td.className]));
  assert.ok(cells.every(([t, cls]) => /^\+0\.0[45]\d$/.test(t) && cls === 'out'), JSON.stringify(cells));
  assert.equal(await page.$$eval('#labels .dim.webframe.out', (ds) => ds.length), 4);
  await page.fill('#cad-tolerance', '0.1');
  assert.equal(await page.$$eval('#labels .dim.webframe.out', (ds) => ds.length), 0, 'within a 0.1 m tolerance');
  await page.fill('#cad-tolerance', '0.01');
  // Read as people write them, and said as read: a decimal comma, millimetres without a unit.
  const read = () => page.$$eval('#cad-read li', (lis) => lis.map((li) => [li.textContent, li.className]));
  const outLabels = () => page.$$eval('#labels .dim.webframe.out', (ds) => ds.length);
  for (const [typed, said] of [['4,80', '4.800 m'], ['4800', '4.800 m (read as millimetres)'], ['4800 mm', '4.800 m']]) {
    await page.fill('#cad-webframe', typed);
    assert.ok((await read()).some(([t, cls]) => t === `Webframe spacing: ${said}` && cls === ''), `${typed}: ${JSON.stringify(await read())}`);
    assert.equal(await outLabels(), 4, typed);
  }
  // What cannot be meant is refused, said, and compares nothing; a 5 m tolerance too (5 alone
  // is 5 mm).
  await page.fill('#cad-webframe', '48.5');
  assert.equal(await page.getAttribute('#cad-webframe', 'class'), 'invalid');
  assert.ok((await read()).some(([t, cls]) => /^Webframe spacing: 48\.5 is no webframe spacing in metres/.test(t) && cls === 'bad'), JSON.stringify(await read()));
  assert.equal(await outLabels(), 0);
  await page.fill('#cad-webframe', '4.80');
  await page.fill('#cad-tolerance', '5');
  assert.ok((await read()).some(([t]) => t === 'Tolerance: 0.005 m (read as millimetres)'));
  await page.fill('#cad-tolerance', '5 m');
  assert.ok((await read()).some(([t, cls]) => /^Tolerance: a tolerance of 5\.000 m is not one/.test(t) && cls === 'bad'));
  await page.fill('#cad-tolerance', '0.01');
  // A list one short: the webframe the drawing does not have is named by its place, and nothing
  // is compared. A webframe missing from the middle of the scan is the drawing's own, placed
  // (the unit test has it).
  const { webframes } = await page.evaluate(() => window.tankseg.result.report);
  await page.fill('#cad-webframe', '4.85, 4.85, 4.85');
  const note = (await read()).find(([t]) => t.startsWith('The drawing gives'));
  // Its spacings uniform, either end's webframe may be the one: both are said.
  const [text, cls] = note;
  assert.equal(cls, 'bad');
  assert.match(text, /^The drawing gives 3 webframe spacings, the scan 4: .+, or .+\. They are not compared until the counts agree\.$/);
  for (const k of [0, 4]) assert.ok(text.includes(`webframe ${k + 1} (${webframes[k].x_from_aft_m.toFixed(2)} m from the aft bulkhead) is not on the drawing`), text);
  assert.equal(await outLabels(), 0);
  await page.fill('#cad-webframe', '4.80');
  // The report.json download is the report the page shows.
  const download = page.waitForEvent('download');
  await page.click('#save-report', { force: true });
  const saved = JSON.parse(readFileSync(await (await download).path(), 'utf8'));
  assert.deepEqual(saved, await page.evaluate(() => JSON.parse(JSON.stringify(window.tankseg.result.report))));
  // From the oblique view the camera is above the deck: the cutaway hides it, and shows it when off.
  const deck = await legendColour(page, 'Deck');
  await settle(page);
  const [withCutaway] = await colourCounts(page, [deck]);
  await page.uncheck('#cutaway');
  await settle(page);
  const [without] = await colourCounts(page, [deck]);
  assert.ok(without > 2 * withCutaway + 1000, `deck pixels: ${withCutaway} with the cutaway, ${without} without`);
  await page.check('#cutaway');
  // Plane outlines draw each plate's rectangle in its colour, the cut-away deck's too; a hidden
  // class's outlines go with its points (the walls' top edges, drawn on the deck's, are hidden
  // here so that the deck's can be counted).
  const walls = ['Outer side shell', 'Inner side', 'Fore bulkhead', 'Aft bulkhead'];
  const wallColours = await Promise.all(walls.map((n) => legendColour(page, n)));
  const legendButton = (name) => page.locator('#legend button', { hasText: name });
  for (const name of walls) await legendButton(name).click({ force: true });
  await page.check('#outlines');
  await settle(page);
  const [outlined, ...wallPixels] = await colourCounts(page, [deck, ...wallColours]);
  assert.ok(outlined > withCutaway + 100, `deck pixels: ${withCutaway} without outlines, ${outlined} with`);
  assert.deepEqual(wallPixels, walls.map(() => 0), 'hidden walls: neither points nor outlines');
  for (const name of walls) await legendButton(name).click({ force: true });
  await page.uncheck('#outlines');
  await settle(page);
});

test('the drawing\'s frame numbering names the webframes and places the findings in frames; one that is none is said', async () => {
  const { page } = app;
  await page.fill('#cad-frames', '62, 0.97');
  const rows = await tableRows(page, 'webframe-table');
  assert.deepEqual(rows.map((r) => r[0]), ['1 · Fr. 62', '2 · Fr. 67', '3 · Fr. 72', '4 · Fr. 77', '5 · Fr. 82']);
  const report = await page.evaluate(() => window.tankseg.result.report);
  assert.deepEqual(report.frame_numbering, { first_frame: 62, frame_spacing_m: 0.97, frames_per_webframe: 5 });
  const where = (await deformationRows(page)).map((r) => r[1]);
  assert.equal(where.length, report.deformations.length);
  report.deformations.forEach((d, i) => {
    assert.match(d.frame_number, /^Fr\. \d+( \+ \d\.\d\d m)?$/);
    assert.equal(where[i], `${d.location} (${d.frame_number})`);
  });
  await page.fill('#cad-frames', '62');
  assert.match(await page.textContent('#frames-error'), /give the first webframe's frame number and the frame spacing in metres/);
  assert.equal((await tableRows(page, 'webframe-table'))[0][0], '1');
  await page.fill('#cad-frames', '');
  assert.equal(await page.isHidden('#frames-error'), true);
  assert.equal(await page.evaluate(() => window.tankseg.result.report.frame_numbering), null);
});

test('the members panel lists every member, answers the close-up survey, finds a longitudinal or a frame, flies to it and exports the CSV', async () => {
  const { page, errors } = app;
  const report = await page.evaluate(() => window.tankseg.result.report);
  assert.equal(report.members.length, 7 + report.webframes.length + report.stringer_decks.length + report.stiffeners.length);
  // The close-up survey as report.json has it.
  const survey = await tableRows(page, 'closeup-table');
  assert.deepEqual(survey.map((r) => r.slice(0, 3)), report.close_up_survey.kinds.map((k) => [k.name, `${k.seen} of ${k.of}`, k.covers]));
  assert.deepEqual(survey.map((r) => r[0]), ['Web frame rings', 'Deck transverses', 'Bottom transverses', 'Transverse bulkheads']);
  assert.ok(report.close_up_survey.kinds[0].of === 5, 'five rings');
  assert.match(await page.textContent('#member-count'), new RegExp(`^\\(${report.members.length}\\)$`));
  // A longitudinal by its number: one row per plate that has a stiffener 12.
  await page.fill('#member-search', 'L12');
  const l12 = await tableRows(page, 'member-table');
  const withL12 = report.members.filter((m) => / L12$/.test(m.name));
  assert.ok(withL12.length >= 3, `${withL12.length} plates with an L12`);
  assert.deepEqual(l12.map((r) => r[0]), withL12.map((m) => m.name));
  // A webframe by its frame, once the drawing's numbering is given.
  await page.fill('#cad-frames', '62, 0.97');
  await page.fill('#member-search', 'Fr. 72');
  const fr72 = await tableRows(page, 'member-table');
  assert.deepEqual(fr72.map((r) => [r[0], r[2]]), [['webframe 3', 'Fr. 72']]);
  for (const typed of ['Fr.72', 'fr72']) {
    await page.fill('#member-search', typed);
    assert.deepEqual(await tableRows(page, 'member-table'), fr72, typed);
  }
  const ring = (await page.evaluate(() => window.tankseg.result.report)).members.find((m) => m.id === 'webframe:3');
  assert.equal(fr72[0][3], `${(ring.seen_fraction * 100).toFixed(0)} %`);
  // A click shows the ring alone (no other class's colour drawn), says so, and details it.
  const colours = await Promise.all(['Webframe', 'Bottom', 'Inner side', 'Stringer deck'].map((n) => legendColour(page, n)));
  await page.click('#member-table tbody tr');
  assert.equal(await page.getAttribute('#member-table tbody tr', 'aria-selected'), 'true');
  assert.equal(await page.evaluate(() => window.tankseg.isolated), 'webframe:3');
  assert.equal(await page.textContent('#isolated-name'), 'Showing webframe 3 alone.');
  await settle(page);
  const alone = await colourCounts(page, colours);
  assert.ok(alone[0] > 200, `the ring is drawn: ${alone}`);
  assert.deepEqual(alone.slice(1), [0, 0, 0], 'nothing else is');
  const dimensionsShown = () => page.$$eval('#labels .dim', (ds) => ds.filter((d) => !d.hidden && Number(d.style.opacity) > 0).map((d) => d.textContent.slice(0, 2)));
  assert.ok((await dimensionsShown()).every((d) => d === 'Δx'), 'only its own dimensions: the webframes’ Δx');
  await page.screenshot({ path: join(ARTIFACTS, 'app-member-alone.png') });
  const detail = await page.$$eval('#member-detail li', (lis) => lis.map((li) => li.textContent));
  assert.equal(await page.textContent('#member-detail h3'), 'webframe 3 (webframe:3)');
  assert.ok(detail.includes(`From the datum (aft · inner · bottom): ${ring.x_from_aft_m.toFixed(2)} · — · — m; Fr. 72`), detail.join('\n'));
  for (const p of ring.parts) {
    assert.ok(detail.some((l) => l.startsWith('Along the ') && l.endsWith(`: ${p.length_m.toFixed(1)} m, ${(p.seen_fraction * 100).toFixed(0)} % seen`)), `${p.along}: ${detail.join('\n')}`);
  }
  assert.equal(detail.filter((l) => l.startsWith('Along the ')).length, ring.parts.length);
  // A finding on another member shows everything again; so does Show all.
  await page.click(deformationRow(report.deformations.findIndex((d) => d.member !== 'webframe:3')));
  assert.equal(await page.evaluate(() => window.tankseg.isolated), null);
  assert.equal(await page.isVisible('#isolated'), false);
  assert.equal(await page.isVisible('#member-detail'), false, 'the detail went with it');
  await page.click('#member-table tbody tr');
  await page.click('#show-all');
  assert.equal(await page.evaluate(() => window.tankseg.isolated), null);
  await settle(page);
  const all = await colourCounts(page, colours);
  assert.ok(all.slice(1).some((n) => n > 200), `the rest drawn again: ${all}`);
  // The CSV has every member, with its place from the datum.
  const download = page.waitForEvent('download');
  await page.click('#save-members');
  const csv = readFileSync(await (await download).path(), 'utf8').trim().split('\n').map((line) => JSON.parse(`[${line}]`));
  assert.equal(csv.length, report.members.length + 1);
  const head = csv[0];
  const row = csv.find((r) => r[0] === 'webframe:3');
  assert.equal(row[head.indexOf('frame_number')], 'Fr. 72');
  assert.equal(Number(row[head.indexOf('x_from_aft_m')]), ring.x_from_aft_m);
  await page.fill('#member-search', '');
  await page.fill('#cad-frames', '');
  // The stiffeners per plate, checked against the drawing's spacing (the demo's: its truth).
  assert.equal(await page.inputValue('#cad-stiffener'), '0.80');
  const plates = await tableRows(page, 'stiffener-table');
  const on = (name) => report.stiffeners.filter((s) => plates.find((p) => p[0] === name) && s.plate === report.members.find((m) => m.name === name.toLowerCase())?.id);
  assert.equal(plates.reduce((n, p) => n + Number(p[1]), 0), report.stiffeners.length);
  for (const p of plates) {
    const mine = on(p[0]);
    assert.equal(Number(p[1]), mine.length, p[0]);
    assert.equal(p[2], `${mine[0].number}–${mine[mine.length - 1].number}`);
    assert.match(p[5], /^([+-]0\.0[0-2]\d|0\.000)( \(\d+ beyond\))?$/, `${p[0]}: ${p[5]}`);
  }
  // A drawing value 5 cm off: every plate beyond it.
  await page.fill('#cad-stiffener', '0.75');
  for (const p of await tableRows(page, 'stiffener-table')) {
    const worst = Number(p[5].split(' ')[0]);
    assert.ok(worst > 0.035 && worst < 0.07 && / \(\d+ beyond\)$/.test(p[5]), `${p[0]}: ${p[5]}`);
  }
  await page.fill('#cad-stiffener', '0.80');

  // The stiffener spacings in the view, on request: one label between each two stiffeners found
  // on a plate, naming them and giving the report's spacing; read near the plate, marked where
  // the drawing's spacing is not met.
  const spacings = report.stiffeners.filter((s, i) => s.spacing_to_next_m != null && report.stiffeners[i + 1]?.plate === s.plate);
  const stiffenerLabels = () => page.$$eval('#labels .dim.stiffener', (ds) => ds.map((d) => ({ text: d.textContent, shown: !d.hidden && Number(d.style.opacity) > 0, out: d.classList.contains('out') })));
  const labels = await stiffenerLabels();
  assert.equal(labels.length, spacings.length);
  const label = (a, b) => (a.id.startsWith('stiffener:') && /L\d+$/.test(report.members.find((m) => m.id === a.id).name)
    ? `L${a.number}–L${b.number}` : `${a.number}–${b.number}`);
  assert.deepEqual(labels.map((l) => l.text), spacings.map((s) => {
    const next = report.stiffeners[report.stiffeners.indexOf(s) + 1];
    return `${label(s, next)} ${s.spacing_to_next_m.toFixed(3)} m`;
  }));
  assert.ok(labels.every((l) => !l.shown), 'not drawn unless asked for');
  const cyan = '#78e6ff';
  // Flown to the inner side's dent, 3–8 m from the plate.
  await page.click(deformationRow(report.deformations.findIndex((d) => d.surface === 'inner_side')));
  await settle(page);
  assert.equal((await colourCounts(page, [cyan]))[0], 0);
  await page.check('#stiffener-spacings');
  await settle(page);
  assert.ok((await colourCounts(page, [cyan]))[0] > 50, 'the spacings are drawn');
  await page.screenshot({ path: join(ARTIFACTS, 'app-stiffener-spacings.png') });
  const near = (await stiffenerLabels()).filter((l) => l.shown);
  assert.ok(near.length >= 3 && near.length < labels.length / 2, `${near.length} of ${labels.length} labels read near the inner side`);
  // Marked where both stiffeners are placed reliably and the spacing per number is off the
  // drawing's by more than the tolerance.
  const outAt = (drawing) => spacings.map((s) => {
    const next = report.stiffeners[report.stiffeners.indexOf(s) + 1];
    const reliable = s.confidence.value >= 0.5 && next.confidence.value >= 0.5;
    return reliable && Math.abs(s.spacing_to_next_m / (next.number - s.number) - drawing) > 0.01;
  });
  assert.deepEqual((await stiffenerLabels()).map((l) => l.out), outAt(0.8));
  assert.ok(outAt(0.8).filter(Boolean).length < spacings.length / 10, 'the demo’s spacings are the drawing’s');
  await page.fill('#cad-stiffener', '0.75');
  assert.deepEqual((await stiffenerLabels()).map((l) => l.out), outAt(0.75));
  assert.ok(outAt(0.75).filter(Boolean).length > spacings.length / 2);
  await page.fill('#cad-stiffener', '0.80');
  await page.uncheck('#stiffener-spacings');
  assert.deepEqual(errors, []);
});

test('the survey says who, what and where first, the tank\'s main dimensions from its planes, and a summary that agrees with the tables', async () => {
  const { page, errors } = app;
  const { report, truth } = await page.evaluate(() => JSON.parse(JSON.stringify({ report: window.tankseg.result.report, truth: window.tankseg.result.truth })));
  // The drawing's webframe spacing as the truth has it (an earlier test left another).
  const drawn = await page.inputValue('#cad-webframe');
  await page.fill('#cad-webframe', truth.webframe_spacings[0].toFixed(2));
  const typed = { 'share-vessel': 'MT Example', 'share-imo': '9876543', 'share-tank': 'COT 3S', 'share-inspector': 'A. Inspector', 'share-class': 'DNV', 'share-scanner': 'Ouster OS0-128 on a drone' };
  await page.click('#share', { force: true });
  for (const [id, v] of Object.entries(typed)) await page.fill(`#${id}`, v);
  await page.click('#share-dialog button[value="cancel"]', { force: true });
  const header = async () => Object.fromEntries(await page.$$eval('#survey-header dt', (dts) => dts.map((dt) => [dt.textContent, dt.nextElementSibling.textContent])));
  const h = await header();
  assert.deepEqual([h.Vessel, h['IMO number'], h.Tank, h.Inspector, h['Class society'], h.Scanner], Object.values(typed));
  assert.equal(h.tankseg, report.tankseg_version);
  assert.match(h.Scan, new RegExp(`^demo tank: ${report.input.points_read.toLocaleString('en')} points, hull plates \\d+ % covered on average$`));
  // Length, breadth and height from the hull planes, as the truth built the tank.
  const [length, breadth, height] = h['Tank (length × breadth × height)'].split(' × ').map(parseFloat);
  const { width_m: B, height_m: H, end_bay_m: end, webframes, webframe_spacing_m: spacing } = truth.layout;
  // The layout's length where it gives none: its end bays and webframe spacings.
  const L = truth.layout.length_m ?? 2 * end + (webframes - 1) * spacing;
  assert.ok(Math.abs(length - L) < 0.05 && Math.abs(breadth - B) < 0.05 && Math.abs(height - H) < 0.05, `${[length, breadth, height]} vs ${[L, B, H]}`);
  // The ship and the inspector are remembered for the next survey.
  assert.equal(await page.evaluate(() => localStorage.getItem('tankseg.share-inspector')), 'A. Inspector');
  // The summary, as the tables and report.json have it.
  const summary = () => page.$$eval('#survey-summary li', (lis) => lis.map((li) => [li.textContent, li.className]));
  const lines = await summary();
  const plates = new Set(report.stiffeners.map((x) => x.plate)).size;
  const beyond = report.deformations.filter((d) => d.exceeds_limit).length;
  // The spacings as the tables grade them (their CAD dev. cells, red beyond the tolerance).
  const graded = async (id, name) => {
    const cells = await page.$$eval(`#${id} tbody tr td:nth-child(4)`, (tds) => tds.slice(1).map((td) => td.className));
    const out = cells.filter((c) => c === 'out').length;
    return [`${name} spacings: ${cells.length - out} of ${cells.length} within ±0.010 m of the drawing${out ? `, ${out} beyond` : ''}.`, out ? 'bad' : ''];
  };
  assert.deepEqual(lines.slice(0, 5), [
    ['Hull surfaces: 7 of 7 found.', ''],
    [`Members: ${report.webframes.length} webframes, ${report.stringer_decks.length} stringer decks, ${report.stiffeners.length} stiffeners on ${plates} plates.`, ''],
    await graded('webframe-table', 'Webframe'),
    await graded('stringer-table', 'Stringer deck'),
    [`Deformations: ${report.deformations.length}, ${beyond} beyond the permissible distortion.`, 'bad'],
  ]);
  assert.equal(lines[2][0], `Webframe spacings: ${report.webframe_spacings.length} of ${report.webframe_spacings.length} within ±0.010 m of the drawing.`);
  const closeUp = lines.find(([t]) => t.startsWith('Close-up survey'));
  assert.equal(closeUp[0], `Close-up survey, seen from 90 %: ${report.close_up_survey.kinds.map((k) => `${k.name.toLowerCase()} ${k.seen} of ${k.of} (${k.covers})`).join('; ')}.`);
  // A drawing value 5 cm off: the summary follows at once.
  await page.fill('#cad-webframe', '4.80');
  const n = report.webframe_spacings.length;
  assert.deepEqual((await summary())[2], [`Webframe spacings: 0 of ${n} within ±0.010 m of the drawing, ${n} beyond.`, 'bad']);
  await page.fill('#cad-webframe', drawn);
  assert.deepEqual(errors, []);
});

test('a thinly seen top deck is found and shown doubtful, as the CLI says; the demo tank has no doubtful member', async () => {
  const { page } = app;
  const doubtfulCells = (id) => page.$$eval(`#${id} tbody tr td:last-child`, (tds) => tds.map((td) => [td.textContent, td.className, td.title]));
  for (const id of ['hull-table', 'webframe-table', 'stringer-table']) {
    assert.ok((await doubtfulCells(id)).every(([t]) => !t.includes('doubtful')), `demo ${id}`);
  }
  const scan = join(dir, 'thin-top-deck.ply');
  cli('generate', '--side', 'starboard', '--points', '1000000', '--seed', '3', '--top-stringer-coverage', '0.02', '--out', scan);
  const reportPath = join(dir, 'thin-report.json');
  cli('segment', scan, '--side', 'starboard', '--report', reportPath);
  const native = JSON.parse(readFileSync(reportPath, 'utf8'));
  assert.ok(native.stringer_decks[0].confidence.value < 0.5, JSON.stringify(native.stringer_decks[0].confidence));
  await openScan(page, scan, 'starboard');
  await waitForIdle(page);
  await assertSpacings(page, 'stringer-table', native.stringer_spacings, 'Δz');
  const decks = await doubtfulCells('stringer-table');
  assert.equal(decks[0][0], `${native.stringer_decks[0].confidence.value.toFixed(2)} doubtful`);
  assert.equal(decks[0][1], 'out');
  assert.equal(decks[0][2], native.stringer_decks[0].confidence.doubts.join('; '));
  assert.ok(decks.slice(1).every(([t]) => !t.includes('doubtful')), JSON.stringify(decks));
  const doubts = await page.$$eval('#doubts li', (lis) => lis.map((li) => li.textContent));
  assert.ok(doubts[0].startsWith('Doubtful: stringer deck 1 (confidence '), JSON.stringify(doubts));
});

/// A port tank of another layout, generated once for the tests that open it, and the CLI's report
/// of it: each test that needs it asks, so that any of them runs alone.
let portTankMade;
function portTank() {
  if (!portTankMade) {
    const scan = join(dir, 'port-tank.ply');
    cli('generate', '--side', 'port', '--points', '600000', '--seed', '5', '--webframes', '4', '--webframe-spacing', '5.1',
      '--stringers', '18.5,13.0,7.5', '--out', scan);
    const reportPath = join(dir, 'port-report.json');
    cli('segment', scan, '--side', 'port', '--report', reportPath);
    portTankMade = { scan, native: JSON.parse(readFileSync(reportPath, 'utf8')) };
  }
  return portTankMade;
}

test('a PLY scan fed through the file input gives the same spacings as `tankseg segment`', async () => {
  const { page } = app;
  const { scan, native } = portTank();

  await openScan(page, scan, 'port');
  await waitForIdle(page);
  await assertSpacings(page, 'webframe-table', native.webframe_spacings, 'Δx');
  await assertSpacings(page, 'stringer-table', native.stringer_spacings, 'Δz');
  const shownX = (await tableRows(page, 'webframe-table')).map((r) => Number(r[1]));
  shownX.forEach((x, i) => assert.ok(Math.abs(x - native.webframes[i].x_from_aft_m) <= 0.002, `webframe ${i + 1} from aft: page ${x}, CLI ${native.webframes[i].x_from_aft_m}`));
  const shownZ = (await tableRows(page, 'stringer-table')).map((r) => Number(r[1]));
  assert.equal(shownZ.length, native.stringer_decks.length);
  shownZ.forEach((z, i) => assert.ok(Math.abs(z - native.stringer_decks[i].z_from_bottom_m) <= 0.002, `stringer deck ${i + 1} above the bottom: page ${z}, CLI ${native.stringer_decks[i].z_from_bottom_m}`));

  // The labels PLY the page writes is the contract's, and agrees with the CLI's point count.
  const download = page.waitForEvent('download');
  await page.click('#save-labels', { force: true });
  const file = await (await download).path();
  const head = readFileSync(file).subarray(0, 400).toString('latin1');
  assert.match(head, /element vertex (\d+)/);
  assert.equal(Number(head.match(/element vertex (\d+)/)[1]), native.input.points_read);
  assert.match(head, /property uchar label\nproperty ushort instance\nproperty float deviation\nend_header/);
  // The legend's counts are the file's, class by class.
  const bytes = readFileSync(file);
  const body = bytes.indexOf('end_header\n') + 'end_header\n'.length;
  const props = [...head.matchAll(/property (\w+) (\w+)/g)].map((m) => ({ type: m[1], name: m[2] }));
  const size = { float: 4, double: 8, uchar: 1, ushort: 2, int: 4, uint: 4 };
  const stride = props.reduce((n, p) => n + size[p.type], 0);
  const at = props.slice(0, props.findIndex((p) => p.name === 'label')).reduce((n, p) => n + size[p.type], 0);
  const inFile = new Map();
  for (let i = 0; i < native.input.points_read; i++) {
    const code = bytes[body + i * stride + at];
    inFile.set(code, (inFile.get(code) ?? 0) + 1);
  }
  const inLegend = await page.$$eval('#legend button .count', (es) => es.map((e) => Number(e.textContent.replace(/,/g, ''))));
  assert.deepEqual(inLegend.filter((n) => n > 0).sort((a, b) => a - b), [...inFile.values()].sort((a, b) => a - b));
  // The findings are the CLI's.
  const shown = await page.evaluate(() => window.tankseg.result.report);
  assert.equal(shown.deformations.length, native.deformations.length);
  shown.deformations.forEach((d, i) => {
    assert.equal(d.location, native.deformations[i].location);
    assert.ok(Math.abs(d.depth_m - native.deformations[i].depth_m) <= 0.001, `${d.location}: ${d.depth_m} vs ${native.deformations[i].depth_m}`);
  });
  for (const [k, c] of Object.entries(native.coverage)) {
    assert.ok(Math.abs(shown.coverage[k].covered_fraction - c.covered_fraction) <= 0.005, k);
    assert.equal(shown.coverage[k].holes.length, c.holes.length, `${k}: holes`);
  }
});

test('a Y-up scan in feet is read so, converted, said in the panel; Up and Units in the toolbar override what is found', async () => {
  const { page } = app;
  const { scan, native } = portTank();
  // The port tank as an exporter writes it: Y up (x, z, −y), in feet.
  const xyz = join(dir, 'port-tank.xyz');
  cli('convert', scan, xyz);
  const ft = 1 / 0.3048;
  const turned = readFileSync(xyz, 'utf8').trim().split('\n').map((line) => {
    const [x, y, z] = line.split(/\s+/).map(Number);
    return `${(x * ft).toFixed(4)} ${(z * ft).toFixed(4)} ${(-y * ft).toFixed(4)}`;
  });
  const feet = join(dir, 'port-tank-y-up-feet.xyz');
  writeFileSync(feet, turned.join('\n') + '\n');
  await openScan(page, feet, 'port');
  await waitForIdle(page);
  assert.match(await page.textContent('#reading-note'), /^Read with its \+y axis up, in feet, converted to metres\./);
  assert.match(await page.textContent('#warnings'), /the scan is in feet/);
  await assertSpacings(page, 'webframe-table', native.webframe_spacings, 'Δx');
  await assertSpacings(page, 'stringer-table', native.stringer_spacings, 'Δz');
  const shown = await page.evaluate(() => window.tankseg.result.report.input);
  assert.equal(shown.units, 'ft');
  assert.equal(shown.up, 'y');
  // Told, the page takes it so: nothing is found, so nothing is said of finding it.
  await page.selectOption('#up', 'y');
  await page.selectOption('#units', 'ft');
  await page.evaluate(() => { window.resultBefore = window.tankseg.result; });
  await page.click('#run', { force: true });
  await page.waitForFunction(() => window.tankseg.result && window.tankseg.result !== window.resultBefore, null, { timeout: 180_000, polling: 100 });
  await waitForIdle(page);
  assert.match(await page.textContent('#reading-note'), /^Read with its \+y axis up, in feet, converted to metres\./);
  assert.doesNotMatch(await page.textContent('#warnings'), /the scan is in feet|not \+z up/);
  await assertSpacings(page, 'webframe-table', native.webframe_spacings, 'Δx');
  // A new scan is read from itself again.
  await openScan(page, scan, 'port');
  await waitForIdle(page);
  assert.equal(await page.inputValue('#up'), 'auto');
  assert.equal(await page.inputValue('#units'), 'auto');
  assert.match(await page.textContent('#reading-note'), /^Read with its \+z axis up, in metres\./);
});

test('above the point budget (?segment-points) the page segments an even sample and labels every point, as the CLI does; above the GPU budget (?gpu-points) the view draws its level of detail', async () => {
  // A sample dense enough that the bottom's 50 mm dent clears its level of detection (at 300 000
  // points only the webframe's does).
  const budget = 400_000;
  const gpu = 150_000;
  // The demo is generated for the side last chosen (an earlier test chose port): this test flies
  // to a dent the starboard demo's 400 000-point sample finds.
  await app.page.evaluate(() => localStorage.setItem('tankseg.side', 'starboard'));
  const { page, errors } = await openApp(context, `${server.url}?segment-points=${budget}&gpu-points=${gpu}`);
  try {
    const demo = await page.evaluate(() => window.tankseg.demo);
    const shown = await page.evaluate(() => {
      const r = window.tankseg.result;
      return { input: r.report.input, labelled: r.counts.reduce((a, b) => a + b, 0) };
    });
    assert.equal(shown.input.sampled, true);
    assert.equal(shown.input.points_read, demo.points);
    assert.ok(Math.abs(shown.input.points_segmented - budget) <= budget * 0.01, `${shown.input.points_segmented} segmented`);
    assert.equal(shown.labelled, demo.points, 'every point has a label');
    assert.ok(shown.input.points_used > 0.9 * demo.points, `${shown.input.points_used} points used`);
    assert.match(await page.textContent('#source'), new RegExp(`an even sample of ${budget.toLocaleString('en').slice(0, 3)}.* segmented, every point labelled`));

    // The CLI on the same tank with the same budget: the same sample, the same structures.
    const scan = join(dir, 'demo-sampled.ply');
    const truthPath = join(dir, 'demo-sampled-truth.json');
    cli('generate', '--side', 'starboard', '--points', String(demo.points), '--seed', String(demo.seed), '--demo-dents',
      '--out', scan, '--truth', truthPath);
    const config = join(dir, 'sampled.json');
    writeFileSync(config, JSON.stringify({ sampling: { max_points: budget } }));
    const reportPath = join(dir, 'sampled-report.json');
    cli('segment', scan, '--side', 'starboard', '--config', config, '--report', reportPath);
    const native = JSON.parse(readFileSync(reportPath, 'utf8'));
    assert.equal(native.input.points_segmented, shown.input.points_segmented);
    const truth = JSON.parse(readFileSync(truthPath, 'utf8'));
    const webframes = await shownSpacings(page, 'webframe-table');
    assert.equal(webframes.length, truth.webframe_spacings.length);
    webframes.forEach((x, i) => {
      assert.ok(Math.abs(x - native.webframe_spacings[i]) <= 0.002, `Δx${i + 1}: page ${x}, CLI ${native.webframe_spacings[i]}`);
      assert.ok(Math.abs(x - truth.webframe_spacings[i]) <= 0.01, `Δx${i + 1}: page ${x}, truth ${truth.webframe_spacings[i]}`);
    });
    assert.equal((await shownSpacings(page, 'stringer-table')).length, truth.stringer_spacings.length);

    // The view holds at most the GPU budget, and says so.
    await settle(page);
    const atStart = await page.evaluate(() => window.tankseg.drawn());
    assert.equal(atStart.lod, true);
    assert.ok(atStart.points <= gpu && atStart.points > 0.95 * gpu, `${atStart.points} points drawn`);
    assert.match(await page.textContent('#drawn'), new RegExp(`^${atStart.points.toLocaleString('en-US').replace(/,/g, ' ')} of ${demo.points.toLocaleString('en-US').replace(/,/g, ' ')} points drawn`));
    // Flown to each dent found (a few metres from its member), at rest, a new selection: the
    // dented member itself as dense as the whole cloud draws it. The plates beyond it are drawn
    // sparser, and a webframe's dent is seen through the ring's opening, so around a webframe's
    // dent only the member is compared; the bottom's plate fills the middle of the view, so there
    // every pixel is.
    const background = await canvasPixel(page, 2, 2);
    const classes = await page.evaluate(() => import('./web/state.js').then((m) => m.state.classes));
    const dents = await page.evaluate(() => window.tankseg.result.report.deformations.map((d) => ({ surface: d.surface, location: d.location })));
    assert.ok(dents.some((d) => d.surface === 'bottom'), `the bottom's dent is found: ${JSON.stringify(dents)}`);
    // Pixels in the middle fifth of the view: of the dented member's colour, and, where its plate
    // fills the middle, of anything drawn (each count reads the whole canvas back).
    const middle = async (colour, fills) => ({
      member: (await colourCounts(page, [colour], { centre: 0.2 }))[0],
      any: fills ? await colourCounts(page, [background], { centre: 0.2, unlike: true }) : null,
    });
    for (const dent of dents) {
      const colour = classes.find((c) => c.key === dent.surface).colour;
      const fills = dent.surface === 'bottom';
      await page.evaluate((n) => window.tankseg.pointBudget(n), gpu);
      await page.click(`#deformation-table tbody tr:has-text("${dent.location}")`, { force: true });
      await settle(page);
      await settle(page);
      const near = await page.evaluate(() => window.tankseg.drawn());
      assert.ok(near.lod && near.points <= gpu, `${near.points} points drawn close up`);
      const lod = await middle(colour, fills);
      await page.evaluate((n) => window.tankseg.pointBudget(n), demo.points);
      await settle(page);
      const whole = await page.evaluate(() => window.tankseg.drawn());
      assert.deepEqual(whole, { points: demo.points, lod: false });
      assert.equal(await page.isHidden('#drawn'), true);
      const all = await middle(colour, fills);
      const at = `flown to ${dent.location}`;
      // Enough of the member's pixels for a 5 % shortfall to show (the inner side, seen past the
      // stringer decks' edges, fills less of the middle than the bottom or a webframe).
      assert.ok(all.member > 100, `${at}: the whole cloud draws the member on ${all.member} pixels in the middle`);
      assert.ok(lod.member >= 0.95 * all.member, `${at}: the level of detail draws the member on ${lod.member} pixels in the middle, the whole cloud on ${all.member}`);
      if (fills) {
        assert.ok(all.any > 1000, `${at}: the whole cloud covers ${all.any} pixels in the middle`);
        assert.ok(lod.any >= 0.95 * all.any, `${at}: the level of detail covers ${lod.any} pixels in the middle, the whole cloud ${all.any}`);
      }
    }
    assert.deepEqual(errors, []);
  } finally {
    await page.close();
  }
});

test('a user\'s scan starts with no drawing values: the demo\'s truth is not carried over', async () => {
  // A fresh page: the demo tank, then the user's scan.
  const { page } = await openApp(context, server.url);
  try {
    assert.notEqual(await page.inputValue('#cad-webframe'), '', 'the demo shows its truth');
    await openScan(page, portTank().scan, 'port');
    await waitForIdle(page);
    await userScanHasNoDrawingValues(page);
  } finally {
    await page.close();
  }
});

async function userScanHasNoDrawingValues(page) {
  assert.match(await page.textContent('#source'), /^port-tank\.ply:/);
  assert.equal(await page.inputValue('#cad-webframe'), '');
  assert.equal(await page.inputValue('#cad-stringers'), '');
  assert.equal(await page.textContent('#cad-note'), '');
  const deviations = (await tableRows(page, 'webframe-table')).map((r) => r[3]);
  assert.deepEqual(deviations, deviations.map(() => ''), 'no deviation without drawing values');
  // Typed values give deviations at once.
  await page.fill('#cad-webframe', '5.1');
  const typed = (await tableRows(page, 'webframe-table')).slice(1).map((r) => r[3]);
  // A deviation that rounds to nothing is 0.000, not "-0.000".
  assert.ok(typed.every((d) => /^([+-]\d\.\d{3}|0\.000)$/.test(d) && d !== '-0.000'), `deviations: ${typed}`);
}

test('LAZ and E57 scans open in the page with the PLY’s spacings; the labels LAZ download reads back', async () => {
  const { page } = app;
  const { scan, native } = portTank();
  for (const ext of ['laz', 'e57']) {
    const file = join(dir, `port-tank.${ext}`);
    cli('convert', scan, file);
    await openScan(page, file, 'port');
    await assertSpacings(page, 'webframe-table', native.webframe_spacings, `${ext} Δx`);
  }
  const download = page.waitForEvent('download');
  await page.click('#save-laz', { force: true });
  const laz = await (await download).path();
  const copy = join(dir, 'page-labels.laz');
  writeFileSync(copy, readFileSync(laz));
  // The CLI reads the page's LAZ back as a scan: every point is there.
  cli('convert', copy, join(dir, 'page-labels.xyz'));
  const lines = readFileSync(join(dir, 'page-labels.xyz'), 'utf8').trim().split('\n').length;
  assert.equal(lines, native.input.points_read);
  // And an independent reader (laspy) finds in it, point for point, the labels, instances,
  // colours and deviations of the page's labels PLY of the same result.
  const plyDownload = page.waitForEvent('download');
  await page.click('#save-labels', { force: true });
  const ply = join(dir, 'page-labels.ply');
  writeFileSync(ply, readFileSync(await (await plyDownload).path()));
  execFileSync('python3', [join(ROOT, 'tests', 'las_check.py'), ply, copy], { stdio: ['ignore', 'inherit', 'inherit'] });
});

test('the scan’s own intensity and RGB colour the view on request', async () => {
  const { page } = app;
  // The port tank as an ascii PLY with every point magenta and an intensity ramp.
  cli('convert', join(dir, 'port-tank.ply'), join(dir, 'port-tank.xyz'));
  const lines = readFileSync(join(dir, 'port-tank.xyz'), 'utf8').trim().split('\n');
  const header = `ply\nformat ascii 1.0\nelement vertex ${lines.length}\nproperty double x\nproperty double y\nproperty double z\n`
    + 'property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float intensity\nend_header\n';
  const body = lines.map((l, i) => `${l} 255 0 255 ${i % 1000}`).join('\n');
  const file = join(dir, 'coloured.ply');
  writeFileSync(file, header + body + '\n');
  await openScan(page, file, 'port');
  const magenta = async () => (await colourCounts(page, ['#ff00ff']))[0];
  await settle(page);
  assert.equal(await magenta(), 0, 'segment colours first');
  assert.ok((await colourCounts(page, [await legendColour(page, 'Webframe')]))[0] > 100, 'and they are drawn');
  await page.selectOption('#colour-by', 'rgb');
  await settle(page);
  assert.ok(await magenta() > 1000, 'the scan’s RGB drawn');
  await page.selectOption('#colour-by', 'intensity');
  await settle(page);
  assert.equal(await magenta(), 0);
  const greys = await page.evaluate(() => {
    const gl = document.getElementById('canvas');
    const c = document.createElement('canvas');
    [c.width, c.height] = [gl.width, gl.height];
    const ctx = c.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    const seen = new Set();
    for (let i = 0; i < px.length; i += 4) if (px[i] === px[i + 1] && px[i] === px[i + 2] && px[i] > 30) seen.add(px[i]);
    return seen.size;
  });
  assert.ok(greys > 50, `intensity drawn as a grey ramp (${greys} levels)`);
  await page.selectOption('#colour-by', 'segment');
});

test('every new scan asks which side’s tank it is, the last answer first; cancelled, nothing opens; the side is shown with the result', async () => {
  const { page } = app;
  const scan = join(dir, 'which-side.ply');
  cli('generate', '--side', 'port', '--points', '400000', '--seed', '12', '--out', scan);
  const before = await page.evaluate(() => [window.tankseg.result.name, document.getElementById('source').textContent]);
  await page.setInputFiles('#file-input', scan);
  await page.waitForSelector('#side-dialog[open]');
  assert.match(await page.textContent('#side-file'), /^which-side\.ply \(/);
  const last = await page.evaluate(() => localStorage.getItem('tankseg.side') ?? 'starboard');
  const order = await page.$$eval('#side-dialog .actions button', (bs) => bs.map((b) => b.id));
  assert.equal(order[0], `side-${last}`, 'the last answer first');
  assert.equal(await page.evaluate(() => document.activeElement.id), `side-${last}`, 'and focused: Enter takes it');
  await page.click('#side-cancel');
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'done', 'nothing runs');
  assert.deepEqual(await page.evaluate(() => [window.tankseg.result.name, document.getElementById('source').textContent]), before);
  // Answered: segmented as that side, and said so with the result.
  await page.setInputFiles('#file-input', scan);
  await answerSide(page, 'port');
  await page.waitForFunction(() => document.getElementById('source').textContent.startsWith('which-side.ply:'), null, { timeout: 180_000, polling: 100 });
  assert.equal(await page.evaluate(() => window.tankseg.result.report.input.side), 'port');
  assert.match(await page.textContent('#source'), / · port tank$/);
  assert.equal(await page.inputValue('#side'), 'port');
  // The next scan offers port first.
  await page.setInputFiles('#file-input', scan);
  await page.waitForSelector('#side-dialog[open]');
  assert.equal(await page.evaluate(() => document.activeElement.id), 'side-port');
  await page.keyboard.press('Escape');
  await page.waitForFunction(() => !document.getElementById('side-dialog').open);
});

test('a bad file shows the reader’s message and keeps the previous result', async () => {
  const { page } = app;
  const before = await tableRows(page, 'webframe-table');
  const bad = join(dir, 'broken.ply');
  writeFileSync(bad, 'ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n' + 'x'.repeat(1200));
  await page.setInputFiles('#file-input', bad);
  await answerSide(page, 'starboard');
  await page.waitForSelector('#error:not([hidden])', { timeout: 60_000 });
  await waitForIdle(page);
  const message = await page.textContent('#error-text');
  assert.match(message, /broken\.ply/);
  assert.match(message, /truncated/);
  assert.deepEqual(await tableRows(page, 'webframe-table'), before);
  assert.ok(await page.evaluate(() => window.tankseg.result.report.webframes.length) > 0);
  // The header names what is shown, not the file refused.
  const shown = await page.evaluate(() => window.tankseg.result.name);
  assert.ok((await page.textContent('#source')).startsWith(`${shown}: `), await page.textContent('#source'));
  // The side changed with a result shown: it is said that the result keeps its side until Run.
  const side = await page.evaluate(() => window.tankseg.result.report.input.side);
  const other = side === 'port' ? 'starboard' : 'port';
  await page.selectOption('#side', other);
  assert.equal(await page.textContent('#notice'), `The result shown was segmented as a ${side} tank. Run segments it again as a ${other} tank (fore and aft, and the two sides, change places).`);
  await page.selectOption('#side', side);
  assert.equal(await page.isVisible('#notice'), false);
});

test('a decompression bomb is refused in the page from its header, the previous result kept', async () => {
  const { page } = app;
  const before = await tableRows(page, 'webframe-table');
  const xyz = join(dir, 'same.xyz');
  writeFileSync(xyz, '1 2 3\n'.repeat(200_000));
  const bomb = join(dir, 'bomb.laz');
  cli('convert', xyz, bomb);
  await page.click('#error-close', { force: true });
  await page.setInputFiles('#file-input', bomb);
  await answerSide(page, 'starboard');
  await page.waitForSelector('#error:not([hidden])', { timeout: 60_000 });
  await waitForIdle(page);
  assert.match(await page.textContent('#error-text'), /bomb\.laz: the LAZ file's \d+ bytes announce \d+ bytes of points \(\d+× the file\), more than any point cloud compresses/);
  assert.deepEqual(await tableRows(page, 'webframe-table'), before);
});

test('Cancel stops a run at once and leaves the previous result; the next run works', async () => {
  const { page } = app;
  const before = await tableRows(page, 'webframe-table');
  // Big enough that the run is still going when Cancel is pressed.
  const scan = join(dir, 'cancel-me.ply');
  cli('generate', '--side', 'starboard', '--points', '3000000', '--seed', '9', '--out', scan);
  await page.setInputFiles('#file-input', scan);
  await answerSide(page, 'starboard');
  // Polled on a timer: animation frames may be throttled while the page is busy.
  await page.waitForFunction(() => document.getElementById('progress-stage').textContent === 'outliers + normals', null, { timeout: 120_000, polling: 50 });
  // "At once" is a bound on work, not on this machine's speed: after Cancel no later stage of the
  // run starts (the page records every stage it shows).
  await page.evaluate(() => {
    window.stagesAfterCancel = [];
    new MutationObserver(() => window.stagesAfterCancel.push(document.getElementById('progress-stage').textContent))
      .observe(document.getElementById('progress-stage'), { childList: true, characterData: true, subtree: true });
  });
  // force: the view redraws 1 M points per frame in software here, so the page never looks "stable".
  await page.click('#cancel', { force: true });
  await waitForIdle(page, { timeout: 120_000 });
  const later = await page.evaluate(() => window.stagesAfterCancel.filter((s) => s && s !== 'outliers + normals'));
  assert.deepEqual(later, [], 'stages shown after Cancel');
  assert.match(await page.textContent('#notice'), /Cancelled/);
  assert.deepEqual(await tableRows(page, 'webframe-table'), before);
  assert.doesNotMatch(await page.textContent('#source'), /^cancel-me\.ply:/);
  // The restarted worker runs the next job.
  await page.waitForFunction(() => window.tankseg.worker !== null, null, { polling: 100 });
  await page.click('#run', { force: true });
  await page.waitForFunction(() => document.getElementById('source').textContent.startsWith('cancel-me.ply:'), null, { timeout: 180_000, polling: 100 });
  assert.equal((await tableRows(page, 'webframe-table')).length, 5);
});

test('a scan opened while another runs (the demo\'s run on load first) stops that run: the page ends showing the last scan, under its name', async () => {
  const first = join(dir, 'first.ply');
  cli('generate', '--side', 'starboard', '--points', '2000000', '--seed', '12', '--out', first);
  const last = join(dir, 'last.ply');
  cli('generate', '--side', 'port', '--points', '400000', '--seed', '11', '--webframes', '4', '--webframe-spacing', '5.3', '--out', last);
  const reportPath = join(dir, 'last-report.json');
  cli('segment', last, '--side', 'port', '--report', reportPath);
  const native = JSON.parse(readFileSync(reportPath, 'utf8'));
  const page = await context.newPage();
  try {
    // Every text the source line shows, from the page's start.
    await page.addInitScript(() => {
      window.sourcesShown = [];
      document.addEventListener('DOMContentLoaded', () => {
        const source = document.getElementById('source');
        new MutationObserver(() => window.sourcesShown.push(source.textContent)).observe(source, { childList: true, characterData: true, subtree: true });
      });
    });
    await page.goto(server.url);
    const running = () => page.evaluate(() => document.body.dataset.state);
    await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 120_000, polling: 50 });
    assert.equal(await running(), 'running', 'the demo still runs');
    await page.setInputFiles('#file-input', first);
    await answerSide(page, 'starboard');
    await page.waitForFunction(() => document.getElementById('progress-stage').textContent === 'outliers + normals', null, { timeout: 120_000, polling: 50 });
    assert.equal(await running(), 'running', 'first.ply still runs');
    await page.setInputFiles('#file-input', last);
    await answerSide(page, 'port');
    await waitForIdle(page);
    assert.match(await page.textContent('#source'), /^last\.ply: 400,000 points/);
    await assertSpacings(page, 'webframe-table', native.webframe_spacings, 'Δx');
    await assertSpacings(page, 'stringer-table', native.stringer_spacings, 'Δz');
    assert.match(await page.textContent('#side-note'), /^Segmented as a port tank/);
    assert.equal(await page.isVisible('#error'), false, await page.textContent('#error-text'));
    // No other result was ever shown: not the demo's, not first.ply's, none without a name.
    const results = (await page.evaluate(() => window.sourcesShown)).filter((s) => s.includes(': '));
    assert.ok(results.length > 0 && results.every((s) => s.startsWith('last.ply: ')), JSON.stringify(results));
  } finally {
    await page.close();
  }
});

test('a panic in the worker is reported, the worker restarted, the result kept', async () => {
  const { page } = app;
  const before = await tableRows(page, 'webframe-table');
  await page.evaluate(() => window.tankseg.panic());
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error-text'), /internal error: .*test panic requested by the page.*restarted/s);
  assert.deepEqual(await tableRows(page, 'webframe-table'), before);
  await page.waitForFunction(() => window.tankseg.worker !== null && window.tankseg.worker.threads >= 2, null, { polling: 100 });
});

test('a panic in the page module (main thread) is reported with its message, and stays reported', async () => {
  const { page } = await openApp(context, server.url);
  try {
    // In an animation frame, as the render loop calls the page module.
    await page.evaluate(() => requestAnimationFrame(() => window.tankseg.pagePanic()));
    await page.waitForSelector('#error:not([hidden])');
    const reported = /internal error in the page: .*test panic requested by the page.*reload the page/s;
    assert.match(await page.textContent('#error-text'), reported);
    // A later failure (the module is not used again after an abort) does not hide it: once the
    // page's own error handler (registered first) has seen it.
    await page.evaluate(() => new Promise((resolve) => {
      window.addEventListener('error', () => setTimeout(resolve, 0), { once: true });
      setTimeout(() => { throw new Error('a later failure'); });
    }));
    assert.match(await page.textContent('#error-text'), reported);
  } finally {
    await page.close();
  }
});

test('running out of memory on a pool thread is reported, not left hanging', async () => {
  const { page } = app;
  const before = await tableRows(page, 'webframe-table');
  // An error an earlier test left is closed first, so that this one's is the one read.
  if (await page.isVisible('#error')) await page.click('#error-close', { force: true });
  await page.evaluate(() => window.tankseg.outOfMemory());
  // A generous bound: the failed allocation is the worker's first act, and a hang never ends.
  await page.waitForFunction(() => document.getElementById('error-text').textContent.includes('out of memory'), null, { timeout: 120_000, polling: 100 });
  assert.match(await page.textContent('#error-text'), /ran out of memory for this scan \(an allocation of 1611 MB failed\).*restarted/s);
  assert.deepEqual(await tableRows(page, 'webframe-table'), before);
  await page.waitForFunction(() => window.tankseg.worker !== null && window.tankseg.worker.threads >= 2, null, { polling: 100 });
});

test('without the isolation headers (and no service worker) the app runs on one thread and says why', async () => {
  const plain = await serve({ isolation: false });
  const noWorker = await browser({ serviceWorkers: 'block' });
  try {
    const { page, errors } = await openApp(noWorker, plain.url);
    assert.equal(await page.evaluate(() => crossOriginIsolated), false);
    assert.equal(await page.textContent('#threads'), '1 thread');
    assert.match(await page.textContent('#thread-note'), /one thread: the page is not cross-origin isolated/);
    assert.equal((await tableRows(page, 'webframe-table')).length, 5);
    assert.equal((await tableRows(page, 'stringer-table')).length, 4);
    // A LAZ of several blocks of chunks: on one thread the next block is read while the last
    // is taken, in turn.
    const ply = join(dir, 'one-thread.ply');
    const laz = join(dir, 'one-thread.laz');
    cli('generate', '--side', 'port', '--points', '300000', '--seed', '7', '--webframes', '4', '--out', ply);
    cli('convert', ply, laz);
    const reportPath = join(dir, 'one-thread-report.json');
    cli('segment', laz, '--side', 'port', '--report', reportPath);
    const native = JSON.parse(readFileSync(reportPath, 'utf8'));
    await openScan(page, laz, 'port');
    assert.match(await page.textContent('#source'), new RegExp(`^one-thread\\.laz: ${native.input.points_read.toLocaleString('en')} points`));
    await assertSpacings(page, 'webframe-table', native.webframe_spacings, 'Δx');
    assert.deepEqual(errors, []);
  } finally {
    await noWorker.close();
    plain.close();
  }
});
