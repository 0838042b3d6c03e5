// Files into the page: the file picker and drag and drop. A bundle opens read-only; a scan is read
// and segmented at once.

import { $, state, store, showError, showNotice } from './state.js';
import { cancel, runDemo, runFile } from './compute.js';
import { isBundle, openBundle } from './share.js';

async function chooseFile(file) {
  if (!file) return;
  if (await isBundle(file)) {
    await openBundle(new Uint8Array(await file.arrayBuffer()), file.name);
    return;
  }
  if (state.readOnly) {
    showError('This page shows a shared result (read-only): open tankseg itself to segment a scan.');
    return;
  }
  state.pendingFile = file;
  // A new scan's way up and unit are found from it again.
  $('up').value = 'auto';
  $('units').value = 'auto';
  $('source').textContent = `${file.name} (${(file.size / 1e6).toFixed(1)} MB)`;
  runFile(file);
}

export function bindInput() {
  const input = $('file-input');
  // Every extension the readers know, and bundles.
  input.accept = `${state.page.scan_accept()},.tankseg`;
  input.onchange = (e) => {
    chooseFile(e.target.files[0]);
    e.target.value = '';
  };
  // A file chosen while the page was starting (the button is there before the page module is).
  if (input.files.length) input.onchange({ target: input });
  $('open-label').onkeydown = (e) => {
    if (e.key === 'Enter' || e.key === ' ') {
      e.preventDefault();
      input.click();
    }
  };
  let depth = 0;
  window.addEventListener('dragenter', (e) => {
    e.preventDefault();
    depth++;
    $('drop-hint').hidden = false;
  });
  window.addEventListener('dragleave', () => {
    if (--depth <= 0) {
      depth = 0;
      $('drop-hint').hidden = true;
    }
  });
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    depth = 0;
    $('drop-hint').hidden = true;
    chooseFile(e.dataTransfer.files[0]);
  });
  const side = $('side');
  side.value = store.get('side', 'starboard');
  side.onchange = () => {
    store.set('side', side.value);
    // The result shown keeps its side until it is run again: say so, and how.
    const shown = state.result && !state.readOnly ? state.result.report.input.side : null;
    showNotice(shown && shown !== side.value
      ? `The result shown was segmented as a ${shown} tank. Run segments it again as a ${side.value} tank (fore and aft, and the two sides, change places).`
      : '');
  };
  $('run').onclick = () => (state.pendingFile ? runFile(state.pendingFile) : runDemo());
  $('cancel').onclick = cancel;
  $('error-close').onclick = () => { $('error').hidden = true; };
}
