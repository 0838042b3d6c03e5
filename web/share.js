// Sharing results: the .tankseg bundle (docs/bundle-format.md; written and read by the viewer's
// wasm) and the standalone HTML report, one file holding the page, the viewer and the bundle, that
// opens from a double click with no network at all.

export const BUNDLE_MAGIC = 'TANKSEG\0';

/// Whether a file starts like a bundle (checked before it would go to the scan readers).
export async function isBundle(file) {
  const head = new Uint8Array(await file.slice(0, 8).arrayBuffer());
  return String.fromCharCode(...head) === BUNDLE_MAGIC;
}

/// The page's own files the report is built from (module sources are stored as text and
/// loaded from blob: URLs, with their imports pointed at each other).
const MODULES = {
  app: 'web/app.js',
  overlays: 'web/overlays.js',
  share: 'web/share.js',
  viewer: 'pkg/viewer/tankseg_viewer.js',
};

/// What each module imports, as written in its source, and which module that is.
const IMPORTS = [
  ['../pkg/viewer/tankseg_viewer.js', 'viewer'],
  ['./overlays.js', 'overlays'],
  ['./share.js', 'share'],
];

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
export async function standaloneReport(bundleBytes, title) {
  const [html, css, wasm, ...sources] = await Promise.all([
    fetchText('index.html'),
    fetchText('web/style.css'),
    fetch('pkg/viewer/tankseg_viewer_bg.wasm').then((r) => r.arrayBuffer()),
    ...Object.values(MODULES).map(fetchText),
  ]);
  const modules = Object.fromEntries(Object.keys(MODULES).map((k, i) => [k, sources[i]]));
  const csp = "default-src 'none'; script-src 'unsafe-inline' blob: 'wasm-unsafe-eval'; style-src 'unsafe-inline'; "
    + "img-src data: blob:; connect-src 'none'; worker-src 'none'; form-action 'none'; base-uri 'none'";
  const stored = Object.entries(modules)
    .map(([k, src]) => `<script type="text/plain" id="tankseg-module-${k}">${scriptSafe(src)}</script>`)
    .join('\n');
  const boot = `<script type="module">
const imports = ${JSON.stringify(IMPORTS)};
const urls = {};
// Leaves first: each module's imports are replaced by the blob URLs of the modules they name.
for (const name of ['viewer', 'overlays', 'share', 'app']) {
  let src = document.getElementById('tankseg-module-' + name).textContent;
  for (const [spec, target] of imports) if (urls[target]) src = src.split("'" + spec + "'").join("'" + urls[target] + "'");
  urls[name] = URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
}
import(urls.app);
</script>`;
  const inline = [
    `<meta http-equiv="Content-Security-Policy" content="${csp}">`,
    `<style>${css}</style>`,
  ].join('\n');
  const data = [
    `<script type="application/octet-stream" id="tankseg-viewer-wasm">${base64(new Uint8Array(wasm))}</script>`,
    `<script type="application/octet-stream" id="tankseg-bundle">${base64(bundleBytes)}</script>`,
    stored,
    boot,
  ].join('\n');
  const page = html
    .replace('<link rel="stylesheet" href="web/style.css">', inline)
    .replace('<link rel="manifest" href="manifest.webmanifest">', '')
    .replace('<script type="module" src="web/app.js"></script>', '')
    .replace(/<title>[^<]*<\/title>/, `<title>${escapeHtml(title || 'tankseg report')}</title>`)
    .replace('</body>', `${data}\n</body>`);
  return new Blob([page], { type: 'text/html' });
}

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}
