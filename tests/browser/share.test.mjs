// Sharing and offline use in a real Chromium: the results bundle, the standalone HTML report (from
// file://, network blocked), the service worker (offline reload, isolation on a header-less host),
// and hostile bundles.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, cpSync } from 'node:fs';
import { createServer } from 'node:http';
import { createHash } from 'node:crypto';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { deflateRawSync, inflateRawSync } from 'node:zlib';
import {
  ROOT, serve, browser, openApp, appSession, waitForIdle, tableRows, shownSpacings, tempDir, colourCounts, settle, legendColour,
  cli, openScan, answerSide, deformationRows,
} from './harness.mjs';

const dir = tempDir();
let server;
let context;
let app;
let bundlePath;
let htmlPath;
const TITLE = '<img src=x onerror="window.__pwned=1"><script>window.__pwned=2</script> $& $` $\'';

let session;
before(async () => {
  session = await appSession();
  ({ server, context, app } = session);
});
after(() => session?.close());

/// A copy of a bundle with its metadata changed by `edit`; with `formatOne`, as format 1.0 wrote
/// it (docs/bundle-format.md: no deviation array in the points).
function rewrite(bundle, edit, { formatOne = false } = {}) {
  const m = bundle.readUInt32LE(12);
  const meta = bundleMetadata(bundle);
  edit(meta);
  const json = Buffer.from(JSON.stringify(meta));
  const head = Buffer.from(bundle.subarray(0, 16));
  head.writeUInt32LE(json.length, 12);
  let points = bundle.subarray(16 + m);
  if (formatOne) {
    head.writeUInt16LE(1, 8);
    const payload = deflateRawSync(inflateRawSync(points.subarray(8)).subarray(0, 9 * meta.cloud.points));
    points = Buffer.alloc(8 + payload.length);
    points.writeBigUInt64LE(BigInt(payload.length));
    payload.copy(points, 8);
  }
  return Buffer.concat([head, json, points]);
}

/// The metadata of a bundle (docs/bundle-format.md): its JSON after the 16-byte head.
function bundleMetadata(bundle) {
  return JSON.parse(bundle.subarray(16, 16 + bundle.readUInt32LE(12)).toString('utf8'));
}

async function share(page, button, points = 300_000) {
  await page.click('#share', { force: true });
  await page.fill('#share-name', TITLE);
  await page.fill('#share-vessel', 'MT Example');
  await page.fill('#share-tank', 'COT 3S');
  await page.fill('#share-date', '2026-12-13');
  await page.fill('#share-imo', '9876543');
  await page.fill('#share-inspector', 'A. Inspector');
  await page.fill('#share-class', 'DNV');
  await page.fill('#share-scanner', 'Ouster OS0-128');
  await page.fill('#share-budget', String(points));
  const download = page.waitForEvent('download');
  await page.click(button, { force: true });
  const path = await (await download).path();
  await page.click('#share-dialog button[value="cancel"]', { force: true });
  return path;
}

