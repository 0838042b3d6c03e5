// The service worker: the app's files cached on the first visit, so the app (demo tank included)
// loads and runs with no network; and the isolation headers added to every response, so threads
// work on static hosts that cannot send them. scripts/build.sh fills in VERSION (a hash of the
// files) and FILES.
//
// A new version installs beside the old one and waits: the page offers a reload, and only then
// does the new worker take over and drop the old cache — one version's files at a time, never a mix.

const VERSION = '%VERSION%';
const FILES = %FILES%;
const CACHE = `tankseg-${VERSION}`;

self.addEventListener('install', (event) => {
  event.waitUntil(caches.open(CACHE).then((c) => c.addAll(FILES)));
});

self.addEventListener('activate', (event) => {
  event.waitUntil((async () => {
    for (const key of await caches.keys()) if (key !== CACHE) await caches.delete(key);
    await self.clients.claim();
  })());
});

self.addEventListener('message', (event) => {
  if (event.data === 'activate-new-version') self.skipWaiting();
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
