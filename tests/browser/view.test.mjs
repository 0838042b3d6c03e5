// The 3D view as a new user meets it, in a real Chromium: the first screen, views that fill the
// canvas and follow its shape, labels that never overlap, the compass, and the points drawn while
// moving paced by the frame time under software WebGL.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { appSession, settle, snapshotCanvas } from './harness.mjs';

let session;
let page;
before(async () => {
  session = await appSession();
  ({ page } = session.app);
});
after(() => session?.close());

/// The share of the canvas's width and height the drawn cloud spans (pixels unlike the
/// background), from the canvas's own pixels.
async function drawnSpan(p) {
  await settle(p);
  await snapshotCanvas(p);
  return p.evaluate(() => {
    const { px, width, height } = window.canvasSnapshot;
    const c = { width, height };
    // The clear colour (0.06, 0.07, 0.09).
    const bg = [15, 18, 23];
    let [x0, x1, y0, y1] = [c.width, -1, c.height, -1];
    for (let i = 0; i < px.length; i += 4) {
      if (bg.every((v, k) => Math.abs(px[i + k] - v) <= 3)) continue;
      const x = (i / 4) % c.width;
      const y = Math.floor(i / 4 / c.width);
      [x0, x1, y0, y1] = [Math.min(x0, x), Math.max(x1, x), Math.min(y0, y), Math.max(y1, y)];
    }
    return { w: (x1 - x0 + 1) / c.width, h: (y1 - y0 + 1) / c.height };
  });
}

/// The dimension labels shown, with their boxes.
function shownLabels(p) {
  return p.$$eval('#labels .dim', (ds) => ds.filter((d) => !d.hidden && Number(d.style.opacity) > 0).map((d) => {
    const r = d.getBoundingClientRect();
    return { text: d.textContent, box: [r.left, r.top, r.right, r.bottom] };
  }));
}

function overlapping(labels) {
  const out = [];
  labels.forEach((a, i) => labels.slice(i + 1).forEach((b) => {
    if (a.box[0] < b.box[2] && b.box[0] < a.box[2] && a.box[1] < b.box[3] && b.box[1] < a.box[3]) out.push(`${a.text} / ${b.text}`);
  }));
  return out;
}

test('the first screen says what to do, once', async () => {
  assert.equal(await page.isVisible('#welcome'), true);
  assert.match(await page.textContent('#welcome'), /Drop a scan of a cargo tank here.*which side’s tank/s);
  await page.click('#welcome-close');
  assert.equal(await page.isVisible('#welcome'), false);
  await page.reload();
  await page.waitForFunction(() => document.body.dataset.state === 'done', null, { timeout: 180_000, polling: 100 });
  assert.equal(await page.isVisible('#welcome'), false, 'remembered');
});

test('at 1280 × 720 each view fills the canvas, every spacing label shows and none overlaps another; a narrower window is framed again', async () => {
  await page.setViewportSize({ width: 1280, height: 720 });
  for (const view of ['reset', 'top', 'side', 'end']) {
    await page.click(`[data-view="${view}"]`);
    const span = await drawnSpan(page);
    assert.ok(Math.max(span.w, span.h) > 0.85, `${view}: the tank spans ${span.w.toFixed(2)} × ${span.h.toFixed(2)} of the canvas`);
    const labels = await shownLabels(page);
    assert.deepEqual(overlapping(labels), [], view);
    if (view === 'side' || view === 'reset') {
      const texts = labels.map((l) => l.text);
      for (const k of [1, 2, 3, 4]) assert.ok(texts.some((t) => t.startsWith(`Δx${k} `)), `${view}: Δx${k} in ${texts}`);
      for (const k of [1, 2, 3]) assert.ok(texts.some((t) => t.startsWith(`Δz${k} `)), `${view}: Δz${k} in ${texts}`);
    }
  }
  // With every stiffener spacing asked for, close up: still none over another.
  await page.check('#stiffener-spacings');
  await page.click('[data-view="side"]');
  await page.focus('#canvas');
  for (let i = 0; i < 12; i++) await page.keyboard.press('+');
  await settle(page);
  const close = await shownLabels(page);
  assert.ok(close.length > 3, `${close.length} labels close up`);
  assert.deepEqual(overlapping(close), []);
  await page.uncheck('#stiffener-spacings');
  // The Side view in a narrower window: framed again to its new shape.
  await page.click('[data-view="side"]');
  await page.setViewportSize({ width: 900, height: 720 });
  const narrow = await drawnSpan(page);
  assert.ok(narrow.w > 0.85 && narrow.w <= 1, `narrowed: ${narrow.w.toFixed(2)} of the width`);
  await page.setViewportSize({ width: 1280, height: 800 });
});

test('the compass points to the bow and the ship’s sides as the view turns', async () => {
  const arrow = (id) => page.evaluate((i) => ['x2', 'y2'].map((a) => Number(document.getElementById(i).getAttribute(a))), id);
  const side = await page.evaluate(() => window.tankseg.result.report.input.side);
  assert.equal(side, 'starboard');
  // From above, the bow up the screen: port to the left, starboard to the right.
  await page.click('[data-view="top"]');
  await settle(page);
  const [fx, fy] = await arrow('compass-fore');
  assert.ok(fy < -20 && Math.abs(fx) < 2, `fore ${fx}, ${fy}`);
  const [px] = await arrow('compass-port');
  const [sx] = await arrow('compass-stbd');
  assert.ok(px < -20 && sx > 20, `port ${px}, starboard ${sx}`);
  // From aft along the tank: the bow away from the eye (end-on), port still on the left.
  await page.click('[data-view="end"]');
  await settle(page);
  const [ex, ey] = await arrow('compass-fore');
  assert.ok(Math.hypot(ex, ey) < 8, `end-on: ${ex}, ${ey}`);
  assert.ok((await arrow('compass-port'))[0] < -20);
  assert.equal(await page.isVisible('#compass'), true);
});

test('moving frames slower than 50 ms draw fewer points while moving; at rest every point is drawn again', async () => {
  await page.click('[data-view="reset"]');
  await settle(page);
  const total = await page.evaluate(() => window.tankseg.drawn().points);
  const box = await page.$eval('#canvas', (c) => { const r = c.getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; });
  await page.mouse.move(box[0], box[1]);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) {
    await page.mouse.move(box[0] + i * 20, box[1]);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  }
  await page.mouse.up();
  const frames = await page.evaluate(() => window.tankseg.movingFrames());
  const budget = await page.evaluate(() => window.tankseg.movingBudget());
  assert.ok(frames.length >= 3, `${frames.length} moving frames`);
  const slow = frames.filter((dt) => dt > 50).length;
  if (slow) assert.ok(budget < total, `${slow} of ${frames.length} frames over 50 ms (${frames.map(Math.round)}): the moving budget ${budget} is below the ${total} points`);
  else assert.ok(budget >= Math.min(total, 2_000_000) * 0.99, `every frame fast: ${budget}`);
  await settle(page);
  assert.equal(await page.evaluate(() => window.tankseg.drawn().points), total, 'at rest, all of them');
});
