// The 3D view: the render loop, camera input, colouring, and the dimension labels (page text over
// the canvas, placed where the page module projects them).

import { $, state, store, showError } from './state.js';

/// Draws a frame at the next animation frame (once, however often asked).
export function requestRender() {
  const r = state.render;
  if (r.requested) return;
  r.requested = true;
  requestAnimationFrame((now) => {
    r.requested = false;
    // The last moving frame took until this one could start: that is its cost.
    if (r.movingDrawnAt) paceMovingFrame(now - r.movingDrawnAt);
    r.movingDrawnAt = 0;
    resizeCanvas();
    state.viewer.render(r.moving);
    if (r.moving) r.movingDrawnAt = now;
    positionLabels();
    placeCompass();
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

/// Segment colours, height, the scan's own intensity (as grey) or RGB, the deviation from the
/// plates, or its change since a previous survey (with their legend).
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
      segment: ColourMode.Segment, height: ColourMode.Height, intensity: ColourMode.File, rgb: ColourMode.File, deviation: ColourMode.Deviation, change: ColourMode.Change,
    }[mode] ?? ColourMode.Segment);
    $('deviation-legend').hidden = mode !== 'deviation' && mode !== 'change';
    $('deviation-hint').textContent = mode === 'change'
      ? 'since the previous survey: blue: moved away from the tank · red: into it · grey: not seen in both'
      : 'blue: away from the tank · red: into it · grey: off the plates';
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
  // Their sizes, once (the text does not change while they move), for keeping them apart.
  state.labelSizes = [...$('labels').children].map((d) => [d.offsetWidth, d.offsetHeight]);
  positionLabels();
}

/// Which label gives way where two would overlap: a spacing beyond the drawing's tolerance is
/// kept first, then the webframes' and stringer decks' before the stiffeners'.
const LABEL_RANK = { webframe: 1, stringer: 1, stiffener: 2 };

function positionLabels() {
  if (!state.dimensions.length) return;
  const xy = state.viewer.label_positions(window.devicePixelRatio || 1);
  // None without a view (no WebGL2): the labels stay hidden.
  if (!xy.length) return;
  const nodes = $('labels').children;
  const sizes = state.labelSizes ?? [];
  const order = [...state.dimensions.keys()]
    .filter((i) => xy[3 * i + 2] > 0)
    .sort((a, b) => {
      const rank = (i) => (state.dimensions[i].out ? 0 : LABEL_RANK[state.dimensions[i].kind] ?? 3);
      return rank(a) - rank(b) || a - b;
    });
  // A label that would overlap one kept already, or a box over the view (the legend, the
  // compass, the notices), moves a line up or down; where both are taken it is hidden, not drawn
  // over the other.
  const stage = $('canvas').getBoundingClientRect();
  const kept = [...document.querySelectorAll('.stage > .legend-box, .stage > .compass, .stage > .pick-box, .stage > .isolated, .stage > .drawn, .stage > .welcome, .stage > .deviation-legend')]
    .filter((el) => !el.hasAttribute('hidden'))
    .map((el) => el.getBoundingClientRect())
    .filter((r) => r.width > 0)
    .map((r) => [r.left - stage.left, r.top - stage.top, r.right - stage.left, r.bottom - stage.top]);
  const shift = new Map();
  for (const i of order) {
    const [w, h] = sizes[i] ?? [0, 0];
    const [x, y] = [xy[3 * i], xy[3 * i + 1]];
    const free = [0, -(h + 3), h + 3].find((dy) => {
      const box = [x - w / 2 - 2, y + dy - h / 2 - 1, x + w / 2 + 2, y + dy + h / 2 + 1];
      if (kept.some((k) => box[0] < k[2] && k[0] < box[2] && box[1] < k[3] && k[1] < box[3])) return false;
      kept.push(box);
      return true;
    });
    if (free !== undefined) shift.set(i, free);
  }
  for (let i = 0; i < nodes.length; i++) {
    const [x, y0, opacity] = [xy[3 * i], xy[3 * i + 1], xy[3 * i + 2]];
    const y = y0 + (shift.get(i) ?? 0);
    nodes[i].style.transform = `translate(${x.toFixed(1)}px, ${y.toFixed(1)}px) translate(-50%, -50%)`;
    nodes[i].style.opacity = opacity.toFixed(2);
    nodes[i].hidden = !shift.has(i);
  }
}

/// The compass: which way the bow and the ship's port and starboard sides point on the screen.
/// The tank frame is right-handed with z up and x toward the bow, so +y is port.
function placeCompass() {
  const axes = state.viewer.tank_axes(window.devicePixelRatio || 1);
  const svg = $('compass');
  const none = axes.length < 4 || !state.result;
  svg.toggleAttribute('hidden', none);
  if (none) return;
  const longest = Math.max(Math.hypot(axes[0], axes[1]), Math.hypot(axes[2], axes[3]), 1e-6);
  const arrow = (id, dx, dy) => {
    const [x, y] = [(dx / longest) * 26, (dy / longest) * 26];
    Object.entries({ x1: 0, y1: 0, x2: x, y2: y }).forEach(([k, v]) => $(id).setAttribute(k, v.toFixed(1)));
    // The label beyond the arrow's tip; an axis seen end-on has none (its two ends would share
    // the middle).
    const t = $(`${id}-t`);
    const len = Math.hypot(x, y);
    t.toggleAttribute('hidden', len < 6);
    t.setAttribute('x', (x * (1 + 11 / Math.max(len, 1e-6))).toFixed(1));
    t.setAttribute('y', (y * (1 + 11 / Math.max(len, 1e-6))).toFixed(1));
  };
  arrow('compass-fore', axes[0], axes[1]);
  arrow('compass-port', axes[2], axes[3]);
  arrow('compass-stbd', -axes[2], -axes[3]);
}

/// Moving frames slower than this lower the points drawn while moving; faster than the second,
/// raise them back (software WebGL: a drag of ten steps took 34 s at the full moving budget).
const SLOW_FRAME_MS = 50;
const FAST_FRAME_MS = 20;

/// Paces the moving budget by what a moving frame took (`dt`, ms: from its start to the next
/// frame's).
function paceMovingFrame(dt) {
  const r = state.render;
  const v = state.viewer;
  // Pacing starts from the points there are: a budget above them draws them all anyway.
  const budget = Math.min(v.moving_budget(), v.point_count());
  r.movingFrames = [...(r.movingFrames ?? []).slice(-19), dt];
  // At most halved a frame: one slow frame may be the page busy, not the points.
  if (dt > SLOW_FRAME_MS) v.set_moving_budget(Math.round(budget * Math.max(0.5, Math.min(0.8, SLOW_FRAME_MS / dt))));
  else if (dt < FAST_FRAME_MS) v.set_moving_budget(Math.round(budget * 1.25));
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
  for (const b of document.querySelectorAll('.view-controls button[data-view]')) {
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
  // The first visit says what to do; it goes once dismissed or once a scan is opened.
  $('welcome').hidden = store.get('welcomed', '') === 'yes' || state.readOnly;
  $('welcome-close').onclick = () => {
    store.set('welcomed', 'yes');
    $('welcome').hidden = true;
  };
}