test('a bundle of the demo tank opens read-only in a fresh page with the same numbers', async () => {
  const { page } = app;
  const webframes = await shownSpacings(page, 'webframe-table');
  const stringers = await shownSpacings(page, 'stringer-table');
  // The sender grades the inner side against a 100 mm limit: the owner sees that grading.
  await page.click('.limits summary');
  await page.fill('#limit-inner_side_m', '100');
  const findings = await deformationRows(page);
  assert.ok(findings.length >= 3 && findings.at(-1)[6] === '100', JSON.stringify(findings));
  bundlePath = join(dir, 'demo.tankseg');
  writeFileSync(bundlePath, readFileSync(await share(page, '#share-bundle')));
  await page.fill('#limit-inner_side_m', '8');
  // The page shows the demo's truth as drawing values, but the bundle carries only what the sender
  // typed: none here.
  assert.notEqual(await page.inputValue('#cad-webframe'), '', 'the demo shows drawing values');
  const sent = bundleMetadata(readFileSync(bundlePath));
  assert.equal(sent.cad.webframe_spacing_m, '');
  assert.equal(sent.cad.stringer_spacings_m, '');

  assert.deepEqual([sent.info.imo, sent.info.inspector, sent.info.class_society, sent.info.scanner], ['9876543', 'A. Inspector', 'DNV', 'Ouster OS0-128']);

  const fresh = await context.newPage();
  await fresh.goto(server.url);
  // The owner's own remembered inspector is not the sender's: the bundle's is shown.
  await fresh.evaluate(() => localStorage.setItem('tankseg.share-inspector', 'someone else'));
  await fresh.reload();
  await fresh.setInputFiles('#file-input', bundlePath);
  await fresh.waitForFunction(() => window.tankseg && window.tankseg.readOnly && document.body.dataset.state === 'done', null, { polling: 100 });
  const header = Object.fromEntries(await fresh.$$eval('#survey-header dt', (dts) => dts.map((dt) => [dt.textContent, dt.nextElementSibling.textContent])));
  assert.deepEqual([header.Vessel, header['IMO number'], header.Tank, header.Date, header.Inspector, header['Class society'], header.Scanner],
    ['MT Example', '9876543', 'COT 3S', '2026-12-13', 'A. Inspector', 'DNV', 'Ouster OS0-128']);
  assert.equal(await fresh.getAttribute('#share-inspector', 'readonly'), '');
  await fresh.evaluate(() => localStorage.removeItem('tankseg.share-inspector'));
  assert.deepEqual(await shownSpacings(fresh, 'webframe-table'), webframes);
  assert.deepEqual(await shownSpacings(fresh, 'stringer-table'), stringers);
  assert.equal(await fresh.isVisible('#readonly'), true, 'read-only badge');
  assert.equal(await fresh.isVisible('#run'), false, 'no Run button');
  assert.equal(await fresh.isVisible('#open-label'), false, 'no Open button');
  assert.equal(await fresh.getAttribute('#cad-webframe', 'readonly'), '');
  // The sender's title is text: shown literally, nothing of it runs.
  assert.equal(await fresh.textContent('#info'), `${TITLE} · MT Example · COT 3S · 2026-12-13`);
  assert.equal(await fresh.evaluate(() => window.__pwned), undefined);
  assert.match(await fresh.textContent('#source'), /300,000 shown/);
  // The viewer derives the overlays from the bundle's own cloud and report: dimensions and outlines.
  const dims = await fresh.$$eval('#labels .dim', (ds) => ds.map((d) => d.textContent));
  assert.deepEqual(dims.filter((d) => d.startsWith('Δx')), webframes.map((s, i) => `Δx${i + 1} ${s.toFixed(3)} m`));
  assert.equal(await fresh.isDisabled('#outlines'), false, 'plate outlines to draw');
  // The findings as the sender graded them, and the deviation map to colour by.
  assert.deepEqual(await tableRows(fresh, 'deformation-table'), findings);
  // The members, the close-up survey and the stiffeners as the sender's page has them (the
  // stiffeners' drawing check aside: the demo's truth is not sent).
  for (const id of ['closeup-table', 'member-table']) assert.deepEqual(await tableRows(fresh, id), await tableRows(page, id), id);
  const noCad = (rows) => rows.map((r) => r.filter((_, i) => i !== 5));
  assert.deepEqual(noCad(await tableRows(fresh, 'stiffener-table')), noCad(await tableRows(page, 'stiffener-table')));
  assert.equal((await tableRows(fresh, 'closeup-table')).length, 4);
  assert.equal(await fresh.inputValue('#limit-inner_side_m'), '100');
  assert.equal(await fresh.getAttribute('#limit-inner_side_m', 'readonly'), '');
  assert.equal(await fresh.isDisabled('#colour-by option[value="deviation"]'), false);
  await fresh.selectOption('#colour-by', 'deviation');
  await settle(fresh);
  const [blue, red, grey] = await colourCounts(fresh, ['#215bd9', '#d61f1f', '#6b6b6b']);
  assert.ok(grey > 100 && blue + red > 20, `deviation colours: blue ${blue}, red ${red}, grey ${grey}`);
  await fresh.close();
});

