// Survey planning (docs/hmi.md; Fig. 2a of the paper): the scenario's base map (its area,
// the known obstacles, the start, the recovery point) on a metric grid; two clicks mark the
// survey rectangle's opposite corners (whole decimetres); Plan posts it with the altitude
// and overlap to POST /api/survey, which answers the lawnmower the Survey primitive will
// fly, its distance, duration, energy and coverage, the survey XML and missions/survey.mcl
// instantiated and proved. "Run this survey" puts that mission in the editor and runs it.
"use strict";
(() => {
  const canvas = $("basemap");
  let map = null, view = null;
  let corners = [];
  let planned = null;

  function draw() {
    const ctx = canvas.getContext("2d");
    ctx.fillStyle = "#0d2233";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (!map) return;
    view = metricView(canvas, [map.north[0], map.north[1], map.east[0], map.east[1]]);
    const { x, y, k } = view;
    for (const o of map.obstacles) {
      ctx.save();
      ctx.translate(x(o.position[1]), y(o.position[0]));
      ctx.rotate(o.yaw);
      ctx.fillStyle = "#8e8e93";
      ctx.fillRect((-o.size[1] / 2) * k, (-o.size[0] / 2) * k, o.size[1] * k, o.size[0] * k);
      ctx.restore();
    }
    ctx.fillStyle = "#fff";
    ctx.fillRect(x(map.start[1]) - 3, y(map.start[0]) - 3, 7, 7);
    ctx.strokeStyle = "#34c759";
    ctx.beginPath(); ctx.arc(x(map.recovery[1]), y(map.recovery[0]), 6, 0, 2 * Math.PI); ctx.stroke();
    if (planned) {
      ctx.strokeStyle = "#64d2ff";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      planned.tracks.forEach(([n, e], i) => (i ? ctx.lineTo(x(e), y(n)) : ctx.moveTo(x(e), y(n))));
      ctx.stroke();
    }
    ctx.strokeStyle = "#ffd60a";
    ctx.lineWidth = 2;
    if (corners.length === 2) {
      const [[n0, e0], [n1, e1]] = corners;
      ctx.strokeRect(x(Math.min(e0, e1)), y(Math.max(n0, n1)), Math.abs(e1 - e0) * k, Math.abs(n1 - n0) * k);
    }
    for (const [n, e] of corners) ctx.fillRect(x(e) - 2, y(n) - 2, 5, 5);
  }

  const dm = (v) => Math.round(v * 10) / 10;
  function at(ev) {
    const r = canvas.getBoundingClientRect();
    const [n, e] = view.world(ev.clientX - r.left, ev.clientY - r.top);
    return [dm(n), dm(e)];
  }

  canvas.addEventListener("mousemove", (ev) => {
    if (view) $("survey-cursor").textContent = "N " + at(ev)[0] + "  E " + at(ev)[1] + " m";
  });
  canvas.addEventListener("click", (ev) => {
    if (!view) return;
    if (corners.length === 2) corners = [];
    corners.push(at(ev));
    planned = null;
    $("survey-run").disabled = true;
    draw();
  });

  async function loadMap() {
    try {
      const path = $("survey-scenario").value;
      map = await api("/api/scenario" + (path ? "?path=" + encodeURIComponent(path) : ""));
      canvas.dataset.ready = "1";
      draw();
    } catch (e) {
      $("survey-verdict").textContent = "error: " + e.message;
    }
  }

  // The area asked: from the clicks, or from the page's address (?survey=N0,E0,N1,E1).
  function area() {
    if (corners.length !== 2) return null;
    const [[a, b], [c, d]] = corners;
    return [Math.min(a, c), Math.min(b, d), Math.max(a, c), Math.max(b, d)];
  }

  async function plan() {
    const v = $("survey-verdict");
    const a = area();
    if (!a) {
      v.textContent = "click two opposite corners of the area first";
      v.className = "refused";
      return;
    }
    v.textContent = "planning…";
    v.className = "";
    try {
      const r = await api("/api/survey", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({
          area: a,
          altitude: Number($("survey-altitude").value),
          overlap: Number($("survey-overlap").value),
          scenario: $("survey-scenario").value || null,
        }),
      });
      planned = { tracks: r.plan.tracks, mission: r.mission.source };
      const p = r.plan;
      const dl = $("survey-facts");
      dl.replaceChildren();
      fact(dl, "area", a[0] + "…" + a[2] + " N, " + a[1] + "…" + a[3] + " E: " + p.area_m2 + " m²");
      fact(dl, "tracks", p.track_count + " tracks, footprint " + p.footprint.join(" × ") + " m");
      fact(dl, "distance", p.distance_m + " m (pattern " + p.pattern_m + ", approach " + p.approach_m + ", return " + p.return_m + ")");
      fact(dl, "duration", (p.duration_s / 60).toFixed(1) + " min");
      fact(dl, "energy", p.energy_wh + " Wh, " + p.battery_percent + " % of the battery");
      fact(dl, "coverage", p.covered_m2 + " m² swept by the footprint (overlaps counted twice), " + p.images + " images");
      for (const w of r.warnings) fact(dl, "warning", w);
      $("survey-xml").textContent = r.xml;
      $("survey-mission").textContent = r.mission.source;
      const ver = r.verification;
      showProof(ver, $("survey-proof"));
      $("survey-diagnostics").textContent = ver.rendered || "no warnings";
      if (ver.compiled && ver.proved && !ver.unbound.length) {
        v.textContent = "survey mission proved deadlock-free and properly terminating (" + ver.net[0] + " places)";
        v.className = "proved";
        $("survey-run").disabled = false;
      } else {
        v.textContent = "the survey mission does not verify (below)";
        v.className = "refused";
      }
      canvas.dataset.planned = String(p.track_count);
      draw();
    } catch (e) {
      v.textContent = "error: " + e.message;
      v.className = "refused";
    }
  }

  function runIt() {
    if (!planned) return;
    $("source").value = planned.mission;
    $("params").value = "";
    $("scenarios").value = $("survey-scenario").value;
    $("run").click();
  }

  async function init() {
    await options($("survey-scenario"), "/api/scenarios", "scenarios", $("survey-verdict"));
    await loadMap();
    const q = new URLSearchParams(location.search).get("survey");
    if (q) {
      const [n0, e0, n1, e1] = q.split(",").map(Number);
      corners = [[n0, e0], [n1, e1]];
      draw();
      await plan();
    }
  }

  $("survey-scenario").addEventListener("change", () => {
    corners = [];
    planned = null;
    loadMap();
  });
  $("survey-plan").addEventListener("click", plan);
  $("survey-run").addEventListener("click", runIt);
  init();
})();
