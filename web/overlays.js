// Overlay geometry from a report (output contract: input coordinates): dimension lines between
// consecutive webframes (Δx) and stringer decks (Δz), and the fitted plates' outlines. Everything
// is returned in the viewer's local coordinates (input minus the cloud's offset).

const TICK_M = 0.6;

/// Height (along z) of a plane [a, b, c, d] above the point (x, y); null for a vertical plane.
function planeZ(plane, x, y) {
  const [a, b, c, d] = plane;
  return Math.abs(c) < 0.3 ? null : -(a * x + b * y + d) / c;
}

/// Signed distance along a horizontal direction u from point p to a vertical plane.
function planeAlong(plane, p, u) {
  const [a, b, c, d] = plane;
  const denom = a * u[0] + b * u[1];
  if (Math.abs(denom) < 0.3) return null;
  return -(a * p[0] + b * p[1] + c * p[2] + d) / denom;
}

/// The tank frame of a report: point at tank coordinates (x, y, z) in input coordinates.
function frameOf(report) {
  const { origin, x_axis: X, y_axis: Y } = report.frame;
  return (x, y, z) => [origin[0] + X[0] * x + Y[0] * y, origin[1] + X[1] * x + Y[1] * y, origin[2] + z];
}

/// Spacing dimensions: `lines` (pairs of points, local), `labels` ({anchor, text, kind, index}).
/// `deckCode` is the stringer decks' label code (their outlines place the Δz dimensions).
export function dimensions(report, offset, outlines, deckCode) {
  const at = frameOf(report);
  const local = (p) => [p[0] - offset[0], p[1] - offset[1], p[2] - offset[2]];
  const hull = report.hull;
  const origin = report.frame.origin;
  const X = report.frame.x_axis;
  const Y = report.frame.y_axis;
  const zOf = (s, fallback) => (hull[s] ? planeZ(hull[s].plane, origin[0], origin[1]) - origin[2] : fallback);
  const yOf = (s, fallback) => (hull[s] ? planeAlong(hull[s].plane, origin, Y) ?? fallback : fallback);
  const xOf = (s, fallback) => (hull[s] ? planeAlong(hull[s].plane, origin, X) ?? fallback : fallback);
  const zDeck = zOf('deck', 20);
  const yMid = (yOf('outer_side_shell', 0) + yOf('inner_side', 0)) / 2;
  const lines = [];
  const labels = [];

  // Δx along the tank, just under the deck, over the tank's centre line.
  const wf = report.webframes;
  const zDim = zDeck - 1.0;
  for (let i = 0; i < wf.length; i++) {
    lines.push({ a: local(at(wf[i].x, yMid, zDim - TICK_M)), b: local(at(wf[i].x, yMid, zDim + TICK_M)), kind: 'webframe' });
    if (i + 1 < wf.length) {
      lines.push({ a: local(at(wf[i].x, yMid, zDim)), b: local(at(wf[i + 1].x, yMid, zDim)), kind: 'webframe' });
      const s = report.webframe_spacings[i];
      labels.push({ anchor: local(at((wf[i].x + wf[i + 1].x) / 2, yMid, zDim)), text: `Δx${i + 1} ${s.toFixed(2)} m`, kind: 'webframe', index: i });
    }
  }

  // Δz up the tank, over the stringer decks (their outlines say where they run), near the aft end.
  const decks = report.stringer_decks;
  if (decks.length) {
    const deckCorners = outlines.filter((o) => o.label === deckCode).flatMap((o) => o.corners);
    let yDim = yMid;
    if (deckCorners.length) {
      const toTankY = (c) => (c[0] + offset[0] - origin[0]) * Y[0] + (c[1] + offset[1] - origin[1]) * Y[1];
      yDim = deckCorners.map(toTankY).reduce((s, v) => s + v, 0) / deckCorners.length;
    }
    const xAft = xOf('aft_bulkhead', wf.length ? wf[0].x - 3 : 0);
    const xDim = xAft + 1.0;
    const tickAlong = (x, y, z) => [local(at(x, y - TICK_M, z)), local(at(x, y + TICK_M, z))];
    for (let i = 0; i < decks.length; i++) {
      const [a, b] = tickAlong(xDim, yDim, decks[i].z);
      lines.push({ a, b, kind: 'stringer' });
      if (i + 1 < decks.length) {
        lines.push({ a: local(at(xDim, yDim, decks[i].z)), b: local(at(xDim, yDim, decks[i + 1].z)), kind: 'stringer' });
        const s = report.stringer_spacings[i];
        labels.push({ anchor: local(at(xDim, yDim, (decks[i].z + decks[i + 1].z) / 2)), text: `Δz${i + 1} ${s.toFixed(2)} m`, kind: 'stringer', index: i });
      }
    }
  }
  return { lines, labels };
}

/// Outlines from the worker's flat array: per outline label, instance, 4 corners × xyz (local).
export function parseOutlines(flat) {
  const out = [];
  for (let i = 0; i + 14 <= flat.length; i += 14) {
    const corners = [0, 1, 2, 3].map((k) => Array.from(flat.slice(i + 2 + 3 * k, i + 5 + 3 * k)));
    out.push({ label: flat[i], instance: flat[i + 1], corners });
  }
  return out;
}

/// Outline rectangles as line pairs.
export function outlineLines(outlines) {
  return outlines.flatMap((o) => [0, 1, 2, 3].map((k) => ({ a: o.corners[k], b: o.corners[(k + 1) % 4], label: o.label })));
}