test('a bundle\'s text cannot become a spreadsheet formula in Copy as CSV', async () => {
  const path = join(dir, 'formula.tankseg');
  // Every character a spreadsheet starts a formula with: = + - @ (and a tab or return first).
  const formulas = ['=HYPERLINK("http://x.invalid","click")', '+cmd|\' /C calc\'!A0', '-2+3', '@SUM(A1)', '\t=1', '\r=1'];
  // In the report's free text: a hull plate's doubts (its keys are the contract's, refused
  // otherwise: see the hostile bundles).
  const keys = ['aft_bulkhead', 'bottom', 'deck', 'fore_bulkhead', 'hopper', 'inner_side'];
  writeFileSync(path, rewrite(readFileSync(bundlePath), (meta) => {
    formulas.forEach((f, k) => { meta.report.hull[keys[k]].confidence.doubts = [f]; });
  }));
  const fresh = await context.newPage();
  await context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: new URL(server.url).origin });
  await fresh.goto(server.url);
  await fresh.setInputFiles('#file-input', path);
  await fresh.waitForFunction(() => window.tankseg && window.tankseg.readOnly && document.body.dataset.state === 'done', null, { polling: 100 });
  await fresh.click('#copy-csv', { force: true });
  await fresh.waitForFunction(() => document.getElementById('notice').textContent.includes('copied as CSV'), null, { polling: 100 });
  const text = await fresh.evaluate(() => navigator.clipboard.readText());
  assert.match(text, /^"hull","aft_bulkhead","","","","","","\d+","[\d.]+","'=HYPERLINK\(""http:\/\/x\.invalid"",""click""\)"$/m);
  formulas.forEach((f, k) => {
    const cell = `"'${f.replaceAll('"', '""')}"`;
    assert.ok(text.includes(`"hull","${keys[k]}",`) && text.includes(`,${cell}\n`), `${JSON.stringify(f)} not quoted as text: ${text.split('\n').filter((l) => l.startsWith('"hull"')).join(' | ')}`);
  });
  await fresh.close();
});

test('a file chosen while the page is still starting opens once it has started', async () => {
  const ctx = await browser({ serviceWorkers: 'block' });
  try {
    const page = await ctx.newPage();
    // The page module comes late: the file is chosen before the page can take it.
    await page.route('**/tankseg_page_bg.wasm', async (r) => {
      await new Promise((resolve) => setTimeout(resolve, 3000));
      await r.continue();
    });
    await page.goto(server.url);
    assert.equal(await page.evaluate(() => window.tankseg), undefined, 'not started yet');
    await page.setInputFiles('#file-input', bundlePath);
    await page.waitForFunction(() => window.tankseg && window.tankseg.readOnly && document.body.dataset.state === 'done', null, { timeout: 60_000, polling: 100 });
    assert.match(await page.textContent('#source'), /^demo\.tankseg: /);
  } finally {
    await ctx.close();
  }
});

test('?bundle=URL opens the bundle read-only', async () => {
  const fresh = await context.newPage();
  // On the context: the app's service worker fetches it, out of a page route's sight.
  const serveBundle = (r) => r.fulfill({ body: readFileSync(bundlePath), contentType: 'application/octet-stream' });
  await context.route('**/shared/demo.tankseg', serveBundle);
  await fresh.goto(`${server.url}?bundle=shared/demo.tankseg`);
  await fresh.waitForFunction(() => window.tankseg && window.tankseg.readOnly && document.body.dataset.state === 'done', null, { polling: 100 });
  assert.equal((await tableRows(fresh, 'webframe-table')).length, 5);
  assert.equal(await fresh.evaluate(() => window.tankseg.worker), null, 'no compute worker in the viewer');
  await fresh.close();
  await context.unroute('**/shared/demo.tankseg', serveBundle);
  // A download announcing more than 512 MiB is refused from its header, before any of it is read.
  const huge = (r) => r.fulfill({ status: 200, headers: { 'content-type': 'application/octet-stream', 'content-length': String(600 * 2 ** 20) }, body: Buffer.alloc(1024) });
  await context.route('**/shared/huge.tankseg', huge);
  const capped = await context.newPage();
  await capped.goto(`${server.url}?bundle=shared/huge.tankseg`);
  await capped.waitForSelector('#error:not([hidden])');
  assert.match(await capped.textContent('#error-text'), /the bundle is 600 MiB or more; at most 512 MiB open here/);
  assert.equal(await capped.evaluate(() => window.tankseg.readOnly), false);
  await capped.close();
  await context.unroute('**/shared/huge.tankseg', huge);
  // A bundle on another site is not fetched: the page says why and runs as usual.
  const other = await context.newPage();
  const requests = [];
  other.on('request', (r) => requests.push(r.url()));
  await other.goto(`${server.url}?bundle=https://elsewhere.invalid/demo.tankseg`);
  await other.waitForSelector('#error:not([hidden])');
  assert.match(await other.textContent('#error-text'), /only bundles on this site open through \?bundle= \(this one is on https:\/\/elsewhere\.invalid\)/);
  assert.equal(await other.evaluate(() => window.tankseg.readOnly), false);
  assert.ok(!requests.some((u) => new URL(u).hostname === 'elsewhere.invalid'), 'never requested');
  await other.close();
});

