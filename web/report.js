// Pictures of the view: *Save view as image* (the canvas with its labels, marks, legend and a
// caption, as PNG), and the standalone report's snapshots: the view flown to each deformation and
// an overview, rendered when the report is made and embedded in it, so that it shows them on a PC
// without WebGL2, and prints them.

import { $, state } from './state.js';
import { frameAtRest, isolate, requestRender } from './view.js';
import { baseName, download } from './panel.js';
import { keyOf, statusText, noteOn } from './notes.js';

/// Deformations pictured in a report, beyond the limit first (the graded order): more would make
/// the report heavy and its making slow under software WebGL.
export const MAX_SNAPSHOTS = 24;
/// A snapshot's width, pixels (JPEG): enough to see a dent and its mark, ~60 kB each.
const SNAPSHOT_PX = 800;

/// The view as an image: the canvas, the dimension labels and marks drawn over it, the legend of
/// the classes shown (`legend`) and a caption; `width` pixels wide (null: the canvas's own size).
function composite(width, caption, { legend = true } = {}) {
  const canvas = $('canvas');
  const scale = width ? width / canvas.width : 1;
  const out = document.createElement('canvas');
  out.width = Math.round(canvas.width * scale);
  out.height = Math.round(canvas.height * scale);
  const g = out.getContext('2d');
  g.drawImage(canvas, 0, 0, out.width, out.height);
  const ratio = (window.devicePixelRatio || 1) * scale;
  const box = canvas.getBoundingClientRect();
  g.font = `600 ${Math.round(12 * ratio)}px system-ui, sans-serif`;
  g.textBaseline = 'middle';
  // Every label and mark shown over the canvas, where it shows.
  for (const el of document.querySelectorAll('#labels .dim, #marks .mark')) {
    if (el.hidden || Number(el.style.opacity || 1) <= 0) continue;
    const r = el.getBoundingClientRect();
    const x = (r.left - box.left) * ratio;
    const y = (r.top - box.top) * ratio;
    g.globalAlpha = Number(el.style.opacity || 1);
    g.fillStyle = 'rgba(10, 12, 16, 0.78)';
    g.fillRect(x, y, r.width * ratio, r.height * ratio);
    g.fillStyle = getComputedStyle(el).color;
    g.fillText(el.textContent, x + 5 * ratio, y + (r.height * ratio) / 2);
  }
  g.globalAlpha = 1;
  drawCompass(g, box, ratio);
  // The legend: the classes drawn, with their colours.
  const shown = legend ? state.classes.filter((c) => !((state.hiddenMask >> c.slot) & 1) && state.result?.counts[c.slot]) : [];
  const line = 16 * ratio;
  g.font = `${Math.round(12 * ratio)}px system-ui, sans-serif`;
  const legendWidth = 150 * ratio;
  g.fillStyle = 'rgba(16, 18, 24, 0.85)';
  if (shown.length) g.fillRect(out.width - legendWidth - 8 * ratio, 8 * ratio, legendWidth, line * shown.length + 8 * ratio);
  shown.forEach((c, i) => {
    const y = 12 * ratio + i * line;
    g.fillStyle = c.colour;
    g.fillRect(out.width - legendWidth, y + 2 * ratio, 10 * ratio, 10 * ratio);
    g.fillStyle = '#e6e8ee';
    g.fillText(c.name, out.width - legendWidth + 16 * ratio, y + 7 * ratio);
  });
  if (caption) {
    g.fillStyle = 'rgba(16, 18, 24, 0.85)';
    g.fillRect(0, out.height - line - 8 * ratio, out.width, line + 8 * ratio);
    g.fillStyle = '#e6e8ee';
    g.fillText(caption, 8 * ratio, out.height - line / 2 - 4 * ratio);
  }
  return out;
}

/// The compass as the view shows it (its SVG, mapped from its view box onto the image).
function drawCompass(g, canvasBox, ratio) {
  const svg = $('compass');
  if (svg.hasAttribute('hidden')) return;
  const r = svg.getBoundingClientRect();
  const [vx, vy, vw, vh] = svg.getAttribute('viewBox').split(/\s+/).map(Number);
  const at = (x, y) => [
    (r.left - canvasBox.left + ((x - vx) / vw) * r.width) * ratio,
    (r.top - canvasBox.top + ((y - vy) / vh) * r.height) * ratio,
  ];
  const num = (el, a) => Number(el.getAttribute(a));
  g.lineWidth = 3 * ratio;
  g.lineCap = 'round';
  for (const line of svg.querySelectorAll('line')) {
    g.strokeStyle = getComputedStyle(line).stroke;
    g.beginPath();
    g.moveTo(...at(num(line, 'x1'), num(line, 'y1')));
    g.lineTo(...at(num(line, 'x2'), num(line, 'y2')));
    g.stroke();
  }
  g.textAlign = 'center';
  for (const t of svg.querySelectorAll('text')) {
    if (t.hasAttribute('hidden')) continue;
    g.fillStyle = getComputedStyle(t).fill;
    g.fillText(t.textContent, ...at(num(t, 'x'), num(t, 'y')));
  }
  g.textAlign = 'start';
}

