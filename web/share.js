// Sharing results: the .tankseg bundle (docs/bundle-format.md; written and read by the page
// module), the read-only view of one, and the standalone HTML report, one file holding the page,
// the page module and the bundle, that opens from a double click with no network at all.

import { $, state, setStatus, showError, showProgress } from './state.js';
import { show } from './results.js';
import { baseName, download, drawingValuesTyped, typedDrawingValues } from './panel.js';
import { showSenderLimits, typedLimits } from './findings.js';
import { stopWorker } from './compute.js';
import { showSenderInfo, surveyInfo } from './survey.js';
import { takeSnapshots } from './report.js';

/// Whether a file starts like a bundle (checked before it would go to the scan readers).
export async function isBundle(file) {
  return state.page.is_bundle(new Uint8Array(await file.slice(0, 16).arrayBuffer()));
}

/// The page's own modules the report is built from, each imported as written in the others
/// (`'./state.js'`, or the page module's path), leaves first (the build lists them, from their
/// imports, in web/modules.json): their sources are stored as text and loaded from blob: URLs,
/// with their imports pointed at each other.
const PAGE_MODULE = 'pkg/page/tankseg_page.js';
const SPECIFIER = (path) => (path === PAGE_MODULE ? `../${path}` : `./${path.slice('web/'.length)}`);

function base64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

export function fromBase64(text) {
  const s = atob(text.trim());
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
  return out;
}

async function fetchText(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`cannot read ${url} (${r.status})`);
  return r.text();
}

/// Text that may sit inside a <script> element without ending it.
function scriptSafe(text) {
  return text.replace(/<\/script/gi, '<\\/script').replace(/<!--/g, '<\\!--');
}

/// The standalone report: index.html with the styles, modules, viewer wasm and bundle inline, and a
/// Content-Security-Policy that allows no network request at all.
async function standaloneReport(bundleBytes, title, snapshots) {
  const MODULES = [PAGE_MODULE, ...JSON.parse(await fetchText('web/modules.json'))];
  const [html, css, wasm, ...sources] = await Promise.all([
    fetchText('index.html'),
    fetchText('web/style.css'),
    fetch('pkg/page/tankseg_page_bg.wasm').then((r) => r.arrayBuffer()),
    ...MODULES.map(fetchText),
  ]);
  const stored = sources
    .map((src, k) => `<script type="text/plain" id="tankseg-module-${k}">${scriptSafe(src)}</script>`)
    .join('\n');
  const bootCode = `
const specifiers = ${JSON.stringify(MODULES.map(SPECIFIER))};
const urls = [];
// Leaves first: each module's imports of the ones before it become their blob URLs.
specifiers.forEach((_, k) => {
  let src = document.getElementById('tankseg-module-' + k).textContent;
  for (let j = 0; j < k; j++) src = src.split("'" + specifiers[j] + "'").join("'" + urls[j] + "'");
  urls.push(URL.createObjectURL(new Blob([src], { type: 'text/javascript' })));
});
import(urls[urls.length - 1]);
`;
  const boot = `<script type="module">${bootCode}</script>`;
  // The one inline script that runs is allowed by its hash, nothing else inline; the modules come
  // from the blob: URLs it makes. No request leaves the file.
  const digest = await crypto.subtle.digest('SHA-256', new TextEncoder().encode(bootCode));
  const csp = `default-src 'none'; script-src 'sha256-${base64(new Uint8Array(digest))}' blob: 'wasm-unsafe-eval'; `
    + "style-src 'unsafe-inline'; img-src data: blob:; connect-src 'none'; worker-src 'none'; form-action 'none'; "
    + "base-uri 'none'";
  const inline = [
    `<meta http-equiv="Content-Security-Policy" content="${csp}">`,
    `<style>${css}</style>`,
  ].join('\n');
  const data = [
    `<script type="application/octet-stream" id="tankseg-page-wasm">${base64(new Uint8Array(wasm))}</script>`,
    `<script type="application/octet-stream" id="tankseg-bundle">${base64(bundleBytes)}</script>`,
    `<script type="application/json" id="tankseg-snapshots">${scriptSafe(JSON.stringify(snapshots))}</script>`,
    stored,
    boot,
  ].join('\n');
  // Replaced by functions: a replacement string would read `$&` or `$'` in a title or a module's
  // source as patterns.
  const page = html
    .replace('<link rel="stylesheet" href="web/style.css">', () => inline)
    .replace('<link rel="manifest" href="manifest.webmanifest">', '')
    .replace('<script type="module" src="web/app.js"></script>', '')
    .replace(/<title>[^<]*<\/title>/, () => `<title>${escapeHtml(title || 'tankseg report')}</title>`)
    .replace('</body>', () => `${data}\n</body>`);
  return new Blob([page], { type: 'text/html' });
}

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}

