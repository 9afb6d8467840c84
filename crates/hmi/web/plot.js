// The track plot the live view and the replay share: a metric grid (north up, east right),
// the survey's mosaic under it when there is one (`background: {image, georef}`),
// the truth (solid) and the estimate (dashed), the recovery point, the object, the vehicle
// with its heading. Only drawing: every number comes from the API.
"use strict";

// Fits [north_min, north_max, east_min, east_max] into the canvas (north up, one scale),
// draws a metric grid, 1, 2, 5, 10 … m apart, and returns the map: x(east), y(north), k
// (pixels per metre), and its inverse: world(px, py) → [north, east].
function metricView(canvas, [n0, n1, e0, e1]) {
  const ctx = canvas.getContext("2d");
  const k = Math.min(canvas.width / (e1 - e0), canvas.height / (n1 - n0));
  const ox = (canvas.width - (e1 - e0) * k) / 2, oy = (canvas.height - (n1 - n0) * k) / 2;
  const x = (e) => (e - e0) * k + ox;
  const y = (n) => canvas.height - ((n - n0) * k + oy);
  const world = (px, py) => [(canvas.height - py - oy) / k + n0, (px - ox) / k + e0];
  const step = [1, 2, 5, 10, 20, 50].find((s) => s * k >= 40) || 100;
  ctx.strokeStyle = "#1f3b52";
  ctx.fillStyle = "#6d8aa3";
  ctx.font = "11px sans-serif";
  ctx.lineWidth = 1;
  for (let e = Math.ceil(e0 / step) * step; e <= e1; e += step) {
    ctx.beginPath(); ctx.moveTo(x(e), 0); ctx.lineTo(x(e), canvas.height); ctx.stroke();
    ctx.fillText("E " + e, x(e) + 2, canvas.height - 4);
  }
  for (let n = Math.ceil(n0 / step) * step; n <= n1; n += step) {
    ctx.beginPath(); ctx.moveTo(0, y(n)); ctx.lineTo(canvas.width, y(n)); ctx.stroke();
    ctx.fillText("N " + n, 2, y(n) - 2);
  }
  return { x, y, k, world };
}

function plotTrack(canvas, p) {
  const ctx = canvas.getContext("2d");
  ctx.fillStyle = "#0d2233";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const pts = p.truth.concat(p.nav, p.future || [], p.marks.map((m) => [m[0], m[1]]));
  if (p.object) pts.push(p.object);
  if (!pts.length) return;
  let [n0, n1, e0, e1] = [Infinity, -Infinity, Infinity, -Infinity];
  for (const [n, e] of pts) {
    n0 = Math.min(n0, n); n1 = Math.max(n1, n);
    e0 = Math.min(e0, e); e1 = Math.max(e1, e);
  }
  const { x, y, k } = metricView(canvas, [n0 - 2, n1 + 2, e0 - 2, e1 + 2]);
  // The survey's mosaic under the track, where its georeference puts it (north up).
  const bg = p.background;
  if (bg && bg.image && bg.georef && !bg.georef.rotation_deg) {
    const g = bg.georef, m = g.metres_per_pixel;
    ctx.globalAlpha = 0.85;
    ctx.drawImage(bg.image, x(g.origin_east - m / 2), y(g.origin_north + m / 2), bg.image.width * m * k, bg.image.height * m * k);
    ctx.globalAlpha = 1;
  }
  const line = (track, colour, dash) => {
    if (track.length < 2) return;
    ctx.strokeStyle = colour;
    ctx.setLineDash(dash);
    ctx.lineWidth = 2;
    ctx.beginPath();
    track.forEach(([n, e], i) => (i ? ctx.lineTo(x(e), y(n)) : ctx.moveTo(x(e), y(n))));
    ctx.stroke();
    ctx.setLineDash([]);
  };
  if (p.recovery) {
    ctx.strokeStyle = "#34c759";
    ctx.beginPath(); ctx.arc(x(p.recovery[1]), y(p.recovery[0]), 6, 0, 2 * Math.PI); ctx.stroke();
  }
  if (p.object) {
    ctx.fillStyle = "#ffd60a";
    ctx.fillRect(x(p.object[1]) - 4, y(p.object[0]) - 4, 8, 8);
  }
  if (p.future) line(p.future, "#2b4a63", []);
  line(p.nav, "#ff9f0a", [6, 4]);
  line(p.truth, "#64d2ff", []);
  if (p.vehicle) {
    const [n, e, , yaw] = p.vehicle;
    ctx.save();
    ctx.translate(x(e), y(n));
    ctx.rotate(yaw);
    ctx.fillStyle = "#fff";
    ctx.beginPath(); ctx.moveTo(0, -10); ctx.lineTo(6, 8); ctx.lineTo(-6, 8); ctx.closePath(); ctx.fill();
    ctx.restore();
  }
}
