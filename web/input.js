// Files into the page: the file picker and drag and drop. A bundle opens read-only; a scan is read
// and segmented at once.

import { $, state, store, showError, showNotice } from './state.js';
import { cancel, runDemo, runFile } from './compute.js';
import { isBundle, openBundle } from './share.js';
import { showSource } from './results.js';

/// Asks which side's tank a new scan is (the last answer first, focused): a starboard tank run as
/// port has fore and aft swapped, and nothing in a scan says which it is. Resolves to the side, or
/// null where the user cancels.
function askSide(file) {
  const dialog = $('side-dialog');
  const last = store.get('side', 'starboard');
  $('side-file').textContent = `${file.name} (${(file.size / 1e6).toFixed(1)} MB)`;
  const buttons = [$('side-starboard'), $('side-port')];
  // The last choice first in the row, and focused: Enter takes it.
  if (last === 'port') buttons.reverse();
  $('side-cancel').before(...buttons);
  dialog.showModal();
  buttons[0].focus();
  return new Promise((resolve) => {
    const answer = (side) => () => {
      dialog.close();
      resolve(side);
    };
    for (const b of buttons) b.onclick = answer(b.dataset.side);
    $('side-cancel').onclick = answer(null);
    dialog.oncancel = answer(null);
  });
}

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
  const side = await askSide(file);
  if (!side) {
    showSource();
    return;
  }
  $('side').value = side;
  store.set('side', side);
  store.set('welcomed', 'yes');
  $('welcome').hidden = true;
  showNotice('');
  state.pendingFile = file;
  // A new scan's way up and unit are found from it again.
  $('up').value = 'auto';
  $('units').value = 'auto';
  $('source').textContent = `${file.name} (${(file.size / 1e6).toFixed(1)} MB), a ${side} tank`;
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