function caption() {
  const r = state.result;
  const title = [$('info').textContent || r?.name, `tankseg ${state.page.version()}`].filter(Boolean);
  return `${title.join(' · ')} · ${new Date().toISOString().slice(0, 10)}`;
}

/// *Save view as image*: the view as it is, labels, marks and legend with it, as PNG.
export async function saveViewImage() {
  await frameAtRest();
  const out = composite(null, caption());
  const blob = await new Promise((resolve) => out.toBlob(resolve, 'image/png'));
  download(`${baseName()}-view.png`, blob);
}

/// The report's pictures: an overview (the reset view) and, for each of the first MAX_SNAPSHOTS
/// deformations, the view flown to it with its mark; the camera, the member shown alone and the
/// mark are put back after. `progress(k, n)` says how far.
export async function takeSnapshots(progress) {
  const v = state.viewer;
  if (!v.has_view()) return { overview: null, findings: {} };
  const camera = v.camera_state();
  const alone = v.isolated();
  // A finding's picture needs no legend (its caption names the plate); the overview has one.
  const shot = (legend) => composite(SNAPSHOT_PX, null, { legend }).toDataURL('image/jpeg', 0.82);
  // Points drawn larger for the pictures: a dent seen from a few metres in a sampled cloud is
  // otherwise a scatter of dots.
  const size = Number($('point-size').value);
  const ratio = window.devicePixelRatio || 1;
  v.set_point_size(Math.max(size, 4), ratio);
  try {
    isolate('');
    v.clear_marker();
    v.view(state.page.View.Reset);
    await frameAtRest();
    const overview = shot(true);
    const findings = {};
    const defs = state.result.report.deformations.slice(0, MAX_SNAPSHOTS);
    for (const [k, d] of defs.entries()) {
      progress?.(k, defs.length);
      const radius = 0.5 * Math.max(...d.extent_m) + 0.15;
      if (!v.focus(d.surface, d.instance || 0, d.centre[0], d.centre[1], d.centre[2], radius)) continue;
      await frameAtRest();
      findings[keyOf(d)] = shot(false);
    }
    return { overview, findings };
  } finally {
    v.set_point_size(size, ratio);
    v.clear_marker();
    if (camera.length) v.set_camera_state(camera);
    isolate(alone ?? '');
    requestRender();
  }
}

/// The snapshots a standalone report carries (null elsewhere).
function embeddedSnapshots() {
  const el = document.getElementById('tankseg-snapshots');
  if (!el) return null;
  try {
    return JSON.parse(el.textContent);
  } catch {
    return null;
  }
}

const mm = (m) => (m * 1000).toFixed(0);

/// The report's findings, each with its picture: number, member, where in the ship's terms, depth
/// ± and limit, the inspector's status and note. Shown only in a standalone report that has
/// pictures.
export function renderSnapshots() {
  const snaps = embeddedSnapshots();
  const section = $('snapshots');
  const r = state.result?.report;
  section.hidden = !snaps || !r;
  if (section.hidden) return;
  const names = Object.fromEntries((r.members ?? []).map((m) => [m.id, m.name]));
  const figures = r.deformations.map((d, i) => {
    const src = snaps.findings?.[keyOf(d)];
    if (!src) return null;
    const fig = document.createElement('figure');
    fig.className = 'snapshot';
    const img = Object.assign(document.createElement('img'), { src, alt: `Deformation ${i + 1}: ${d.location}` });
    const cap = document.createElement('figcaption');
    const n = noteOn('deformation', keyOf(d));
    const grade = d.exceeds_limit ? 'exceeded' : d.verifiable === false ? 'cannot be verified' : 'within the limit';
    const lines = [
      `${i + 1}. ${names[d.member] ?? d.surface}${d.frame_number ? ` (${d.frame_number})` : ''}`,
      d.location,
      `depth ${d.depth_m >= 0 ? '+' : '−'}${mm(Math.abs(d.depth_m))} mm${d.depth_uncertainty_m ? ` ± ${mm(d.depth_uncertainty_m)}` : ''}, `
        + `limit ${mm(d.limit_m)} mm: ${grade}; ${d.area_m2.toFixed(2)} m²`,
      `status: ${n ? statusText(n).replace(' ✎', '') : 'open (not reviewed)'}${n?.text ? ` — ${n.text}` : ''}`,
    ];
    cap.replaceChildren(...lines.map((t, k) => Object.assign(document.createElement(k ? 'div' : 'strong'), { textContent: t })));
    fig.append(img, cap);
    return fig;
  }).filter(Boolean);
  $('snapshot-list').replaceChildren(...figures);
  const more = r.deformations.length - figures.length;
  $('snapshot-note').textContent = more > 0
    ? `${more} more deformation${more > 1 ? 's' : ''} without a picture (the first ${MAX_SNAPSHOTS} are pictured): see the Deformations table.`
    : '';
  const overview = $('overview');
  overview.hidden = !snaps.overview || state.viewer.has_view();
  if (snaps.overview) overview.querySelector('img').src = snaps.overview;
}
