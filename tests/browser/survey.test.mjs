// Survey against survey in a real Chromium: a tank scanned twice (another seed and pose, drift in
// the second; one dent deepened, two added), the second opened in the page and compared with the
// first's bundle (*Compare with a previous survey…*): the change table says what the CLI's
// change.json says, the view colours by the change, and a bundle of the result carries the
// previous survey's findings to the owner, who sees the same table read-only.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { appSession, openApp, openScan, tableRows, tempDir, cli, waitForIdle } from './harness.mjs';

const dir = tempDir();
let session;
let page;
const prevScan = join(dir, '2024.ply');
const curScan = join(dir, '2026.ply');
const prevBundle = join(dir, '2024.tankseg');
const changeJson = join(dir, 'change.json');

before(async () => {
  const kept = ['webframe:0,8,11,0.6,0.05', 'bottom:-3,2,0,1.0,-0.05'];
  const dents = (list) => list.flatMap((d) => ['--dent', d]);
  cli('generate', '--side', 'starboard', '--points', '1000000', '--seed', '1',
    ...dents([...kept, 'inner_side:2,9,7,0.8,-0.06']), '--out', prevScan);
  cli('generate', '--side', 'starboard', '--points', '1000000', '--seed', '2', '--drift', '0.1,0.3',
    ...dents([...kept, 'inner_side:2,9,7,0.8,-0.10', 'outer_side_shell:-6,-9,11,0.8,-0.06', 'fore_bulkhead:12.5,3,11,0.8,-0.06']),
    '--out', curScan);
  cli('share', prevScan, '--side', 'starboard', '--out', prevBundle, '--vessel', 'MT Sister', '--tank', 'COT 3S', '--date', '2024-05');
  cli('compare', prevBundle, curScan, '--side', 'starboard', '--out', changeJson);
  session = await appSession();
  ({ page } = session.app);
});
after(() => session?.close());

test('a scan compared with its previous survey in the page shows exactly the changes the CLI finds, coloured by the change', async () => {
  await openScan(page, curScan, 'starboard');
  await waitForIdle(page);
  assert.equal(await page.$eval('#change-summary', (p) => p.textContent), 'No previous survey compared.');
  await page.setInputFiles('#compare-file', prevBundle);
  await page.waitForFunction(() => !document.getElementById('change-table').hidden, null, { timeout: 120_000, polling: 100 });
  const cliChange = JSON.parse(readFileSync(changeJson, 'utf8'));
  const change = await page.evaluate(() => window.tankseg.previous.change);
  assert.equal(change.previous, 'MT Sister COT 3S 2024-05 (2024.tankseg)');
  // The same survey segmented in the page as by the CLI: the same statuses, the same numbers.
  const statuses = (c) => c.deformations.map((d) => [d.surface, d.status]).sort();
  assert.deepEqual(statuses(change), statuses(cliChange));
  assert.deepEqual(statuses(change), [
    ['bottom', 'unchanged'], ['fore_bulkhead', 'new'], ['inner_side', 'grown'], ['outer_side_shell', 'new'], ['webframe', 'unchanged'],
  ]);
  for (const d of change.deformations) {
    const c = cliChange.deformations.find((x) => x.surface === d.surface);
    assert.ok(Math.abs(d.change_m - c.change_m) < 0.002, `${d.surface}: ${d.change_m} vs ${c.change_m}`);
  }
  assert.equal(change.summary.spacings_changed, 0);
  // The table says it, what changed first.
  const rows = await tableRows(page, 'change-table');
  assert.deepEqual(rows.slice(0, 3).map((r) => r[0]), ['new', 'new', 'grown']);
  const grown = rows.find((r) => r[0] === 'grown');
  const g = change.deformations.find((d) => d.status === 'grown');
  assert.equal(grown[4], `−${Math.round(-g.change_m * 1000)} mm ± ${Math.round(g.change_uncertainty_m * 1000)} mm`);
  assert.ok(rows.filter((r) => r[1].startsWith('Webframe spacing')).every((r) => r[0] === 'unchanged'));
  assert.match(await page.textContent('#change-summary'), /2 new, 1 grown; 2 unchanged; no spacing changed detectably/);
  // The view coloured by the change, with its legend.
  assert.equal(await page.$eval('#colour-by', (s) => s.value), 'change');
  assert.ok(!(await page.$eval('#deviation-legend', (d) => d.hidden)));
  assert.match(await page.textContent('#deviation-hint'), /since the previous survey/);
});