test('?bundle= refuses a redirect, never following it to another site', async () => {
  // Another origin that would hand the bundle to anyone (CORS and CORP open).
  let asked = 0;
  const elsewhere = createServer((req, res) => {
    asked++;
    res.writeHead(200, { 'access-control-allow-origin': '*', 'cross-origin-resource-policy': 'cross-origin', 'content-type': 'application/octet-stream' });
    res.end(readFileSync(bundlePath));
  });
  await new Promise((resolve) => elsewhere.listen(0, '127.0.0.1', resolve));
  const target = `http://127.0.0.1:${elsewhere.address().port}/demo.tankseg`;
  // On the context: the service worker's fetch is redirected too.
  const redirect = (r) => r.fulfill({ status: 302, headers: { location: target } });
  await context.route('**/moved/demo.tankseg', redirect);
  const page = await context.newPage();
  try {
    await page.goto(`${server.url}?bundle=moved/demo.tankseg`);
    await page.waitForSelector('#error:not([hidden])');
    assert.match(await page.textContent('#error-text'), /cannot load the bundle moved\/demo\.tankseg: the server redirected it elsewhere/);
    await waitForIdle(page);
    assert.equal(await page.evaluate(() => window.tankseg.readOnly), false);
    assert.equal(asked, 0, 'the other site was never asked');
  } finally {
    await page.close();
    await context.unroute('**/moved/demo.tankseg', redirect);
    elsewhere.close();
  }
});