/// The bundle's metadata as the page has it: what the sender typed, the drawing values and the
/// camera (the viewer adds its report).
function bundleMeta() {
  const cam = state.viewer.camera_state();
  return {
    info: { title: $('share-name').value, ...surveyInfo() },
    cad: typedDrawingValues(),
    limits: typedLimits(),
    view: cam.length === 9 ? [0, 3, 6].map((k) => Array.from(cam.slice(k, k + 3))) : null,
    notes: state.notes,
    previous: state.previous,
  };
}

/// Points a small report keeps: with its pictures it stays near 5 MB, under most mail gateways'
/// limits.
const SMALL_REPORT_POINTS = 150_000;

/// The points a bundle keeps: `points`, else as typed in the dialog.
function bundleBudget(points) {
  return points ?? Math.max(10_000, Math.round(Number($('share-budget').value) || 2_000_000));
}

function writeBundle(points) {
  return state.viewer.write_bundle(JSON.stringify(bundleMeta()), bundleBudget(points));
}

const megabytes = (bytes) => `${(bytes / 2 ** 20).toFixed(1)} MB`;

/// Exports the standalone report (`points`: the points it keeps; null: as typed), with its
/// pictures, and says its size.
async function exportReport(points) {
  const said = $('share-size');
  const title = $('info').textContent || [$('share-name').value, $('share-vessel').value, $('share-tank').value].filter(Boolean).join(' · ');
  try {
    said.textContent = 'Taking the pictures…';
    const snapshots = await takeSnapshots((k, n) => { said.textContent = `Taking the pictures: ${k + 1} of ${n}…`; });
    const bundle = writeBundle(points);
    const report = await standaloneReport(bundle, title, snapshots);
    const name = `${shareName()}${points ? '-small' : ''}.html`;
    download(name, report);
    const kept = Math.min(bundleBudget(points), state.viewer.point_count());
    const pictures = Object.keys(snapshots.findings).length;
    said.textContent = `${name}: ${megabytes(report.size)} (${kept.toLocaleString('en')} points, ${pictures} picture${pictures === 1 ? '' : 's'} of deformations and an overview). `
      + (report.size > 10 * 2 ** 20 && !points ? 'Mail gateways often refuse attachments over 10–25 MB: Export small report keeps 150 000 points and every picture.' : '');
  } catch (e) {
    said.textContent = '';
    showError(`cannot export the report: ${e.message || e}`);
  }
}

function shareName() {
  const t = [$('share-vessel').value, $('share-tank').value, $('share-name').value].filter(Boolean).join('-');
  return (t || baseName()).replace(/[^\w.-]+/g, '_');
}

/// What of the user's own a bundle would replace, in words (null for nothing: the demo tank, a
/// shared result): a run of their scan under way, its result, drawing values they typed.
function ownWork() {
  if (state.readOnly) return null;
  const own = [];
  if (state.result && state.result.kind === 'file') own.push(`your result of ${state.result.name}`);
  if (state.job && state.job.kind === 'file') own.push(`the run of ${state.job.name} under way (it stops)`);
  if (drawingValuesTyped()) own.push('the drawing values you typed');
  if (state.notes.length) own.push(`your ${state.notes.length} note${state.notes.length > 1 ? 's' : ''} (remembered for that scan)`);
  return own.length ? own.join(', ') : null;
}

/// Asks whether the shared result may replace the user's own (`own`, in words); resolves to the
/// answer.
function confirmReplace(name, own) {
  const dialog = $('replace-dialog');
  $('replace-text').textContent = `${name} opens read-only in place of ${own}, which would be gone: `
    + 'to keep them, choose Keep mine and save them first (Share… writes a bundle), or open the shared result in another tab.';
  dialog.showModal();
  // The answer from the buttons themselves (or Escape): Chromium fires the dialog's close event
  // with the next animation frame, which a page may not draw for a while (seen headless).
  return new Promise((resolve) => {
    const answer = (open) => () => {
      dialog.close();
      resolve(open);
    };
    $('replace-open').onclick = answer(true);
    $('replace-keep').onclick = answer(false);
    dialog.oncancel = answer(false);
  });
}