test('a bundle of the compared result carries the previous survey to the owner, read-only', async () => {
  await page.click('#share', { force: true });
  await page.fill('#share-budget', '300000');
  const download = page.waitForEvent('download');
  await page.click('#share-bundle', { force: true });
  const bundle = readFileSync(await (await download).path());
  await page.click('#share-dialog button[value="cancel"]', { force: true });
  const meta = JSON.parse(bundle.subarray(16, 16 + bundle.readUInt32LE(12)).toString('utf8'));
  assert.equal(bundle.readUInt16LE(10), 2, 'format 2.2');
  assert.equal(meta.previous.info.date, '2024-05');
  // (the same numbers: serde_json reads back floats to within the last bit)
  const here = await page.evaluate(() => window.tankseg.previous.change);
  assert.deepEqual(meta.previous.change.summary, here.summary);
  meta.previous.change.deformations.forEach((d, k) => {
    assert.equal(d.status, here.deformations[k].status);
    assert.ok(Math.abs(d.change_m - here.deformations[k].change_m) < 1e-9);
  });
  const rowsHere = await tableRows(page, 'change-table');
  // The owner opens it: the same table, no comparing, no Change colours (no previous points).
  const owner = (await openApp(session.context, session.server.url)).page;
  const path = join(dir, 'compared.tankseg');
  writeFileSync(path, bundle);
  await owner.setInputFiles('#file-input', path);
  await owner.waitForFunction(() => window.tankseg.readOnly && !document.getElementById('change-table').hidden, null, { timeout: 120_000, polling: 100 });
  assert.deepEqual(await tableRows(owner, 'change-table'), rowsHere);
  assert.ok(!(await owner.isVisible('#compare-open')));
  assert.ok(await owner.$eval('#colour-by option[value="change"]', (o) => o.disabled));
  await owner.close();
});

test('Open several… tables sister tanks against the drawing as tankseg table does, each bundle cell opening its tank', async () => {
  const sister = join(dir, 'sister.tankseg');
  const report = join(dir, 'cot4s.json');
  cli('share', curScan, '--side', 'starboard', '--out', sister, '--points', '200000', '--vessel', 'MT Sister', '--tank', 'COT 3S 2026', '--cad-webframe', '4.85', '--cad-stringers', '5.53, 5.53, 3.20');
  cli('segment', prevScan, '--side', 'starboard', '--report', report);
  const files = [sister, prevBundle, report];
  const markdown = cli('table', ...files).split('\n').filter((l) => l.startsWith('|'));
  const cells = (line) => line.split('|').slice(1, -1).map((c) => c.trim());
  const owner = (await openApp(session.context, session.server.url)).page;
  await owner.setInputFiles('#fleet-file', files);
  await owner.waitForSelector('#fleet-dialog[open]');
  const head = await owner.$$eval('#fleet-table thead th', (ths) => ths.map((th) => th.textContent));
  assert.deepEqual(head, cells(markdown[0]));
  assert.deepEqual(head.slice(2), ['MT Sister COT 3S 2026', 'MT Sister COT 3S', 'cot4s']);
  const rows = await tableRows(owner, 'fleet-table');
  assert.deepEqual(rows.map((r) => r.map((c) => c.replaceAll('−', '-'))), markdown.slice(2).map(cells));
  assert.ok(rows.some((r) => r[0] === 'Δx1') && rows.some((r) => r[0] === 'Δz3'));
  // The drawing is the first bundle's (as the CLI's default): 4.85 for every webframe spacing.
  assert.ok(rows.filter((r) => r[0].startsWith('Δx')).every((r) => r[1] === '4.850'));
  // A bundle's cell opens its tank; a report.json has no points to open.
  assert.equal(await owner.$eval('#fleet-table tbody tr td:nth-child(5)', (td) => td.classList.contains('link')), false);
  await owner.click('#fleet-table tbody tr td:nth-child(3)');
  await owner.waitForFunction(() => window.tankseg.readOnly && document.getElementById('source').textContent.startsWith('sister.tankseg'), null, { timeout: 120_000, polling: 100 });
  await owner.close();
});
