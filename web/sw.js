// The service worker: the app's files cached on the first visit, so the app (demo tank included)
// loads and runs with no network; and the isolation headers added to every response, so threads
// work on static hosts that cannot send them. scripts/build.sh fills in VERSION (a hash of the
// files) and FILES.
//
// A new version installs beside the old one and waits: the page offers a reload, and only then
// does the new worker take over and drop the old cache — one version's files at a time, never a mix.

const VERSION = '%VERSION%';
const FILES = %FILES%;
const PREFIX = 'tankseg-';
const CACHE = `${PREFIX}${VERSION}`;

// From the network itself (`cache: 'reload'`), never from the browser's HTTP cache, which may still
// hold the previous version's files.
self.addEventListener('install', (event) => {
  event.waitUntil(caches.open(CACHE).then((c) => c.addAll(FILES.map((f) => new Request(f, { cache: 'reload' })))));
});

self.addEventListener('activate', (event) => {
  event.waitUntil((async () => {
    // Only this app's older caches: other apps on the same origin keep theirs.
    for (const key of await caches.keys()) if (key.startsWith(PREFIX) && key !== CACHE) await caches.delete(key);
    await self.clients.claim();
  })());
});

// The app's page, whatever its query (`?bundle=`): a window showing it is a tankseg tab. Other
// windows of the origin (another app's pages) run none of tankseg's scripts.
const APP_PAGES = ['./', 'index.html'].map((p) => new URL(p, self.location).href);
function isTanksegTab(client) {
  const url = new URL(client.url);
  url.search = '';
  url.hash = '';
  return APP_PAGES.includes(url.href);
}

// The new version takes over only when one tab asks and it is the only tankseg tab: a second one
// would go on running the old version's scripts with the new version's workers and wasm.
self.addEventListener('message', (event) => {
  if (event.data !== 'activate-new-version') return;
  event.waitUntil((async () => {
    const windows = await self.clients.matchAll({ type: 'window', includeUncontrolled: true });
    const others = windows.filter((c) => c.id !== event.source.id && isTanksegTab(c)).length;
    if (others === 0) await self.skipWaiting();
    else event.source.postMessage({ type: 'close-other-tabs', others });
  })());
});

function isolated(response) {
  if (response.status === 0 || response.type === 'opaque') return response;
  const headers = new Headers(response.headers);
  headers.set('Cross-Origin-Opener-Policy', 'same-origin');
  headers.set('Cross-Origin-Embedder-Policy', 'require-corp');
  headers.set('Cross-Origin-Resource-Policy', 'same-origin');
  return new Response(response.body, { status: response.status, statusText: response.statusText, headers });
}

self.addEventListener('fetch', (event) => {
  const url = new URL(event.request.url);
  if (event.request.method !== 'GET' || url.origin !== self.location.origin) return;
  event.respondWith((async () => {
    const cache = await caches.open(CACHE);
    // The app's own files from this version's cache; anything else (a ?bundle=, a scan) from the network.
    const cached = await cache.match(event.request, { ignoreSearch: event.request.mode === 'navigate' });
    return isolated(cached || await fetch(event.request));
  })());
});