/// Opens a bundle read-only: no Run, no editing; the sender's text shown as text. The bundle is
/// read and checked whole before the page changes: a refused one leaves everything as it was.
/// Over the user's own result the page asks first.
export async function openBundle(bytes, name) {
  let opened;
  try {
    opened = state.page.read_bundle(bytes);
  } catch (e) {
    showError(`${name}: ${e.message || e}`);
    return false;
  }
  const own = ownWork();
  if (own && !(await confirmReplace(name, own))) {
    opened.free();
    return false;
  }
  const meta = JSON.parse(opened.meta_json());
  const offset = Array.from(opened.offset());
  // The run under way stops first: its result would come in over the bundle.
  stopWorker();
  state.viewer.show_bundle(opened);
  enterReadOnly(meta);
  show({ name, kind: 'bundle', offset, truth: null, elapsed: 0, view: meta.view, shownPoints: meta.cloud.points, notes: meta.notes, previous: meta.previous });
  return true;
}

function enterReadOnly(meta) {
  state.readOnly = true;
  document.body.dataset.readonly = 'true';
  $('readonly').hidden = false;
  const info = meta.info || {};
  const line = [info.title, info.vessel, info.tank, info.date].filter(Boolean).join(' · ');
  $('info').textContent = line; // text, never markup: a bundle is someone else's file
  $('info').hidden = !line;
  if (line) document.title = `${line} — tankseg`;
  showSenderInfo(info);
  const cad = meta.cad || {};
  $('cad-webframe').value = cad.webframe_spacing_m || '';
  $('cad-stringers').value = cad.stringer_spacings_m || '';
  $('cad-stiffener').value = cad.stiffener_spacing_m || '';
  $('cad-tolerance').value = cad.tolerance_m || '0.01';
  for (const id of ['cad-webframe', 'cad-stringers', 'cad-stiffener', 'cad-tolerance']) $(id).readOnly = true;
  $('cad-frames').readOnly = true;
  $('cad-note').textContent = 'Drawing values as the sender entered them.';
  showSenderLimits(meta.limits);
  // What graded the findings shows, on screen and printed.
  document.querySelector('details.limits').open = true;
}

/// The share dialog: save a bundle, or export the standalone report.
export function bindShare() {
  $('share').onclick = () => $('share-dialog').showModal();
  $('share-bundle').onclick = () => {
    try {
      download(`${shareName()}.tankseg`, new Blob([writeBundle()], { type: 'application/octet-stream' }));
    } catch (e) {
      showError(`cannot write the bundle: ${e.message || e}`);
    }
  };
  $('share-html').onclick = () => exportReport(null);
  $('share-small').onclick = () => exportReport(SMALL_REPORT_POINTS);
}

/// The standalone report carries the page module and the bundle inline (see standaloneReport).
export function embedded() {
  const wasm = document.getElementById('tankseg-page-wasm');
  const bundle = document.getElementById('tankseg-bundle');
  return wasm && bundle ? { wasm: fromBase64(wasm.textContent), bundle: fromBase64(bundle.textContent) } : null;
}

/// The largest bundle `?bundle=` downloads (a 20 M-point bundle is about 130 MB).
const MAX_BUNDLE_BYTES = 512 * 2 ** 20;

/// The bundle a link names (`?bundle=URL`): from this site only, at most MAX_BUNDLE_BYTES, its
/// download shown in the progress line. No redirect is followed: one may lead off this site, and
/// the page cannot tell where a response came from once the service worker has passed it on (a
/// response it makes has the request's URL).
export async function fetchBundle(url) {
  const target = new URL(url, location.href);
  if (target.origin !== location.origin) {
    throw new Error(`only bundles on this site open through ?bundle= (this one is on ${target.origin}): download it and drop it on the page`);
  }
  const started = performance.now();
  setStatus('running');
  try {
    const r = await fetch(target, { redirect: 'manual' });
    if (r.type === 'opaqueredirect') throw new Error('the server redirected it elsewhere; a link must name the bundle itself, on this site');
    if (!r.ok) throw new Error(`the server answered ${r.status}`);
    const announced = Number(r.headers.get('content-length')) || 0;
    const tooBig = (bytes) => new Error(`the bundle is ${(bytes / 2 ** 20).toFixed(0)} MiB or more; at most ${MAX_BUNDLE_BYTES / 2 ** 20} MiB open here`);
    if (announced > MAX_BUNDLE_BYTES) throw tooBig(announced);
    const reader = r.body.getReader();
    const parts = [];
    let received = 0;
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      received += value.length;
      if (received > MAX_BUNDLE_BYTES) {
        reader.cancel();
        throw tooBig(received);
      }
      parts.push(value);
      showProgress('downloading the bundle', announced ? received / announced : 0, started);
    }
    const bytes = new Uint8Array(received);
    let at = 0;
    for (const p of parts) {
      bytes.set(p, at);
      at += p.length;
    }
    return bytes;
  } finally {
    setStatus('idle');
  }
}
