// The paper's Table I for a fleet in the page (issue 32 §1): *Open several…* reports and bundles
// of sister tanks, one table against the drawing (the page module's, as `tankseg table` makes
// it); each cell opens its tank where it came in a bundle.

import { $, state, showError } from './state.js';
import { openBundle } from './share.js';

export function bindFleet() {
  $('fleet-open').onclick = () => $('fleet-file').click();
  $('fleet-file').onchange = async () => {
    const files = [...$('fleet-file').files];
    $('fleet-file').value = '';
    if (files.length) await openSeveral(files);
  };
}

/// The drawing values in the page: the table's where no bundle carries one.
function typedDrawing() {
  const v = (id) => $(id).value.trim();
  return { webframe_spacing_m: v('cad-webframe'), stringer_spacings_m: v('cad-stringers'), stiffener_spacing_m: v('cad-stiffener'), tolerance_m: v('cad-tolerance') };
}

/// Tables `files` (File objects: report.json files and .tankseg bundles).
export async function openSeveral(files) {
  const bytes = await Promise.all(files.map(async (f) => new Uint8Array(await f.arrayBuffer())));
  let out;
  try {
    out = JSON.parse(state.page.fleet_table(bytes, files.map((f) => f.name), JSON.stringify(typedDrawing())));
  } catch (e) {
    showError(`cannot table these tanks: ${e.message || e}`);
    return;
  }
  renderFleet(out, files, bytes);
  $('fleet-dialog').showModal();
}

const signed = (v) => {
  const t = Math.abs(v).toFixed(3);
  return Number(t) === 0 ? t : `${v > 0 ? '+' : '−'}${t}`;
};

function renderFleet({ table, legend, bundles }, files, bytes) {
  const head = $('fleet-table').tHead.rows[0];
  head.replaceChildren(...['Spacing', 'Drawing', ...table.tanks].map((name) => {
    const th = document.createElement('th');
    th.textContent = name; // text, never markup: names come from someone's bundle
    return th;
  }));
  const body = $('fleet-table').tBodies[0];
  body.replaceChildren();
  for (const row of table.rows) {
    const tr = body.insertRow();
    tr.insertCell().textContent = row.label;
    tr.insertCell().textContent = row.drawing_m == null ? '—' : row.drawing_m.toFixed(3);
    row.cells.forEach((c, k) => {
      const td = tr.insertCell();
      if (!c) {
        td.textContent = '—';
        td.className = 'none';
      } else {
        const dev = c.deviation_m == null ? '' : ` (${signed(c.deviation_m)})`;
        td.textContent = `${c.value_m.toFixed(3)}${dev}${c.beyond_tolerance ? '*' : c.doubted ? '?' : ''}`;
        td.className = c.beyond_tolerance ? 'out' : c.doubted ? 'doubted' : '';
      }
      if (bundles[k]) {
        td.classList.add('link');
        td.title = `Open ${files[k].name}`;
        td.onclick = async () => {
          $('fleet-dialog').close();
          await openBundle(bytes[k], files[k].name);
        };
      } else {
        td.title = `${files[k].name}: a report.json (no points to open)`;
      }
    });
  }
  $('fleet-legend').textContent = legend;
}
