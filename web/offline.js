// The service worker (sw.js) makes the app work offline and isolated on any host. A new version
// waits until the user reloads for it (one version's files at a time, never a mix).

import { $ } from './state.js';

export async function registerServiceWorker() {
  if (!('serviceWorker' in navigator) || !/^https?:$/.test(location.protocol)) return;
  let updating = false;
  const offer = (waiting) => {
    const note = $('update-note');
    note.textContent = 'A new version of tankseg is ready. ';
    note.hidden = false;
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = 'Reload to update';
    b.onclick = () => {
      updating = true;
      waiting.postMessage('activate-new-version');
    };
    note.append(b);
  };
  navigator.serviceWorker.addEventListener('message', (e) => {
    if (e.data && e.data.type === 'close-other-tabs') {
      updating = false;
      const n = e.data.others;
      $('update-note').firstChild.textContent = `A new version of tankseg is ready: close the other ${n} tankseg tab${n > 1 ? 's' : ''} first (each would keep running the old version), then `;
    }
  });
  try {
    const reg = await navigator.serviceWorker.register('sw.js');
    navigator.serviceWorker.addEventListener('controllerchange', () => { if (updating) location.reload(); });
    const track = (w) => w && w.addEventListener('statechange', () => {
      if (w.state === 'installed' && navigator.serviceWorker.controller) offer(w);
    });
    // The browser may have found the new version before this ran: waiting, or still installing.
    if (reg.waiting && navigator.serviceWorker.controller) offer(reg.waiting);
    track(reg.installing);
    reg.addEventListener('updatefound', () => track(reg.installing));
    // A host without the isolation headers: once the worker adds them, one reload gives threads.
    if (!crossOriginIsolated && !navigator.serviceWorker.controller && !sessionStorage.getItem('tankseg.isolation-reload')) {
      await navigator.serviceWorker.ready;
      sessionStorage.setItem('tankseg.isolation-reload', '1');
      location.reload();
    }
  } catch (e) {
    console.warn('no service worker (the app will not work offline):', e);
  }
}
