// The 3D view: the render loop, camera input, colouring, and the dimension labels (page text over
// the canvas, placed where the page module projects them).

import { $, state, store, showError } from './state.js';

/// Draws a frame at the next animation frame (once, however often asked).
export function requestRender() {
  const r = state.render;
  if (r.requested) return;
  r.requested = true;
  requestAnimationFrame(() => {
    r.requested = false;
    resizeCanvas();
    state.viewer.render(r.moving);
    positionLabels();
    for (const place of r.overlays) place();
    showDrawn();
    if (!r.moving) r.atRest.splice(0).forEach((resolve) => resolve());
  });
}

/// Resolves once the view has drawn a whole frame (the camera at rest, every point the budget
/// allows) after this call: what a snapshot or a test waits for, rather than a guess of time.
export function frameAtRest() {
  return new Promise((resolve) => {
    state.render.atRest.push(resolve);
    requestRender();
  });
}

/// Says how many points are drawn when the cloud is over the GPU point budget.
function showDrawn() {
  const v = state.viewer;
  const el = $('drawn');
  el.hidden = !v.level_of_detail();
  if (el.hidden) return;
  const n = (x) => x.toLocaleString('en-US').replace(/,/g, ' ');
  el.textContent = `${n(v.drawn_points())} of ${n(v.point_count())} points drawn `
    + `(GPU budget ${n(v.point_budget())}): the nearest at full density`;
}

/// Marks the camera as moving (a sample is drawn) until it rests for a moment.
function motion() {
  const r = state.render;
  r.moving = true;
  clearTimeout(r.timer);
  r.timer = setTimeout(() => {
    r.moving = false;
    requestRender();
  }, 200);
  requestRender();
}

function resizeCanvas() {
  const c = $('canvas');
  const ratio = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(c.clientWidth * ratio));
  const h = Math.max(1, Math.round(c.clientHeight * ratio));
  if (c.width !== w || c.height !== h) {
    c.width = w;
    c.height = h;
    state.viewer.resize(w, h);
  }
}

/// Segment colours, height, the scan's own intensity (as grey) or RGB, or the deviation from the
/// plates (with its legend).
export function applyColouring() {
  const { viewer, result } = state;
  const { ColourMode } = state.page;
  const mode = $('colour-by').value;
  try {
    if (mode === 'intensity' && result && result.intensity) {
      const v = result.intensity;
      const grey = new Uint8Array(v.length * 3);
      for (let i = 0; i < v.length; i++) grey[3 * i] = grey[3 * i + 1] = grey[3 * i + 2] = Math.round(v[i] * 255);
      viewer.set_file_colours(grey);
    } else if (mode === 'rgb' && result && result.colour) {
      viewer.set_file_colours(result.colour);
    }
    viewer.set_colour_mode({
      segment: ColourMode.Segment, height: ColourMode.Height, intensity: ColourMode.File, rgb: ColourMode.File, deviation: ColourMode.Deviation,
    }[mode] ?? ColourMode.Segment);
    $('deviation-legend').hidden = mode !== 'deviation';
    showHeightScale(mode === 'height');
  } catch (e) {
    showError(`cannot colour the points this way: ${e.message || e}`);
    viewer.set_colour_mode(ColourMode.Segment);
    $('deviation-legend').hidden = true;
    $('height-legend').hidden = true;
  }
  requestRender();
}

/// Shows the member report.json names `id` alone in the view ('' or null: every point again);
/// false where the result has no points of it.
export function isolate(id) {
  const ok = state.viewer.isolate(id ?? '');
  sayIsolated();
  return ok;
}

/// Shows the member `id` alone with the camera where it sees all of it.
export function showMember(id) {
  const ok = state.viewer.show_member(id);
  sayIsolated();
  return ok;
}

/// Says which member is shown alone, with the way back.
function sayIsolated() {
  const alone = state.viewer.isolated();
  const member = alone && (state.result?.report.members ?? []).find((m) => m.id === alone);
  $('isolated').hidden = !alone;
  $('isolated-name').textContent = alone ? `Showing ${member ? member.name : alone} alone.` : '';
  requestRender();
}