test('hostile bundles give their messages and change nothing', async () => {
  const { page } = app;
  const good = readFileSync(bundlePath);
  const before = await tableRows(page, 'webframe-table');
  const cases = [
    ['truncated.tankseg', good.subarray(0, good.length - 1000), /damaged: it announces \d+ bytes of points but holds \d+ \(truncated\?\)/],
    ['newer.tankseg', Buffer.concat([good.subarray(0, 8), Buffer.from([9, 0]), good.subarray(10)]), /newer tankseg \(bundle format 9\.\d+\)/],
    ['absurd.tankseg', Buffer.concat([good.subarray(0, 12), Buffer.from([0xff, 0xff, 0xff, 0x7f]), good.subarray(16)]), /announces 2147483647 bytes of metadata/],
  ];
  // A valid bundle whose report is no report: refused before the page turns read-only.
  cases.push(['no-report.tankseg', rewrite(good, (meta) => { meta.report = {}; }), /the bundle's report is not one this tankseg reads/]);
  // A hull key the contract does not have (text that would be a formula in a spreadsheet).
  cases.push(['formula-key.tankseg', rewrite(good, (meta) => { meta.report.hull['=HYPERLINK("x")'] = null; }),
    /the bundle's report is not one this tankseg reads: unknown hull surface `=HYPERLINK\("x"\)`/]);
  // Notes that are no notes (docs/bundle-format.md): refused whole, saying which.
  cases.push(['bad-note.tankseg', rewrite(good, (meta) => { meta.notes = [{ on: 'deformation', status: 'fixed', text: 'x' }]; }),
    /damaged: note 1 has the status "fixed"/]);
  for (const [name, bytes, message] of cases) {
    const path = join(dir, name);
    writeFileSync(path, bytes);
    await page.setInputFiles('#file-input', path);
    await page.waitForSelector('#error:not([hidden])');
    assert.match(await page.textContent('#error-text'), message, name);
    assert.match(await page.textContent('#error-text'), new RegExp(name.replace('.', '\\.')));
    await page.click('#error-close', { force: true });
  }
  assert.deepEqual(await tableRows(page, 'webframe-table'), before);
  assert.equal(await page.evaluate(() => window.tankseg.readOnly), false);
});

/// What the page shows of its result, everything a refused bundle must leave as it was.
function shownResult(page) {
  return page.evaluate(() => {
    const text = (id) => document.getElementById(id).textContent;
    const rows = (id) => [...document.querySelectorAll(`#${id} tbody tr`)].map((tr) => tr.textContent);
    return {
      source: text('source'),
      tables: ['hull-table', 'webframe-table', 'stringer-table', 'deformation-table', 'coverage-table'].map(rows),
      cad: ['cad-webframe', 'cad-stringers', 'cad-tolerance'].map((id) => document.getElementById(id).value),
      readOnly: window.tankseg.readOnly,
      worker: window.tankseg.worker !== null,
      camera: window.tankseg.camera(),
      drawn: window.tankseg.drawn(),
      report: JSON.stringify(window.tankseg.result.report),
    };
  });
}

test('a format 1.x bundle opens whole, without findings; one whose findings are malformed is refused whole', async () => {
  // As tankseg before the findings wrote it: no deformations, coverage, scan quality or limits.
  const old = (meta) => {
    for (const k of ['deformations', 'coverage', 'scan_quality']) delete meta.report[k];
    delete meta.limits;
  };
  const good = readFileSync(bundlePath);
  const { page } = app;
  const before = await shownResult(page);
  const malformed = join(dir, 'malformed-findings.tankseg');
  writeFileSync(malformed, rewrite(good, (meta) => {
    old(meta);
    meta.report.deformations = [{ surface: 'bottom', depth_m: 'deep' }];
  }, { formatOne: true }));
  await page.setInputFiles('#file-input', malformed);
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error-text'), /^malformed-findings\.tankseg: the bundle's report is not one this tankseg reads/);
  await settle(page);
  assert.deepEqual(await shownResult(page), before);
  await page.click('#error-close', { force: true });

  const path = join(dir, 'format-1.tankseg');
  writeFileSync(path, rewrite(good, old, { formatOne: true }));
  const fresh = await context.newPage();
  const errors = [];
  fresh.on('pageerror', (e) => errors.push(e.message));
  try {
    await fresh.goto(server.url);
    await waitForIdle(fresh);
    await fresh.setInputFiles('#file-input', path);
    await fresh.waitForFunction(() => window.tankseg.readOnly && document.body.dataset.state === 'done', null, { polling: 100 });
    assert.match(await fresh.textContent('#source'), /^format-1\.tankseg: /);
    assert.deepEqual(await shownSpacings(fresh, 'webframe-table'), await shownSpacings(page, 'webframe-table'));
    assert.equal(await fresh.textContent('#deformation-count'), '(0)');
    assert.equal(await fresh.textContent('#hole-count'), '(0 holes)');
    // (isDisabled on an option asks its select)
    assert.equal(await fresh.$eval('#colour-by option[value="deviation"]', (o) => o.disabled), true, 'no deviation map in 1.x');
    assert.equal(await fresh.isVisible('#error'), false, await fresh.textContent('#error-text'));
    assert.deepEqual(errors, []);
  } finally {
    await fresh.close();
  }
});

test('a bundle opened over the user\'s own result asks first: kept, the result and typed values stay; opened, the run under way stops', async () => {
  const scan = join(dir, 'own.ply');
  cli('generate', '--side', 'port', '--points', '300000', '--seed', '4', '--webframes', '4', '--webframe-spacing', '5.1', '--out', scan);
  const big = join(dir, 'own-big.ply');
  cli('generate', '--side', 'starboard', '--points', '2000000', '--seed', '6', '--out', big);
  const page = await context.newPage();
  try {
    await page.goto(server.url);
    await waitForIdle(page);
    await openScan(page, scan, 'port');
    await waitForIdle(page);
    await page.fill('#cad-webframe', '5.1');
    const before = await shownResult(page);
    await page.setInputFiles('#file-input', bundlePath);
    await page.waitForSelector('#replace-dialog[open]');
    assert.match(await page.textContent('#replace-text'), /demo\.tankseg.*own\.ply.*drawing values you typed/s);
    await page.click('#replace-keep');
    await page.waitForSelector('#replace-dialog', { state: 'hidden' });
    assert.deepEqual(await shownResult(page), before);
    // What the user typed travels in a bundle they share, and only that.
    const typed = bundleMetadata(readFileSync(await share(page, '#share-bundle')));
    assert.equal(typed.cad.webframe_spacing_m, '5.1');
    assert.equal(typed.cad.stringer_spacings_m, '');

    // Opened while a scan of the user's runs: the run stops, its result never comes.
    await page.setInputFiles('#file-input', big);
    await answerSide(page, 'starboard');
    await page.waitForFunction(() => document.getElementById('progress-stage').textContent === 'outliers + normals', null, { timeout: 120_000, polling: 50 });
    await page.setInputFiles('#file-input', bundlePath);
    await page.waitForSelector('#replace-dialog[open]');
    assert.match(await page.textContent('#replace-text'), /own-big\.ply/);
    await page.click('#replace-open');
    await page.waitForFunction(() => window.tankseg.readOnly && document.body.dataset.state === 'done', null, { polling: 100 });
    assert.match(await page.textContent('#source'), /^demo\.tankseg: /);
    assert.equal(await page.evaluate(() => window.tankseg.worker), null, 'no compute worker');
    assert.equal(await page.isVisible('#cancel'), false);
    await page.waitForTimeout(3000);
    assert.match(await page.textContent('#source'), /^demo\.tankseg: /);
  } finally {
    await page.close();
  }
});

test('the standalone report opens from file:// with no network: canvas, tables, header', async () => {
  const { page } = app;
  const webframes = await shownSpacings(page, 'webframe-table');
  htmlPath = join(dir, 'report.html');
  writeFileSync(htmlPath, readFileSync(await share(page, '#share-html')));
  // Its size as the README states it: about 24 MB at 2 M points (within 15 %), from the sizes at
  // 300 000 and 100 000 points (the demo tank holds only 1 M).
  const size = readFileSync(htmlPath).length;
  const smaller = readFileSync(await share(page, '#share-html', 100_000)).length;
  const perPoint = (size - smaller) / 200_000;
  const at2M = size + perPoint * 1_700_000;
  assert.ok(Math.abs(at2M / 24e6 - 1) <= 0.15, `${(at2M / 1e6).toFixed(1)} MB at 2 M points (${size} bytes at 300 000, ${smaller} at 100 000)`);
  const html = readFileSync(htmlPath, 'utf8');
  // The title literally, `$&`, `` $` `` and `$'` included; no inline script runs but the one hashed.
  const title = html.match(/<title>([^<]*)<\/title>/)[1];
  assert.ok(title.includes("$&amp; $` $&#39;"), title);
  const csp = html.match(/Content-Security-Policy" content="([^"]*)"/)[1];
  assert.doesNotMatch(csp, /'unsafe-inline'[^;]*;\s*style-src|script-src[^;]*'unsafe-inline'/);
  // Nothing is fetched from the file (no network for a report), and the one script allowed to run
  // inline is the one the file holds: its hash is the policy's.
  assert.match(csp, /(^|; )connect-src 'none'(;|$)/);
  const allowed = csp.match(/script-src 'sha256-([^']+)'/)[1];

  const offline = await browser();
  try {
    const viewerPage = await offline.newPage();
    const requests = [];
    offline.on('request', (r) => requests.push(r.url()));
    await offline.route(/^https?:/, (r) => r.abort());
    const errors = [];
    viewerPage.on('pageerror', (e) => errors.push(e.message));
    await viewerPage.goto(pathToFileURL(htmlPath).href);
    await viewerPage.waitForFunction(() => window.tankseg && document.body.dataset.state === 'done', null, { timeout: 120_000, polling: 100 });
    assert.deepEqual(errors, []);
    // The document's one script that runs (the rest are data: text/plain, octet-stream, json) is the
    // one whose hash the policy allows.
    const running = await viewerPage.$$eval('script', (ss) => ss.filter((e) => !['text/plain', 'application/octet-stream', 'application/json'].includes(e.type)).map((e) => e.textContent));
    assert.equal(running.length, 1, 'one script runs');
    assert.equal(createHash('sha256').update(running[0], 'utf8').digest('base64'), allowed);
    assert.deepEqual(await shownSpacings(viewerPage, 'webframe-table'), webframes);
    assert.deepEqual(await tableRows(viewerPage, 'deformation-table'), await tableRows(page, 'deformation-table'));
    for (const id of ['closeup-table', 'member-table']) assert.deepEqual(await tableRows(viewerPage, id), await tableRows(page, id), id);
    assert.equal(await viewerPage.isDisabled('#colour-by option[value="deviation"]'), false);
    assert.equal(await viewerPage.isVisible('#readonly'), true);
    assert.equal(await viewerPage.textContent('#info'), `${TITLE} · MT Example · COT 3S · 2026-12-13`);
    assert.equal(await viewerPage.evaluate(() => window.__pwned), undefined);
    await settle(viewerPage);
    const colours = await Promise.all(['Webframe', 'Stringer deck'].map((n) => legendColour(viewerPage, n)));
    const counts = await colourCounts(viewerPage, colours);
    assert.ok(counts.every((c) => c > 100), `segment colours drawn: ${counts}`);
    const network = requests.filter((u) => !u.startsWith('file:') && !u.startsWith('blob:') && !u.startsWith('data:'));
    assert.deepEqual(network, [], 'no request leaves the file');
  } finally {
    await offline.close();
  }
});

test('offline: after one visit the app loads and segments the demo tank with the network off', async () => {
  const ctx = await browser();
  try {
    const { page } = await openApp(ctx, server.url);
    await page.evaluate(() => navigator.serviceWorker.ready);
    await page.waitForFunction(() => navigator.serviceWorker.controller !== null, null, { polling: 100 });
    await ctx.setOffline(true);
    await page.reload();
    await page.waitForFunction(() => window.tankseg && window.tankseg.result && document.body.dataset.state === 'done', null, { timeout: 180_000, polling: 100 });
    assert.equal((await tableRows(page, 'webframe-table')).length, 5);
    assert.equal(await page.textContent('#hull-count'), '7/7');
  } finally {
    await ctx.close();
  }
});

test('on a host without isolation headers the service worker gives threads after one reload', async () => {
  const plain = await serve({ isolation: false });
  const ctx = await browser();
  try {
    const page = await ctx.newPage();
    await page.goto(plain.url);
    await page.waitForFunction(() => crossOriginIsolated && window.tankseg && window.tankseg.worker, null, { timeout: 120_000, polling: 100 });
    await waitForIdle(page);
    assert.ok(Number(await page.getAttribute('#threads', 'data-threads')) >= 2);
    assert.equal((await tableRows(page, 'webframe-table')).length, 5);
  } finally {
    await ctx.close();
    plain.close();
  }
});

test('a new version replaces the cache only when the user reloads for it, and wholly', async () => {
  // A copy of the site, so that a "new build" can be made of it.
  const site = join(tempDir(), 'site');
  cpSync(join(ROOT, 'dist'), site, { recursive: true });
  const host = await serve({ root: site });
  const ctx = await browser();
  try {
    const { page } = await openApp(ctx, host.url);
    await page.waitForFunction(() => navigator.serviceWorker.controller !== null, null, { polling: 100 });
    const oldCaches = await page.evaluate(() => caches.keys());
    assert.equal(oldCaches.length, 1);
    // The new build: a changed page and a service worker with a new version.
    const sw = readFileSync(join(site, 'sw.js'), 'utf8');
    writeFileSync(join(site, 'sw.js'), sw.replace(/const VERSION = '[^']+'/, "const VERSION = 'next-build'"));
    writeFileSync(join(site, 'index.html'), readFileSync(join(site, 'index.html'), 'utf8').replace('<h1>tankseg</h1>', '<h1>tankseg next</h1>'));
    await page.reload();
    await waitForIdle(page);
    // Still the old version, whole, until the user asks.
    assert.equal(await page.textContent('h1'), 'tankseg');
    await page.waitForSelector('#update-note button', { timeout: 60_000 });
    assert.match(await page.textContent('#update-note'), /A new version of tankseg is ready/);
    // Another app's cache on the same origin is not ours to delete.
    await page.evaluate(() => caches.open('other-app').then((c) => c.put('/other', new Response('keep'))));
    // With a second tab open, the update waits: that tab would run old scripts on new files. A
    // window of another app on the same origin is not a tankseg tab: it counts for nothing.
    writeFileSync(join(site, 'other.html'), '<!doctype html><title>another app</title><p>another app');
    const otherApp = await ctx.newPage();
    await otherApp.goto(`${host.url}other.html`);
    const second = await ctx.newPage();
    await second.goto(`${host.url}?segment-points=200000`);
    await page.click('#update-note button', { force: true });
    await page.waitForFunction(() => document.getElementById('update-note').textContent.includes('close the other 1 tankseg tab first'), null, { polling: 100 });
    assert.equal(await page.textContent('h1'), 'tankseg');
    await second.close();
    await Promise.all([page.waitForEvent('load'), page.click('#update-note button', { force: true })]);
    await page.waitForFunction(() => document.querySelector('h1').textContent === 'tankseg next', null, { polling: 100 });
    const caches = await page.evaluate(() => caches.keys());
    assert.deepEqual(caches.sort(), ['other-app', 'tankseg-next-build']);
  } finally {
    await ctx.close();
    host.close();
  }
});