/// The Height colours' scale under the view: the heights shown full blue and full red.
function showHeightScale(on) {
  $('height-legend').hidden = !on;
  if (!on) return;
  const scale = JSON.parse(state.viewer.height_scale());
  if (!scale) {
    $('height-legend').hidden = true;
    return;
  }
  const { lo_m: lo, hi_m: hi, above_bottom: above } = scale;
  $('height-lo').textContent = `${lo.toFixed(1)} m`;
  $('height-hi').textContent = `${hi.toFixed(1)} m`;
  $('height-note').textContent = above ? 'height above the bottom (tank top)' : 'height in the scan’s own z: the bottom was not found';
}

/// The dimension labels of the result shown (their text and out-of-tolerance flags).
export function renderLabels() {
  $('labels').replaceChildren(...state.dimensions.map((l) => {
    const d = document.createElement('div');
    d.className = `dim ${l.kind}${l.out ? ' out' : ''}`;
    d.textContent = l.text;
    return d;
  }));
  positionLabels();
}

function positionLabels() {
  if (!state.dimensions.length) return;
  const xy = state.viewer.label_positions(window.devicePixelRatio || 1);
  // None without a view (no WebGL2): the labels stay hidden.
  if (!xy.length) return;
  const nodes = $('labels').children;
  for (let i = 0; i < nodes.length; i++) {
    const [x, y, opacity] = [xy[3 * i], xy[3 * i + 1], xy[3 * i + 2]];
    nodes[i].style.transform = `translate(${x.toFixed(1)}px, ${y.toFixed(1)}px) translate(-50%, -50%)`;
    nodes[i].style.opacity = opacity.toFixed(2);
    nodes[i].hidden = !(opacity > 0);
  }
}

/// Camera input (drag, wheel, keys, the view buttons) and the view's controls.
export function bindView() {
  const { viewer } = state;
  const c = $('canvas');
  let drag = null;
  c.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey || e.button === 1 };
    c.setPointerCapture(e.pointerId);
  });
  c.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const ratio = window.devicePixelRatio || 1;
    const dx = (e.clientX - drag.x) * ratio;
    const dy = (e.clientY - drag.y) * ratio;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) viewer.pan(dx, dy);
    else viewer.orbit(dx, dy);
    motion();
  });
  const end = () => { drag = null; };
  c.addEventListener('pointerup', end);
  c.addEventListener('pointercancel', end);
  c.addEventListener('contextmenu', (e) => e.preventDefault());
  c.addEventListener('wheel', (e) => {
    e.preventDefault();
    viewer.zoom(-Math.sign(e.deltaY) * Math.min(3, Math.abs(e.deltaY) / 100 || 1));
    motion();
  }, { passive: false });
  c.addEventListener('keydown', (e) => {
    const step = 40;
    const keys = {
      ArrowLeft: () => viewer.orbit(-step, 0), ArrowRight: () => viewer.orbit(step, 0),
      ArrowUp: () => viewer.orbit(0, -step), ArrowDown: () => viewer.orbit(0, step),
      '+': () => viewer.zoom(1), '=': () => viewer.zoom(1), '-': () => viewer.zoom(-1),
    };
    if (keys[e.key]) {
      e.preventDefault();
      keys[e.key]();
      motion();
    }
  });
  const { View } = state.page;
  const views = { reset: View.Reset, top: View.Top, side: View.Side, end: View.End };
  for (const b of document.querySelectorAll('[data-view]')) {
    b.onclick = () => {
      viewer.view(views[b.dataset.view]);
      requestRender();
    };
  }
  const size = $('point-size');
  size.value = store.get('pointSize', '2');
  const applySize = () => {
    viewer.set_point_size(Number(size.value), window.devicePixelRatio || 1);
    store.set('pointSize', size.value);
    requestRender();
  };
  size.oninput = applySize;
  applySize();
  $('colour-by').onchange = applyColouring;
  $('cutaway').onchange = (e) => {
    viewer.set_cutaway(e.target.checked);
    requestRender();
  };
  $('outlines').onchange = (e) => {
    viewer.set_outlines(e.target.checked);
    requestRender();
  };
  $('show-all').onclick = () => isolate('');
  $('stiffener-spacings').onchange = (e) => {
    viewer.set_stiffener_spacings(e.target.checked);
    requestRender();
  };
  new ResizeObserver(() => requestRender()).observe(c);
}
